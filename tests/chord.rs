//! The chord solver (Newton starting on the factorisation kept from the previous point)
//! against plain Newton with a fresh Jacobian every step: same points to 1e-10, same
//! determinant signs, jumps in the same places — and the chord path really is taken.

use elastica::continuation::{
    ArclengthBounds, Branch, SweepOptions, SweepParam, arclength, natural,
};
use elastica::solver::NewtonCounts;
use elastica::{Params, Resolution, Solution, Solver};

mod common;
use common::max_abs_diff;

/// Natural continuation on a fresh solver (from `start`, or from rest), every solution
/// kept; with what Newton did along it.
fn sweep(
    chord: bool,
    n: usize,
    base: Params,
    param: SweepParam,
    values: &[f64],
    start: Option<Solution>,
) -> (Branch, NewtonCounts) {
    let mut solver = Solver::new(Resolution::Fixed(n));
    solver.newton.chord = chord;
    let opts = SweepOptions {
        stability: false,
        keep_solutions: true,
        ..SweepOptions::default()
    };
    let branch = natural(
        &mut solver,
        &base,
        param,
        values,
        start,
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    (branch, solver.newton_counts())
}

fn compare(base: Params, param: SweepParam, from: f64, to: f64, n: usize) -> (usize, usize, usize) {
    let values = elastica::continuation::grid(from, to, 161);
    let (plain, chord, flips) = compare_on(base, param, &values, n);
    (plain, chord.factorizations, flips)
}

/// `compare` along the given values: (plain factorisations, what the chord solver did,
/// determinant sign flips).
fn compare_on(
    base: Params,
    param: SweepParam,
    values: &[f64],
    n: usize,
) -> (usize, NewtonCounts, usize) {
    let values = values.to_vec();
    let (plain, f_plain) = sweep(false, n, base, param, &values, None);
    let (chord, f_chord) = sweep(true, n, base, param, &values, None);
    assert_eq!(plain.points.len(), chord.points.len());
    // the largest difference, and where: (size, point, what)
    let mut worst = (0.0f64, 0, "");
    let mut note = |d: f64, i: usize, what: &'static str| {
        if d > worst.0 {
            worst = (d, i, what);
        }
    };
    let mut flips = 0;
    for (i, (p, c)) in plain.points.iter().zip(&chord.points).enumerate() {
        assert_eq!(p.converged, c.converged, "point {i}");
        assert_eq!(p.jump, c.jump, "point {i}");
        assert_eq!(p.n, c.n, "point {i}");
        note((p.kappa0 - c.kappa0).abs(), i, "κ0");
        note((p.tip_y - c.tip_y).abs(), i, "tip height");
        let (Some(sp), Some(sc)) = (&plain.solutions[i], &chord.solutions[i]) else {
            continue;
        };
        for (a, b) in sp.theta.iter().zip(&sc.theta) {
            note((a - b).abs(), i, "θ");
        }
        assert_eq!(sp.det_sign, sc.det_sign, "determinant sign at point {i}");
        if i > 0
            && let Some(prev) = &plain.solutions[i - 1]
            && prev.det_sign != sp.det_sign
        {
            flips += 1;
        }
    }
    let (d, at, what) = worst;
    assert!(
        d < 1e-10,
        "chord and Newton differ by {d:e} in {what} at point {at} ({param} = {}, κ0 = {})",
        values[at],
        plain.points[at].kappa0
    );
    let kinds = |b: &Branch| b.events.iter().map(|e| e.kind.name()).collect::<Vec<_>>();
    assert_eq!(kinds(&plain), kinds(&chord));
    (f_plain.factorizations, f_chord, flips)
}

