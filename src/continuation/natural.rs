//! Natural-parameter continuation: step the parameter through given values, each solve
//! warm-started from a cubic (or quadratic), secant or tangent prediction, halving the
//! step when Newton fails or the shape would change by more than 2 %, and when the branch ends following the rod's own dynamics to
//! where it goes: a stable state (a jump), or a runaway / oscillation recorded as such.
//! Under automatic resolution every accepted point passes the resolution test, N moving
//! up or down.

use std::borrow::Cow;

use super::branch::{Branch, BranchPoint, Event, EventKind, PointKind, RampEnd};
use super::cancel::CancelToken;
use super::linearize::linearize;
use super::param::SweepParam;
use super::relax::{RelaxOptions, Relaxed, relax};
use super::{SweepError, stability_at, weighted_norm};
use crate::model::{ParamError, Params, Resolution};
use crate::solver::{Lu, Solution, SolveError, Solver, Stability};

/// Options shared by the continuation methods.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Classify every point (eigenvalues of the linearisation).
    pub stability: bool,
    /// Keep every converged solution in `Branch::solutions` (for drawing).
    pub keep_solutions: bool,
    pub cancel: Option<CancelToken>,
    /// Halvings of a step where Newton fails: once the step is below the step over
    /// 2^max_halvings the target is unreachable on the current branch (steps that converge
    /// to doubtful states go shorter, see `FINEST_HALVINGS`).
    pub max_halvings: u32,
    /// What natural continuation does after the rod ran away from an ended branch.
    pub after_loss: AfterLoss,
    pub relax: RelaxOptions,
    /// Arclength continuation stops where located folds accumulate around one value
    /// (`snaking::accumulating_folds`); false follows the coils on (to `max_points`).
    pub stop_at_accumulating_folds: bool,
}

/// When a branch ends and the rod's dynamics do not settle (it diverges or oscillates),
/// there is no state for the rod to be in; the point is recorded as such, and then:
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AfterLoss {
    /// continue along the equilibrium nearest the last shape at the next values (found by
    /// Newton, else by deflation), flagged by its stability: the equations' solutions,
    /// which the rod itself would not stay on when they are unstable;
    Follow,
    /// or stop: the remaining values get no points.
    Stop,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            stability: true,
            keep_solutions: false,
            cancel: None,
            max_halvings: 10,
            after_loss: AfterLoss::Follow,
            relax: RelaxOptions::default(),
            stop_at_accumulating_folds: true,
        }
    }
}

