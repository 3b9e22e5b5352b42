//! Keller's pseudo-arclength continuation: tangent predictor, bordered Newton corrector,
//! adaptive arclength step. Goes around folds, locates them (t_λ = 0) by false position
//! along the arc, and flags branch points by a sign change of the bordered determinant.

use super::branch::{Branch, BranchPoint, Event, EventKind, RampEnd};
use super::cancel::CancelToken;
use super::linearize::linearize;
use super::natural::{SweepOptions, check_sweep};
use super::param::SweepParam;
use super::snaking::{Accumulation, SHRINKING_SPACINGS, accumulating_folds};
use super::{SweepError, stability_at};
use crate::model::Params;
use crate::solver::{Lu, Solution, Solver};
use faer::Mat;

/// Bounds of an arclength run.
#[derive(Debug, Clone, Copy)]
pub struct ArclengthBounds {
    pub from: f64,
    pub to: f64,
    /// Nominal number of steps across [from, to] (sets the initial and largest step).
    pub steps: usize,
    /// Hard cap on the number of points.
    pub max_points: usize,
}

/// A point on the branch with its unit tangent (CC-weighted norm on θ).
struct Node {
    lambda: f64,
    sol: Solution,
    t_theta: Vec<f64>,
    t_lambda: f64,
    det_sign: f64,
    /// Distance the corrector moved from the prediction that led here.
    correction: f64,
}

const CORRECTOR_ITERATIONS: usize = 12;