#[test]
fn chord_steps_give_newtons_points_on_the_benchmark_paths() {
    for n in [64, 128] {
        let (plain, chord, _) = compare(
            Params::kernel(8.0, 0.0, 0.22, 0.0),
            SweepParam::A,
            0.0,
            1.6,
            n,
        );
        // Newton factors at every step (two or three per point); the chord path rarely
        assert!(plain >= 2 * 161, "{plain}");
        assert!(
            chord * 4 < plain,
            "chord factored {chord} times, Newton {plain}"
        );
        let (plain, chord, _) = compare(
            Params::kernel(0.1, 2.0, 0.1, 0.3),
            SweepParam::G,
            0.1,
            8.0,
            n,
        );
        assert!(
            chord * 4 < plain,
            "chord factored {chord} times, Newton {plain}"
        );
    }
}

#[test]
fn references_placed_ahead_serve_both_sides_and_a_reversal_costs_only_factorisations() {
    // Where the kept factorisation no longer proves the sign, the next one is made at
    // the state extrapolated ahead along the path, so it serves points on both sides:
    // on the benchmark path from rest 20 factorisations for 161 points (12 of them
    // ahead), against 28 with every one made at a solution (seen with `AHEAD` at 0)
    let base = Params::kernel(8.0, 0.0, 0.22, 0.0);
    let values = elastica::continuation::grid(0.0, 1.6, 161);
    let (_, chord, _) = compare_on(base, SweepParam::A, &values, 64);
    assert!(
        chord.factorizations <= 22 && chord.ahead_kept >= 10,
        "{chord:?}"
    );
    // the path turns back, and again (the extrapolation points the wrong way at each
    // turn): the same points and signs as plain Newton
    let mut turns = elastica::continuation::grid(0.0, 1.2, 121);
    turns.extend(elastica::continuation::grid(1.19, 0.4, 80));
    turns.extend(elastica::continuation::grid(0.41, 1.0, 60));
    let (plain, chord, _) = compare_on(base, SweepParam::A, &turns, 64);
    assert!(
        chord.factorizations * 4 < plain,
        "chord {chord:?}, plain {plain}"
    );
    // small steps into the hysteresis loop's fold (near A = −3.90), where the Jacobian
    // changes fast and the state extrapolated ahead may lie past it
    let fold = Params::kernel(30.0, 0.0, 0.3, 0.0).without_contact();
    let mut into = elastica::continuation::grid(0.0, -3.8, 39);
    into.extend(elastica::continuation::grid(-3.801, -3.95, 150));
    let (_, chord, _) = compare_on(fold, SweepParam::A, &into, 64);
    // there the bound refuses most of them (8 of 9), and the solution is factored
    assert!(chord.ahead_refused >= 4, "{chord:?}");
}

#[test]
fn chord_steps_keep_the_determinant_sign_through_folds_jumps_and_runaways() {
    // the hysteresis path of the notes both ways: the sagging branch folds near
    // A = −3.90 and the rod jumps onto the coil; back, the coil folds near −2.37
    let base = Params::kernel(30.0, 0.0, 0.3, 0.0).without_contact();
    compare(base, SweepParam::A, 0.0, -4.5, 64);
    compare(base, SweepParam::A, -4.5, 0.0, 64);
    // a G path whose branch ends in a runaway (A = −2.6, W = 0.2), after which the sweep
    // follows the nearest equilibrium
    compare(
        Params::kernel(0.5, -2.6, 0.2, 0.0),
        SweepParam::G,
        0.5,
        30.0,
        64,
    );
    // and the moment-free tip, whose tip row carries the gain
    let mut moment = Params::kernel(1.0, -2.0, 0.2, 0.2);
    moment.bc = elastica::model::TipBc::Moment;
    compare(moment, SweepParam::G, 1.0, 20.0, 64);
}

