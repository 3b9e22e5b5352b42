//! The continuation engine: natural and pseudo-arclength branches, folds, jumps and
//! hysteresis, stability, deflation, phase grids, cancellation and bad input.

use elastica::continuation::*;
use elastica::{Params, Resolution, Solver, TipBc};

fn grid(from: f64, to: f64, count: usize) -> Vec<f64> {
    (0..count)
        .map(|i| from + (to - from) * i as f64 / (count - 1) as f64)
        .collect()
}

fn sweep(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    values: &[f64],
    start: Option<elastica::Solution>,
) -> Branch {
    let opts = SweepOptions {
        keep_solutions: true,
        ..SweepOptions::default()
    };
    natural(solver, base, param, values, start, &opts, &mut |_, _| {}).unwrap()
}

/// Pseudo-arclength continuation of `param` from `from` to `to` in `steps` nominal steps
/// (at most `max_points`), from rest, with the default options.
fn arc(
    solver: &mut Solver,
    base: &Params,
    param: SweepParam,
    (from, to): (f64, f64),
    steps: usize,
    max_points: usize,
) -> Branch {
    let bounds = ArclengthBounds {
        from,
        to,
        steps,
        max_points,
    };
    let opts = SweepOptions::default();
    arclength(solver, base, param, bounds, None, &opts, &mut |_, _| {}).unwrap()
}

const HYSTERESIS: Params = Params {
    g: 20.0,
    a: 0.0,
    ws: 0.3,
    wa: 0.0,
    alpha: 0.0,
    global: false,
    bc: TipBc::Paper,
    convention: elastica::Convention::Stated,
    // the stated model: no contact, the coil passes through itself
    h: 0.0,
    wall: false,
    stiffness: elastica::DEFAULT_STIFFNESS,
};

#[test]
fn warm_started_points_equal_independent_solves() {
    let mut solver = Solver::new(Resolution::Fixed(64));
    let base = Params::kernel(0.5, 1.5, 0.22, 0.0);
    let values = grid(0.5, 12.0, 24);
    let b = sweep(&mut solver, &base, SweepParam::G, &values, None);
    assert!(
        b.events.iter().all(|e| e.kind == EventKind::Resolution)
            && b.failed_count() == 0
            && !b.partial
    );
    for (pt, &g) in b.points.iter().zip(&values) {
        let cold = Solver::new(Resolution::Fixed(64))
            .reach(&Params { g, ..base })
            .unwrap()
            .0;
        assert!((pt.kappa0 - cold.kappa0).abs() < 1e-10, "G={g}");
        assert!((pt.tip_y - cold.tip_y).abs() < 1e-10, "G={g}");
        assert_eq!(pt.stability.unwrap().unstable, 0);
    }
}

#[test]
fn hysteresis_loop_jumps_at_different_gains_each_way() {
    let mut solver = Solver::new(Resolution::Fixed(64));
    let down = grid(0.0, -4.0, 401);
    let b = sweep(&mut solver, &HYSTERESIS, SweepParam::A, &down, None);
    let jumps: Vec<&Event> = b.events_of(EventKind::Jump).collect();
    assert_eq!(jumps.len(), 1, "{:?}", b.events);
    assert!(
        jumps[0].value < -3.44 && jumps[0].value > -3.47,
        "{:?}",
        jumps[0]
    );
    let landed = &b.points[jumps[0].index];
    assert!(landed.jump && landed.kappa0 > 0.0, "{landed:?}");
    assert!(b.points[jumps[0].index - 1].kappa0 < 0.0);
    assert!(
        b.points
            .iter()
            .all(|p| p.converged && p.stability.unwrap().unstable == 0)
    );
    // sweep back from where it ended
    let end = b.solutions.last().unwrap().clone().unwrap();
    let up: Vec<f64> = down.iter().rev().copied().collect();
    let back = sweep(&mut solver, &HYSTERESIS, SweepParam::A, &up, Some(end));
    let first = back
        .events_of(EventKind::Jump)
        .next()
        .expect("a jump on the way back");
    assert!(
        first.value > -2.39 && first.value < -2.36,
        "{:?}",
        back.events
    );
    // …and it ends on the branch it started from
    let (start, stop) = (&b.points[0], back.points.last().unwrap());
    assert!((start.kappa0 - stop.kappa0).abs() < 1e-8 && (start.tip_y - stop.tip_y).abs() < 1e-8);
}

/// The folds of the hysteresis loop (pseudo-arclength, `arclength_goes_around…` below).
const DOWN_FOLD: f64 = -3.45267358;
const UP_FOLD: f64 = -2.37414010;

