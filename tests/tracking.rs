//! Stability followed along a branch (solver::StabilityTracker) against what it replaces
//! and against spectra known by construction: the count must be exact at every point and
//! the leading real part equal to a full decomposition's, while most points skip the
//! decomposition.

use elastica::continuation::{
    ArclengthBounds, Branch, SweepOptions, SweepParam, arclength, natural,
};
use elastica::model::TipBc;
use elastica::solver::{StabilityTracker, TrackingCounts};
use elastica::{Params, Resolution, Solver};
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;

fn opts() -> SweepOptions {
    SweepOptions {
        keep_solutions: true,
        ..SweepOptions::default()
    }
}

/// Every point's (tracked) stability against a full decomposition of its Jacobian
/// (every point must have its solution kept); returns how many points were unstable.
fn agrees_with_full(solver: &mut Solver, branch: &Branch, what: &str) -> usize {
    let mut unstable = 0;
    for (pt, sol) in branch.points.iter().zip(&branch.solutions) {
        let sol = sol
            .as_ref()
            .unwrap_or_else(|| panic!("{what}: no solution at {}", pt.value));
        let full = solver.stability_alone(sol).unwrap();
        let got = pt.stability.expect("classified");
        assert_eq!(got.unstable, full.unstable, "{what}: count at {}", pt.value);
        let scale = full.leading.abs().max(1.0);
        assert!(
            (got.leading - full.leading).abs() <= 1e-8 * scale,
            "{what}: leading {} vs {} at {}",
            got.leading,
            full.leading,
            pt.value
        );
        unstable += usize::from(full.unstable > 0);
    }
    unstable
}

/// The bench path (G = 8, W_s = 0.22, A from 0 to `to` in `steps` natural steps) at
/// N = `n`, solutions kept: the solver, the branch and the tracker's counts on it alone.
fn mixed_a_sweep(n: usize, to: f64, steps: usize) -> (Solver, Branch, TrackingCounts) {
    let mut solver = Solver::new(Resolution::Fixed(n));
    let base = Params::kernel(8.0, 0.0, 0.22, 0.0);
    let start = solver.reach(&base).unwrap().0;
    let values: Vec<f64> = (0..=steps).map(|i| to * i as f64 / steps as f64).collect();
    let before = solver.tracker.counts;
    let b = natural(
        &mut solver,
        &base,
        SweepParam::A,
        &values,
        Some(start),
        &opts(),
        &mut |_, _| {},
    )
    .unwrap();
    let c = solver.tracker.counts;
    let counts = TrackingCounts {
        full: c.full - before.full,
        followed: c.followed - before.followed,
        by_subspace_iteration: c.by_subspace_iteration - before.by_subspace_iteration,
        by_history: c.by_history - before.by_history,
        anchors: c.anchors - before.anchors,
        by_correction: c.by_correction - before.by_correction,
        written: c.written - before.written,
    };
    (solver, b, counts)
}

#[test]
fn a_smooth_sweep_is_followed_and_agrees_at_every_point() {
    for n in [64, 128] {
        let (mut solver, b, counts) = mixed_a_sweep(n, 1.6, 400);
        let (full, followed, anchors) = (counts.full, counts.followed, counts.anchors);
        assert_eq!(full + followed, b.points.len());
        // the bound renewed in the reference's eigenbasis (anchors) halves the full
        // decompositions: 5 and 7 with them, 10 and 16 without (seen)
        let most_full = if n == 64 { 7 } else { 10 };
        assert!(
            anchors > 0 && full <= most_full,
            "N = {n}: {full} full with {anchors} anchors"
        );
        // the point of the tracker: most points skip the decomposition
        assert!(
            followed * 10 >= 8 * b.points.len(),
            "N = {n}: {full} full, {followed} followed"
        );
        // and most followed points need no Krylov space: Rayleigh–Ritz on the last
        // points' subspaces without a factorisation, or plain subspace iteration (each
        // seen failing with its path switched off); every one of them is checked below
        let (plain, history) = (counts.by_subspace_iteration, counts.by_history);
        // nearly all from the last points' subspaces, about a third of them after one
        // Davidson step with the last factorisation kept (392 and 386 of 398 and 397
        // seen, 135 and 153 of them corrected; without the step 249 of 398 at N = 64)
        assert!(
            history * 100 >= 95 * followed,
            "N = {n}: {history} of {followed} from the last points' subspaces"
        );
        assert!(
            counts.by_correction > 0 && counts.by_correction < history,
            "N = {n}: {} corrected of {history}",
            counts.by_correction
        );
        assert!(
            (plain + history) * 10 >= 8 * followed,
            "N = {n}: {plain} by subspace iteration, {history} by history, of {followed}"
        );
        assert_eq!(agrees_with_full(&mut solver, &b, "mixed A"), 0);
    }
}