#[test]
fn across_a_fold_the_kept_factorisation_does_not_lend_its_sign() {
    // the sagging branch of the hysteresis loop by arclength, around its fold: the last
    // stable point before the fold and the first unstable one after it have Jacobians
    // of opposite determinant sign
    let mut solver = Solver::new(Resolution::Fixed(64));
    let base = Params::kernel(30.0, 0.0, 0.3, 0.0).without_contact();
    let opts = SweepOptions {
        stability: true,
        keep_solutions: true,
        ..SweepOptions::default()
    };
    let bounds = ArclengthBounds {
        from: 0.0,
        to: -4.5,
        steps: 90,
        max_points: 2000,
    };
    let b = arclength(
        &mut solver,
        &base,
        SweepParam::A,
        bounds,
        None,
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    // the located fold itself is left out: its Jacobian is singular to rounding, and
    // plain Newton from there takes a step of order one and converges only linearly
    let off_fold: Vec<usize> = (0..b.points.len()).filter(|&i| !b.points[i].fold).collect();
    let k = (1..off_fold.len())
        .find(|&k| !b.points[off_fold[k - 1]].is_unstable() && b.points[off_fold[k]].is_unstable())
        .expect("the branch turns unstable at its fold");
    let (stable, unstable) = (
        b.solutions[off_fold[k - 1]].clone().unwrap(),
        b.solutions[off_fold[k]].clone().unwrap(),
    );
    let mut plain = Solver::new(Resolution::Fixed(64));
    plain.newton.chord = false;
    let s_plain = plain
        .solve_from_theta(64, &stable.params, stable.theta.clone())
        .unwrap();
    let u_plain = plain
        .solve_from_theta(64, &unstable.params, unstable.theta.clone())
        .unwrap();
    assert_eq!(
        s_plain.det_sign, -u_plain.det_sign,
        "a fold lies between them"
    );
    // chord: the stable point's factorisation is kept, then the unstable point is solved
    let mut chord = Solver::new(Resolution::Fixed(64));
    let s_chord = chord
        .solve_from_theta(64, &stable.params, stable.theta.clone())
        .unwrap();
    let before = chord.newton_counts();
    let u_chord = chord
        .solve_from_theta(64, &unstable.params, unstable.theta.clone())
        .unwrap();
    let after = chord.newton_counts();
    assert_eq!(s_chord.det_sign, s_plain.det_sign);
    assert_eq!(
        u_chord.det_sign, u_plain.det_sign,
        "the sign came from the stale factorisation"
    );
    assert!(
        after.factorizations > before.factorizations,
        "{before:?} → {after:?}"
    );
    for (a, c) in u_plain.theta.iter().zip(&u_chord.theta) {
        assert!((a - c).abs() < 1e-10);
    }
}

#[test]
fn the_cubic_prediction_saves_chord_steps() {
    // the benchmark's mixed A path at N = 64: with the secant prediction a point took
    // 4.19 linear solves on average, with the quadratic through three points (error
    // O(h³)) 3.11, and with the cubic through four (O(h⁴)) 2.07 — two chord steps, the
    // fewest that measure a contraction (counts, not timings: deterministic)
    let base = Params::kernel(8.0, 0.0, 0.22, 0.0);
    let start = Solver::new(Resolution::Fixed(64)).reach(&base).unwrap().0;
    let values = elastica::continuation::grid(0.0, 1.6, 161);
    let (b, counts) = sweep(true, 64, base, SweepParam::A, &values, Some(start));
    assert_eq!(b.failed_count(), 0);
    let per_point = counts.linear_solves as f64 / 160.0;
    assert!(per_point < 2.5, "{per_point} linear solves per point");
    // and every point is the root plain Newton finds from the previous point's shape
    // (not the prediction the sweep started from)
    let mut plain = Solver::new(Resolution::Fixed(64));
    plain.newton.chord = false;
    for k in (1..b.points.len()).step_by(10) {
        let previous = b.solutions[k - 1].as_ref().expect("kept");
        let p = SweepParam::A.set(&base, b.points[k].value);
        let again = plain
            .solve_from_theta(64, &p, previous.theta.clone())
            .unwrap();
        let here = b.solutions[k].as_ref().expect("kept");
        let gap = max_abs_diff(&again.theta, &here.theta);
        assert!(gap < 1e-10, "point {k}: {gap}");
    }
}
