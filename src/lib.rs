//! elastica — equilibria of a sagging elastica with intrinsic curvature sensing and
//! actuation (arXiv:2509.17572): spectral grid → model → solver → observables.
//!
//! Transcendentals in the hot paths go through the `libm` crate rather than the system
//! libm: on this project's machines glibc's `exp`/`sin`/`cos` ran 35× slower (140 ns per
//! call) right after faer's AVX matrix kernels, while `libm`'s stayed at 4 ns.

pub mod continuation;
pub mod dynamics;
pub mod figures;
pub mod model;
pub mod morph;
pub mod replay;
pub mod solver;
pub mod spectral;
#[cfg(feature = "render")]
pub mod view;

// The numerics, flat at the root (the modules stay available for the rest).
pub use continuation::{
    ArclengthBounds, Branch, BranchPoint, CancelToken, Event, EventKind, PhaseKind, PhaseSpec,
    Range, SweepOptions, SweepParam, arclength, equilibria, natural,
};
pub use model::{
    Convention, DEFAULT_STIFFNESS, DEFAULT_THICKNESS, Params, Regime, Resolution, TipBc,
};
pub use morph::{
    Axis, Landscape, LandscapeSpec, MorphParams, MorphSolution, MorphTip, Morpher, Target,
    landscape,
};
pub use replay::{ReplayOptions, ReplayPoint, replay};
pub use solver::{Solution, SolveError, Solver, Stability};
#[cfg(feature = "window")]
pub mod app;
#[cfg(feature = "window")]
pub mod cli;
pub mod output;
#[cfg(feature = "render")]
pub mod render;