/// A sweep that starts where the ramp from rest has lost its branch (below the lower
/// fold, contact off) says so, with where the branch ended; one that starts on the
/// branch does not. Both methods.
#[test]
fn a_sweep_started_beyond_a_fold_says_its_start_is_not_connected_to_rest() {
    let mut solver = Solver::new(Resolution::Auto);
    let run = |solver: &mut Solver, from: f64, method: &str| {
        if method == "natural" {
            sweep(
                solver,
                &HYSTERESIS,
                SweepParam::A,
                &grid(from, -3.0, 6),
                None,
            )
        } else {
            arc(solver, &HYSTERESIS, SweepParam::A, (from, -3.0), 10, 200)
        }
    };
    for method in ["natural", "arclength"] {
        let beyond = run(&mut solver, -3.5, method);
        let end = beyond
            .start_off_rest
            .unwrap_or_else(|| panic!("{method}: the start beyond the fold is not flagged"));
        assert_eq!(end.param, "A");
        assert!(
            (end.value - DOWN_FOLD).abs() < 1e-6,
            "{method}: the branch ended at {}, the fold is at {DOWN_FOLD}",
            end.value
        );
        // the coil it starts from (κ0 = 1.069), not the sagging rod
        assert!((beyond.points[0].kappa0 - 1.069006).abs() < 1e-5);
        let on = run(&mut solver, -3.4, method);
        assert_eq!(on.start_off_rest, None, "{method}: flagged on the branch");
    }
}

/// Coarse natural steps must not step over a fold onto another branch: with 11 to 51
/// points from A = 0 to −4 (steps of 0.4 to 0.08, across which κ0 changes by up to 5),
/// the way down snaps once, in the step that holds the lower fold, and the way back stays
/// on the coil until the step that holds the upper one; every point is the state a fine
/// sweep (401 points, whose jumps `hysteresis_loop_jumps_at_different_gains_each_way`
/// checks) has at the same A on the same leg, and none is unstable; the jump is placed at
/// the fold, where the branch ended. (Seen failing before
/// the step-change bound: at 21 points the way down went from the sagging state at −3.4
/// to the coil at −3.6 with no jump, and the way back stepped from the coil onto the
/// unstable middle branch.)
#[test]
fn coarse_steps_do_not_step_over_the_folds() {
    let legs = |solver: &mut Solver, count: usize| {
        let down = grid(0.0, -4.0, count);
        let b = sweep(solver, &HYSTERESIS, SweepParam::A, &down, None);
        let end = b.solutions.last().unwrap().clone().unwrap();
        let up: Vec<f64> = down.iter().rev().copied().collect();
        let back = sweep(solver, &HYSTERESIS, SweepParam::A, &up, Some(end));
        (b, back)
    };
    let (fine_down, fine_up) = legs(&mut Solver::new(Resolution::Auto), 401);
    let same_as = |fine: &Branch, p: &BranchPoint, case: &str| {
        let q = fine
            .points
            .iter()
            .find(|q| (q.value - p.value).abs() < 1e-9)
            .unwrap_or_else(|| panic!("{case}: no fine point at A = {}", p.value));
        assert!(
            (q.kappa0 - p.kappa0).abs() < 1e-6 && (q.tip_y - p.tip_y).abs() < 1e-6,
            "{case}: A = {}: κ0 {} where the fine sweep has {}",
            p.value,
            p.kappa0,
            q.kappa0
        );
    };
    for count in [11, 21, 26, 51] {
        for resolution in [Resolution::Auto, Resolution::Fixed(48)] {
            let (down, up) = legs(&mut Solver::new(resolution), count);
            for (b, fine, fold, name) in [
                (&down, &fine_down, DOWN_FOLD, "down"),
                (&up, &fine_up, UP_FOLD, "back"),
            ] {
                let case = format!("{count} points, {resolution:?}, {name}");
                let jumps: Vec<&Event> = b.events_of(EventKind::Jump).collect();
                assert_eq!(jumps.len(), 1, "{case}: {:?}", b.events);
                let at = jumps[0].index;
                let (before, after) = (b.points[at - 1].value, b.points[at].value);
                assert!(
                    (before - fold) * (after - fold) < 0.0,
                    "{case}: jump between {before} and {after}"
                );
                // the event sits where the branch ended: at the fold, to within twice the
                // shortest step tried (the step over 2^10); its state is the one landed on
                let shortest = 4.0 / (count - 1) as f64 / 1024.0;
                assert!(
                    (jumps[0].value - fold).abs() <= 2.0 * shortest,
                    "{case}: the branch ended at {}, the fold is at {fold}",
                    jumps[0].value
                );
                assert_eq!(jumps[0].kappa0, b.points[at].kappa0, "{case}");
                assert!(
                    b.events_of(EventKind::Branch).next().is_none(),
                    "{case}: {:?}",
                    b.events
                );
                for p in &b.points {
                    assert_eq!(p.stability.unwrap().unstable, 0, "{case}: A = {}", p.value);
                    same_as(fine, p, &case);
                }
            }
        }
    }
}

