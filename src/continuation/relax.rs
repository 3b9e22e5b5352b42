//! Where the rod goes when its equilibrium disappears: the overdamped dynamics θ_t = R(θ)
//! (boundary rows as algebraic constraints) integrated by the trapezoidal rule with an
//! adaptive step, until the rod settles on a stable equilibrium, runs away, or oscillates.
//!
//! Why the trapezoidal rule: for a mode e^{λt} one step multiplies it by
//! (1 + λΔt/2)/(1 − λΔt/2), whose modulus exceeds 1 exactly when Re λ > 0, at every Δt.
//! Backward Euler's factor 1/(1 − λΔt) is below 1 in modulus whenever |1 − λΔt| > 1, so a
//! large step damps unstable modes (complex ones, or real ones above 2/Δt) and converges
//! onto saddles and unstable foci. The local error is estimated by Milne's device (the
//! difference to the explicit second-order Adams–Bashforth predictor, ÷ 6), which also
//! catches the ±1 ringing of stiff modes that the trapezoidal rule does not damp.
//! A candidate destination counts only when its eigenvalues say it is stable.

use super::cancel::CancelToken;
use super::weighted_norm;
use crate::model::Params;
use crate::solver::{
    Lu, Solution, Solver, Stability, System, can_cross, crossing, inf_norm, stability_of,
};
use faer::Mat;
use serde::Serialize;

/// Speed (relative to 1 + ‖θ‖∞) below which a settled state is looked for.
const SETTLE_CHECK: f64 = 1e-4;

/// Limits of one relaxation (time in units of the relaxation time τ = ηL²/B_p).
#[derive(Debug, Clone, Copy)]
pub struct RelaxOptions {
    pub t_max: f64,
    pub max_steps: usize,
    /// Local error per step, relative to 1 + ‖θ‖∞.
    pub tol: f64,
    /// ‖θ‖∞ beyond which the rod is declared to wind up without bound.
    pub theta_bound: f64,
}

impl Default for RelaxOptions {
    fn default() -> Self {
        Self {
            t_max: 2e4,
            max_steps: 20_000,
            tol: 1e-6,
            theta_bound: 40.0 * std::f64::consts::PI,
        }
    }
}

/// How a relaxation ended.
#[derive(Debug, Clone)]
pub enum Relaxed {
    /// Reached a stable equilibrium at time `time`.
    Settled {
        solution: Box<Solution>,
        stability: Stability,
        time: f64,
        /// First time the centreline touched itself on the way, if it did.
        contact_time: Option<f64>,
    },
    /// Left every bound: the rod curls without limit (or the grid can no longer hold it).
    Diverged {
        time: f64,
        contact_time: Option<f64>,
        reason: String,
    },
    /// Kept oscillating in κ0 with a steady period and amplitude.
    Oscillating {
        period: f64,
        amplitude: f64,
        time: f64,
        contact_time: Option<f64>,
    },
    /// Neither settled nor left the bounds within the time or step limit.
    Stalled {
        time: f64,
    },
    Cancelled,
}

/// A plain-data summary of a relaxation, for records and JSON.
#[derive(Debug, Clone, Serialize)]
pub struct RelaxSummary {
    pub outcome: &'static str,
    pub time: f64,
    pub contact_time: Option<f64>,
    pub period: Option<f64>,
    pub amplitude: Option<f64>,
    pub reason: Option<String>,
}

impl Relaxed {
    pub fn summary(&self) -> RelaxSummary {
        let base = |outcome, time, contact_time| RelaxSummary {
            outcome,
            time,
            contact_time,
            period: None,
            amplitude: None,
            reason: None,
        };
        match self {
            Relaxed::Settled {
                time, contact_time, ..
            } => base("settled", *time, *contact_time),
            Relaxed::Diverged {
                time,
                contact_time,
                reason,
            } => RelaxSummary {
                reason: Some(reason.clone()),
                ..base("diverged", *time, *contact_time)
            },
            Relaxed::Oscillating {
                period,
                amplitude,
                time,
                contact_time,
            } => RelaxSummary {
                period: Some(*period),
                amplitude: Some(*amplitude),
                ..base("oscillating", *time, *contact_time)
            },
            Relaxed::Stalled { time } => base("stalled", *time, None),
            Relaxed::Cancelled => base("cancelled", f64::NAN, None),
        }
    }

