//! Natural-parameter continuation: step the parameter through given values, each solve
//! warm-started from a secant (or tangent) prediction, halving the step when Newton
//! fails, relaxing to the nearest attracting state when the branch ends (a jump).

use super::branch::{Branch, BranchPoint, Event, EventKind};
use super::cancel::CancelToken;
use super::linearize::linearize;
use super::param::SweepParam;
use super::relax::relax;
use super::{SweepError, stability_at, weighted_norm};
use crate::model::{ParamError, Params, Regime};
use crate::solver::{Lu, Solution, SolveError, Solver};

/// Options shared by the continuation methods.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Classify every point (eigenvalues of the linearisation).
    pub stability: bool,
    /// Keep every converged solution in `Branch::solutions` (for drawing).
    pub keep_solutions: bool,
    pub cancel: Option<CancelToken>,
    /// Step halvings before a target is declared unreachable on the current branch.
    pub max_halvings: u32,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            stability: true,
            keep_solutions: false,
            cancel: None,
            max_halvings: 10,
        }
    }
}

/// Checks that a sweep of `param` over `values` at `base` makes sense; errors name the field.
pub fn check_sweep(base: &Params, param: SweepParam, values: &[f64]) -> Result<(), SweepError> {
    if values.len() < 2 || values.len() > 1_000_000 {
        return Err(SweepError::Steps(values.len()));
    }
    if param == SweepParam::Alpha && base.regime() != Regime::Global {
        return Err(SweepError::AlphaNeedsGlobal);
    }
    for &v in values {
        let p = param.set(base, v);
        match p.validate() {
            Ok(()) | Err(ParamError::SingularLocalGain) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(())
}

/// Natural continuation of `param` through `values` from `start` (or from rest at the first
/// value). `on_point` sees every point as it is found.
pub fn natural(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    values: &[f64],
    start: Option<Solution>,
    opts: &SweepOptions,
    on_point: &mut dyn FnMut(&BranchPoint, Option<&Solution>),
) -> Result<Branch, SweepError> {
    check_sweep(base, param, values)?;
    let mut branch = Branch::new(param, "natural");
    let first = param.set(base, values[0]);
    let mut cur = match start {
        Some(s) => s,
        None => solver.reach(&first).map_err(SweepError::Start)?.0,
    };
    let mut cur_v = values[0];
    let mut prev: Option<(f64, Solution)> = None;
    push(&mut branch, solver, opts, cur_v, &cur, false, on_point);
    for &v in &values[1..] {
        if opts.cancel.as_ref().is_some_and(CancelToken::is_cancelled) {
            branch.partial = true;
            return Ok(branch);
        }
        let p = param.set(base, v);
        if p.validate().is_err() {
            let pt = BranchPoint::failed(v, 0, f64::NAN, cur.n);
            on_point(&pt, None);
            branch.points.push(pt);
            branch.solutions.push(None);
            continue;
        }
        // A path that turns back (e.g. a hysteresis loop 0 → −4 → 0) must not extrapolate
        // the secant across the turn.
        if prev
            .as_ref()
            .is_some_and(|(pv, _)| (v - cur_v) * (cur_v - pv) < 0.0)
        {
            prev = None;
        }
        match advance(solver, base, param, (cur_v, &cur), prev.as_ref(), v, opts) {
            Ok((sol, jumped, sub_prev)) => {
                let det_flip = cur.det_sign * sol.det_sign < 0.0;
                if jumped {
                    branch.events.push(event(
                        EventKind::Jump,
                        0.5 * (cur_v + v),
                        &sol,
                        branch.points.len(),
                    ));
                } else if det_flip {
                    branch.events.push(event(
                        EventKind::Branch,
                        0.5 * (cur_v + v),
                        &sol,
                        branch.points.len(),
                    ));
                }
                push(&mut branch, solver, opts, v, &sol, jumped, on_point);
                prev = if jumped { None } else { Some(sub_prev) };
                cur = sol;
                cur_v = v;
            }
            Err(e) => {
                let (iterations, residual) = match e {
                    SolveError::NotConverged {
                        iterations,
                        residual,
                        ..
                    } => (iterations, residual),
                    _ => (0, f64::NAN),
                };
                let pt = BranchPoint::failed(v, iterations, residual, cur.n);
                on_point(&pt, None);
                branch.points.push(pt);
                branch.solutions.push(None);
            }
        }
    }
    Ok(branch)
}

fn event(kind: EventKind, value: f64, sol: &Solution, index: usize) -> Event {
    Event {
        kind,
        value,
        kappa0: sol.kappa0,
        tip_y: sol.tip_y,
        index,
    }
}

fn push(
    branch: &mut Branch,
    solver: &mut Solver,
    opts: &SweepOptions,
    v: f64,
    sol: &Solution,
    jump: bool,
    on_point: &mut dyn FnMut(&BranchPoint, Option<&Solution>),
) {
    let stability = if opts.stability {
        stability_at(solver, sol)
    } else {
        None
    };
    let pt = BranchPoint::from_solution(v, sol, jump, stability);
    on_point(&pt, Some(sol));
    branch.points.push(pt);
    branch
        .solutions
        .push(opts.keep_solutions.then(|| sol.clone()));
}

/// Moves from (cur_v, cur) to the target value, sub-stepping when Newton fails.
/// Returns the solution, whether it jumped, and the last point before it (for the secant).
fn advance(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    (mut cur_v, cur): (f64, &Solution),
    prev: Option<&(f64, Solution)>,
    target: f64,
    opts: &SweepOptions,
) -> Result<(Solution, bool, (f64, Solution)), SolveError> {
    let mut here = cur.clone();
    let mut before: Option<(f64, Solution)> = prev.cloned();
    let mut h = target - cur_v;
    let mut halvings = 0;
    let last_err = loop {
        let t = if (target - cur_v).abs() <= h.abs() {
            target
        } else {
            cur_v + h
        };
        let p = param.set(base, t);
        let guess = predict(solver, base, param, (cur_v, &here), before.as_ref(), t);
        let attempt = solver
            .solve_from_theta(here.n, &p, guess.clone())
            .and_then(|sol| {
                // A solution far from the prediction may sit on another branch: treat it as a
                // failed step, so the step shrinks until the prediction is trusted or the
                // branch is shown to end.
                let suspicious = left_branch(&here, &guess, &sol)
                    || (fast(&here, before.as_ref(), cur_v, t, &sol)
                        && !returns_to(solver, base, param, cur_v, &here, &sol));
                if suspicious {
                    Err(SolveError::NotConverged {
                        n: sol.n,
                        iterations: sol.iterations,
                        residual: sol.residual,
                    })
                } else {
                    Ok(sol)
                }
            });
        match attempt {
            Ok(sol) => {
                before = Some((cur_v, here));
                here = sol;
                cur_v = t;
                if t == target {
                    return Ok((here, false, before.expect("set above")));
                }
                h = target - cur_v;
            }
            Err(e) => {
                halvings += 1;
                if halvings > opts.max_halvings {
                    break e;
                }
                h *= 0.5;
            }
        }
    };
    // The branch ends before the target: let the rod relax to where it goes.
    let p = param.set(base, target);
    match relax(solver, &p, &here) {
        Some(sol) => {
            let jumped = !returns_to(solver, base, param, cur_v, &here, &sol);
            Ok((sol, jumped, (cur_v, here)))
        }
        None => Err(last_err),
    }
}

/// The step from `here` (at `cur_v`) to `sol` (at `t`) changed the shape by more than 2 %,
/// or more than 1.2 times faster than the step before it (or is the first step): worth
/// checking that it did not jump over a fold.
fn fast(
    here: &Solution,
    before: Option<&(f64, Solution)>,
    cur_v: f64,
    t: f64,
    sol: &Solution,
) -> bool {
    let size = weighted_norm(here, &here.theta, &vec![0.0; here.theta.len()]);
    if weighted_norm(here, &sol.theta, &here.theta) > 0.02 * (1.0 + size) {
        return true;
    }
    let Some((bv, b)) = before.filter(|(bv, b)| b.n == here.n && *bv != cur_v) else {
        return true;
    };
    let rate = |a: &[f64], c: &[f64], h: f64| weighted_norm(here, a, c) / h.abs();
    rate(&sol.theta, &here.theta, t - cur_v) > 1.2 * rate(&here.theta, &b.theta, cur_v - bv)
}

/// Solving back at `cur_v` from `sol` returns to `here`: the two are on one branch. Near a
/// fold a natural step can land on the far side of an S, where the secant's direction and
/// size look plausible; stepping back then finds the other branch, not `here`.
fn returns_to(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    cur_v: f64,
    here: &Solution,
    sol: &Solution,
) -> bool {
    let size = weighted_norm(here, &here.theta, &vec![0.0; here.theta.len()]);
    match solver.solve_from_theta(here.n, &param.set(base, cur_v), sol.theta.clone()) {
        Ok(back) => weighted_norm(here, &back.theta, &here.theta) <= 1e-6 * (1.0 + size),
        Err(_) => false,
    }
}

/// The converged `sol` is much farther from the prediction `guess` than the prediction is
/// from the last point `here`.
fn left_branch(here: &Solution, guess: &[f64], sol: &Solution) -> bool {
    let expected = weighted_norm(here, guess, &here.theta);
    let miss = weighted_norm(here, &sol.theta, guess);
    let size = weighted_norm(here, &sol.theta, &vec![0.0; sol.theta.len()]);
    miss > 0.5 * expected + 1e-3 * (1.0 + size)
}

/// Secant extrapolation from the last two points, or the tangent −J⁻¹R_λ at the first.
fn predict(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    (cur_v, cur): (f64, &Solution),
    prev: Option<&(f64, Solution)>,
    t: f64,
) -> Vec<f64> {
    if let Some((pv, ps)) = prev
        && ps.n == cur.n
        && *pv != cur_v
    {
        let r = (t - cur_v) / (cur_v - pv);
        return cur
            .theta
            .iter()
            .zip(&ps.theta)
            .map(|(c, q)| c + r * (c - q))
            .collect();
    }
    let lin = linearize(solver, &param.set(base, cur_v), param, &cur.theta);
    let mut lu = Lu::from_owned(lin.jacobian);
    if lu.is_singular() {
        return cur.theta.clone();
    }
    let mut z = lin.r_lambda;
    lu.solve_in_place(&mut z);
    let h = t - cur_v;
    cur.theta.iter().zip(&z).map(|(c, dz)| c - h * dz).collect()
}
