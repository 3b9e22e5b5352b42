//! The nonlinear boundary-value solver: cached operators, Newton on a fixed grid,
//! automatic resolution, and the homotopy that reaches hard points from the straight rod.

mod affine;
pub mod contact;
mod dense;
mod eigenbasis;
mod error;
mod geometry;
mod homotopy;
mod interior;
mod newton;
mod operator;
mod solution;
mod solve;
mod stability;
mod tracking;

pub use dense::Lu;
pub use error::SolveError;
pub use geometry::{Crossing, GAP_SEPARATION, SAMPLES, SelfCheck, can_cross, crossing, self_check};
pub use homotopy::HomotopyReport;
pub use interior::Factored;
pub(crate) use newton::inf_norm;
pub use newton::{
    CHORD_RATE, NewtonCounts, NewtonOptions, NewtonRun, NewtonWorkspace, SIGN_MARGIN, System,
};
pub use operator::Operator;
pub use solution::{ContactReport, MAX_STEP_CHANGE, ShapePoint, Solution, Summary, end_values};
pub(crate) use solve::observable_change;
pub use solve::{
    ALONE_MAX_N, AUTO_KERNEL_TOL, AUTO_LADDER, AUTO_TAIL_TOL, CONTACT_N_TOL, CONTACT_RUNGS, Solver,
};
pub use stability::{Stability, spectrum_of, stability_of};
pub use tracking::{FULL_EVERY, StabilityTracker, TrackingCounts};