/// Pseudo-arclength continuation of `param` from `bounds.from` towards `bounds.to`.
pub fn arclength(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    bounds: ArclengthBounds,
    start: Option<Solution>,
    opts: &SweepOptions,
    on_point: &mut dyn FnMut(&BranchPoint, Option<&Solution>),
) -> Result<Branch, SweepError> {
    check_sweep(base, param, &[bounds.from, bounds.to])?;
    if bounds.steps < 2 || bounds.steps > 1_000_000 {
        return Err(SweepError::Steps(bounds.steps));
    }
    let mut branch = Branch::new(param, "arclength");
    let first = param.set(base, bounds.from);
    let sol = match start {
        Some(s) => s,
        None => {
            let (sol, report) = solver.reach(&first).map_err(SweepError::Start)?;
            branch.start_off_rest = RampEnd::of(&report);
            sol
        }
    };
    let dir = if bounds.to >= bounds.from { 1.0 } else { -1.0 };
    let n = sol.n;
    let no_tangent = SweepError::Start(crate::solver::SolveError::NotConverged {
        n,
        iterations: 0,
        residual: f64::NAN,
    });
    let auto = solver.resolution == crate::model::Resolution::Auto;
    let sol = if auto {
        solver.refine(sol)
    } else {
        solver.check_contact(sol)
    };
    let zero = vec![0.0; sol.n + 1];
    let mut node =
        tangent_at(solver, base, param, bounds.from, sol, &zero, dir).ok_or(no_tangent)?;
    record(&mut branch, solver, opts, &node, false, on_point);
    let span = (bounds.to - bounds.from).abs();
    let ds0 = span / (bounds.steps - 1) as f64;
    let (ds_max, ds_min) = (4.0 * ds0, 1e-7 * ds0);
    let mut ds = ds0;
    let (lo, hi) = (bounds.from.min(bounds.to), bounds.from.max(bounds.to));
    while branch.points.len() < bounds.max_points {
        if opts.cancel.as_ref().is_some_and(CancelToken::is_cancelled) {
            branch.partial = true;
            return Ok(branch);
        }
        // A step is accepted only if the tangent turned by less than ~25°: larger turns
        // mean the arc bends faster than the step resolves (it could jump over an S).
        // The corrector must also stay close to the prediction (curvature × step small).
        let accepted = step(solver, base, param, &node, ds).filter(|(next, _)| {
            turn_cosine(&node, next) > 0.9 && next.correction <= 0.1 * ds.abs()
        });
        let Some((next, iterations)) = accepted else {
            // A corrector that fails only because the prediction leaves the window (a width
            // cannot leave [0, 1]): land on the edge from here.
            let predicted = node.lambda + ds * node.t_lambda;
            if !(lo..=hi).contains(&predicted)
                && let Some(last) =
                    land_on(solver, base, param, &node, None, predicted.clamp(lo, hi))
            {
                record(&mut branch, solver, opts, &last, false, on_point);
                landed(&mut branch, &node, &last);
                return Ok(branch);
            }
            ds *= 0.5;
            if ds < ds_min {
                branch.partial = true;
                return Ok(branch);
            }
            continue;
        };
        // Left the parameter window: land exactly on its edge and stop.
        if next.lambda > hi || next.lambda < lo {
            let edge = if next.lambda > hi { hi } else { lo };
            if let Some(last) = land_on(solver, base, param, &node, Some(&next), edge) {
                record(&mut branch, solver, opts, &last, false, on_point);
                landed(&mut branch, &node, &last);
            }
            return Ok(branch);
        }
        // a fold or a branch point between the two nodes accounts for a change in the
        // count of growing modes; without one, the change is recorded after `next`
        let mut explained = true;
        if node.t_lambda * next.t_lambda < 0.0 {
            match locate_fold(solver, base, param, &node, ds) {
                Some(fold) => {
                    let at = branch.points.len();
                    let e = Event::of(EventKind::Fold, fold.lambda, &fold.sol, at);
                    branch.events.push(e);
                    record(&mut branch, solver, opts, &fold, true, on_point);
                    if opts.stop_at_accumulating_folds
                        && let Some(acc) = accumulating_folds(&branch.events, (hi - lo).abs())
                    {
                        branch
                            .events
                            .push(accumulation_event(param, &acc, &fold, &branch));
                        branch.partial = true;
                        return Ok(branch);
                    }
                }
                None => {
                    let mid = 0.5 * (node.lambda + next.lambda);
                    let at = branch.points.len();
                    branch.events.push(Event {
                        note: format!(
                            "the tangent's {param}-component changed sign between {param} = {:.10} and {:.10}; false position did not converge",
                            node.lambda, next.lambda
                        ),
                        ..Event::of(EventKind::FoldNotLocated, mid, &next.sol, at)
                    })
                }
            }
        } else if node.det_sign * next.det_sign < 0.0 {
            let mid = 0.5 * (node.lambda + next.lambda);
            let at = branch.points.len();
            branch
                .events
                .push(Event::of(EventKind::Branch, mid, &next.sol, at));
        } else {
            explained = false;
        }
        // Automatic resolution: every accepted point passes the test; a change of N moves
        // the node (shape and tangent) to the new grid. The determinant's sign is not
        // comparable across grids, so the next branch-point test starts afresh there.
        let next = if auto {
            match regrid_node(solver, base, param, next) {
                Ok(moved) => {
                    if let Some(from) = moved.1 {
                        let (node, at) = (&moved.0, branch.points.len());
                        branch.events.push(Event {
                            note: format!("N {from} → {}", node.sol.n),
                            ..Event::of(EventKind::Resolution, node.lambda, &node.sol, at)
                        });
                    }
                    moved.0
                }
                Err(kept) => *kept,
            }
        } else {
            // a touching state on a fixed grid is still compared with a finer one
            let mut next = next;
            next.sol = solver.check_contact(next.sol);
            next
        };
        record(&mut branch, solver, opts, &next, false, on_point);
        if !explained {
            // On one grid, with the tangent's λ-component and the bordered determinant
            // both keeping their signs, det J kept its sign too (det J = det B · t_λ / ⟨b, t⟩
            // with ⟨b, t⟩ > 0): no real mode crossed. A moved node has no sign (0).
            let same_sign = node.sol.n == next.sol.n && node.det_sign * next.det_sign > 0.0;
            branch.stability_change(node.lambda, next.lambda, same_sign);
        }
        node = next;
        ds = if iterations <= 3 {
            (ds * 1.5).min(ds_max)
        } else if iterations > 6 {
            ds * 0.5
        } else {
            ds
        };
    }
    branch.partial = true;
    Ok(branch)
}

