//! Answers that can be trusted: resolution held at every point of a branch (both
//! directions, natural and arclength), under-resolution labelled, jumps that land only on
//! stable states, runaways recorded as such (checked against an independent explicit
//! time integration written here), and self-intersection flagged.

use elastica::continuation::{
    ArclengthBounds, Branch, EventKind, PointKind, RelaxOptions, Relaxed, SweepOptions, SweepParam,
    arclength, natural, relax,
};
use elastica::solver::System;
use elastica::{Params, Resolution, Solution, Solver, TipBc};

fn values(from: f64, to: f64, steps: usize) -> Vec<f64> {
    (0..steps)
        .map(|i| from + (to - from) * i as f64 / (steps - 1) as f64)
        .collect()
}

fn sweep(base: &Params, param: SweepParam, path: &[f64], start: Option<Solution>) -> Branch {
    let opts = SweepOptions {
        keep_solutions: true,
        ..SweepOptions::default()
    };
    natural(
        &mut Solver::new(Resolution::Auto),
        base,
        param,
        path,
        start,
        &opts,
        &mut |_, _| {},
    )
    .unwrap()
}

fn direct(p: &Params) -> Solution {
    Solver::new(Resolution::Auto).reach(p).unwrap().0
}

#[test]
fn auto_resolution_holds_along_a_width_sweep_in_both_directions() {
    // The case that used to end on N = 24 with ỹ(1) 27 % off.
    let base = Params::kernel(8.0, 1.6, 1.0, 0.0).without_contact();
    for (from, to) in [(1.0, 0.01), (0.01, 1.0)] {
        let b = sweep(&base, SweepParam::Ws, &values(from, to, 100), None);
        assert_eq!(b.failed_count(), 0);
        assert!(b.points.iter().all(|p| p.resolved), "{from} → {to}");
        let end = b.points.last().unwrap();
        let reference = direct(&SweepParam::Ws.set(&base, to));
        assert!(reference.resolved());
        assert!(
            (end.kappa0 - reference.kappa0).abs() < 1e-7
                && (end.tip_y - reference.tip_y).abs() < 1e-7,
            "{from} → {to}: {} {} vs {} {}",
            end.kappa0,
            end.tip_y,
            reference.kappa0,
            reference.tip_y
        );
        // independent numbers from the report: N = 320 Clenshaw–Curtis solve
        if to == 0.01 {
            assert!((end.kappa0 + 2.36838).abs() < 1e-5 && (end.tip_y + 0.35058).abs() < 1e-5);
        }
        // N moved with the width, and every move is an event
        let moves = b.events_of(EventKind::Resolution).count();
        let changes = b.points.windows(2).filter(|w| w[0].n != w[1].n).count();
        assert!(
            moves >= 3 && moves == changes,
            "{moves} events, {changes} changes"
        );
    }
}

#[test]
fn arclength_holds_resolution_too() {
    let base = Params::kernel(8.0, 1.6, 1.0, 0.0).without_contact();
    for (from, to) in [(1.0, 0.01), (0.01, 1.0)] {
        let bounds = ArclengthBounds {
            from,
            to,
            steps: 60,
            max_points: 3000,
        };
        let b = arclength(
            &mut Solver::new(Resolution::Auto),
            &SweepParam::Ws.set(&base, from),
            SweepParam::Ws,
            bounds,
            None,
            &SweepOptions::default(),
            &mut |_, _| {},
        )
        .unwrap();
        let end = b.points.last().unwrap();
        assert!((end.value - to).abs() < 1e-12, "ended at {}", end.value);
        assert!(b.points.iter().all(|p| p.resolved));
        let reference = direct(&SweepParam::Ws.set(&base, to));
        assert!(
            (end.kappa0 - reference.kappa0).abs() < 1e-7
                && (end.tip_y - reference.tip_y).abs() < 1e-7,
            "{} vs {}",
            end.tip_y,
            reference.tip_y
        );
    }
}

