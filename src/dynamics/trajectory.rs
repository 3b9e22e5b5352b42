//! Integrating the dynamics over a time window: samples at fixed output times (κ0, ỹ(1),
//! x̃(1), E where it exists, ‖R‖), and how the run ended (self-contact, settled,
//! diverged, or the end of the window).

use super::stepper::{StepFailure, Stepper};
use crate::continuation::CancelToken;
use crate::continuation::SweepParam;
use crate::model::Params;
use crate::solver::{Solver, System, can_cross, crossing, inf_norm, stability_of};
use serde::Serialize;

/// Limits and outputs of one integration (times in units of τ).
#[derive(Debug, Clone, Copy)]
pub struct DynamicsOptions {
    pub t_start: f64,
    pub t_end: f64,
    /// Evenly spaced output times from t_start to t_end (both included).
    pub samples: usize,
    /// Local error per step, relative to 1 + ‖θ‖∞.
    pub tol: f64,
    /// ‖θ‖∞ beyond which the rod winds up without bound.
    pub theta_bound: f64,
    /// Stop when the centreline first touches itself (the model has no contact).
    pub stop_at_contact: bool,
    /// End the run when the rod has settled.
    pub stop_when_settled: bool,
    /// A parameter ramped at a constant rate from its value in the parameters at
    /// t_start (G, A or α; the widths cannot move: they change the operator).
    pub ramp: Option<(SweepParam, f64)>,
    /// Settled when the L² norm of R falls below this (relative to 1 + ‖θ‖∞), or below the rounding
    /// floor 1000·ε·N² of R's L² norm where that is larger.
    pub settle_residual: f64,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            t_start: 0.0,
            t_end: 20.0,
            samples: 401,
            tol: 1e-8,
            theta_bound: 40.0 * std::f64::consts::PI,
            stop_at_contact: true,
            stop_when_settled: true,
            ramp: None,
            settle_residual: 1e-10,
        }
    }
}

/// How an integration ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum End {
    /// Reached the end of the window.
    Finished {
        time: f64,
    },
    /// The centreline touched itself: this model has no contact, so the motion after it
    /// is not that of a real rod.
    SelfContact {
        time: f64,
    },
    /// At rest: the residual fell below the settling tolerance, or the rod slowed down
    /// within 10 × the step tolerance of a stable equilibrium (Newton from its shape).
    Settled {
        time: f64,
    },
    /// The rod wound up without bound, curled beyond the grid, or the step collapsed.
    Diverged {
        time: f64,
        reason: String,
    },
    Cancelled {
        time: f64,
    },
}

impl End {
    pub fn name(&self) -> &'static str {
        match self {
            End::Finished { .. } => "end",
            End::SelfContact { .. } => "self-contact",
            End::Settled { .. } => "settled",
            End::Diverged { .. } => "diverged",
            End::Cancelled { .. } => "cancelled",
        }
    }

    pub fn time(&self) -> f64 {
        match self {
            End::Finished { time }
            | End::SelfContact { time }
            | End::Settled { time }
            | End::Diverged { time, .. }
            | End::Cancelled { time } => *time,
        }
    }
}

/// The state at one output time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub t: f64,
    pub kappa0: f64,
    pub tip_y: f64,
    pub tip_x: f64,
    /// E[θ] where the flow is a gradient flow.
    pub energy: Option<f64>,
    /// ‖R‖ in the Clenshaw–Curtis L² norm over the interior.
    pub residual: f64,
    /// The trailing tenth of θ's Chebyshev coefficients relative to the largest: the
    /// shape is resolved on its grid when this is at most `AUTO_TAIL_TOL` (1e-12).
    pub tail: f64,
    /// The ramped parameter's value (NaN without a ramp).
    pub value: f64,
}

impl Sample {
    /// The shape passes the resolution test of its grid (what `resolved` means for an
    /// equilibrium: trailing coefficients ≤ 1e-12 of the largest).
    pub fn resolved(&self) -> bool {
        self.tail <= crate::solver::AUTO_TAIL_TOL
    }
}

/// A whole integration.
#[derive(Debug, Clone, Serialize)]
pub struct Trajectory {
    pub params: Params,
    #[serde(rename = "N")]
    pub n: usize,
    pub samples: Vec<Sample>,
    pub end: End,
    /// The state where it ended.
    #[serde(skip)]
    pub theta: Vec<f64>,
    pub steps: usize,
    pub rejected: usize,
    /// When the centreline first touched itself (also when the run went on through it).
    pub contact_time: Option<f64>,
}