#[test]
fn arclength_goes_around_the_s_curve_and_locates_its_folds() {
    let mut solver = Solver::new(Resolution::Fixed(64));
    let run = |solver: &mut Solver, steps| {
        arc(solver, &HYSTERESIS, SweepParam::A, (0.0, -4.0), steps, 5000)
    };
    let coarse = run(&mut solver, 61);
    let fine = run(&mut solver, 161);
    for b in [&coarse, &fine] {
        assert!(!b.partial);
        assert_eq!(b.events_of(EventKind::Fold).count(), 2, "{:?}", b.events);
        assert_eq!(b.points.last().unwrap().value, -4.0);
    }
    let folds = |b: &Branch| {
        b.events_of(EventKind::Fold)
            .map(|e| e.value)
            .collect::<Vec<_>>()
    };
    let (fc, ff) = (folds(&coarse), folds(&fine));
    for (a, b) in fc.iter().zip(&ff) {
        assert!((a - b).abs() < 1e-8, "fold located at {a} and {b}");
    }
    assert!(
        (ff[0] + 3.4527).abs() < 1e-3 && (ff[1] + 2.3741).abs() < 1e-3,
        "{ff:?}"
    );
    // stability changes by exactly one eigenvalue across each fold
    for e in fine.events_of(EventKind::Fold) {
        let before = fine.points[e.index - 1].stability.unwrap().unstable;
        let after = fine.points[e.index + 1].stability.unwrap().unstable;
        assert_eq!((before as i64 - after as i64).abs(), 1, "{e:?}");
        let at = fine.points[e.index].stability.unwrap();
        assert!(
            at.leading.abs() < 1e-4,
            "leading eigenvalue at the fold: {}",
            at.leading
        );
    }
    // the middle (returning) part of the S is unstable, the two ends stable
    let middle = &fine.points[(fine.events[0].index + fine.events[1].index) / 2];
    assert!(middle.is_unstable());
    assert!(!fine.points[0].is_unstable() && !fine.points.last().unwrap().is_unstable());
    // natural continuation jumps within one step of the located folds
    let down = grid(0.0, -4.0, 401);
    let nat = sweep(&mut solver, &HYSTERESIS, SweepParam::A, &down, None);
    let jump = nat.events_of(EventKind::Jump).next().unwrap();
    assert!(
        (jump.value - ff[0]).abs() <= 0.01,
        "{} vs {}",
        jump.value,
        ff[0]
    );
    // both methods end on the same equilibrium at A = −4
    let (a, b) = (nat.points.last().unwrap(), fine.points.last().unwrap());
    assert!(
        (a.kappa0 - b.kappa0).abs() < 1e-8,
        "{} {}",
        a.kappa0,
        b.kappa0
    );
}

#[test]
fn arclength_points_lie_on_the_natural_branch() {
    let mut solver = Solver::new(Resolution::Fixed(64));
    let base = Params::kernel(8.0, 0.0, 0.22, 0.0);
    let b = arc(&mut solver, &base, SweepParam::A, (0.0, 1.6), 41, 1000);
    assert!(b.events.is_empty(), "{:?}", b.events);
    assert_eq!(b.points.last().unwrap().value, 1.6);
    for p in &b.points {
        let check = Solver::new(Resolution::Fixed(64))
            .reach(&Params { a: p.value, ..base })
            .unwrap()
            .0;
        assert!((p.kappa0 - check.kappa0).abs() < 1e-9, "A={}", p.value);
        assert!(p.residual < 1e-8);
    }
}

#[test]
fn positive_gains_give_smooth_branches() {
    // the paper's mixed-regime paths (video 3: A at W = 0.22, video 2: W at A = 1.6)
    let mut solver = Solver::new(Resolution::Auto);
    let b = sweep(
        &mut solver,
        &Params::kernel(8.0, 0.0, 0.22, 0.0),
        SweepParam::A,
        &grid(0.0, 1.6, 33),
        None,
    );
    assert!(
        b.events.iter().all(|e| e.kind == EventKind::Resolution) && b.failed_count() == 0,
        "{:?}",
        b.events
    );
    let b = sweep(
        &mut solver,
        &Params::kernel(8.0, 1.6, 1.0, 0.0),
        SweepParam::Ws,
        &grid(1.0, 0.05, 40),
        None,
    );
    assert!(
        b.events.iter().all(|e| e.kind == EventKind::Resolution) && b.failed_count() == 0,
        "{:?}",
        b.events
    );
    // and a unique equilibrium
    let mut s64 = Solver::new(Resolution::Fixed(64));
    // the stated model (with contact, penalty-held curled states join it)
    let found = equilibria(
        &mut s64,
        &Params::kernel(8.0, 1.5, 0.22, 0.0).without_contact(),
    )
    .unwrap();
    assert_eq!(
        found.len(),
        1,
        "{:?}",
        found.iter().map(|e| e.summary()).collect::<Vec<_>>()
    );
}