#[test]
fn a_fixed_grid_far_too_small_is_labelled_and_auto_resolves_it() {
    let p = Params::kernel(1.0, 1.0, 1e-4, 0.0).without_contact();
    let coarse = Solver::new(Resolution::Fixed(64)).solve(&p, None).unwrap();
    assert!(!coarse.resolved(), "tail {}", coarse.tail);
    assert!(coarse.tail > 1e-3);
    let fine = Solver::new(Resolution::Auto).solve(&p, None).unwrap();
    assert!(fine.resolved() && fine.n >= 1024, "N = {}", fine.n);
    // convergence in N: N = 1024 (just short of the tail test) agrees to 1e-8
    let n1024 = Solver::new(Resolution::Fixed(1024))
        .solve(&p, None)
        .unwrap();
    assert!((fine.tip_y - n1024.tip_y).abs() < 1e-8);
    assert!((fine.kappa0 - n1024.kappa0).abs() < 1e-6);
    // the value the old fixed N = 64 default printed (−0.00284) is 22× off
    assert!((fine.tip_y + 0.0623).abs() < 5e-4, "{}", fine.tip_y);
}

fn hysteresis_base() -> Params {
    Params::kernel(20.0, 0.0, 0.3, 0.0)
        .without_contact()
        .with_bc(TipBc::Paper)
}

#[test]
fn hysteresis_jumps_land_on_stable_states_and_the_coil_is_flagged() {
    let base = hysteresis_base();
    let there = sweep(&base, SweepParam::A, &values(0.0, -4.0, 81), None);
    let jumps: Vec<_> = there.events_of(EventKind::Jump).collect();
    assert_eq!(jumps.len(), 1, "{:?}", there.events);
    // the sagging branch holds (stable, κ0 < −2, clean) down to the fold at A = −3.45267
    for p in there.points.iter().take_while(|p| p.value > -3.45) {
        assert_eq!(p.kind, PointKind::Stable, "{}", p.value);
        assert!(p.kappa0 < -2.0 && !p.self_intersecting);
    }
    assert!((jumps[0].value + 3.4627).abs() < 0.02, "{}", jumps[0].value);
    let dest = &there.points[jumps[0].index];
    assert_eq!(dest.kind, PointKind::JumpDestination);
    assert_eq!(dest.stability.unwrap().unstable, 0);
    assert!(dest.kappa0 > 0.0 && dest.self_intersecting, "{dest:?}");
    // the independent report: κ0 = −3.91 on the other branch at A = −2.40
    // ...the only equilibrium there (deflation), and its centreline crosses itself
    let mut s = Solver::new(Resolution::Auto);
    let all =
        elastica::continuation::equilibria(&mut s, &SweepParam::A.set(&base, dest.value)).unwrap();
    assert_eq!(all.len(), 1);
    assert!((all[0].solution.kappa0 - dest.kappa0).abs() < 1e-8);
    // back again from where the rod is: it stays on the coil until A ≈ −2.37
    let end = there.solutions.last().unwrap().clone().unwrap();
    let back = sweep(&base, SweepParam::A, &values(-4.0, 0.0, 81), Some(end));
    let first_jump = back.events_of(EventKind::Jump).next().expect("a jump back");
    assert!(
        (first_jump.value + 2.375).abs() < 0.03,
        "{}",
        first_jump.value
    );
    assert!((back.points[first_jump.index].kappa0 + 5.5018).abs() < 1e-3);
    // hysteresis: between the folds the way back is on the other branch, beyond them on
    // the same one (both legs use the same A values)
    for q in &back.points {
        let Some(p) = there
            .points
            .iter()
            .find(|p| (p.value - q.value).abs() < 1e-9)
        else {
            continue;
        };
        if (-3.45..=-2.4).contains(&q.value) {
            assert!(
                (p.kappa0 - q.kappa0).abs() > 0.1,
                "A = {}: same state both ways",
                q.value
            );
        }
        if q.value >= -2.35 && q.value <= -1.35 {
            assert!(
                (p.kappa0 - q.kappa0).abs() < 1e-6,
                "A = {}: {} vs {}",
                q.value,
                p.kappa0,
                q.kappa0
            );
        }
    }
    // every state on both legs is stable: the rod is never shown on an unstable one
    for p in there.points.iter().chain(&back.points) {
        assert!(
            matches!(p.kind, PointKind::Stable | PointKind::JumpDestination),
            "{} at A = {}",
            p.kind.name(),
            p.value
        );
    }
    for e in back.events_of(EventKind::Jump) {
        assert_eq!(back.points[e.index].stability.unwrap().unstable, 0);
    }
}