/// The event that ends a sweep whose folds accumulate, at the middle of the last two.
fn accumulation_event(
    param: SweepParam,
    acc: &Accumulation,
    fold: &Node,
    branch: &Branch,
) -> Event {
    let (a, b) = acc.between;
    let at = branch.points.len() - 1;
    Event {
        note: format!(
            "the last {} folds lie within {:.3e} of each other, each spacing smaller than the one before (the last {:.3} of the one before): they close in on {param} between {a:.10} and {b:.10}, the last two, if the pattern goes on; the sweep stops here (the state given is the last fold's; --through-accumulating-folds follows on)",
            SHRINKING_SPACINGS + 1,
            acc.spread,
            acc.ratio
        ),
        ..Event::of(EventKind::FoldsAccumulate, 0.5 * (a + b), &fold.sol, at)
    }
}

/// The node on the grid automatic resolution asks for, with the old N when it moved;
/// `Err` gives the node back unchanged when the move failed.
fn regrid_node(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    node: Node,
) -> Result<(Node, Option<usize>), Box<Node>> {
    let from = node.sol.n;
    let sol = solver.refine(node.sol.clone());
    if sol.n == from {
        let mut node = node;
        if sol.theta == node.sol.theta {
            // the same state, now judged (a touching state's change to finer grids);
            // dropping it left every touching point that kept its N labelled
            // under-resolved
            node.sol.n_check = sol.n_check;
        }
        return Ok((node, None));
    }
    let nodes = solver.grid(sol.n).nodes().to_vec();
    let b: Vec<f64> = nodes
        .iter()
        .map(|&s| crate::spectral::lobatto_interpolate(node.sol.s(), &node.t_theta, s))
        .collect();
    match tangent_at(solver, base, param, node.lambda, sol, &b, node.t_lambda) {
        Some(mut moved) => {
            moved.det_sign = 0.0;
            Ok((moved, Some(from)))
        }
        None => Err(Box::new(node)),
    }
}

fn record(
    branch: &mut Branch,
    solver: &mut Solver,
    opts: &SweepOptions,
    node: &Node,
    fold: bool,
    on_point: &mut dyn FnMut(&BranchPoint, Option<&Solution>),
) {
    let stability = if opts.stability {
        stability_at(solver, &node.sol)
    } else {
        None
    };
    let mut pt = BranchPoint::from_solution(node.lambda, &node.sol, false, stability);
    pt.fold = fold;
    on_point(&pt, Some(&node.sol));
    branch.push_point(pt, opts.keep_solutions.then(|| node.sol.clone()));
}

/// cos of the angle between the unit tangents of two nodes.
fn turn_cosine(a: &Node, b: &Node) -> f64 {
    dot_w(a.sol.weights(), &a.t_theta, &b.t_theta) + a.t_lambda * b.t_lambda
}

fn dot_w(w: &[f64], a: &[f64], b: &[f64]) -> f64 {
    w.iter().zip(a).zip(b).map(|((w, a), b)| w * a * b).sum()
}

/// The bordered matrix [[J, R_λ], [W b_θ, b_λ]] at (θ, λ).
/// The bordered matrix [[J, R_λ], [W b_θ, b_λ]] at (θ, p), and R there.
fn bordered(
    solver: &mut Solver,
    p: &Params,
    param: SweepParam,
    theta: &[f64],
    w: &[f64],
    b_theta: &[f64],
    b_lambda: f64,
) -> (Mat<f64>, Vec<f64>) {
    let lin = linearize(solver, p, param, theta);
    let m = theta.len();
    let big = Mat::from_fn(m + 1, m + 1, |i, j| match (i < m, j < m) {
        (true, true) => lin.jacobian[(i, j)],
        (true, false) => lin.r_lambda[i],
        (false, true) => w[j] * b_theta[j],
        (false, false) => b_lambda,
    });
    (big, lin.residual)
}

