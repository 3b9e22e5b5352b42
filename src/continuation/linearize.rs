//! The linearisation of the discrete system at a point: the Jacobian (with boundary rows)
//! and the derivative of the residual with respect to the continuation parameter.

use super::param::SweepParam;
use crate::model::{
    Params, Regime, TipBc, gaussian_convolution, kernel_matrix, kernel_quadrature_error,
};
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
            match d_residual_d_width(&op, p, param, theta) {
                Some(v) => v,
                None => {
                    // The operator's kernel of this width is not the Clenshaw–Curtis
                    // matrix (a narrow kernel integrated against the interpolant), whose
                    // width derivative is not available here: central difference.
                    let w = param.get(p);
                    let h = 1e-6 * w;
                    let r = |v: f64, solver: &mut Solver| {
                        let q = param.set(p, v);
                        let op = solver.operator(n, &q);
                        System::new(&op, &q).residual(theta)
                    };
                    let (rl, rh) = (r(w - h, solver), r(w + h, solver));
                    rl.iter()
                        .zip(&rh)
                        .map(|(a, b)| (b - a) / (2.0 * h))
                        .collect()
                }
            }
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

/// Exact ∂R/∂W_s or ∂R/∂W_a at a positive width, from the derivative of the Gaussian
/// kernel: R = D²θ + A·D·K_a·K_s·D·θ − G(1 − s) cos θ in the collocation rows, so
/// ∂R/∂W_s = A·D·K_a·(∂K_s/∂w)·D·θ and ∂R/∂W_a = A·D·(∂K_a/∂w)·K_s·D·θ (a kernel of
/// width 0 is the identity). The clamp row θ(0) does not depend on the widths; the tip
/// row θ'(1) does not either, unless it is the zero-moment row θ'(1) + A·(K_a K_s D θ)(1).
/// `None` when the operator's kernel of the swept width is not the Clenshaw–Curtis matrix
/// `gaussian_convolution` (whose derivative `gaussian_convolution_dw` is).
fn d_residual_d_width(
    op: &Operator,
    p: &Params,
    param: SweepParam,
    theta: &[f64],
) -> Option<Vec<f64>> {
    let n = theta.len() - 1;
    let grid = &op.grid;
    let w = if param == SweepParam::Ws {
        op.ws
    } else {
        op.wa
    };
    let cc = gaussian_convolution(grid, w);
    if kernel_matrix(grid, w).0 != cc {
        return None;
    }
    let dk = grid.gaussian_convolution_dw(w);
    // ∂(K_a K_s D θ)/∂w, the derivative of the moment per unit gain
    let dm = if param == SweepParam::Ws {
        let u = mat_vec(&dk, &grid.derivative(theta));
        if op.wa > 0.0 {
            mat_vec(&kernel_matrix(grid, op.wa).0, &u)
        } else {
            u
        }
    } else {
        mat_vec(&dk, &mat_vec(&op.sensing, theta))
    };
    let mut v: Vec<f64> = grid.derivative(&dm).iter().map(|x| p.a * x).collect();
    v[0] = 0.0;
    v[n] = if p.bc == TipBc::Moment {
        p.a * dm[n]
    } else {
        0.0
    };
    Some(v)
}