#[test]
fn a_runaway_is_recorded_as_such_and_the_later_jump_is_exact() {
    let base = Params::kernel(0.5, -2.6, 0.2, 0.0).without_contact();
    let b = sweep(&base, SweepParam::G, &values(0.5, 30.0, 60), None);
    // no jump onto an unstable state, ever
    for e in b.events_of(EventKind::Jump) {
        let p = &b.points[e.index];
        assert_eq!(
            p.stability.unwrap().unstable,
            0,
            "jump to unstable at {}",
            p.value
        );
    }
    let runaway = b.events_of(EventKind::Diverged).next().expect("a runaway");
    assert!((18.9..19.6).contains(&runaway.value), "{}", runaway.value);
    assert_eq!(b.points[runaway.index].kind, PointKind::Diverged);
    assert!(b.points[runaway.index].kappa0.is_nan());
    // the jump near G = 27.3 lands on the stable sagging state
    let jump = b.events_of(EventKind::Jump).next().expect("a jump");
    assert!((27.0..27.6).contains(&jump.value), "{}", jump.value);
    let dest = &b.points[jump.index];
    assert!((dest.kappa0 + 4.421369).abs() < 1e-6, "{}", dest.kappa0);
    // between the two, the followed equilibrium is unstable and says so
    let between = b
        .points
        .iter()
        .filter(|p| p.value > 19.6 && p.value < 26.8)
        .collect::<Vec<_>>();
    assert!(!between.is_empty());
    assert!(between.iter().all(|p| p.kind == PointKind::Unstable));
}

/// θ(0) and θ(N) from the interior values so that the (linear) boundary rows hold.
fn impose_boundary(system: &System, theta: &mut [f64]) {
    let n = theta.len() - 1;
    theta[0] = 0.0;
    // the tip row is affine in θ: r_n(θ) = c·θ − v; solve for θ_n
    let r = system.residual(theta)[n];
    let mut probe = theta.to_vec();
    probe[n] += 1.0;
    let c_n = system.residual(&probe)[n] - r;
    theta[n] -= r / c_n;
}

