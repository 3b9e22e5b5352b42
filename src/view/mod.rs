//! Drawing code shared by the explorer window and the headless renderer: the rod, the
//! branch plots and the profiles, all from plain data (no solver, no matrices).

mod colors;
mod figure;
mod frame;
mod heat;
mod morph;
mod motion;
mod plots;
mod rod;
mod shape;

pub use colors::{Palette, diverging};
pub use figure::draw_figure;
pub use frame::{VideoFrame, video_frame};
pub use heat::{cached_texture, colour_bar, viridis};
pub use morph::{
    HeatMap, LandscapeView, MorphFrame, MorphView, heat_map, morph_frame, morph_shapes,
};
pub use motion::{MotionFrame, motion_frame, time_plots};
pub use plots::{BranchPlot, Observable, branch_plot, profiles_plot};
pub use rod::{ColorBy, RodStyle, draw_rod, draw_rod_with};
pub use shape::ShapeView;