/// Checks that a sweep of `param` over `values` at `base` makes sense; errors name the field.
pub fn check_sweep(base: &Params, param: SweepParam, values: &[f64]) -> Result<(), SweepError> {
    if values.len() < 2 || values.len() > 1_000_000 {
        return Err(SweepError::Steps(values.len()));
    }
    param.check_regime(base)?;
    // the ends first, so that an out-of-range end is named rather than the first grid
    // value past the limit (`--to 2` in W_s: "got 2", not "got 1.02")
    let ends = [values[0], values[values.len() - 1]];
    for &v in ends.iter().chain(values) {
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
    // (a point a value at least: the two vectors are not regrown and copied as they
    // fill; 0.7 % of mixed_A_sweep's instructions)
    branch.points.reserve(values.len());
    branch.solutions.reserve(values.len());
    let first = param.set(base, values[0]);
    let auto = solver.resolution == Resolution::Auto;
    let mut cur = match start {
        Some(s) => {
            let s = solver.settle_stiffness(s, base.stiffness);
            solver.settle(s)
        }
        None => {
            let (sol, report) = solver.reach(&first).map_err(SweepError::Start)?;
            branch.start_off_rest = RampEnd::of(&report);
            sol
        }
    };
    let mut cur_v = values[0];
    let mut prev: Option<(f64, Solution)> = None;
    // the points before `prev` (their θ, the nearest first), for a higher-order prediction
    let mut older: Vec<(f64, Vec<f64>)> = Vec::new();
    push(&mut branch, solver, opts, cur_v, &cur, false, on_point);
    for &v in &values[1..] {
        if cancelled(opts) {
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
        if prev.is_none() {
            older.clear();
        }
        let behind = (prev.as_ref().map(|(v, s)| (*v, s)), older.as_slice());
        match advance(solver, base, param, (cur_v, &cur), behind, v, opts) {
            Ok(Step::On(sol, trail)) => {
                // the point at the least stiffness that holds it (the steps to it ran at
                // the last point's)
                let sol = solver.settle_stiffness(*sol, base.stiffness);
                let sol = regrid(solver, auto, sol, &mut branch, v, &cur);
                let det_flip = cur.n == sol.n && cur.det_sign * sol.det_sign < 0.0;
                if det_flip {
                    branch.events.push(Event::of(
                        EventKind::Branch,
                        0.5 * (cur_v + v),
                        &sol,
                        branch.points.len(),
                    ));
                }
                push(&mut branch, solver, opts, v, &sol, false, on_point);
                if !det_flip {
                    // the determinant kept its sign (on one grid): no real mode crossed
                    let same_sign = cur.n == sol.n && cur.det_sign * sol.det_sign > 0.0;
                    branch.stability_change(cur_v, v, same_sign);
                }
                let last = match trail {
                    Trail::Direct => {
                        if let Some((pv, ps)) = prev.take() {
                            remember(&mut older, pv, ps.theta);
                        }
                        (cur_v, std::mem::replace(&mut cur, sol))
                    }
                    Trail::Own(last, sub_older) => {
                        older = sub_older;
                        cur = sol;
                        *last
                    }
                };
                older.retain(|(_, t)| t.len() == cur.n + 1);
                // a prediction through points at two stiffnesses would carry the change
                // of stiffness forward as if it were the branch's
                let same_model = last.1.params.stiffness == cur.params.stiffness;
                prev = (last.1.n == cur.n && same_model).then_some(last);
                cur_v = v;
            }
            Ok(Step::Jumped(sol, _stability, note, ended, left)) => {
                let sol = solver.settle_stiffness(*sol, base.stiffness);
                let sol = regrid(solver, auto, sol, &mut branch, v, &cur);
                // where the branch ended; the state is the one the rod landed on at v
                let mut e = Event::of(EventKind::Jump, ended, &sol, branch.points.len());
                e.note = note;
                e.left = Some(left);
                branch.events.push(e);
                push(&mut branch, solver, opts, v, &sol, true, on_point);
                prev = None;
                cur = sol;
                cur_v = v;
            }
            Ok(Step::Lost(relaxed, last_v, last)) => {
                let (kind, ekind) = match relaxed {
                    Relaxed::Diverged { .. } => (PointKind::Diverged, EventKind::Diverged),
                    Relaxed::Oscillating { .. } => (PointKind::Oscillating, EventKind::Oscillating),
                    _ => (PointKind::NotConverged, EventKind::Unsettled),
                };
                if matches!(relaxed, Relaxed::Cancelled) {
                    branch.partial = true;
                    return Ok(branch);
                }
                branch.events.push(Event {
                    kind: ekind,
                    // where the branch ended, with the last state on it
                    value: last_v,
                    kappa0: last.kappa0,
                    tip_y: last.tip_y,
                    index: branch.points.len(),
                    note: format!(
                        "branch ended after {param} = {last_v:.10}; from there the rod {}",
                        relaxed.describe()
                    ),
                    left: Some([last.kappa0, last.tip_y]),
                });
                let pt = BranchPoint::lost(kind, v, 0, f64::NAN, last.n);
                on_point(&pt, None);
                branch.points.push(pt);
                branch.solutions.push(None);
                if opts.after_loss == AfterLoss::Stop {
                    return Ok(branch);
                }
                // Follow the equations: the equilibrium nearest the last shape at v, if any,
                // becomes the start of the next step (it is not itself a point: the rod is
                // not there).
                if let Some(sol) = nearest_equilibrium(solver, &p, &last) {
                    cur = sol;
                    cur_v = v;
                } else {
                    cur = *last;
                    cur_v = last_v;
                }
                prev = None;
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

fn cancelled(opts: &SweepOptions) -> bool {
    opts.cancel.as_ref().is_some_and(CancelToken::is_cancelled)
}

/// Under automatic resolution, moves `sol` to the N the resolution test asks for and
/// records a change of N as an event.
fn regrid(
    solver: &mut Solver,
    auto: bool,
    sol: Solution,
    branch: &mut Branch,
    v: f64,
    cur: &Solution,
) -> Solution {
    if !auto {
        // a touching state on a fixed grid is still compared with a finer one
        return solver.check_contact(sol);
    }
    let from = cur.n;
    let sol = solver.refine(sol);
    if sol.n != from {
        let mut e = Event::of(EventKind::Resolution, v, &sol, branch.points.len());
        e.note = format!("N {from} → {}", sol.n);
        branch.events.push(e);
    }
    sol
}

/// An equilibrium at `p` near `last`: Newton from it, else the closest one deflation finds.
fn nearest_equilibrium(solver: &mut Solver, p: &Params, last: &Solution) -> Option<Solution> {
    if let Ok(sol) = solver.solve_on(last.n, p, Some(last)) {
        return Some(sol);
    }
    // Deflation may answer on another grid: compare the shapes by their observables.
    let gap = |s: &Solution| {
        (s.kappa0 - last.kappa0).abs() + (s.tip_y - last.tip_y).abs() + (s.tip_x - last.tip_x).abs()
    };
    let all = super::deflation::equilibria(solver, p).ok()?;
    all.into_iter()
        .map(|e| e.solution)
        .min_by(|a, b| gap(a).total_cmp(&gap(b)))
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
    let stability = if opts.stability || jump {
        stability_at(solver, sol)
    } else {
        None
    };
    let pt = BranchPoint::from_solution(v, sol, jump, stability);
    on_point(&pt, Some(sol));
    branch.push_point(pt, opts.keep_solutions.then(|| sol.clone()));
}

/// The points behind the current one: the last (value, solution) and the θ of up to
/// `OLDER` before it, the nearest first.
type Behind<'a> = (Option<(f64, &'a Solution)>, &'a [(f64, Vec<f64>)]);

/// The points behind the target after a step reached it.
enum Trail {
    /// One step straight from the current point: it becomes the last point behind, and
    /// the one before it joins the older θ's (the caller's own, moved rather than copied).
    Direct,
    /// Sub-steps, or a relaxation that came back: the last point before the target and
    /// the older θ's, the nearest first.
    Own(Box<(f64, Solution)>, Vec<(f64, Vec<f64>)>),
}

/// Halvings of a step whose states Newton reaches but which are doubtful (far from the
/// prediction, or farther than `MAX_STEP_CHANGE`): a fast stretch of a branch needs many
/// (G from 1 to 10⁵ in two steps of 5·10⁴ starts with steps of ΔG ≈ 0.1), so these go to
/// 2^-30 of the step where Newton's own failures stop at `SweepOptions::max_halvings`.
const FINEST_HALVINGS: i32 = 30;

/// The step from a value towards a target in natural continuation and in the check that
/// a branch continued: the whole distance first, halved when refused, doubled (up to the
/// target) after a shortened step is taken. A refused step ends the attempt below the
/// step over 2^max_halvings where Newton failed, below the step over 2^FINEST_HALVINGS
/// where it converged to a doubtful state, and at once for a step of zero length.
struct StepSize {
    target: f64,
    h: f64,
    shortest: f64,
    finest: f64,
}

impl StepSize {
    fn new(from: f64, target: f64, opts: &SweepOptions) -> Self {
        let h = target - from;
        Self {
            target,
            h,
            shortest: h.abs() * 0.5f64.powi(opts.max_halvings as i32),
            finest: h.abs() * 0.5f64.powi(FINEST_HALVINGS),
        }
    }

    /// The value to try from `v`.
    fn next(&self, v: f64) -> f64 {
        if (self.target - v).abs() <= self.h.abs() {
            self.target
        } else {
            v + self.h
        }
    }

    /// A step reached `v` (short of the target): the next is twice as long, at most to it.
    fn taken(&mut self, v: f64) {
        let left = self.target - v;
        self.h = left.signum() * (2.0 * self.h.abs()).min(left.abs());
    }

    /// The step was refused (`doubtful`: Newton converged to a state not taken); true when
    /// the step has become too short to go on.
    fn refused(&mut self, doubtful: bool) -> bool {
        self.h *= 0.5;
        let floor = if doubtful { self.finest } else { self.shortest };
        self.h == 0.0 || self.h.abs() < floor
    }
}

/// How many θ's before the last point the prediction keeps (a cubic through four points).
const OLDER: usize = 2;

/// Puts the θ of the point at `v` first among the older ones, keeping at most `OLDER`.
fn remember(older: &mut Vec<(f64, Vec<f64>)>, v: f64, theta: Vec<f64>) {
    older.insert(0, (v, theta));
    older.truncate(OLDER);
}

/// The largest Σ|w| of the cubic's Lagrange weights taken (15 at even spacing); above it
/// the quadratic through the last three serves.
const CUBIC_WEIGHTS: f64 = 20.0;

/// The outcome of one natural step.
enum Step {
    /// Still on the branch, with the points behind the target (for the prediction).
    On(Box<Solution>, Trail),
    /// The branch ended after the value given; the rod relaxed to this stable state
    /// (note: how it got there).
    Jumped(Box<Solution>, Stability, String, f64, [f64; 2]),
    /// The branch ended after the value given with the last shape on it, and the rod did
    /// not settle.
    Lost(Relaxed, f64, Box<Solution>),
}

/// Moves from (cur_v, cur) to the target value, sub-stepping when Newton fails.
fn advance(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    (mut cur_v, cur): (f64, &Solution),
    (prev, older): Behind<'_>,
    target: f64,
    opts: &SweepOptions,
) -> Result<Step, SolveError> {
    // borrowed until a sub-step moves them: a direct step copies no solution
    let mut here = Cow::Borrowed(cur);
    let mut before: Option<(f64, Cow<'_, Solution>)> = prev.map(|(v, s)| (v, Cow::Borrowed(s)));
    let mut older = Cow::Borrowed(older);
    let mut step = StepSize::new(cur_v, target, opts);
    loop {
        if cancelled(opts) {
            return Ok(Step::Lost(
                Relaxed::Cancelled,
                cur_v,
                Box::new(here.into_owned()),
            ));
        }
        let t = step.next(cur_v);
        let p = param.set(base, t);
        let behind = (before.as_ref().map(|(v, s)| (*v, &**s)), &*older);
        let guess = predict(solver, base, param, (cur_v, &here), behind, t);
        // Err(true): converged, but doubtful; Err(false): Newton failed
        let attempt =
            match solver.solve_at_stiffness(here.n, &stiffness_of(p, &here), guess.clone()) {
                Ok(sol) => {
                    // A solution far from the prediction, or farther than a step along a
                    // branch goes, may sit on another branch: the step shrinks until the
                    // prediction is trusted or the branch is shown to end.
                    let suspicious = left_branch(&here, &guess, &sol)
                        || here.moved_far(&sol)
                        || (fast(&here, behind.0, cur_v, t, &sol)
                            && !returns_to(solver, base, param, cur_v, &here, &sol));
                    if suspicious { Err(true) } else { Ok(sol) }
                }
                Err(_) => Err(false),
            };
        match attempt {
            Ok(sol) => {
                if t == target && matches!(here, Cow::Borrowed(_)) {
                    return Ok(Step::On(Box::new(sol), Trail::Direct));
                }
                if let Some((v, s)) = before.take() {
                    let theta = match s {
                        Cow::Borrowed(s) => s.theta.clone(),
                        Cow::Owned(s) => s.theta,
                    };
                    remember(older.to_mut(), v, theta);
                }
                before = Some((cur_v, std::mem::replace(&mut here, Cow::Owned(sol))));
                cur_v = t;
                if t == target {
                    let (v, b) = before.expect("set above");
                    let trail = Trail::Own(Box::new((v, b.into_owned())), older.into_owned());
                    return Ok(Step::On(Box::new(here.into_owned()), trail));
                }
                step.taken(cur_v);
            }
            Err(doubtful) => {
                if step.refused(doubtful) {
                    break;
                }
            }
        }
    }
    // The branch ends before the target: follow the rod's dynamics from its last shape,
    // pushed slightly further along the direction it was moving.
    // (the rod keeps the contact it was held with: from a coil held at 10⁹, the user's
    // softer k̂ would let it sink into itself on the way)
    let p = stiffness_of(param.set(base, target), &here);
    let push = before
        .as_ref()
        .filter(|(_, b)| b.n == here.n)
        .map(|(_, b)| {
            let d: Vec<f64> = here
                .theta
                .iter()
                .zip(&b.theta)
                .map(|(x, y)| x - y)
                .collect();
            let norm = weighted_norm(&here, &d, &vec![0.0; d.len()]).max(1e-300);
            d.into_iter().map(|x| 1e-3 * x / norm).collect::<Vec<f64>>()
        });
    let relaxed = relax(
        solver,
        &p,
        &here,
        push.as_deref(),
        opts.cancel.as_ref(),
        &opts.relax,
    );
    match relaxed {
        Relaxed::Settled {
            solution,
            stability,
            time,
            contact_time,
        } => {
            let mut note =
                format!("branch ended after {param} = {cur_v:.10}; settled after t = {time:.3} τ");
            if let Some(c) = contact_time {
                note.push_str(&format!(", passing through itself at t = {c:.3} τ"));
            }
            let continued = continues_to(
                solver,
                base,
                param,
                (target, &solution),
                (cur_v, &here),
                opts,
            );
            if cancelled(opts) {
                return Ok(Step::Lost(
                    Relaxed::Cancelled,
                    cur_v,
                    Box::new(here.into_owned()),
                ));
            }
            if continued {
                // It came back to the same branch: no jump after all (a slow stretch).
                let trail = Trail::Own(Box::new((cur_v, here.into_owned())), Vec::new());
                Ok(Step::On(solution, trail))
            } else {
                let left = [here.kappa0, here.tip_y];
                Ok(Step::Jumped(solution, stability, note, cur_v, left))
            }
        }
        other => Ok(Step::Lost(other, cur_v, Box::new(here.into_owned()))),
    }
}

/// The step from `here` (at `cur_v`) to `sol` (at `t`) changed the shape more than 1.2
/// times faster than the step before it (or is the first step): worth checking that it
/// did not jump over a fold.
fn fast(
    here: &Solution,
    before: Option<(f64, &Solution)>,
    cur_v: f64,
    t: f64,
    sol: &Solution,
) -> bool {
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
    let size = here.theta_norm();
    // which root the step back reaches is the question: plain Newton's basin, not the
    // (larger) one of chord steps on a Jacobian kept from `here`
    let chord = std::mem::replace(&mut solver.newton.chord, false);
    let p = stiffness_of(param.set(base, cur_v), here);
    let back = solver.solve_at_stiffness(here.n, &p, sol.theta.clone());
    solver.newton.chord = chord;
    match back {
        Ok(back) => weighted_norm(here, &back.theta, &here.theta) <= 1e-6 * (1.0 + size),
        Err(_) => false,
    }
}

/// Whether the state `from` at `v_from` lies on the branch of `to` at `v_to`: natural
/// steps from one to the other (plain Newton from the last shape, each step changing it by
/// at most `MAX_STEP_CHANGE`, under `StepSize`) reach `to`. One
/// Newton solve at `v_to` from `from` is not enough after a snap: from the coil at A = −3.52
/// it converges to the sagging state at −3.44 that the rod left.
fn continues_to(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    (v_from, from): (f64, &Solution),
    (v_to, to): (f64, &Solution),
    opts: &SweepOptions,
) -> bool {
    let chord = std::mem::replace(&mut solver.newton.chord, false);
    let mut cur = from.clone();
    let mut v = v_from;
    let mut step = StepSize::new(v_from, v_to, opts);
    let mut reached = loop {
        if cancelled(opts) {
            break false;
        }
        let t = step.next(v);
        let p = stiffness_of(param.set(base, t), &cur);
        match solver.solve_at_stiffness(cur.n, &p, cur.theta.clone()) {
            Ok(next) if !cur.moved_far(&next) => {
                cur = next;
                v = t;
                if t == v_to {
                    break true;
                }
                step.taken(v);
            }
            result => {
                if step.refused(result.is_ok()) {
                    break false;
                }
            }
        }
    };
    if reached && cur.params.stiffness != to.params.stiffness {
        // compared at `to`'s stiffness: the steps ran at the relaxed state's
        let p = Params {
            stiffness: to.params.stiffness,
            ..cur.params
        };
        match solver.solve_at_stiffness(cur.n, &p, cur.theta.clone()) {
            Ok(there) => cur = there,
            Err(_) => reached = false,
        }
    }
    solver.newton.chord = chord;
    reached && same_state(&cur, to)
}

/// `p` at the stiffness a continuation step from `here` runs at: the one `here` was
/// found with when it touches (`Solver::solve_at_stiffness`), else `p`'s own.
fn stiffness_of(mut p: Params, here: &Solution) -> Params {
    if here.touching() {
        p.stiffness = here.params.stiffness;
    }
    p
}

/// Two solutions are one state: θ within 1e-4 of 1 + its size (far below the 2 % that
/// separates branches a step apart, and above what a nearly singular Jacobian at a fold
/// leaves between two converged solves), across grids by interpolation.
fn same_state(a: &Solution, b: &Solution) -> bool {
    b.distance_to(a) <= 1e-4 * (1.0 + b.theta_norm())
}

/// The converged `sol` is much farther from the prediction `guess` than the prediction is
/// from the last point `here`.
fn left_branch(here: &Solution, guess: &[f64], sol: &Solution) -> bool {
    let expected = weighted_norm(here, guess, &here.theta);
    let miss = weighted_norm(here, &sol.theta, guess);
    let size = sol.theta_norm();
    miss > 0.5 * expected + 1e-3 * (1.0 + size)
}

/// Steps along the values (oldest first, then the target) even enough for a polynomial
/// through them: all in one direction, each within a factor 2 of the one before, and the
/// step to the target at most twice the last. After a halving the spacing is uneven (a
/// short step, then the whole remaining distance), and the Lagrange weights grow large
/// exactly where the branch bends.
fn even_steps(values: &[f64], t: f64) -> bool {
    let k = values.len();
    k >= 2
        && values.windows(3).all(|w| {
            let ratio = (w[2] - w[1]) / (w[1] - w[0]);
            (0.5..=2.0).contains(&ratio)
        })
        && (values[k - 1] - values[k - 2]) * (t - values[k - 1]) > 0.0
        && (t - values[k - 1]).abs() <= 2.0 * (values[k - 1] - values[k - 2]).abs()
}

/// How many of the last `values` (oldest first) the prediction at t goes through: the
/// most, up to four, whose steps are `even_steps`, and three where the cubic's weights
/// would exceed Σ|w| = `CUBIC_WEIGHTS`; 2 means the secant.
fn polynomial_nodes(values: &[f64], t: f64) -> usize {
    let n = values.len();
    let mut k = 2.min(n);
    while k < n.min(OLDER + 2) && even_steps(&values[n - k - 1..], t) {
        k += 1;
    }
    if k == 4
        && lagrange_weights(&values[n - 4..], t)
            .iter()
            .map(|w| w.abs())
            .sum::<f64>()
            > CUBIC_WEIGHTS
    {
        // steps even by the factor-2 rule can still give a cubic large weights
        // (steps h, 2h, 4h, then 8h: Σ|w| = 269): the quadratic serves
        k = 3;
    }
    k
}

/// Lagrange weights at t of the polynomial through the nodes `values`.
fn lagrange_weights(values: &[f64], t: f64) -> Vec<f64> {
    values
        .iter()
        .enumerate()
        .map(|(i, &vi)| {
            values
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &vj)| (t - vj) / (vi - vj))
                .product()
        })
        .collect()
}

/// Polynomial extrapolation through the last points — up to four, a cubic with an error
/// O(h⁴) for a step h where the secant's is O(h²), which saves chord steps — while they
/// are `even_steps`, else the secant through the last two, or the tangent −J⁻¹R_λ at
/// the first.
fn predict(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    (cur_v, cur): (f64, &Solution),
    (prev, older): Behind<'_>,
    t: f64,
) -> Vec<f64> {
    if let Some((pv, ps)) = prev
        && ps.n == cur.n
    {
        // the candidates oldest first: the older θ's on this grid, then the last two
        let usable = older
            .iter()
            .take(OLDER)
            .take_while(|(_, th)| th.len() == cur.theta.len())
            .count();
        let mut values = [0.0; OLDER + 2];
        let mut thetas: [&[f64]; OLDER + 2] = [&[]; OLDER + 2];
        let candidates = older[..usable]
            .iter()
            .rev()
            .map(|(v, th)| (*v, th.as_slice()))
            .chain([(pv, ps.theta.as_slice()), (cur_v, cur.theta.as_slice())]);
        for (i, (v, th)) in candidates.enumerate() {
            (values[i], thetas[i]) = (v, th);
        }
        let count = usable + 2;
        let (values, thetas) = (&values[..count], &thetas[..count]);
        let k = polynomial_nodes(values, t);
        if k > 2 {
            let w = lagrange_weights(&values[values.len() - k..], t);
            let mut out = vec![0.0; cur.theta.len()];
            for (wk, th) in w.iter().zip(&thetas[thetas.len() - k..]) {
                for (o, x) in out.iter_mut().zip(th.iter()) {
                    *o += wk * x;
                }
            }
            return out;
        }
    }
    if let Some((pv, ps)) = prev
        && ps.n == cur.n
        && pv != cur_v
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

#[cfg(test)]
mod tests {
    use super::{even_steps, lagrange_weights, polynomial_nodes};

    /// A polynomial serves evenly spaced points only: after a halving (a step of H/8,
    /// then the remaining 7H/8) the quadratic's Lagrange weights reach 14 (the reviewer's
    /// case: −H, 0, H/8 → H), where the secant's are 8 and −7.
    #[test]
    fn uneven_steps_fall_back_to_the_secant() {
        assert!(even_steps(&[0.0, 1.0, 2.0], 3.0));
        assert!(even_steps(&[3.0, 2.0, 1.0], 0.0));
        assert!(even_steps(&[0.0, 1.0, 2.5], 4.0));
        assert!(!even_steps(&[-1.0, 0.0, 0.125], 1.0));
        assert!(!even_steps(&[0.0, 0.125, 1.0], 2.0));
        assert!(!even_steps(&[0.0, 1.0, 2.0], 5.0));
        // four points: every step within a factor 2 of the one before
        assert!(even_steps(&[0.0, 1.0, 2.0, 3.0], 4.0));
        assert!(!even_steps(&[0.0, 0.25, 1.0, 2.0], 3.0));
        // the target behind the last point (a path turning back)
        assert!(!even_steps(&[0.0, 1.0, 2.0], 1.5));
        // how many nodes the prediction takes: four at even spacing, three when the
        // oldest step is uneven, two (the secant) after a halving, never more than four
        assert_eq!(polynomial_nodes(&[0.0, 1.0, 2.0, 3.0], 4.0), 4);
        assert_eq!(polynomial_nodes(&[-1.0, 0.0, 0.25, 0.5], 0.75), 3);
        assert_eq!(polynomial_nodes(&[-1.0, 0.0, 0.125], 1.0), 2);
        assert_eq!(polynomial_nodes(&[0.0, 1.0, 2.0, 3.0, 4.0], 5.0), 4);
        assert_eq!(polynomial_nodes(&[0.0, 1.0], 2.0), 2);
    }

    /// The weights reproduce a cubic exactly: at even spacing they are −1, 4, −6, 4
    /// (Σ|w| = 15, within `CUBIC_WEIGHTS`); at uneven nodes they are checked against the
    /// polynomial's value; steps doubling each time give Σ|w| = 269, above it.
    #[test]
    fn lagrange_weights_reproduce_cubics() {
        let w = lagrange_weights(&[0.0, 1.0, 2.0, 3.0], 4.0);
        for (a, b) in w.iter().zip([-1.0, 4.0, -6.0, 4.0]) {
            assert!((a - b).abs() < 1e-14, "{w:?}");
        }
        let nodes = [0.1, 0.35, 0.5, 0.9];
        let f = |x: f64| 2.0 - 3.0 * x + 0.5 * x * x + 7.0 * x * x * x;
        let t = 1.3;
        let w = lagrange_weights(&nodes, t);
        let value: f64 = w.iter().zip(nodes).map(|(w, x)| w * f(x)).sum();
        assert!((value - f(t)).abs() < 1e-12, "{value} against {}", f(t));
        let doubling: f64 = lagrange_weights(&[0.0, 1.0, 3.0, 7.0], 15.0)
            .iter()
            .map(|v| v.abs())
            .sum();
        assert!((doubling - 269.0).abs() < 1e-9 && doubling > super::CUBIC_WEIGHTS);
        // and the prediction then goes through three points, not four
        assert_eq!(polynomial_nodes(&[0.0, 1.0, 3.0, 7.0], 15.0), 3);
        let w = lagrange_weights(&[0.0, 1.0], 2.0);
        assert!((w[0] + 1.0).abs() < 1e-15 && (w[1] - 2.0).abs() < 1e-15);
    }
}
