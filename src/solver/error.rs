//! Typed failures of a solve: bad parameters, Newton not converging, resolution not reached.

use crate::model::ParamError;
use thiserror::Error;

#[derive(Debug, Clone, Error)]
pub enum SolveError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("Newton did not converge at N = {n}: {iterations} iterations, residual {residual:.3e}")]
    NotConverged {
        n: usize,
        iterations: usize,
        residual: f64,
    },
    #[error(
        "resolution not reached: at N = {n} the trailing Chebyshev coefficients are {tail:.2e} (tolerance {tol:.0e})"
    )]
    Unresolved { n: usize, tail: f64, tol: f64 },
    #[error(
        "continuation from the straight rod stopped in the {stage} ramp at {reached:.6} of the way: {cause}"
    )]
    ContinuationFailed {
        stage: &'static str,
        reached: f64,
        /// Why (part of the message, not a separate source, so it is said once).
        cause: Box<SolveError>,
    },
}