#[test]
fn the_runaway_agrees_with_an_independent_explicit_integration() {
    // Start: the last stable state before the runaway, relaxed at the next G.
    let base = Params::kernel(18.9, -2.6, 0.2, 0.0).without_contact();
    let mut solver = Solver::new(Resolution::Fixed(32));
    let start = solver.reach(&base).unwrap().0;
    let p = SweepParam::G.set(&base, 19.2);
    let outcome = relax(
        &mut solver,
        &p,
        &start,
        None,
        None,
        &RelaxOptions::default(),
    );
    let Relaxed::Diverged {
        contact_time: Some(tc),
        ..
    } = outcome
    else {
        panic!(
            "expected a runaway through self-contact, got {}",
            outcome.describe()
        );
    };
    // Classical RK4 with a fixed step far below the stiff limit (|λ| ≲ 3·10⁵ at N = 32),
    // on the same collocation residual, boundary rows imposed after every stage.
    let op = solver.operator(32, &p);
    let system = System::new(&op, &p);
    let grid = op.grid.clone();
    let mut theta = start.theta.clone();
    impose_boundary(&system, &mut theta);
    let rate = |th: &[f64]| {
        let mut r = system.residual(th);
        r[0] = 0.0;
        r[32] = 0.0;
        r
    };
    let dt = 2e-6;
    let mut t = 0.0;
    let mut touched = None;
    let mut steps = 0usize;
    while t < 1.5 * tc && touched.is_none() {
        let k1 = rate(&theta);
        let stage = |k: &[f64], h: f64| -> Vec<f64> {
            let mut s: Vec<f64> = theta.iter().zip(k).map(|(a, b)| a + h * b).collect();
            impose_boundary(&system, &mut s);
            s
        };
        let k2 = rate(&stage(&k1, 0.5 * dt));
        let k3 = rate(&stage(&k2, 0.5 * dt));
        let k4 = rate(&stage(&k3, dt));
        for i in 0..theta.len() {
            theta[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        impose_boundary(&system, &mut theta);
        t += dt;
        steps += 1;
        if steps.is_multiple_of(200) {
            let cos: Vec<f64> = theta.iter().map(|v| v.cos()).collect();
            let sin: Vec<f64> = theta.iter().map(|v| v.sin()).collect();
            let (x, y) = (grid.cumulative(&cos), grid.cumulative(&sin));
            if elastica::solver::self_check(grid.nodes(), &x, &y, &theta).intersects() {
                touched = Some(t);
            }
        }
    }
    let t_rk4 = touched.expect("RK4 run reaches self-contact too");
    assert!(
        (t_rk4 - tc).abs() < 0.02 * tc + 1e-3,
        "contact at t = {t_rk4} (RK4) vs {tc} (trapezoidal)"
    );
}

#[test]
fn relaxing_from_an_unstable_focus_never_settles_there() {
    // W = 0.2, A = −2.6, paper tip, G = 25: the only equilibrium is an unstable focus
    // (../shared/notes: λ = 1.577 ± 1.971i). Started exactly on it, the rod must leave it:
    // it is never reported as where the rod settles.
    let p = Params::kernel(25.0, -2.6, 0.2, 0.0).without_contact();
    let mut solver = Solver::new(Resolution::Auto);
    let all = elastica::continuation::equilibria(&mut solver, &p).unwrap();
    assert_eq!(all.len(), 1);
    let st = all[0].stability.unwrap();
    assert_eq!(st.unstable, 2);
    assert!((st.leading - 1.577).abs() < 2e-3, "{}", st.leading);
    let out = relax(
        &mut solver,
        &p,
        &all[0].solution,
        None,
        None,
        &RelaxOptions::default(),
    );
    assert!(
        matches!(out, Relaxed::Diverged { .. }),
        "{}",
        out.describe()
    );
}

/// The passive rod has one branch from rest, with no fold, and at large G its clamp
/// curvature is −√(2G) + O(1): in the boundary layer at the clamp (width 1/√G, where
/// 1 − s ≈ 1) the first integral of the balance θ'' ∝ G cos θ gives κ0²/2 = G (sin 0 −
/// sin(−π/2)), and the layer's width brings a correction of relative order 1/√G. The O(1)
/// remainder κ0 + √(2G) must be the same at every G (0.415–0.416 here). `reach` must find
/// that branch and say so. A linear ramp in steps of up to half of G used to land on
/// a rod looped past the vertical (κ0 = +242.5 at G = 3·10⁴, +444.8 at 10⁵) and call it
/// connected to rest; with the step-change bound the ramp stays on the branch.
#[test]
fn reach_at_large_g_stays_on_the_hanging_branch() {
    let mut remainders = Vec::new();
    for g in [2e4, 3e4, 5e4, 1e5] {
        let p = Params::kernel(g, 0.0, 0.0, 0.0).without_contact();
        let (sol, report) = Solver::new(Resolution::Auto).reach(&p).unwrap();
        let remainder = sol.kappa0 + (2.0 * g).sqrt();
        assert!(
            (0.3..0.5).contains(&remainder),
            "G = {g}: κ0 {} is −√(2G) + {remainder}",
            sol.kappa0
        );
        remainders.push(remainder);
        assert!(sol.resolved(), "G = {g}");
        assert!(report.left_branch.is_none(), "G = {g}: {report:?}");
        // the ramp ran (Newton from the straight rod is not trusted this far out)
        assert!(!report.direct && report.g_steps > 0, "G = {g}: {report:?}");
        // hanging: θ between the vertical and the clamp's horizontal, never past them
        let (lo, hi) = sol
            .theta
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &t| {
                (l.min(t), h.max(t))
            });
        assert!(
            lo > -std::f64::consts::FRAC_PI_2 - 1e-6 && hi <= 1e-12,
            "G = {g}: θ in [{lo}, {hi}]"
        );
    }
    let spread = remainders
        .iter()
        .fold(0.0f64, |m, r| m.max((r - remainders[0]).abs()));
    assert!(spread < 5e-3, "κ0 + √(2G): {remainders:?}");
}

/// Beyond a fold `reach` cannot stay on the branch from rest: it says where that branch
/// ended (the fold of the hysteresis loop, A = −3.45267358 by arclength) and that the state
/// it returns lies on another branch. Before the fold the ramp stays on its branch.
#[test]
fn reach_beyond_a_fold_says_where_its_branch_ended() {
    let base = hysteresis_base();
    let mut solver = Solver::new(Resolution::Fixed(48));
    let (before, report) = solver.reach(&Params { a: -3.0, ..base }).unwrap();
    assert!(report.left_branch.is_none(), "{report:?}");
    assert!(before.kappa0 < -2.0, "{}", before.kappa0);
    let (mut ramped, mut ramped_auto) = (0, 0);
    // at automatic N too, where the ramp's failed steps near the fold stay on the
    // branch's grid and only the first step off its end tries finer ones
    let cases = [-3.5, -3.6, -3.7]
        .into_iter()
        .flat_map(|a| [(a, Resolution::Fixed(48)), (a, Resolution::Auto)]);
    for (a, resolution) in cases {
        let (sol, report) = Solver::new(resolution)
            .reach(&Params { a, ..base })
            .unwrap();
        if report.direct {
            // Newton from the straight rod landed directly (free of contact and
            // self-crossing, no saddle): nothing was ramped
            continue;
        }
        ramped += 1;
        ramped_auto += usize::from(resolution == Resolution::Auto);
        let (name, at) = report.left_branch.expect("the ramp crossed the fold");
        assert_eq!(name, "A");
        assert!(
            (at + 3.45267358).abs() < 1e-6,
            "A = {a}: branch ended at {at}"
        );
        assert!(sol.kappa0 > 0.0, "A = {a}: κ0 {}", sol.kappa0);
        let stability = solver.stability_alone(&sol).unwrap();
        assert_eq!(stability.unstable, 0, "A = {a}");
    }
    assert!(
        ramped > ramped_auto && ramped_auto > 0,
        "every target was landed on directly at one resolution: its ramp went untested"
    );
}

/// A ramp from rest that ends at a fold fails honestly and cheaply. At G = 20, A = −1.5,
/// W_s = W_a = 0.01 (moment-free tip, no contact) the branch from rest ends at a fold
/// just before A = −1.5 (0.9996 of the gain ramp; deflation finds only an unstable state
/// with 20 growing modes there). Newton failing at every short step near the fold used to
/// try grids up to four times finer each time, up to N = 2048 at 9 s a try, and the
/// failing solve took two minutes; the wild direct landing was also carried up to
/// N = 2048 before it was refused. Now the search stays on the grids the branch needs,
/// but for the first step off the end of a branch.
#[test]
fn a_ramp_ending_at_a_fold_fails_on_the_grids_its_branch_needs() {
    let p = Params::kernel(20.0, -1.5, 0.01, 0.01)
        .without_contact()
        .with_bc(TipBc::Moment);
    let mut solver = Solver::new(Resolution::Auto);
    let err = solver.reach(&p).unwrap_err();
    match &err {
        elastica::SolveError::ContinuationFailed { stage, reached, .. } => {
            assert_eq!(*stage, "gain", "{err}");
            assert!(*reached > 0.999 && *reached < 1.0, "{err}");
        }
        other => panic!("{other}"),
    }
    // W = 0.01 needs N = 160 for its kernels, and the ramp's states are resolved there;
    // only the first step off each fold may try grids up to four times finer
    assert!(
        solver.largest_grid() <= 640,
        "Newton ran on N = {}",
        solver.largest_grid()
    );
}
