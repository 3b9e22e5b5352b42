//! Shape morphing with limited sensing and actuation (arXiv:2509.17572, Fig. 4): a rod
//! that senses a target curvature through a Gaussian kernel, computes with a perfect
//! model the moment that would hold the sensed shape against gravity, and applies it
//! through a second kernel with gain K. The shape error E(K, W) between the equilibrium
//! reached and the target, its landscape, the optimal width W*(K) and its power law.

mod column;
mod fit;
mod landscape;
mod output;
mod params;
mod solve;
mod target;

pub use column::{Column, MorphSolution, MorphSummary, Workspace};
pub use fit::{PowerLawFit, fit_power_law, minimise_bracketed};
pub use landscape::{
    Axis, Landscape, LandscapePoint, LandscapeSpec, WStar, finish, landscape, optimal_widths,
    width_line,
};
pub use output::{fit_json, landscape_csv, wstar_csv};
pub use params::{MorphError, MorphParams, MorphTip};
pub use solve::Morpher;
pub use target::{DEFAULT_TARGET, Target};