/// G = 40, A = −1, W_s = 0.05, moment-free tip: a stable state bent over the top
/// (κ0 = 7.4473620800, ỹ(1) = −0.6932892644 by an outside Chebyshev collocation in numpy
/// with damped Newton from 530 starts, resolved at N = 128 and 192 to 1e-10) was missing
/// from the list; it is the same branch as the over-the-top state at G = 30, followed
/// here by natural continuation in G from there.
#[test]
fn deflation_finds_the_stable_state_bent_over_the_top() {
    let at = |g: f64| {
        Params::kernel(g, -1.0, 0.05, 0.0)
            .with_bc(TipBc::Moment)
            .without_contact()
    };
    let mut solver = Solver::new(Resolution::Fixed(64));
    let found = equilibria(&mut solver, &at(40.0)).unwrap();
    let over = found
        .iter()
        .find(|e| (e.solution.kappa0 - 7.4473620800).abs() < 1e-7)
        .unwrap_or_else(|| {
            let k: Vec<f64> = found.iter().map(|e| e.solution.kappa0).collect();
            panic!("not found among κ0 = {k:?}")
        });
    assert!((over.solution.tip_y + 0.6932892644).abs() < 1e-7);
    assert_eq!(over.stability.unwrap().unstable, 0);
    assert!(over.solution.crossing().is_none());
    // the same branch as the over-the-top state that deflation finds at G = 30
    let at30 = equilibria(&mut solver, &at(30.0))
        .unwrap()
        .into_iter()
        .find(|e| e.solution.kappa0 > 5.0 && e.stability.unwrap().unstable == 0)
        .expect("the over-the-top state at G = 30")
        .solution;
    let values: Vec<f64> = (0..=40).map(|i| 30.0 + 0.25 * i as f64).collect();
    let b = sweep(&mut solver, &at(30.0), SweepParam::G, &values, Some(at30));
    assert!(
        b.events.iter().all(|e| e.kind == EventKind::Resolution),
        "{:?}",
        b.events
    );
    let end = b.points.last().unwrap();
    assert!(
        (end.kappa0 - over.solution.kappa0).abs() < 1e-8,
        "{}",
        end.kappa0
    );
}

#[test]
fn deflation_finds_the_three_equilibria() {
    let mut solver = Solver::new(Resolution::Fixed(32));
    let p = Params::kernel(8.0, -1.6, 0.45, 0.0)
        .with_bc(TipBc::Moment)
        .without_contact();
    let found = equilibria(&mut solver, &p).unwrap();
    let stable = found
        .iter()
        .find(|e| (e.solution.kappa0 + 3.94).abs() < 0.01)
        .expect("the stable sagging state");
    let curled = found
        .iter()
        .find(|e| e.solution.kappa0.abs() < 0.1)
        .expect("the curled-up state");
    assert_eq!(stable.stability.unwrap().unstable, 0);
    assert!(curled.stability.unwrap().unstable >= 1);
    assert!(
        curled.solution.tip_y > 0.3,
        "tip curls up: {}",
        curled.solution.tip_y
    );
    for e in [stable, curled] {
        assert!(e.solution.residual <= 1e-10, "{}", e.solution.residual);
        // the same equilibrium on a finer grid
        let fine = Solver::new(Resolution::Fixed(64))
            .solve(&p, Some(&e.solution))
            .unwrap();
        assert!((fine.kappa0 - e.solution.kappa0).abs() < 1e-8);
    }
    assert!(
        found
            .iter()
            .any(|e| (e.solution.kappa0 + 5.2).abs() < 0.1 && e.stability.unwrap().unstable >= 1)
    );
    // all distinct
    for (i, a) in found.iter().enumerate() {
        for b in &found[i + 1..] {
            assert!((a.solution.kappa0 - b.solution.kappa0).abs() > 1e-6);
        }
    }
}

#[test]
fn global_regime_kappa0_grows_with_alpha() {
    let mut solver = Solver::new(Resolution::Fixed(48));
    let b = sweep(
        &mut solver,
        &Params::global(2.5, 0.0).without_contact(),
        SweepParam::Alpha,
        &grid(0.0, 10.0, 41),
        None,
    );
    assert!(b.failed_count() == 0 && b.events.is_empty());
    assert!(b.points.windows(2).all(|w| w[1].kappa0 > w[0].kappa0));
}

#[test]
fn unreachable_points_are_recorded_not_faked() {
    let mut solver = Solver::new(Resolution::Fixed(32));
    let b = sweep(
        &mut solver,
        &Params::kernel(1.0, 0.0, 0.0, 0.0),
        SweepParam::A,
        &grid(-0.5, -1.5, 11),
        None,
    );
    let singular = b
        .points
        .iter()
        .find(|p| (p.value + 1.0).abs() < 1e-12)
        .unwrap();
    assert!(!singular.converged && singular.kappa0.is_nan());
    assert!(b.points[0].converged);
}

#[test]
fn cancellation_leaves_a_valid_partial_branch_and_points_stream() {
    let mut solver = Solver::new(Resolution::Fixed(48));
    let cancel = CancelToken::new();
    let opts = SweepOptions {
        cancel: Some(cancel.clone()),
        stability: false,
        ..SweepOptions::default()
    };
    let mut seen = Vec::new();
    let b = natural(
        &mut solver,
        &Params::kernel(0.1, 1.0, 0.2, 0.0),
        SweepParam::G,
        &grid(0.1, 8.0, 100),
        None,
        &opts,
        &mut |p, _| {
            seen.push(p.value);
            if seen.len() == 10 {
                cancel.cancel();
            }
        },
    )
    .unwrap();
    assert!(b.partial);
    assert_eq!(b.points.len(), 10);
    assert_eq!(seen, b.points.iter().map(|p| p.value).collect::<Vec<_>>());
    assert!(b.points.iter().all(|p| p.converged));
}

