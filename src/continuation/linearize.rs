//! The linearisation of the discrete system at a point: the Jacobian (with boundary rows)
//! and the derivative of the residual with respect to the continuation parameter.

use super::param::SweepParam;
use crate::model::Params;
use crate::solver::{Solver, System};
use faer::Mat;

/// J = ∂R/∂θ and R_λ = ∂R/∂λ at (θ, λ), plus R itself.
pub struct Linearization {
    pub residual: Vec<f64>,
    pub jacobian: Mat<f64>,
    pub r_lambda: Vec<f64>,
}

/// Builds the linearisation on the grid of `theta` (degree theta.len() − 1).
pub fn linearize(
    solver: &mut Solver,
    p: &Params,
    param: SweepParam,
    theta: &[f64],
) -> Linearization {
    let n = theta.len() - 1;
    let op = solver.operator(n, p);
    let system = System::new(&op, p);
    let residual = system.residual(theta);
    let jacobian = system.jacobian(theta);
    let r_lambda = match param {
        SweepParam::G => system.d_residual_d_g(theta),
        SweepParam::A => system.d_residual_d_a(theta, p),
        SweepParam::Alpha => system.d_residual_d_alpha(theta, p),
        SweepParam::Ws | SweepParam::Wa => {
            // Central difference in the kernel width (the operator depends on it through
            // Gaussians); one-sided at the ends of [0, 1].
            let w = param.get(p);
            let h = 1e-6 * w.max(1e-2);
            let (lo, hi) = ((w - h).max(0.0), (w + h).min(1.0));
            let r = |v: f64, solver: &mut Solver| {
                let q = param.set(p, v);
                let op = solver.operator(n, &q);
                System::new(&op, &q).residual(theta)
            };
            let (rl, rh) = (r(lo, solver), r(hi, solver));
            rl.iter()
                .zip(&rh)
                .map(|(a, b)| (b - a) / (hi - lo))
                .collect()
        }
    };
    Linearization {
        residual,
        jacobian,
        r_lambda,
    }
}
