//! Continuation and bifurcation: natural and pseudo-arclength continuation, stability,
//! all equilibria at one point (deflation), and phase diagrams over parameter grids.

mod arclength;
mod branch;
mod cancel;
mod deflation;
mod linearize;
mod natural;
mod param;
mod phase;
mod relax;
mod snaking;

pub use arclength::{ArclengthBounds, arclength};
pub use branch::{
    Branch, BranchPoint, Event, EventKind, PointKind, RampEnd, contact_cells, points_csv,
};
pub use cancel::CancelToken;
pub use deflation::{Equilibrium, EquilibriumSummary, STARTING_SHAPES, equilibria};
pub use linearize::{Linearization, linearize};
pub use natural::{AfterLoss, SweepOptions, check_sweep, natural};
pub use param::{MAX_RANGE_COUNT, Range, RangeError, SweepParam, grid};
pub use phase::{Along, LineResult, MAX_PHASE_POINTS, PhaseKind, PhaseSpec, Transition, phase_csv};
pub use relax::{RelaxOptions, RelaxSummary, Relaxed, relax};
pub use snaking::{Accumulation, SHRINKING_SPACINGS, SPREAD, accumulating_folds};

use crate::model::ParamError;
use crate::solver::{Solution, SolveError, Solver, Stability};
use thiserror::Error;

/// Why a continuation could not run at all (points that fail are recorded, not errors).
#[derive(Debug, Clone, Error)]
pub enum SweepError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Range(#[from] RangeError),
    #[error("steps must be between 2 and 1000000, got {0}")]
    Steps(usize),
    #[error("parameter alpha can only be swept in the global regime (--regime global)")]
    AlphaNeedsGlobal,
    #[error(
        "parameter {0} does not enter the global regime (its uniform moment is set by alpha alone); sweep G or alpha there"
    )]
    NotInGlobal(SweepParam),
    #[error("no equilibrium at the start of the sweep: {0}")]
    Start(SolveError),
}

/// Stability of a converged solution (eigenvalues of the constrained linearisation),
/// followed along the branch by the solver's tracker.
pub fn stability_at(solver: &mut Solver, sol: &Solution) -> Option<Stability> {
    solver.stability(sol)
}

/// ‖a − b‖ in the Clenshaw–Curtis-weighted L² norm on the grid of `like`.
pub(crate) fn weighted_norm(like: &Solution, a: &[f64], b: &[f64]) -> f64 {
    weighted_distance(like.weights(), a, b)
}

/// ‖a − b‖ in the L² norm of the quadrature `weights`.
pub(crate) fn weighted_distance(weights: &[f64], a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(weights)
        .map(|((x, y), w)| w * (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