#[test]
fn bad_sweeps_are_named_errors() {
    let e = "Q".parse::<SweepParam>().unwrap_err().to_string();
    assert!(e.contains("Q") && e.contains("G, A, Ws, Wa, alpha"), "{e}");
    let mut solver = Solver::new(Resolution::Fixed(32));
    let base = Params::kernel(1.0, 0.0, 0.2, 0.0);
    let run = |solver: &mut Solver, param, values: &[f64]| {
        natural(
            solver,
            &base,
            param,
            values,
            None,
            &SweepOptions::default(),
            &mut |_, _| {},
        )
        .unwrap_err()
        .to_string()
    };
    assert!(run(&mut solver, SweepParam::G, &[1.0]).contains("steps"));
    assert!(run(&mut solver, SweepParam::Alpha, &[0.0, 1.0]).contains("global"));
    let global = Params::global(1.0, 0.0);
    for param in [SweepParam::A, SweepParam::Ws, SweepParam::Wa] {
        let e = natural(
            &mut solver,
            &global,
            param,
            &[0.0, 0.5],
            None,
            &SweepOptions::default(),
            &mut |_, _| {},
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains(&format!("{param} does not enter the global")),
            "{e}"
        );
    }
    let e = run(&mut solver, SweepParam::Ws, &[0.5, 1.5]);
    assert!(e.contains("Ws") && e.contains("1.5"), "{e}");
    // an out-of-range end is named, not the first grid value past the limit
    let e = run(&mut solver, SweepParam::Ws, &grid(0.0, 2.0, 51));
    assert!(e.contains("got 2"), "{e}");
    let e = run(&mut solver, SweepParam::G, &[0.0, f64::NAN]);
    assert!(e.contains('G') && e.contains("NaN"), "{e}");
    let big = PhaseSpec {
        kind: PhaseKind::Mixed,
        g: Range::parse("G", "0:1:1000").unwrap(),
        w: Range::parse("W", "0.1:1:1000").unwrap(),
        gain: Range::parse("AoverW", "0:1:1000").unwrap(),
        along: Along::G,
        bc: TipBc::Paper,
        resolution: Resolution::Fixed(32),
        convention: elastica::Convention::Stated,
    };
    assert!(big.validate().unwrap_err().to_string().contains("grid"));
    let wide = PhaseSpec {
        w: Range::parse("W", "0.1:2:5").unwrap(),
        g: Range::parse("G", "0:1:5").unwrap(),
        ..big
    };
    assert!(wide.validate().unwrap_err().to_string().contains('W'));
}

#[test]
fn phase_grid_is_deterministic_and_finds_the_negative_gain_transitions() {
    let spec = PhaseSpec {
        kind: PhaseKind::Mixed,
        g: Range::parse("G", "0.5:30:60").unwrap(),
        w: Range::parse("W", "0.2").unwrap(),
        gain: Range::parse("AoverW", "-13:0:5").unwrap(),
        along: Along::G,
        bc: TipBc::Paper,
        resolution: Resolution::Fixed(48),
        convention: elastica::Convention::Stated,
    };
    let a = spec.run(&|| {}).unwrap();
    let b = spec.run(&|| {}).unwrap();
    assert_eq!(phase_csv(&spec, &a), phase_csv(&spec, &b));
    assert_eq!(a.len(), 5);
    // A/W = 0 (no feedback) and −3.25 are smooth; the strongest negative gain is not
    assert!(a[4].transitions.is_empty() && a[3].transitions.is_empty());
    let strongest = &a[0];
    assert!(
        strongest
            .transitions
            .iter()
            .any(|t| t.kind == EventKind::Jump && t.at > 15.0),
        "{strongest:?}"
    );
    for t in &strongest.transitions {
        if t.kind == EventKind::Diverged {
            // the rod ran away: there is no state after it
            assert!(
                t.kappa0_after.is_nan() && t.kappa0_before.is_finite(),
                "{t:?}"
            );
            continue;
        }
        assert!(
            (t.kappa0_before - t.kappa0_after).abs() > 1e-3,
            "a jump changes the shape: {t:?}"
        );
    }
    // positive gains: none
    let positive = PhaseSpec {
        gain: Range::parse("AoverW", "0:5:6").unwrap(),
        g: Range::parse("G", "0.1:8:30").unwrap(),
        ..spec
    };
    assert!(
        positive
            .run(&|| {})
            .unwrap()
            .iter()
            .all(|l| l.transitions.is_empty() && l.failed == 0)
    );
}