#[test]
fn references_that_last_hundreds_of_points_still_agree_at_every_point() {
    // the bench path at fine steps: a reference now lasts past 200 points (the old
    // periodic refresh), through several anchors; every point against a full decomposition
    let (mut solver, b, counts) = mixed_a_sweep(64, 1.2, 1000);
    let (full, anchors) = (counts.full, counts.anchors);
    // 2 full decompositions in 1001 points, the fewest the periodic check allows (seen,
    // with 29 anchors; one disc for all made 4 with 13 anchors, a refresh every 200
    // points alone at least 6)
    assert!(anchors > 0 && full <= 2, "{full} full, {anchors} anchors");
    assert_eq!(agrees_with_full(&mut solver, &b, "fine mixed A"), 0);
}

#[test]
fn a_nonlocal_g_sweep_in_both_directions_agrees() {
    let mut solver = Solver::new(Resolution::Fixed(64));
    let base = Params::kernel(0.1, 2.0, 0.1, 0.3);
    let up: Vec<f64> = (0..=300).map(|i| 0.1 + 7.9 * i as f64 / 300.0).collect();
    let start = solver.reach(&base).unwrap().0;
    let before = solver.tracker.counts;
    let b = natural(
        &mut solver,
        &base,
        SweepParam::G,
        &up,
        Some(start),
        &opts(),
        &mut |_, _| {},
    )
    .unwrap();
    let followed = solver.tracker.counts.followed - before.followed;
    assert!(
        followed * 10 >= 8 * b.points.len(),
        "G up: {followed} followed"
    );
    assert_eq!(agrees_with_full(&mut solver, &b, "G up"), 0);
    let down: Vec<f64> = up.iter().rev().copied().collect();
    let top = b.solutions.last().unwrap().clone();
    assert!(top.is_some());
    let before = solver.tracker.counts;
    let b = natural(
        &mut solver,
        &Params { g: 8.0, ..base },
        SweepParam::G,
        &down,
        top,
        &opts(),
        &mut |_, _| {},
    )
    .unwrap();
    let followed = solver.tracker.counts.followed - before.followed;
    assert!(
        followed * 10 >= 8 * b.points.len(),
        "G down: {followed} followed"
    );
    assert_eq!(agrees_with_full(&mut solver, &b, "G down"), 0);
}

#[test]
fn across_folds_and_unstable_foci_the_count_is_exact() {
    // the stated model's hysteresis loop (paper tip, W_s = 0.3, G = 30): both folds,
    // an unstable middle branch; and W_s = 0.2, G = 25, where the only equilibrium
    // becomes an unstable focus (a complex pair crossing the axis)
    let cases = [(30.0, 0.3, -4.5, 400), (25.0, 0.2, -3.0, 300)];
    for (g, ws, to, steps) in cases {
        let mut solver = Solver::new(Resolution::Fixed(64));
        let mut base = Params::kernel(g, 0.0, ws, 0.0).without_contact();
        base.bc = TipBc::Paper;
        let start = solver.reach(&base).unwrap().0;
        let bounds = ArclengthBounds {
            from: 0.0,
            to,
            steps,
            max_points: 20_000,
        };
        let before = solver.tracker.counts;
        let b = arclength(
            &mut solver,
            &base,
            SweepParam::A,
            bounds,
            Some(start),
            &opts(),
            &mut |_, _| {},
        )
        .unwrap();
        let followed = solver.tracker.counts.followed - before.followed;
        // large steps run the plain bound out within a few points; anchors keep the
        // reference (full decompositions 36 of 324 and 35 of 396 points with them, 93
        // and 98 without, seen)
        let full = solver.tracker.counts.full - before.full;
        assert!(
            full * 5 <= b.points.len(),
            "G = {g}: {full} full of {}",
            b.points.len()
        );
        let unstable = agrees_with_full(&mut solver, &b, "arclength");
        assert!(unstable >= 50, "G = {g}: only {unstable} unstable points");
        assert!(
            followed * 4 >= b.points.len(),
            "G = {g}: {followed} of {} followed",
            b.points.len()
        );
    }
}

/// A Jacobian whose constrained operator is exactly `s` (boundary rows pick θ₀, θ_N).
fn jacobian_with(s: &Mat<f64>) -> Mat<f64> {
    let m = s.nrows();
    Mat::from_fn(m + 2, m + 2, |r, c| match (r, c) {
        (0, 0) => 1.0,
        (r, c) if r == m + 1 && c == m + 1 => 1.0,
        (0, _) | (_, 0) => 0.0,
        (r, c) if r == m + 1 || c == m + 1 => 0.0,
        (r, c) => s[(r - 1, c - 1)],
    })
}