/// Integrates θ_t = R(θ) under `p` from `theta0` on the grid of degree theta0.len() − 1,
/// calling `on_sample` at every output time with the sample and the shape.
pub fn integrate(
    solver: &mut Solver,
    p: &Params,
    theta0: Vec<f64>,
    opts: &DynamicsOptions,
    cancel: Option<&CancelToken>,
    on_sample: &mut dyn FnMut(&Sample, &[f64]),
) -> Trajectory {
    let n = theta0.len() - 1;
    if let Some((SweepParam::Ws | SweepParam::Wa, _)) = opts.ramp {
        return Trajectory {
            params: *p,
            n,
            samples: Vec::new(),
            end: End::Diverged {
                time: opts.t_start,
                reason:
                    "a kernel width cannot be ramped (it changes the operator); ramp G, A or alpha"
                        .into(),
            },
            theta: theta0,
            steps: 0,
            rejected: 0,
            contact_time: None,
        };
    }
    let op = solver.operator(n, p);
    let system = System::new(&op, p);
    let ramped = |t: f64| {
        opts.ramp
            .map(|(param, rate)| param.set(p, param.get(p) + rate * (t - opts.t_start)))
    };
    let grid = op.grid.clone();
    let sample_at = |t: f64, theta: &[f64], rate: &[f64]| {
        let q = ramped(t).unwrap_or(*p);
        let mut smp = sample(&op, &q, t, theta, rate);
        smp.value = opts.ramp.map_or(f64::NAN, |(param, _)| param.get(&q));
        smp
    };
    let l2 = |r: &[f64]| l2_norm(&grid, r);
    // R cannot be evaluated below rounding; its L² norm (the weights make the noisy end
    // rows count little) stays near 1e-10 at N = 64: 1000·ε·N² = 9e-10 there
    let settle = opts
        .settle_residual
        .max(1e3 * f64::EPSILON * (n as f64).powi(2));
    let op_ref: &crate::solver::Operator = &op;
    let moving = |t: f64| ramped(t).map(|q| System::new(op_ref, &q));
    let mut stepper = Stepper::new(&system, theta0, opts.t_start, opts.tol);
    let mut check_below = 1e-4;
    let mut contact_time = None;
    let count = opts.samples.max(2);
    let span = opts.t_end - opts.t_start;
    let times: Vec<f64> = (0..count)
        .map(|k| opts.t_start + span * k as f64 / (count - 1) as f64)
        .collect();
    let mut samples = Vec::with_capacity(count);
    let mut next = 0;
    let mut emit = |stepper: &Stepper, samples: &mut Vec<Sample>| {
        let s = sample_at(stepper.t, &stepper.theta, &stepper.rate);
        on_sample(&s, &stepper.theta);
        samples.push(s);
    };
    emit(&stepper, &mut samples);
    next += 1;
    let end = loop {
        if next >= count {
            break End::Finished { time: stepper.t };
        }
        if cancel.is_some_and(CancelToken::is_cancelled) {
            break End::Cancelled { time: stepper.t };
        }
        let target = times[next];
        let before = stepper.theta.clone();
        let step = if opts.ramp.is_some() {
            stepper.advance_moving(target - stepper.t, &moving, &system)
        } else {
            stepper.advance(target - stepper.t)
        };
        let dt = match step {
            Ok(dt) => dt,
            Err(StepFailure::Collapsed) => {
                break End::Diverged {
                    time: stepper.t,
                    reason:
                        "the time step collapsed (the shape changes faster than it can be followed)"
                            .into(),
                };
            }
        };
        // land exactly on the output time (the last step was cut to reach it)
        if (target - stepper.t).abs() <= 1e-12 * (1.0 + target.abs()) {
            stepper.t = target;
            emit(&stepper, &mut samples);
            next += 1;
        }
        let theta_max = inf_norm(&stepper.theta);
        if !theta_max.is_finite() || theta_max > opts.theta_bound {
            break End::Diverged {
                time: stepper.t,
                reason: format!("the rod winds up without bound (|θ| reached {theta_max:.1})"),
            };
        }
        // curled beyond the grid: the trailing tenth of the Chebyshev coefficients above
        // 1e-4 in absolute terms (a relative test would fire on the thin boundary layer
        // of the first instants, when θ itself is tiny)
        let c = grid.coefficients(&stepper.theta);
        let tail = c[c.len() - c.len() / 10..]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        if tail > 1e-4 * (1.0 + theta_max) {
            break End::Diverged {
                time: stepper.t,
                reason: format!(
                    "the shape curls beyond what N = {n} resolves (trailing coefficients {tail:.1e})"
                ),
            };
        }
        if contact_time.is_none() && touches(&grid, &stepper.theta) {
            contact_time = Some(stepper.t);
            if opts.stop_at_contact {
                break End::SelfContact { time: stepper.t };
            }
        }
        if opts.stop_when_settled && opts.ramp.is_none() {
            if l2(&stepper.rate) <= settle * (1.0 + theta_max) {
                break End::Settled { time: stepper.t };
            }
            // The trapezoidal rule does not damp the stiffest modes, so near rest R can
            // stay at the tolerance's level: when the rod has slowed down, ask Newton for
            // the equilibrium there and whether it attracts (after a check that decides
            // nothing, the next waits until the rod has slowed 3× more).
            let size = 1.0 + theta_max;
            let speed = stepper
                .theta
                .iter()
                .zip(&before)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / dt;
            if speed < check_below * size {
                check_below = 0.3 * speed / size;
                if let Ok(eq) = solver.solve_from_theta(n, p, stepper.theta.clone()) {
                    let dist = eq
                        .theta
                        .iter()
                        .zip(&stepper.theta)
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    let stable =
                        stability_of(&system.jacobian(&eq.theta)).is_some_and(|s| s.unstable == 0);
                    if stable && dist <= 10.0 * opts.tol * size {
                        break End::Settled { time: stepper.t };
                    }
                }
            }
        }
    };
    // the state where it stopped is the last sample
    if samples.last().is_none_or(|s| s.t != stepper.t) {
        emit(&stepper, &mut samples);
    }
    Trajectory {
        params: *p,
        n,
        samples,
        end,
        theta: stepper.theta.clone(),
        steps: stepper.accepted,
        rejected: stepper.rejected,
        contact_time,
    }
}