/// Along the gain axis the events are reported on that axis (A/W), not in A: the
/// hysteresis line at G = 20, W = 0.3 snaps in the step holding A/W = −3.45267/0.3 =
/// −11.509, with 21 points as with 81 (the coarse line used to step over the fold and
/// report no transition). Seen failing with the event left in A (at = −3.45).
#[test]
fn phase_lines_along_the_gain_report_events_on_the_gain_axis() {
    for count in [21, 81] {
        let spec = PhaseSpec {
            kind: PhaseKind::Mixed,
            g: Range::parse("G", "20").unwrap(),
            w: Range::parse("W", "0.3").unwrap(),
            gain: Range::parse("AoverW", &format!("0:{}:{count}", -4.0 / 0.3)).unwrap(),
            along: Along::Gain,
            bc: TipBc::Paper,
            resolution: Resolution::Fixed(48),
            convention: elastica::Convention::Stated,
        };
        let lines = spec.run(&|| {}).unwrap();
        assert_eq!(lines.len(), 1);
        let jumps: Vec<&Transition> = lines[0]
            .transitions
            .iter()
            .filter(|t| t.kind == EventKind::Jump)
            .collect();
        assert_eq!(jumps.len(), 1, "{count} points: {:?}", lines[0].transitions);
        // where the branch ended: within twice the shortest step of the fold (an event
        // at the middle of the step would be up to half a step off)
        let fold = DOWN_FOLD / 0.3;
        let shortest = 4.0 / 0.3 / (count - 1) as f64 / 1024.0;
        assert!(
            (jumps[0].at - fold).abs() <= 2.0 * shortest,
            "{count} points: jump at A/W = {}, the fold at {fold}",
            jumps[0].at
        );
        // the CSV carries the axis value in the axis' column
        let (csv, _) = phase_csv(&spec, &lines);
        let row = csv.lines().find(|l| l.contains(",jump,")).unwrap();
        let at: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
        assert!((at - jumps[0].at).abs() < 1e-9, "{row}");
        assert!(csv.starts_with("G,W,kind,AoverW,"), "{csv}");
        // the state before the jump is the sagging one at the jump's own value (the
        // grid point before lies up to a step away, κ0 off by up to about 1)
        let a = jumps[0].at * 0.3;
        let mut solver = Solver::new(Resolution::Fixed(48));
        let fine = sweep(
            &mut solver,
            &HYSTERESIS,
            SweepParam::A,
            &grid(0.0, a, 201),
            None,
        );
        let last = fine.points.last().unwrap();
        assert!(
            fine.events.is_empty() && last.value == a,
            "{:?}",
            fine.events
        );
        assert!(
            (jumps[0].kappa0_before - last.kappa0).abs() < 1e-6
                && (jumps[0].tip_y_before - last.tip_y).abs() < 1e-6,
            "{count} points: before the jump κ0 {} against {} at A = {a}",
            jumps[0].kappa0_before,
            last.kappa0
        );
    }
}

/// A smooth branch stays one branch however coarse the steps: G from 1 to 400 in two steps
/// of ≈ 200 (the shape goes from a slight sag to hanging, far more than the 2 % a step may
/// change it) is taken in shorter steps and ends on the state `reach` finds at G = 400,
/// with no jump, fold, branch point or runaway recorded.
#[test]
fn coarse_steps_along_a_smooth_branch_record_no_event() {
    let base = Params::kernel(1.0, 0.0, 0.0, 0.0).without_contact();
    let mut solver = Solver::new(Resolution::Fixed(96));
    let b = sweep(
        &mut solver,
        &base,
        SweepParam::G,
        &grid(1.0, 400.0, 3),
        None,
    );
    assert!(
        b.events.is_empty() && b.failed_count() == 0,
        "{:?}",
        b.events
    );
    let direct = Solver::new(Resolution::Fixed(96))
        .reach(&Params { g: 400.0, ..base })
        .unwrap()
        .0;
    let last = b.points.last().unwrap();
    assert!(
        (last.kappa0 - direct.kappa0).abs() < 1e-8,
        "{} vs {}",
        last.kappa0,
        direct.kappa0
    );
}

/// A sweep in G from 1 to 10⁵ in three points (steps of 5·10⁴) at automatic N: the
/// first step cannot be taken on the N = 24 grid of G = 1, so the branch seems to end and
/// the rod's dynamics take over; the hanging shape they reach outgrows N = 24 on the way.
/// It used to be labelled a runaway after G = 1 ("diverges: the shape curls beyond what
/// N = 24 resolves"); the relaxation now moves up the ladder as the shape needs, settles
/// on the hanging state, and the step back finds it on the same branch: no jump or
/// runaway (only changes of N), and
/// every point the state `reach` finds there (itself checked against −√(2G) + 0.415).
#[test]
fn a_coarse_sweep_to_large_g_follows_the_hanging_branch_without_a_false_runaway() {
    let base = Params::kernel(1.0, 0.0, 0.0, 0.0).without_contact();
    let values = [1.0, 50_000.5, 100_000.0];
    let mut solver = Solver::new(Resolution::Auto);
    let b = sweep(&mut solver, &base, SweepParam::G, &values, None);
    assert!(
        b.events.iter().all(|e| e.kind == EventKind::Resolution),
        "{:?}",
        b.events
    );
    for (p, &g) in b.points.iter().zip(&values) {
        assert!(p.converged && p.resolved && !p.jump, "G = {g}: {p:?}");
        let (reached, _) = Solver::new(Resolution::Auto)
            .reach(&Params { g, ..base })
            .unwrap();
        assert!(
            (p.kappa0 - reached.kappa0).abs() < 1e-8 * (1.0 + reached.kappa0.abs()),
            "G = {g}: κ0 {} against {}",
            p.kappa0,
            reached.kappa0
        );
    }
    let last = b.points.last().unwrap();
    assert!((last.kappa0 + (2.0f64 * 1e5).sqrt() - 0.415).abs() < 5e-3);
}

