//! The explorer window (eframe): controls, the live rod, branch plots, and the solver
//! thread behind them. Only this module knows eframe; it never touches matrices.

mod explorer;
mod morph_panel;
mod morph_worker;
mod motion_worker;
mod state;
mod worker;

pub use explorer::{Autopilot, Explorer, Mode, Tab, run_window};
pub use morph_panel::{MorphPanel, MorphSettings};
pub use morph_worker::{MorphReply, MorphRequest, MorphWorker};
pub use motion_worker::{MOTION_FPS, MotionReply, MotionRequest, MotionWorker};
pub use state::{Preset, Settings, SliderRange, builtin_presets};
pub use worker::{Reply, Request, Worker};