/// S(t) = Q B(t) Q⁻¹ on t ∈ [0, 1]: a complex pair a(t) ± 2i crossing at t = 0.5, a
/// real eigenvalue b(t) crossing at t = 0.7, one c(t) that rests far left among the
/// unwatched until t = 0.8, then rushes across the axis (at t = 0.93) between two
/// periodic checks, the `fixed` eigenvalues, and stiff ones; Q a fixed non-orthogonal
/// matrix. Every count and leading value is checked against the construction.
fn known_spectra(fixed: &[f64]) {
    let m = 20;
    let q = Mat::from_fn(m, m, |r, c| {
        let x = ((r * 31 + c * 17) % 23) as f64 / 23.0 - 0.5;
        if r == c { 1.0 + x } else { 0.3 * x }
    });
    let qinv = q.partial_piv_lu().inverse();
    let mut tracker = StabilityTracker::default();
    let steps = 400;
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        let (a, b) = (-1.0 + 2.0 * t, -3.5 + 5.0 * t);
        let c = -52.0 + 400.0 * (t - 0.8).max(0.0);
        let mut bm = Mat::<f64>::zeros(m, m);
        bm[(0, 0)] = a;
        bm[(0, 1)] = 2.0;
        bm[(1, 0)] = -2.0;
        bm[(1, 1)] = a;
        bm[(2, 2)] = b;
        bm[(3, 3)] = c;
        for k in 4..m {
            bm[(k, k)] = match fixed.get(k - 4) {
                Some(&f) => f,
                None => -10.0 * (k as f64 - 1.0) * (1.0 + t * 0.1),
            };
        }
        let s = &q * &bm * &qinv;
        let st = tracker.classify(&jacobian_with(&s)).unwrap();
        let moving = 2 * usize::from(a > 0.0) + usize::from(b > 0.0) + usize::from(c > 0.0);
        let expected = moving + fixed.iter().filter(|&&f| f > 0.0).count();
        if [a, b, c].iter().all(|x| x.abs() > 1e-9) {
            assert_eq!(st.unstable, expected, "{fixed:?}, t = {t}");
        }
        let leading = fixed.iter().fold(a.max(b).max(c), |x, &f| x.max(f));
        assert!(
            (st.leading - leading).abs() < 1e-10 * leading.abs().max(1.0),
            "{fixed:?}, t = {t}: {} vs {leading}",
            st.leading
        );
    }
    let c = tracker.counts;
    // 7 and 16 full decompositions with anchors and their blocks' bounds, 9 and 26 with
    // one disc for all, 37 and 74 without anchors (seen)
    let most_full = if fixed.is_empty() { 8 } else { 18 };
    assert!(c.anchors > 0 && c.full <= most_full, "{fixed:?}: {c:?}");
    assert_eq!(c.full + c.followed, steps + 1);
    assert!(c.followed >= steps / 2, "{fixed:?}: {c:?}");
}

#[test]
fn spectra_known_by_construction_cross_the_axis_and_are_counted() {
    known_spectra(&[]);
    // unstable eigenvalues that are not followed (the rightmost one is, +15 is not)
    known_spectra(&[30.0, 15.0]);
}

/// S = Q diag(values) Q⁻¹ with `pair` = (re, im) as a 2 × 2 block in front.
fn built(values: &[f64], pair: (f64, f64)) -> Mat<f64> {
    let m = values.len() + 2;
    let q = Mat::from_fn(m, m, |r, c| {
        let x = ((r * 13 + c * 29) % 19) as f64 / 19.0 - 0.5;
        if r == c { 1.0 + x } else { 0.25 * x }
    });
    let qinv = q.partial_piv_lu().inverse();
    let mut b = Mat::<f64>::zeros(m, m);
    b[(0, 0)] = pair.0;
    b[(0, 1)] = pair.1;
    b[(1, 0)] = -pair.1;
    b[(1, 1)] = pair.0;
    for (k, &v) in values.iter().enumerate() {
        b[(k + 2, k + 2)] = v;
    }
    &q * &b * &qinv
}

#[test]
fn the_reference_is_refreshed_every_thousand_points() {
    let s = built(&[-1.0, -5.0, -30.0, -60.0, -90.0, -120.0], (-2.0, 1.0));
    let j = jacobian_with(&s);
    let mut tracker = StabilityTracker::default();
    for _ in 0..2100 {
        let st = tracker.classify(&j).unwrap();
        assert_eq!(st.unstable, 0);
        assert!((st.leading + 1.0).abs() < 1e-10, "{}", st.leading);
    }
    assert_eq!(elastica::solver::FULL_EVERY, 1000);
    assert_eq!((tracker.counts.full, tracker.counts.followed), (3, 2097));
    // a constant S never runs the bounds out
    assert_eq!(tracker.counts.anchors, 0);
}