/// The Clenshaw–Curtis L² norm of `r` on the grid.
pub fn l2_norm(grid: &crate::spectral::Grid, r: &[f64]) -> f64 {
    grid.weights()
        .iter()
        .zip(r)
        .map(|(w, v)| w * v * v)
        .sum::<f64>()
        .sqrt()
}

/// The observables of the state θ (with its rate R) at time t under `p`.
pub fn sample(
    op: &crate::solver::Operator,
    p: &Params,
    t: f64,
    theta: &[f64],
    rate: &[f64],
) -> Sample {
    let grid = &op.grid;
    // the same arithmetic as a Solution's, so a state at rest reads as its equilibrium
    let (kappa0, tip_x, tip_y) = crate::solver::end_values(grid, theta);
    Sample {
        t,
        kappa0,
        tip_y,
        tip_x,
        energy: super::energy(op, p, theta),
        residual: l2_norm(grid, rate),
        tail: crate::spectral::tail_size(&grid.coefficients(theta)),
        value: f64::NAN,
    }
}

/// Why a centreline can cross itself at `p`, in words: contact is off, or the penalty
/// that keeps it apart was overcome.
pub fn crossing_cause(p: &Params) -> &'static str {
    if p.h > 0.0 {
        "the contact penalty gave way"
    } else {
        "contact is off: h = 0"
    }
}

/// The centreline crosses itself: x and y integrated on the grid, interpolated to
/// `geometry::SAMPLES` equal steps in s (the nodal polyline alone, with its nodes
/// clustered at the ends, can cross where the curve does not), then checked segment
/// against segment.
pub fn touches(grid: &crate::spectral::Grid, theta: &[f64]) -> bool {
    if !can_cross(theta) {
        return false;
    }
    let (cos, sin) = crate::spectral::trig::cos_sin(theta);
    let (x, y) = (grid.cumulative(&cos), grid.cumulative(&sin));
    let m = crate::solver::SAMPLES;
    let s: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
    let at = |v: &[f64]| -> Vec<f64> {
        s.iter()
            .map(|&t| crate::spectral::lobatto_interpolate(grid.nodes(), v, t))
            .collect()
    };
    crossing(&s, &at(&x), &at(&y), &at(theta)).is_some()
}

/// CSV: t, κ0, ỹ(1), x̃(1), E (empty where there is none), ‖R‖, the ramped parameter
/// (empty without a ramp), whether the shape is resolved on its grid, and the event on
/// the last row.
pub fn trajectory_csv(tr: &Trajectory) -> String {
    use crate::output::num;
    let mut out = format!(
        "# dynamics: G = {}, A = {}, Ws = {}, Wa = {}, {} tip, N = {}; time in units of tau = eta L^2 / B_p\nt,kappa0,tip_y,tip_x,E,residual,value,resolved,event\n",
        num(tr.params.g),
        num(tr.params.a),
        num(tr.params.ws),
        num(tr.params.wa),
        tr.params.bc,
        tr.n
    );
    let last = tr.samples.len().saturating_sub(1);
    for (i, s) in tr.samples.iter().enumerate() {
        out += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            num(s.t),
            num(s.kappa0),
            num(s.tip_y),
            num(s.tip_x),
            s.energy.map(num).unwrap_or_default(),
            num(s.residual),
            if s.value.is_nan() {
                String::new()
            } else {
                num(s.value)
            },
            s.resolved(),
            if i == last { tr.end.name() } else { "" }
        );
    }
    out
}
