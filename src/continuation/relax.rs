//! Where the rod goes when its equilibrium disappears: the overdamped dynamics θ_t = R(θ)
//! integrated by `dynamics::Stepper` (the trapezoidal rule with an adaptive step, which
//! never damps an unstable mode), until the rod settles on a stable equilibrium, runs
//! away, or oscillates. A candidate destination counts only when its eigenvalues say it
//! is stable.

use super::cancel::CancelToken;
use super::weighted_distance;
use crate::dynamics::{StepFailure, Stepper, touches};
use crate::model::{Params, Resolution};
use crate::solver::{AUTO_LADDER, Solution, Solver, Stability, System, inf_norm, stability_of};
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
                // with contact off the model has nothing against it; with contact on the
                // penalty let it through: either way no real rod from there on
                format!("; it passes through itself at t = {t:.3} τ (not a real rod from there on)")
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
                "oscillates with period {period:.4} τ and κ0 amplitude {amplitude:.3e}{}",
                contact(contact_time)
            ),
            Relaxed::Stalled { time } => format!("did not settle by t = {time:.0} τ"),
            Relaxed::Cancelled => "cancelled".into(),
        }
    }
}

/// Relaxes `start` (plus `push`, if given: a small displacement along the direction the
/// branch was moving) under the parameters `p`. In automatic resolution a shape that
/// outgrows its grid (trailing coefficients above `OUTGROWN`) moves on to the next rung of
/// the ladder and the motion goes on there (from the same time); on a fixed grid, or past
/// `RELAX_MAX_N`, that ends the relaxation as diverged, with the reason.
pub fn relax(
    solver: &mut Solver,
    p: &Params,
    start: &Solution,
    push: Option<&[f64]>,
    cancel: Option<&CancelToken>,
    opts: &RelaxOptions,
) -> Relaxed {
    let mut theta = start.theta.clone();
    if let Some(d) = push {
        theta.iter_mut().zip(d).for_each(|(t, d)| *t += d);
    }
    let mut progress = Progress::default();
    loop {
        let n = theta.len() - 1;
        let (shape, tail) = match relax_on(solver, p, theta, &mut progress, cancel, opts) {
            Leg::Ended(r) => return r,
            Leg::Outgrown(shape, tail) => (shape, tail),
        };
        let finer = AUTO_LADDER
            .iter()
            .copied()
            .find(|&m| m > n)
            .filter(|&m| m <= RELAX_MAX_N);
        match finer.filter(|_| solver.resolution == Resolution::Auto) {
            Some(m) => {
                let (from, to) = (solver.grid(n), solver.grid(m));
                theta = to
                    .nodes()
                    .iter()
                    .map(|&s| from.interpolate(&shape, s))
                    .collect();
            }
            None => {
                return Relaxed::Diverged {
                    time: progress.t,
                    contact_time: progress.contact_time,
                    reason: format!(
                        "the shape curls beyond what N = {n} resolves (trailing coefficients {tail:.1e})"
                    ),
                };
            }
        }
    }
}

/// The largest grid a relaxation moves up to: a rod winding up would otherwise climb to
/// N = 2048, where each implicit step factors a 2049 × 2049 Jacobian.
const RELAX_MAX_N: usize = 512;

/// Relative size of the trailing coefficients at which a moving shape has outgrown its
/// grid.
const OUTGROWN: f64 = 1e-4;

/// What a relaxation carries from one grid to the next.
#[derive(Default)]
struct Progress {
    t: f64,
    /// Steps accepted and rejected on the grids before this one.
    accepted: usize,
    rejected: usize,
    contact_time: Option<f64>,
    maxima: Maxima,
    saddles: usize,
}

/// How the motion on one grid ended.
enum Leg {
    Ended(Relaxed),
    /// The shape (on this grid) outgrew it, with its trailing coefficients' size.
    Outgrown(Vec<f64>, f64),
}