#[test]
fn the_leading_value_passes_to_an_unfollowed_pair() {
    // the followed rightmost eigenvalue moves from 1.0 to 0.9 while a pair at
    // 0.95 ± 20i, farther from the axis than the other followed ones (−0.1, 0.2), is not
    // followed: past t = 0.5 the pair leads
    let mut tracker = StabilityTracker::default();
    for i in 0..=100 {
        let lead = 1.0 - 0.1 * i as f64 / 100.0;
        let s = built(&[lead, -0.1, 0.2, -40.0, -80.0, -120.0], (0.95, 20.0));
        let st = tracker.classify(&jacobian_with(&s)).unwrap();
        assert_eq!(st.unstable, 4, "lead {lead}");
        let expected = lead.max(0.95);
        assert!(
            (st.leading - expected).abs() < 1e-9,
            "lead {lead}: {} vs {expected}",
            st.leading
        );
    }
    assert!(tracker.counts.followed > 0, "{:?}", tracker.counts);
}

/// The tracker fed S with its affine form (‖S − S_a‖₂ in O(N)) and without it (the two
/// matrices compared) along the bench path: the same counts, leading values and routes
/// at every point, since the two bounds agree to rounding; storing the wrong point at
/// an anchor or the reference moves the anchors and the routes (seen failing, on a
/// leading value, with the reference's point kept at every anchor).
#[test]
fn the_affine_bound_classifies_as_the_matrices_do() {
    use elastica::solver::{Operator, System};
    use elastica::spectral::Grid;
    let (_, b, _) = mixed_a_sweep(64, 1.2, 1000);
    let op = Operator::new(std::sync::Arc::new(Grid::new(64)), 0.22, 0.0);
    let (mut with, mut without) = (StabilityTracker::default(), StabilityTracker::default());
    for sol in b.solutions.iter().map(|s| s.as_ref().unwrap()) {
        let system = System::new(&op, &sol.params);
        let a = with
            .classify_with(63, |s| system.interior_operator_and_point(&sol.theta, s))
            .unwrap();
        let c = without
            .classify_with(63, |s| (system.interior_operator_into(&sol.theta, s), None))
            .unwrap();
        assert_eq!(a.unstable, c.unstable);
        assert!((a.leading - c.leading).abs() <= 1e-12 * c.leading.abs());
    }
    assert_eq!(with.counts, without.counts);
    assert!(with.counts.anchors > 10, "{:?}", with.counts);
}

/// The tracker fed S in factored form (`classify_factored`: products from L, the tip row
/// and the load, the matrix written only where it is needed) and written out at every
/// point, along the bench path: the same counts of unstable eigenvalues at every point
/// and leading values within 1e-9 relative (the products' rounding differs, so the
/// routes may differ at a few points), with the matrix written at under 5 % of the
/// points (35 of 1001 seen: the full decompositions, anchors and factorisations; 2.4e-10
/// apart at worst). Seen failing with the load's diagonal left out of the general
/// product from the factors: the last points' subspaces then fail their tests, and the
/// matrix is written at 923 points for subspace iteration.
#[test]
fn the_factored_form_classifies_as_the_written_matrices_do() {
    use elastica::solver::{Operator, System};
    use elastica::spectral::Grid;
    let (_, b, _) = mixed_a_sweep(64, 1.2, 1000);
    let op = Operator::new(std::sync::Arc::new(Grid::new(64)), 0.22, 0.0);
    let (mut lazy, mut eager) = (StabilityTracker::default(), StabilityTracker::default());
    let mut worst = 0.0f64;
    for sol in b.solutions.iter().map(|s| s.as_ref().unwrap()) {
        let system = System::new(&op, &sol.params);
        let (form, point) = system.interior_factored(&sol.theta).unwrap();
        let a = lazy.classify_factored(form, point).unwrap();
        let c = eager
            .classify_with(63, |s| system.interior_operator_and_point(&sol.theta, s))
            .unwrap();
        assert_eq!(a.unstable, c.unstable, "A = {}", sol.params.a);
        worst = worst.max((a.leading - c.leading).abs() / c.leading.abs());
    }
    let (l, e) = (lazy.counts, eager.counts);
    assert!(worst <= 1e-9, "leading values {worst:e} apart");
    assert!(
        l.written * 20 <= b.points.len(),
        "{l:?} of {} points (written out: {e:?})",
        b.points.len()
    );
}