    /// One line for people: what the rod did.
    pub fn describe(&self) -> String {
        let contact = |c: &Option<f64>| {
            c.map(|t| {
                format!("; it passes through itself at t = {t:.3} τ (no contact in this model)")
            })
            .unwrap_or_default()
        };
        match self {
            Relaxed::Settled {
                time, contact_time, ..
            } => format!(
                "settled on a stable state after t = {time:.3} τ{}",
                contact(contact_time)
            ),
            Relaxed::Diverged {
                time,
                contact_time,
                reason,
            } => format!(
                "diverges: {reason} at t = {time:.3} τ{}",
                contact(contact_time)
            ),
            Relaxed::Oscillating {
                period,
                amplitude,
                contact_time,
                ..
            } => format!(
                "oscillates with period {period:.4} τ and κ0 amplitude {amplitude:.4}{}",
                contact(contact_time)
            ),
            Relaxed::Stalled { time } => format!("did not settle by t = {time:.0} τ"),
            Relaxed::Cancelled => "cancelled".into(),
        }
    }
}

/// Relaxes `start` (plus `push`, if given: a small displacement along the direction the
/// branch was moving) under the parameters `p`.
pub fn relax(
    solver: &mut Solver,
    p: &Params,
    start: &Solution,
    push: Option<&[f64]>,
    cancel: Option<&CancelToken>,
    opts: &RelaxOptions,
) -> Relaxed {
    let n = start.n;
    let op = solver.operator(n, p);
    let system = System::new(&op, p);
    let grid = op.grid.clone();
    let mut theta = start.theta.clone();
    if let Some(d) = push {
        theta.iter_mut().zip(d).for_each(|(t, d)| *t += d);
    }
    // A pushed (or interpolated) start need not satisfy the boundary rows; an inconsistent
    // start would make the first step's correction O(push) however small Δt is.
    system.impose_boundary(&mut theta);
    let interior = |r: &mut Vec<f64>| {
        r[0] = 0.0;
        r[n] = 0.0;
    };
    let mut f0 = system.residual(&theta);
    interior(&mut f0);
    // The two accepted states before the current one, for the error estimate.
    let mut history: Vec<(f64, Vec<f64>)> = Vec::with_capacity(3);
    let (mut t, mut dt) = (0.0f64, 1e-4f64);
    let mut contact_time = None;
    let mut maxima = Maxima::default();
    let mut saddles = 0;
    let mut check_below = SETTLE_CHECK;
    let mut lu = Lu::from_owned(Mat::identity(n + 1, n + 1));
    let mut jac = Mat::zeros(n + 1, n + 1);
    let mut steps = 0;
    // Rejected steps count too, so that no sequence of rejections can loop forever.
    let mut attempts = 0;
    while steps < opts.max_steps && attempts < 4 * opts.max_steps && t < opts.t_max {
        attempts += 1;
        if cancel.is_some_and(CancelToken::is_cancelled) {
            return Relaxed::Cancelled;
        }
        let Some(theta1) = trapezoid_step(&system, &theta, &f0, dt, &mut lu, &mut jac) else {
            dt *= 0.25;
            if dt.is_nan() || dt < 1e-12 {
                return Relaxed::Diverged {
                    time: t,
                    contact_time,
                    reason:
                        "the time step collapsed (the shape changes faster than it can be followed)"
                            .into(),
                };
            }
            continue;
        };
        let size = 1.0 + inf_norm(&theta1);
        // Milne's device with stored states: the quadratic through the last three accepted
        // states extrapolated to t + Δt misses by ≈ 13/12·Δt³θ‴ while the trapezoidal rule
        // errs by Δt³θ‴/12. Built from states, not from R, so stiff modes ringing at
        // rounding level (R ~ λ·10⁻¹⁴ with λ ~ N⁴) do not shrink the step.
        let est = if history.len() == 2 {
            let ((ta, a), (tb, b)) = (&history[0], &history[1]);
            let (la, lb, lc) = lagrange3([*ta, *tb, t], t + dt);
            (0..=n)
                .map(|i| (theta1[i] - (la * a[i] + lb * b[i] + lc * theta[i])).abs() / 10.0)
                .fold(0.0, f64::max)
        } else {
            // First steps: the trapezoidal update against explicit Euler (interior rows;
            // the boundary values follow from them).
            (1..n)
                .map(|i| 0.5 * (theta1[i] - theta[i] - dt * f0[i]).abs())
                .fold(0.0, f64::max)
        };
        let tol = opts.tol * size;
        let factor = if est > 0.0 {
            0.9 * (tol / est).cbrt()
        } else {
            4.0
        };
        if est > tol || !est.is_finite() {
            // (a NaN estimate shrinks the step by the largest factor, never to NaN)
            dt *= if factor.is_nan() {
                0.1
            } else {
                factor.clamp(0.1, 0.9)
            };
            continue;
        }
        let mut f1 = system.residual(&theta1);
        interior(&mut f1);
        steps += 1;
        let speed = weighted_norm(start, &theta1, &theta) / dt;
        history.push((t, std::mem::replace(&mut theta, theta1)));
        if history.len() > 2 {
            history.remove(0);
        }
        t += dt;
        f0 = f1;
        dt *= factor.clamp(1.0, 4.0);
        let theta_max = inf_norm(&theta);
        if theta_max.is_nan() || theta_max > opts.theta_bound {
            return Relaxed::Diverged {
                time: t,
                contact_time,
                reason: format!("the rod winds up without bound (|θ| reached {theta_max:.1})"),
            };
        }
        let tail = crate::spectral::tail_size(&grid.coefficients(&theta));
        if tail > 1e-4 {
            return Relaxed::Diverged {
                time: t,
                contact_time,
                reason: format!(
                    "the shape curls beyond what N = {n} resolves (trailing coefficients {tail:.1e})"
                ),
            };
        }
        if contact_time.is_none() && touches(&grid, &theta) {
            contact_time = Some(t);
        }
        let k0 = grid.derivative(&theta)[0];
        if let Some((period, amplitude)) = maxima.push(t, k0) {
            return Relaxed::Oscillating {
                period,
                amplitude,
                time: t,
                contact_time,
            };
        }
        // Near an equilibrium: polish it and ask whether it attracts. After a check that
        // decides nothing, the next waits until the rod has slowed 3× more (each check is
        // a Newton solve and an eigenvalue problem).
        if speed < check_below * size {
            check_below = 0.3 * speed / size;
            if let Ok(eq) = solver.solve_from_theta(n, p, theta.clone()) {
                let dist = weighted_norm(start, &eq.theta, &theta);
                match stability_of(&system.jacobian(&eq.theta)) {
                    Some(stability) if stability.unstable == 0 && dist < 0.05 * size => {
                        return Relaxed::Settled {
                            solution: Box::new(eq),
                            stability,
                            time: t,
                            contact_time,
                        };
                    }
                    Some(s) if s.unstable > 0 && dist < 1e-6 * size => {
                        // On a saddle (or focus): leave it along the direction of motion.
                        saddles += 1;
                        if saddles > 5 {
                            return Relaxed::Stalled { time: t };
                        }
                        let v = inf_norm(&f0).max(1e-300);
                        theta
                            .iter_mut()
                            .zip(&f0)
                            .for_each(|(x, d)| *x += 1e-3 * d / v);
                        system.impose_boundary(&mut theta);
                        f0 = system.residual(&theta);
                        interior(&mut f0);
                        history.clear();
                        dt = 1e-3;
                        check_below = SETTLE_CHECK;
                    }
                    _ => {}
                }
            }
        }
    }
    Relaxed::Stalled { time: t }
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

/// The nodal centreline crosses itself (cheap check for the first contact time).
fn touches(grid: &crate::spectral::Grid, theta: &[f64]) -> bool {
    if !can_cross(theta) {
        return false;
    }
    let cos: Vec<f64> = theta.iter().map(|&t| libm::cos(t)).collect();
    let sin: Vec<f64> = theta.iter().map(|&t| libm::sin(t)).collect();
    let (x, y) = (grid.cumulative(&cos), grid.cumulative(&sin));
    crossing(grid.nodes(), &x, &y, theta).is_some()
}

/// Local maxima of κ0(t); reports (period, amplitude) once four successive periods and
/// amplitudes agree to 2 %.
#[derive(Default)]
struct Maxima {
    last: Option<(f64, f64)>,
    rising: bool,
    low: f64,
    peaks: Vec<(f64, f64)>,
}

impl Maxima {
    fn push(&mut self, t: f64, v: f64) -> Option<(f64, f64)> {
        let Some((tp, vp)) = self.last.replace((t, v)) else {
            self.low = v;
            return None;
        };
        self.low = self.low.min(v);
        if v < vp && self.rising {
            self.peaks.push((tp, vp - self.low));
            self.low = v;
        }
        self.rising = v > vp;
        let k = self.peaks.len();
        if k < 6 {
            return None;
        }
        let recent = &self.peaks[k - 5..];
        let periods: Vec<f64> = recent.windows(2).map(|w| w[1].0 - w[0].0).collect();
        let amps: Vec<f64> = recent.iter().skip(1).map(|p| p.1).collect();
        let steady = |xs: &[f64]| {
            let (lo, hi) = xs
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            lo > 0.0 && hi <= 1.02 * lo
        };
        (steady(&periods) && steady(&amps) && amps[0] > 1e-6).then(|| {
            (
                periods.iter().sum::<f64>() / periods.len() as f64,
                0.5 * amps.iter().sum::<f64>() / amps.len() as f64,
            )
        })
    }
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