/// The motion from `theta0` on its own grid, from `progress.t` on.
fn relax_on(
    solver: &mut Solver,
    p: &Params,
    theta0: Vec<f64>,
    progress: &mut Progress,
    cancel: Option<&CancelToken>,
    opts: &RelaxOptions,
) -> Leg {
    let n = theta0.len() - 1;
    let op = solver.operator(n, p);
    let system = System::new(&op, p);
    let grid = op.grid.clone();
    let mut stepper = Stepper::new(&system, theta0, progress.t, opts.tol);
    let mut check_below = SETTLE_CHECK;
    let weighted = |a: &[f64], b: &[f64]| weighted_distance(grid.weights(), a, b);
    // Rejected steps count too, so that no sequence of rejections can loop forever.
    loop {
        progress.t = stepper.t;
        let accepted = progress.accepted + stepper.accepted;
        let tried = accepted + progress.rejected + stepper.rejected;
        if accepted >= opts.max_steps || tried >= 4 * opts.max_steps || stepper.t >= opts.t_max {
            return Leg::Ended(Relaxed::Stalled { time: stepper.t });
        }
        if cancel.is_some_and(CancelToken::is_cancelled) {
            return Leg::Ended(Relaxed::Cancelled);
        }
        let before = stepper.theta.clone();
        let dt = match stepper.advance(f64::INFINITY) {
            Ok(dt) => dt,
            Err(StepFailure::Collapsed) => {
                return Leg::Ended(Relaxed::Diverged {
                    time: stepper.t,
                    contact_time: progress.contact_time,
                    reason:
                        "the time step collapsed (the shape changes faster than it can be followed)"
                            .into(),
                });
            }
        };
        let t = stepper.t;
        let theta = &stepper.theta;
        let size = 1.0 + inf_norm(theta);
        let speed = weighted(theta, &before) / dt;
        let theta_max = inf_norm(theta);
        if theta_max.is_nan() || theta_max > opts.theta_bound {
            return Leg::Ended(Relaxed::Diverged {
                time: t,
                contact_time: progress.contact_time,
                reason: format!("the rod winds up without bound (|θ| reached {theta_max:.1})"),
            });
        }
        let tail = crate::spectral::tail_size(&grid.coefficients(theta));
        if tail > OUTGROWN {
            progress.t = t;
            progress.accepted += stepper.accepted;
            progress.rejected += stepper.rejected;
            return Leg::Outgrown(stepper.theta, tail);
        }
        if progress.contact_time.is_none() && touches(&grid, theta) {
            progress.contact_time = Some(t);
        }
        let k0 = grid.derivative(theta)[0];
        if let Some((period, amplitude)) = progress.maxima.push(t, k0) {
            return Leg::Ended(Relaxed::Oscillating {
                period,
                amplitude,
                time: t,
                contact_time: progress.contact_time,
            });
        }
        // Near an equilibrium: polish it and ask whether it attracts. After a check that
        // decides nothing, the next waits until the rod has slowed 3× more (each check is
        // a Newton solve and an eigenvalue problem).
        if speed < check_below * size {
            check_below = 0.3 * speed / size;
            if let Ok(eq) = solver.solve_from_theta(n, p, theta.clone()) {
                let dist = weighted(&eq.theta, theta);
                match stability_of(&system.jacobian(&eq.theta)) {
                    Some(stability) if stability.unstable == 0 && dist < 0.05 * size => {
                        return Leg::Ended(Relaxed::Settled {
                            solution: Box::new(eq),
                            stability,
                            time: t,
                            contact_time: progress.contact_time,
                        });
                    }
                    Some(s) if s.unstable > 0 && dist < 1e-6 * size => {
                        // On a saddle (or focus): leave it along the direction of motion.
                        progress.saddles += 1;
                        if progress.saddles > 5 {
                            return Leg::Ended(Relaxed::Stalled { time: t });
                        }
                        let f = &stepper.rate;
                        let v = inf_norm(f).max(1e-300);
                        let kicked: Vec<f64> =
                            theta.iter().zip(f).map(|(x, d)| x + 1e-3 * d / v).collect();
                        stepper.reset(kicked, 1e-3);
                        check_below = SETTLE_CHECK;
                    }
                    _ => {}
                }
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::Relaxed;

    /// A small oscillation shows its size (at G = 30, W_s = 0.05, A = −1.404 in contact a
    /// steady one of κ0 amplitude 2.95e-5 printed as 0.0000), and a crossing does not
    /// claim that the model has no contact (it has, where h > 0).
    #[test]
    fn a_description_prints_small_amplitudes_and_crossings_truly() {
        let wobble = Relaxed::Oscillating {
            period: 0.2546,
            amplitude: 2.952e-5,
            time: 3.0,
            contact_time: Some(1.25),
        };
        let line = wobble.describe();
        assert!(line.contains("κ0 amplitude 2.952e-5"), "{line}");
        assert!(
            line.contains("passes through itself at t = 1.250 τ (not a real rod from there on)"),
            "{line}"
        );
        assert!(!line.contains("no contact"), "{line}");
    }
}
