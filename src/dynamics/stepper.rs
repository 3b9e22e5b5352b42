//! The time stepper of the overdamped dynamics θ_t = R(θ) (boundary rows as algebraic
//! constraints): the trapezoidal rule with an adaptive step, shared by the relaxation
//! that decides where a rod goes when its branch ends and by `elastica dynamics`.
//!
//! Why the trapezoidal rule: for a mode e^{λt} one step multiplies it by
//! (1 + λΔt/2)/(1 − λΔt/2), whose modulus exceeds 1 exactly when Re λ > 0, at every Δt.
//! Backward Euler's factor 1/(1 − λΔt) is below 1 in modulus whenever |1 − λΔt| > 1, so a
//! large step damps unstable modes (complex ones, or real ones above 2/Δt) and converges
//! onto saddles and unstable foci. The local error is estimated by Milne's device with
//! stored states (the quadratic through the last three accepted states extrapolated to
//! t + Δt misses by ≈ 13/12·Δt³θ‴ while the trapezoidal rule errs by Δt³θ‴/12), which also
//! catches the ±1 ringing of stiff modes that the trapezoidal rule does not damp.

use crate::solver::{Lu, System, inf_norm};
use faer::Mat;

/// Why a step could not be taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepFailure {
    /// The step size fell below 1e-12 τ: the shape changes faster than it can be followed.
    Collapsed,
}

/// The state of an integration: time, shape, the residual there, and the step control.
pub struct Stepper<'a> {
    system: &'a System<'a>,
    pub t: f64,
    pub theta: Vec<f64>,
    /// R(θ) in the interior rows (zero in the boundary rows).
    pub rate: Vec<f64>,
    pub dt: f64,
    /// Local error per step, relative to 1 + ‖θ‖∞.
    pub tol: f64,
    /// The two accepted states before the current one (for the error estimate).
    history: Vec<(f64, Vec<f64>)>,
    lu: Lu,
    jac: Mat<f64>,
    /// Accepted and rejected steps so far.
    pub accepted: usize,
    pub rejected: usize,
}

impl<'a> Stepper<'a> {
    /// Starts at `theta` (made to satisfy the boundary rows) at time `t`.
    pub fn new(system: &'a System<'a>, mut theta: Vec<f64>, t: f64, tol: f64) -> Self {
        let n = theta.len() - 1;
        // A pushed (or interpolated) start need not satisfy the boundary rows; an
        // inconsistent start would make the first step's correction O(push) however
        // small Δt is.
        system.impose_boundary(&mut theta);
        let rate = interior_rate(system, &theta);
        Self {
            system,
            t,
            theta,
            rate,
            dt: 1e-4,
            tol,
            history: Vec::with_capacity(3),
            lu: Lu::from_owned(Mat::identity(n + 1, n + 1)),
            jac: Mat::zeros(n + 1, n + 1),
            accepted: 0,
            rejected: 0,
        }
    }

    /// Replaces the state (a kick), forgetting the step history.
    pub fn reset(&mut self, mut theta: Vec<f64>, dt: f64) {
        self.system.impose_boundary(&mut theta);
        self.rate = interior_rate(self.system, &theta);
        self.theta = theta;
        self.history.clear();
        self.dt = dt;
    }

    /// Takes one accepted step, no longer than `max_dt` (rejected attempts shrink the
    /// step and are counted). Returns the step taken.
    pub fn advance(&mut self, max_dt: f64) -> Result<f64, StepFailure> {
        let system = self.system;
        self.advance_moving(max_dt, &|_| None, system)
    }

