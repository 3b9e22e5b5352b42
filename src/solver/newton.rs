//! Newton's method with the exact Jacobian on one grid: collocation rows
//! L θ − G(1 − s) cos θ = 0, with the clamp row θ(0) = 0 and the tip row replacing the ends.

use super::dense::Lu;
use super::operator::Operator;
use crate::model::{Params, Regime, TipBc};
use faer::Mat;
use std::sync::Arc;

/// Stopping rules for Newton's method.
#[derive(Debug, Clone, Copy)]
pub struct NewtonOptions {
    pub max_iterations: usize,
    /// Converged when the update is below this, relative to max(1, ‖θ‖∞).
    pub step_tol: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iterations: 30,
            step_tol: 1e-12,
        }
    }
}

/// What one Newton run produced (converged or not).
#[derive(Debug, Clone)]
pub struct NewtonRun {
    pub theta: Vec<f64>,
    pub iterations: usize,
    /// ‖R‖∞ before each update and after the last one.
    pub history: Vec<f64>,
    pub converged: bool,
    /// Sign of det of the last Jacobian factored (+1/−1; 0 if none was).
    pub det_sign: f64,
}

/// The discretised system for one parameter point on one operator.
pub struct System<'a> {
    op: &'a Operator,
    lin: Arc<Mat<f64>>,
    tip_row: Vec<f64>,
    tip_value: f64,
    load: Vec<f64>,
}

impl<'a> System<'a> {
    pub fn new(op: &'a Operator, p: &Params) -> Self {
        let global = p.regime() == Regime::Global;
        let a = if global { 0.0 } else { p.a };
        let lin = op.linear(a);
        let n = op.grid.degree();
        let d = op.grid.d1();
        let tip_row: Vec<f64> = (0..=n)
            .map(|j| {
                let base = d[(n, j)];
                if !global && p.bc == TipBc::Moment {
                    base + a * op.moment[(n, j)]
                } else {
                    base
                }
            })
            .collect();
        let tip_value = if global { p.alpha } else { 0.0 };
        let load = op.grid.nodes().iter().map(|s| p.g * (1.0 - s)).collect();
        Self {
            op,
            lin,
            tip_row,
            tip_value,
            load,
        }
    }

    /// R(θ) with the boundary rows in place of the end rows.
    pub fn residual(&self, theta: &[f64]) -> Vec<f64> {
        let mut r = crate::spectral::mat_vec(&self.lin, theta);
        for ((ri, &t), &q) in r.iter_mut().zip(theta).zip(&self.load) {
            *ri -= q * libm::cos(t);
        }
        let n = theta.len() - 1;
        r[0] = theta[0];
        r[n] = self
            .tip_row
            .iter()
            .zip(theta)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            - self.tip_value;
        r
    }

    /// Makes `theta` satisfy the (linear) boundary rows: θ(0) = 0, and the tip row solved
    /// for θ(1) with the other values kept.
    pub fn impose_boundary(&self, theta: &mut [f64]) {
        let n = theta.len() - 1;
        theta[0] = 0.0;
        let row: f64 = self
            .tip_row
            .iter()
            .zip(theta.iter())
            .map(|(a, b)| a * b)
            .sum();
        theta[n] -= (row - self.tip_value) / self.tip_row[n];
    }

    /// ∂R/∂θ with the boundary rows.
    pub fn jacobian(&self, theta: &[f64]) -> Mat<f64> {
        let mut j = Mat::zeros(theta.len(), theta.len());
        self.jacobian_into(theta, &mut j);
        j
    }

    /// Writes ∂R/∂θ into `j` (same size), allocating nothing.
    pub fn jacobian_into(&self, theta: &[f64], j: &mut Mat<f64>) {
        let n = theta.len() - 1;
        j.copy_from(self.lin.as_ref());
        for (i, (&t, &q)) in theta.iter().zip(&self.load).enumerate() {
            j[(i, i)] += q * libm::sin(t);
        }
        for c in 0..=n {
            j[(0, c)] = if c == 0 { 1.0 } else { 0.0 };
            j[(n, c)] = self.tip_row[c];
        }
    }

