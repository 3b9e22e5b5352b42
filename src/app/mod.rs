//! The explorer window (eframe): controls, the live rod, branch plots, and the solver
//! thread behind them. Only this module knows eframe; it never touches matrices.

mod explorer;
mod state;
mod worker;

pub use explorer::{Autopilot, Explorer, Tab, run_window};
pub use state::{Preset, Settings, SliderRange, builtin_presets};
pub use worker::{Reply, Request, Worker};