/// The relaxation of that sweep on its own: from the hanging rod at G = 1 (N = 24) under
/// G = 50000.5. At automatic N it moves up the ladder and settles on the hanging state
/// (κ0 = −√(2G) + 0.415); on the fixed grid N = 24 the shape outgrows the grid, which
/// ends it as diverged with the grid named, at the same time as the automatic run
/// leaves N = 24.
#[test]
fn a_relaxation_moves_up_the_ladder_at_automatic_n_and_names_the_grid_when_fixed() {
    let base = Params::kernel(1.0, 0.0, 0.0, 0.0).without_contact();
    let target = Params {
        g: 50_000.5,
        ..base
    };
    let start = Solver::new(Resolution::Fixed(24))
        .solve(&base, None)
        .unwrap();
    let opts = RelaxOptions::default();
    let mut auto = Solver::new(Resolution::Auto);
    match relax(&mut auto, &target, &start, None, None, &opts) {
        Relaxed::Settled { solution, time, .. } => {
            assert!(solution.n > 24 && solution.n <= 512, "N = {}", solution.n);
            let remainder = solution.kappa0 + (2.0 * target.g).sqrt();
            assert!((remainder - 0.415).abs() < 5e-3, "κ0 {}", solution.kappa0);
            assert!(time > 0.0, "settled at t = {time}");
        }
        other => panic!("automatic N: {}", other.describe()),
    }
    let mut fixed = Solver::new(Resolution::Fixed(24));
    match relax(&mut fixed, &target, &start, None, None, &opts) {
        Relaxed::Diverged { reason, time, .. } => {
            assert!(reason.contains("N = 24 resolves"), "{reason}");
            assert!(time > 0.0, "the outgrowing step is counted: t = {time}");
        }
        other => panic!("N = 24: {}", other.describe()),
    }
    // a step budget too small to settle ends it as stalled, not as anything else
    let short = RelaxOptions {
        max_steps: 3,
        ..opts
    };
    assert!(matches!(
        relax(&mut auto, &target, &start, None, None, &short),
        Relaxed::Stalled { .. }
    ));
}

/// An oscillatory instability is an event: along W_s from 0.5 to 0.02 at G = 20,
/// A = −1.5 (contact off) the sagging state loses stability between W_s = 0.10 and 0.08
/// through a complex pair (an outside solver: −2.06 ± 1.94i, then 5.55 ± 1.36i) with no
/// fold or branch point. The sweep records it there, with the counts; the full spectra
/// at both ends of that step (a direct decomposition, not the tracker) show the pair.
#[test]
fn a_complex_pair_crossing_the_axis_is_recorded_as_a_stability_change() {
    let base = Params::kernel(20.0, -1.5, 0.5, 0.0).without_contact();
    let mut solver = Solver::new(Resolution::Auto);
    let b = sweep(
        &mut solver,
        &base,
        SweepParam::Ws,
        &grid(0.5, 0.02, 25),
        None,
    );
    let change = b
        .events
        .iter()
        .find(|e| e.kind == EventKind::StabilityChange)
        .unwrap_or_else(|| panic!("{:?}", b.events));
    assert!((change.value - 0.09).abs() < 1e-12, "{change:?}");
    assert!(change.note.contains("0 → 2") && change.note.contains("complex pair"));
    // every change of the count between neighbours is an event (or a fold/branch point)
    let changes = b
        .points
        .windows(2)
        .filter(|w| w[0].stability.map(|s| s.unstable) != w[1].stability.map(|s| s.unstable))
        .count();
    let recorded = b
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::StabilityChange | EventKind::Branch))
        .count();
    assert_eq!(changes, recorded, "{:?}", b.events);
    let mut spectrum = |ws: f64| {
        let i = b
            .points
            .iter()
            .position(|p| (p.value - ws).abs() < 1e-12)
            .unwrap();
        let sol = b.solutions[i].clone().unwrap();
        let p = Params { ws, ..base };
        let op = solver.operator(sol.n, &p);
        let system = elastica::solver::System::new(&op, &p);
        elastica::solver::spectrum_of(&system.jacobian(&sol.theta)).unwrap()
    };
    let lead = |z: &[(f64, f64)]| *z.iter().max_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    let (before, after) = (lead(&spectrum(0.1)), lead(&spectrum(0.08)));
    assert!(
        before.0 < 0.0 && before.1.abs() > 0.1,
        "at 0.10: {before:?}"
    );
    assert!(after.0 > 0.0 && after.1.abs() > 0.1, "at 0.08: {after:?}");
    assert!((after.0 - 5.55).abs() < 0.01 && (after.1.abs() - 1.36).abs() < 0.01);
}