    /// Derivative of the residual with respect to G (zero in the boundary rows).
    pub fn d_residual_d_g(&self, theta: &[f64]) -> Vec<f64> {
        let n = theta.len() - 1;
        let s = self.op.grid.nodes();
        let mut v: Vec<f64> = theta
            .iter()
            .zip(s)
            .map(|(&t, s)| -(1.0 - s) * libm::cos(t))
            .collect();
        v[0] = 0.0;
        v[n] = 0.0;
        v
    }

    /// Derivative of the residual with respect to A (interior rows and, with the
    /// zero-moment tip condition, the tip row); zero in the global regime.
    pub fn d_residual_d_a(&self, theta: &[f64], p: &Params) -> Vec<f64> {
        let n = theta.len() - 1;
        if p.regime() == Regime::Global {
            return vec![0.0; n + 1];
        }
        let mut v = crate::spectral::mat_vec(&self.op.feedback, theta);
        v[0] = 0.0;
        v[n] = if p.bc == TipBc::Moment {
            (0..=n).map(|j| self.op.moment[(n, j)] * theta[j]).sum()
        } else {
            0.0
        };
        v
    }

    /// Derivative of the residual with respect to α (the tip row of the global regime).
    pub fn d_residual_d_alpha(&self, theta: &[f64], p: &Params) -> Vec<f64> {
        let n = theta.len() - 1;
        let mut v = vec![0.0; n + 1];
        if p.regime() == Regime::Global {
            v[n] = -1.0;
        }
        v
    }

    /// Runs Newton from `theta0`, factoring in `lu` (reused storage of the right size).
    pub fn newton(&self, theta0: Vec<f64>, opts: &NewtonOptions, lu: &mut Lu) -> NewtonRun {
        let mut theta = theta0;
        let mut history = Vec::with_capacity(8);
        let mut converged = false;
        let mut iterations = 0;
        let mut r = self.residual(&theta);
        let mut prev_step = f64::INFINITY;
        let mut det_sign = 0.0;
        let n = theta.len() as f64;
        let rounding_floor = (f64::EPSILON * n * n).max(opts.step_tol);
        for _ in 0..opts.max_iterations {
            let rnorm = inf_norm(&r);
            history.push(rnorm);
            if !rnorm.is_finite() {
                break;
            }
            lu.refactor_with(|m| self.jacobian_into(&theta, m));
            det_sign = lu.det_sign_log().0;
            let mut delta = r.clone();
            lu.solve_in_place(&mut delta);
            iterations += 1;
            let mut step = 0.0f64;
            for (t, d) in theta.iter_mut().zip(&delta) {
                *t -= d;
                step = step.max(d.abs());
            }
            r = self.residual(&theta);
            let size = inf_norm(&theta).max(1.0);
            if !step.is_finite() || !size.is_finite() || size > 1e4 {
                break;
            }
            // Stop when the update, or the error left after it (estimated from the observed
            // contraction step/prev_step), is below tolerance.
            let rate = step / prev_step;
            // Stagnation at a tiny step is the rounding floor of a large grid, not a failure.
            // Measured at a converged point, the steps Newton still takes are rounding
            // noise of ≈ 1e-14 (N ≤ 64), 3e-12 (N = 512), 3e-11 (N = 2048); ε·N² lies
            // 10–40× above that and far below any real error.
            if step <= opts.step_tol * size
                || (prev_step.is_finite() && rate < 0.1 && rate * step <= opts.step_tol * size)
                || (step <= rounding_floor * size && rate > 0.5)
            {
                converged = true;
                break;
            }
            prev_step = step;
        }
        history.push(inf_norm(&r));
        if !history.last().is_some_and(|v| v.is_finite()) {
            converged = false;
        }
        NewtonRun {
            theta,
            iterations,
            history,
            converged,
            det_sign,
        }
    }
}

pub(crate) fn inf_norm(v: &[f64]) -> f64 {
    // NaN.max(x) is x: once a NaN is seen it must stay
    v.iter().fold(0.0f64, |m, x| {
        if m.is_nan() || x.is_nan() {
            f64::NAN
        } else {
            m.max(x.abs())
        }
    })
}