    /// As `advance`, with parameters that move in time: `at(t)` gives the system at time
    /// t (None: the fixed one), used for the implicit half of each trapezoidal step, so
    /// a ramped parameter enters at the right time to second order.
    pub fn advance_moving<'s>(
        &mut self,
        max_dt: f64,
        at: &dyn Fn(f64) -> Option<System<'s>>,
        fixed: &System,
    ) -> Result<f64, StepFailure> {
        let n = self.theta.len() - 1;
        loop {
            let dt = self.dt.min(max_dt);
            let moved = at(self.t + dt);
            let system = moved.as_ref().unwrap_or(fixed);
            let Some(theta1) = trapezoid_step(
                system,
                &self.theta,
                &self.rate,
                dt,
                &mut self.lu,
                &mut self.jac,
            ) else {
                self.rejected += 1;
                self.dt = dt * 0.25;
                if self.dt.is_nan() || self.dt < 1e-12 {
                    return Err(StepFailure::Collapsed);
                }
                continue;
            };
            let size = 1.0 + inf_norm(&theta1);
            let est = if self.history.len() == 2 {
                let ((ta, a), (tb, b)) = (&self.history[0], &self.history[1]);
                let (la, lb, lc) = lagrange3([*ta, *tb, self.t], self.t + dt);
                (0..=n)
                    .map(|i| {
                        (theta1[i] - (la * a[i] + lb * b[i] + lc * self.theta[i])).abs() / 10.0
                    })
                    .fold(0.0, f64::max)
            } else {
                // First steps: the trapezoidal update against explicit Euler (interior
                // rows; the boundary values follow from them).
                (1..n)
                    .map(|i| 0.5 * (theta1[i] - self.theta[i] - dt * self.rate[i]).abs())
                    .fold(0.0, f64::max)
            };
            let tol = self.tol * size;
            let factor = if est > 0.0 {
                0.9 * (tol / est).cbrt()
            } else {
                4.0
            };
            if est > tol || !est.is_finite() {
                // (a NaN estimate shrinks the step by the largest factor, never to NaN)
                self.rejected += 1;
                self.dt = dt
                    * if factor.is_nan() {
                        0.1
                    } else {
                        factor.clamp(0.1, 0.9)
                    };
                if self.dt < 1e-12 {
                    return Err(StepFailure::Collapsed);
                }
                continue;
            }
            self.rate = interior_rate(system, &theta1);
            self.history
                .push((self.t, std::mem::replace(&mut self.theta, theta1)));
            if self.history.len() > 2 {
                self.history.remove(0);
            }
            self.t += dt;
            self.accepted += 1;
            // a step cut short by max_dt keeps the controller's own size
            self.dt = if dt < self.dt {
                self.dt
            } else {
                dt * factor.clamp(1.0, 4.0)
            };
            return Ok(dt);
        }
    }
}

/// R(θ) with the boundary rows zeroed (they are constraints, not rates).
pub fn interior_rate(system: &System, theta: &[f64]) -> Vec<f64> {
    let n = theta.len() - 1;
    let mut r = system.residual(theta);
    r[0] = 0.0;
    r[n] = 0.0;
    r
}

/// One trapezoidal step θ₁ − θ₀ = Δt/2 (R(θ₁) + R(θ₀)) in the interior rows, the boundary
/// rows R_b(θ₁) = 0, solved by Newton from an explicit Euler predictor.
fn trapezoid_step(
    system: &System,
    theta0: &[f64],
    f0: &[f64],
    dt: f64,
    lu: &mut Lu,
    jac: &mut Mat<f64>,
) -> Option<Vec<f64>> {
    let n = theta0.len() - 1;
    let mut x: Vec<f64> = theta0.iter().zip(f0).map(|(t, f)| t + dt * f).collect();
    for _ in 0..10 {
        let r = system.residual(&x);
        let mut g: Vec<f64> = (0..=n)
            .map(|i| {
                if i == 0 || i == n {
                    r[i]
                } else {
                    x[i] - theta0[i] - 0.5 * dt * (r[i] + f0[i])
                }
            })
            .collect();
        system.jacobian_into(&x, jac);
        lu.refactor_with(|m| {
            for i in 0..=n {
                let boundary = i == 0 || i == n;
                for j in 0..=n {
                    m[(i, j)] = if boundary {
                        jac[(i, j)]
                    } else {
                        -0.5 * dt * jac[(i, j)] + if i == j { 1.0 } else { 0.0 }
                    };
                }
            }
        });
        if lu.is_singular() {
            return None;
        }
        lu.solve_in_place(&mut g);
        let mut step = 0.0f64;
        for (xi, d) in x.iter_mut().zip(&g) {
            *xi -= d;
            step = step.max(d.abs());
        }
        if !step.is_finite() {
            return None;
        }
        if step <= 1e-11 * (1.0 + inf_norm(&x)) {
            return Some(x);
        }
    }
    None
}

/// Lagrange weights of the quadratic through times `ts`, evaluated at `t`.
fn lagrange3(ts: [f64; 3], t: f64) -> (f64, f64, f64) {
    let [a, b, c] = ts;
    (
        (t - b) * (t - c) / ((a - b) * (a - c)),
        (t - a) * (t - c) / ((b - a) * (b - c)),
        (t - a) * (t - b) / ((c - a) * (c - b)),
    )
}