/// Unit tangent at a converged solution, oriented along the previous tangent (b_θ, b_λ).
fn tangent_at(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    lambda: f64,
    sol: Solution,
    b_theta: &[f64],
    b_lambda: f64,
) -> Option<Node> {
    let w = sol.weights().to_vec();
    let (m, _) = bordered(
        solver,
        &param.set(base, lambda),
        param,
        &sol.theta,
        &w,
        b_theta,
        b_lambda,
    );
    let size = m.nrows();
    let mut lu = Lu::from_owned(m);
    if lu.is_singular() {
        return None;
    }
    let det_sign = lu.det_sign_log().0;
    let mut t = vec![0.0; size];
    t[size - 1] = 1.0;
    lu.solve_in_place(&mut t);
    let t_lambda = t.pop()?;
    let norm = (dot_w(&w, &t, &t) + t_lambda * t_lambda).sqrt();
    if !norm.is_finite() || norm == 0.0 {
        return None;
    }
    t.iter_mut().for_each(|v| *v /= norm);
    // det [[J, R_λ], [bᵀ, b_λ]] = c·⟨b, t⟩ with c the determinant bordered by t itself; the
    // orientation keeps ⟨b, t⟩ > 0, so this sign is that of the bordered determinant, which
    // changes at branch points and not at folds.
    Some(Node {
        lambda,
        sol,
        t_theta: t,
        t_lambda: t_lambda / norm,
        det_sign,
        correction: 0.0,
    })
}

/// Predictor along the tangent by `ds`, then the bordered Newton corrector on the
/// hyperplane orthogonal to the tangent. Returns the new node and the corrector iterations.
fn step(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    node: &Node,
    ds: f64,
) -> Option<(Node, usize)> {
    let w = node.sol.weights().to_vec();
    let theta_p: Vec<f64> = node
        .sol
        .theta
        .iter()
        .zip(&node.t_theta)
        .map(|(t, d)| t + ds * d)
        .collect();
    let lambda_p = node.lambda + ds * node.t_lambda;
    let (theta, lambda, iterations, residual) = correct(
        solver,
        base,
        param,
        &w,
        &node.t_theta,
        node.t_lambda,
        theta_p.clone(),
        lambda_p,
    )?;
    let dtheta: Vec<f64> = theta.iter().zip(&theta_p).map(|(a, b)| a - b).collect();
    let correction = (dot_w(&w, &dtheta, &dtheta) + (lambda - lambda_p).powi(2)).sqrt();
    // The corrector has converged (θ, λ): no further Newton at fixed λ, which is
    // ill-conditioned next to a fold.
    let sol = solver.assemble(&param.set(base, lambda), theta, iterations, residual);
    let mut next = tangent_at(
        solver,
        base,
        param,
        lambda,
        sol,
        &node.t_theta,
        node.t_lambda,
    )?;
    next.correction = correction;
    Some((next, iterations))
}

/// Newton on R(θ, λ) = 0, ⟨t, (θ, λ) − (θ_p, λ_p)⟩ = 0.
#[allow(clippy::too_many_arguments)]
fn correct(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    w: &[f64],
    t_theta: &[f64],
    t_lambda: f64,
    theta_p: Vec<f64>,
    lambda_p: f64,
) -> Option<(Vec<f64>, f64, usize, f64)> {
    let (mut theta, mut lambda) = (theta_p.clone(), lambda_p);
    for it in 1..=CORRECTOR_ITERATIONS {
        if param.moves_kernels() && !(0.0..=1.0).contains(&lambda) {
            return None;
        }
        let p = param.set(base, lambda);
        if p.validate().is_err() {
            return None;
        }
        let (m, residual) = bordered(solver, &p, param, &theta, w, t_theta, t_lambda);
        let mut rhs = residual;
        let dtheta: Vec<f64> = theta.iter().zip(&theta_p).map(|(a, b)| a - b).collect();
        rhs.push(dot_w(w, t_theta, &dtheta) + t_lambda * (lambda - lambda_p));
        let mut lu = Lu::from_owned(m);
        if lu.is_singular() {
            return None;
        }
        lu.solve_in_place(&mut rhs);
        let dl = rhs.pop()?;
        let mut step = dl.abs();
        for (t, d) in theta.iter_mut().zip(&rhs) {
            *t -= d;
            step = step.max(d.abs());
        }
        lambda -= dl;
        let size = theta.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        if !step.is_finite() || size > 1e4 {
            return None;
        }
        if step <= 1e-11 * size {
            let p = param.set(base, lambda);
            let op = solver.operator(theta.len() - 1, &p);
            let r = crate::solver::System::new(&op, &p).residual(&theta);
            let residual = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            return Some((theta, lambda, it, residual));
        }
    }
    None
}