/// The same crossing found by pseudo-arclength, which steps where it likes: the event
/// lies between the two points the count changed across, inside the bracket the natural
/// sweep and an outside solver give (0.08–0.10), and every change of the count between
/// neighbours is an event, a fold or a branch point.
#[test]
fn an_arclength_sweep_records_the_complex_pair_crossing_too() {
    let base = Params::kernel(20.0, -1.5, 0.5, 0.0).without_contact();
    let mut solver = Solver::new(Resolution::Auto);
    let b = arc(&mut solver, &base, SweepParam::Ws, (0.5, 0.06), 40, 400);
    let change = b
        .events
        .iter()
        .find(|e| e.kind == EventKind::StabilityChange)
        .unwrap_or_else(|| panic!("{:?}", b.events));
    assert!(change.value > 0.08 && change.value < 0.10, "{change:?}");
    assert!(change.note.contains("0 → 2"), "{change:?}");
    let (before, after) = (&b.points[change.index - 1], &b.points[change.index]);
    assert!(before.value > change.value && after.value < change.value);
    // both on one grid here, so the bordered determinant's sign and t_λ's say that
    // det J kept its sign
    assert_eq!((before.n, after.n), (48, 48));
    assert!(change.note.contains("complex pair"), "{change:?}");
    let changes = b
        .points
        .windows(2)
        .filter(|w| w[0].stability.map(|s| s.unstable) != w[1].stability.map(|s| s.unstable))
        .count();
    let fold_points = b.points.iter().filter(|p| p.fold).count();
    let recorded = b
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::StabilityChange | EventKind::Branch))
        .count();
    // a located fold is a point of its own, with the count changing on one side of it
    assert!(
        changes >= recorded && changes <= recorded + 2 * fold_points,
        "{changes} changes, {recorded} recorded, {fold_points} folds: {:?}",
        b.events
    );
}

/// The last step, the landing on the window's edge, records a change in the count of
/// growing modes like any other step: with the edge at W_s = 0.0969, just past the
/// complex pair's crossing (W_s ≈ 0.09697), the count goes 0 → 2 on the landing step
/// (from W_s = 0.09703, both on N = 48). Before, that step recorded nothing.
#[test]
fn an_arclength_sweep_records_a_stability_change_on_its_landing_step() {
    let base = Params::kernel(20.0, -1.5, 0.5, 0.0).without_contact();
    let mut solver = Solver::new(Resolution::Auto);
    let b = arc(&mut solver, &base, SweepParam::Ws, (0.5, 0.0969), 40, 400);
    let last = b.points.last().unwrap();
    assert_eq!(last.value, 0.0969, "the sweep lands on its edge");
    let before = &b.points[b.points.len() - 2];
    assert_eq!(before.stability.map(|s| s.unstable), Some(0));
    assert_eq!(last.stability.map(|s| s.unstable), Some(2));
    assert!(
        before.value > 0.09697 && before.value < 0.0972,
        "{}",
        before.value
    );
    let change = b
        .events
        .iter()
        .rfind(|e| e.kind == EventKind::StabilityChange)
        .unwrap_or_else(|| panic!("no stability change recorded: {:?}", b.events));
    assert_eq!(change.index, b.points.len() - 1, "{change:?}");
    assert!(
        (change.value - 0.5 * (before.value + 0.0969)).abs() < 1e-15,
        "{change:?}"
    );
    assert_eq!((before.n, last.n), (48, 48));
    assert!(
        change.note.contains("0 → 2") && change.note.contains("complex pair"),
        "{change:?}"
    );
    let stability_events = b
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::StabilityChange | EventKind::Branch))
        .count();
    assert_eq!(stability_events, 1, "{:?}", b.events);
}

/// Under automatic resolution every root free of contact comes back resolved: at G = 20,
/// A = −3.2, W_s = 0.3 with contact off, the search grid (N = 32, the continuation's) holds
/// the curled state at κ0 = 2.52559357 with a coefficient tail of 2e-8, 1.8e-6 from the
/// continuum's value. Refined, it agrees with a solve on N = 128 to 1e-10; on a fixed
/// N = 32 it keeps the search grid's digits and says it is under-resolved.
#[test]
fn deflation_under_auto_resolution_refines_every_free_root() {
    let p = Params::kernel(20.0, -3.2, 0.3, 0.0).without_contact();
    let mut auto = Solver::new(Resolution::Auto);
    let found = equilibria(&mut auto, &p).unwrap();
    assert_eq!(
        found.len(),
        3,
        "{:?}",
        found.iter().map(|e| e.summary()).collect::<Vec<_>>()
    );
    let mut fine = Solver::new(Resolution::Fixed(128));
    for e in &found {
        let s = e.summary();
        assert!(s.resolved, "{s:?}");
        let check = fine.solve_on(128, &p, Some(&e.solution)).unwrap();
        assert!(
            (check.kappa0 - s.kappa0).abs() < 1e-10 && (check.tip_y - s.tip_y).abs() < 1e-10,
            "N = {}: κ0 {} against {} at N = 128",
            s.n,
            s.kappa0,
            check.kappa0
        );
    }
    let curled = found.iter().find(|e| e.solution.kappa0 > 2.0).unwrap();
    assert!(curled.solution.n > 32, "N = {}", curled.solution.n);
    assert!(curled.summary().self_intersecting);
    // the same search on the fixed search grid: the root is there, unrefined and labelled
    let mut fixed = Solver::new(Resolution::Fixed(32));
    let coarse = equilibria(&mut fixed, &p).unwrap();
    let c = coarse
        .iter()
        .find(|e| e.solution.kappa0 > 2.0)
        .unwrap()
        .summary();
    assert!(!c.resolved && c.tail > 1e-9, "{c:?}");
    assert!(
        (c.kappa0 - curled.solution.kappa0).abs() > 1e-6,
        "{} against {}",
        c.kappa0,
        curled.solution.kappa0
    );
}
