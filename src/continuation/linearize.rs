//! The linearisation of the discrete system at a point: the Jacobian (with boundary rows)
//! and the derivative of the residual with respect to the continuation parameter.

use super::param::SweepParam;
use crate::model::{Params, Regime, TipBc, kernel_quadrature_error};
use crate::solver::{Operator, Solver, System};
use crate::spectral::mat_vec;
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
        SweepParam::Ws | SweepParam::Wa if p.regime() == Regime::Global => {
            // The global regime has no kernels: nothing depends on the widths.
            vec![0.0; n + 1]
        }
        SweepParam::Ws | SweepParam::Wa if param.get(p) > 0.0 => {
            d_residual_d_width(&op, p, param, theta)
        }
        SweepParam::Ws | SweepParam::Wa => {
            // At w = 0 the width derivative does not exist: the truncated kernel jumps
            // from the identity (K_w f → f/2 at the ends as w → 0+, a boundary layer of
            // width w), so a difference quotient over a tiny h is O(1/h) in the boundary
            // rows. What is returned is the one-sided difference from w = 0 to the
            // smallest width h (doubling from 1e-3) whose Gaussian the nodes resolve
            // (Clenshaw–Curtis error on constants ≤ 1e-10), i.e. the secant to the first
            // nonzero width this grid can represent.
            let grid = solver.grid(n);
            let mut h = 1e-3;
            while h < 0.5 && kernel_quadrature_error(&grid, h) > 1e-10 {
                h *= 2.0;
            }
            let q = param.set(p, h);
            let op_h = solver.operator(n, &q);
            let rh = System::new(&op_h, &q).residual(theta);
            rh.iter().zip(&residual).map(|(b, a)| (b - a) / h).collect()
        }
    };
    Linearization {
        residual,
        jacobian,
        r_lambda,
    }
}

/// Exact ∂R/∂W_s or ∂R/∂W_a at a positive width, from the derivative of the kernel
/// matrix (Clenshaw–Curtis or product rule, whichever built it; cached in the operator):
/// R = D²θ + A·D·K_a·K_s·D·θ − G(1 − s) cos θ in the collocation rows, so
/// ∂R/∂W_s = A·D·K_a·(∂K_s/∂w)·D·θ and ∂R/∂W_a = A·D·(∂K_a/∂w)·K_s·D·θ (a kernel of
/// width 0 is the identity). The clamp row θ(0) does not depend on the widths; the tip
/// row θ'(1) does not either, unless it is the zero-moment row θ'(1) + A·(K_a K_s D θ)(1).
fn d_residual_d_width(op: &Operator, p: &Params, param: SweepParam, theta: &[f64]) -> Vec<f64> {
    let n = theta.len() - 1;
    let grid = &op.grid;
    let sensing = param == SweepParam::Ws;
    let dk = op.kernel_dw(sensing).expect("called at a positive width");
    // ∂(K_a K_s D θ)/∂w, the derivative of the moment per unit gain
    let dm = if sensing {
        let u = mat_vec(dk, &grid.derivative(theta));
        match op.actuation() {
            Some(ka) => mat_vec(ka, &u),
            None => u,
        }
    } else {
        mat_vec(dk, &mat_vec(&op.sensing, theta))
    };
    let mut v: Vec<f64> = grid.derivative(&dm).iter().map(|x| p.a * x).collect();
    v[0] = 0.0;
    v[n] = if p.bc == TipBc::Moment {
        p.a * dm[n]
    } else {
        0.0
    };
    v
}