/// The last step, onto the window's edge: a change in the count of growing modes is
/// recorded as after any other step with neither the tangent's λ-component nor the
/// bordered determinant changing sign (a landing across a fold or a branch point is
/// not located, and records nothing).
fn landed(branch: &mut Branch, node: &Node, last: &Node) {
    let turned = node.t_lambda * last.t_lambda < 0.0;
    let flipped = node.det_sign * last.det_sign < 0.0;
    if !turned && !flipped {
        let same_sign = node.sol.n == last.sol.n && node.det_sign * last.det_sign > 0.0;
        branch.stability_change(node.lambda, last.lambda, same_sign);
    }
}

/// Corrects onto λ = edge from the last node inside the window: from the secant towards
/// `outside` when there is one, else from the inside shape; under automatic resolution
/// the landed node passes the resolution test like every other.
fn land_on(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    inside: &Node,
    outside: Option<&Node>,
    edge: f64,
) -> Option<Node> {
    let guess: Vec<f64> = match outside {
        Some(out) => {
            let r = (edge - inside.lambda) / (out.lambda - inside.lambda);
            inside
                .sol
                .theta
                .iter()
                .zip(&out.sol.theta)
                .map(|(a, b)| a + r * (b - a))
                .collect()
        }
        None => inside.sol.theta.clone(),
    };
    let sol = solver
        .solve_from_theta(inside.sol.n, &param.set(base, edge), guess)
        .ok()?;
    let node = tangent_at(
        solver,
        base,
        param,
        edge,
        sol,
        &inside.t_theta,
        inside.t_lambda,
    )?;
    Some(if solver.resolution == crate::model::Resolution::Auto {
        regrid_node(solver, base, param, node).map_or_else(|n| *n, |m| m.0)
    } else {
        node
    })
}

/// Finds σ ∈ (0, ds] along the tangent of `node` where the tangent's λ-component vanishes
/// (Illinois false position), returning the fold node.
fn locate_fold(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    node: &Node,
    ds: f64,
) -> Option<Node> {
    let at = |solver: &mut Solver, sigma: f64| -> Option<Node> {
        step(solver, base, param, node, sigma).map(|(n, _)| n)
    };
    let (mut a, mut fa) = (0.0, node.t_lambda);
    let mut hi_node = at(solver, ds)?;
    let (mut b, mut fb) = (ds, hi_node.t_lambda);

    if fa * fb > 0.0 {
        return None;
    }
    let mut last_lambda = f64::NAN;
    for _ in 0..60 {
        let c = b - fb * (b - a) / (fb - fa);
        let cn = at(solver, c)?;
        let fc = cn.t_lambda;
        let done =
            (cn.lambda - last_lambda).abs() < 1e-12 * cn.lambda.abs().max(1.0) || fc.abs() < 1e-13;
        last_lambda = cn.lambda;
        if fc * fb < 0.0 {
            (a, fa) = (b, fb);
        } else {
            fa *= 0.5; // Illinois: keep the stale end from stalling the iteration
        }
        (b, fb) = (c, fc);
        hi_node = cn;
        if done {
            break;
        }
    }
    Some(hi_node)
}
