//! Headless rendering: scenario files, an offscreen egui/wgpu target, and the frame
//! sequences that stand in for the paper's SI videos.

mod damage;
mod frames;
mod morph_frames;
mod morph_scenario;
mod motion_frames;
mod motion_scenario;
mod offscreen;
mod pixels;
mod plan;
#[cfg(test)]
mod reference;
mod scenario;
mod sink;
mod solid_fill;

pub use frames::{RenderReport, RenderSettings, data_csv, encode_png, render};
pub use morph_frames::{MorphReport, figure_png, landscape_png, render_morph};
pub use morph_scenario::{MorphScenario, is_morph_scenario};
pub use motion_frames::{MotionReport, describe_end, render_motion};
pub use motion_scenario::{MotionScenario, is_motion_scenario};
pub use offscreen::{Offscreen, RenderError};
pub use scenario::{MAX_FRAMES, Scenario, ScenarioError};
pub use sink::{ClaimedDir, LOCK_FILE, QUEUE_FRAMES, check_gif, claim_dir};
