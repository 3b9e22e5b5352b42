//! Shape morphing: exact reproduction at W = 0, K = 1; the closed form at G = 0; an
//! independent shooting solution; convergence in N; the landscape and its fit; bad input.

mod common;

use common::morph_shooting::morph_reference;
use elastica::Resolution;
use elastica::morph::*;

fn kappa_default(s: f64) -> f64 {
    3.0 * (s + 1.0).powi(3) - (2.0 * s - 3.0).powi(2)
}

/// θ_t = ∫₀ˢ κ_t, in closed form.
fn theta_default(s: f64) -> f64 {
    0.75 * ((s + 1.0).powi(4) - 1.0) - ((2.0 * s - 3.0).powi(3) + 27.0) / 6.0
}

fn params(g: f64, k: f64, w: f64) -> MorphParams {
    MorphParams {
        g,
        k,
        w,
        wa: None,
        tip: MorphTip::Free,
    }
}

#[test]
fn local_unit_gain_reproduces_the_target() {
    for target in [
        Target::default(),
        Target::expression("2*sin(3*s) - 4*s*exp(-s)").unwrap(),
    ] {
        let morpher = Morpher::new(target.clone(), Resolution::Auto);
        for g in [0.5, 1.0, 5.0] {
            let sol = morpher.solve_converged(&params(g, 1.0, 0.0), None).unwrap();
            assert!(sol.resolved(), "{target}, G = {g}");
            assert!(sol.error < 1e-18, "{target}, G = {g}: E = {:e}", sol.error);
            let worst = sol
                .theta
                .iter()
                .zip(&sol.column.theta_t)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-10, "{target}, G = {g}: |θ − θ_t| = {worst:e}");
            // the grid's θ_t is the closed form for the default target
            if target == Target::default() {
                for (s, t) in sol.column.grid.nodes().iter().zip(&sol.column.theta_t) {
                    assert!((t - theta_default(*s)).abs() < 1e-12, "s = {s}");
                }
            }
            // the pinned tip holds θ(1) = θ̃(1) = θ_t(1): the same shape
            let mut pinned = params(g, 1.0, 0.0);
            pinned.tip = MorphTip::Pinned;
            assert!(morpher.solve_converged(&pinned, None).unwrap().error < 1e-18);
        }
    }
}

#[test]
fn weightless_local_rod_takes_k_times_the_target_curvature() {
    let morpher = Morpher::new(Target::default(), Resolution::Auto);
    for k in [0.7, 1.8, -0.4] {
        let sol = morpher.solve_converged(&params(0.0, k, 0.0), None).unwrap();
        for (s, t) in sol.column.grid.nodes().iter().zip(&sol.theta) {
            assert!(
                (t - k * theta_default(*s)).abs() < 1e-10,
                "K = {k}, s = {s}"
            );
        }
        let kappa0 = k * kappa_default(0.0);
        assert!(
            (sol.kappa0 - kappa0).abs() < 1e-9,
            "{} vs {kappa0}",
            sol.kappa0
        );
        // and the error grows with |K − 1| (E = 0 only at K = 1)
        assert!(sol.error > 1e-4, "K = {k}: E = {}", sol.error);
    }
}

#[test]
fn agrees_with_independent_shooting() {
    let morpher = Morpher::new(Target::default(), Resolution::Auto);
    // (G, K, W, W_a): one width, and sensing and actuation widths that differ both ways
    for (g, k, w, wa) in [
        (1.0, 1.5, 0.1, None),
        (1.0, 2.0, 0.05, None),
        (5.0, 1.2, 0.2, None),
        (1.0, 1.4, 0.05, Some(0.2)),
        (2.0, 0.9, 0.15, Some(0.08)),
    ] {
        let p = MorphParams {
            wa,
            ..params(g, k, w)
        };
        let sol = morpher.solve_converged(&p, None).unwrap();
        assert!(sol.resolved());
        let r = morph_reference(
            &kappa_default,
            &theta_default,
            g,
            k,
            w,
            wa.unwrap_or(w),
            false,
        );
        eprintln!(
            "G = {g}, K = {k}, W = {w}, Wa = {wa:?}: E = {:.12e} (shooting {:.12e}), N = {}",
            sol.error,
            r.error,
            sol.n()
        );
        assert!(
            (sol.error - r.error).abs() < 1e-11,
            "E {} vs {}",
            sol.error,
            r.error
        );
        assert!((sol.x1 - r.x1).abs() < 1e-10 && (sol.y1 - r.y1).abs() < 1e-10);
        // a real comparison: the point is far from the target
        assert!(sol.error > 1e-4);
    }
}

#[test]
fn pinned_tip_matches_its_closed_form_without_gravity() {
    // G = 0, W = 0, tip held at θ(1) = θ_t(1): θ'' = K κ_t' gives θ = K θ_t + (1 − K) θ_t(1) s
    let morpher = Morpher::new(Target::default(), Resolution::Auto);
    for k in [0.6, 1.7] {
        let p = MorphParams {
            tip: MorphTip::Pinned,
            ..params(0.0, k, 0.0)
        };
        let sol = morpher.solve_converged(&p, None).unwrap();
        for (s, t) in sol.column.grid.nodes().iter().zip(&sol.theta) {
            let exact = k * theta_default(*s) + (1.0 - k) * theta_default(1.0) * s;
            assert!(
                (t - exact).abs() < 1e-10,
                "K = {k}, s = {s}: {t} vs {exact}"
            );
        }
        // and it differs from the free tip, whose θ(1) is K θ_t(1)
        let free = morpher.solve_converged(&params(0.0, k, 0.0), None).unwrap();
        assert!((free.theta.last().unwrap() - sol.theta.last().unwrap()).abs() > 0.5);
    }
    // with gravity and a kernel, against shooting with θ(1) = θ̃(1)
    for (g, k, w) in [(1.0, 1.5, 0.1), (3.0, 0.8, 0.25)] {
        let p = MorphParams {
            tip: MorphTip::Pinned,
            ..params(g, k, w)
        };
        let sol = morpher.solve_converged(&p, None).unwrap();
        let r = morph_reference(&kappa_default, &theta_default, g, k, w, w, true);
        assert!(
            (sol.error - r.error).abs() < 1e-11,
            "E {} vs {}",
            sol.error,
            r.error
        );
        let free = morph_reference(&kappa_default, &theta_default, g, k, w, w, false);
        assert!(
            (free.error - r.error).abs() > 1e-4,
            "the tips must differ here"
        );
    }
}

#[test]
fn converges_in_n() {
    for (k, w) in [(1.5, 0.05), (2.2, 0.1), (0.8, 0.3), (1.3, 0.5)] {
        let e = |n: usize| {
            Morpher::new(Target::default(), Resolution::Fixed(n))
                .solve_converged(&params(1.0, k, w), None)
                .unwrap()
                .error
        };
        let (e1, e2) = (e(128), e(192));
        assert!(
            (e1 - e2).abs() < 1e-10,
            "K = {k}, W = {w}: {e1:e} vs {e2:e}"
        );
        // a grid far too coarse for W = 0.05 is caught by the resolution test
    }
    let coarse = Morpher::new(Target::default(), Resolution::Fixed(16))
        .solve(&params(1.0, 1.5, 0.05), None)
        .unwrap();
    assert!(!coarse.resolved(), "tail {:e}", coarse.tail);
}

#[test]
fn chord_reuse_gives_newtons_answers() {
    let morpher = Morpher::new(Target::default(), Resolution::Fixed(96));
    let column = morpher.column(96, &params(1.0, 1.0, 0.08)).unwrap();
    let mut ws = Workspace::default();
    let mut warm: Option<Vec<f64>> = None;
    for i in 0..30 {
        let k = 0.5 + 0.07 * i as f64;
        let chord = column.solve_in(k, warm.as_deref(), &mut ws);
        let newton = column.solve(k, None);
        assert!(chord.converged && newton.converged);
        let worst = chord
            .theta
            .iter()
            .zip(&newton.theta)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-10, "K = {k}: {worst:e}");
        warm = Some(chord.theta);
    }
    assert!(
        ws.factorisations < 30,
        "{} factorisations",
        ws.factorisations
    );
}

#[test]
fn landscape_is_nonnegative_continuous_and_deterministic() {
    let morpher = Morpher::new(Target::default(), Resolution::Auto);
    let spec = LandscapeSpec {
        g: 1.0,
        k: Axis::new(0.6, 2.4, 10),
        w: Axis::new(0.0, 0.3, 12),
        wa: None,
        tip: MorphTip::Free,
    };
    let a = landscape(&morpher, &spec, &|_, _| {}, None).unwrap();
    assert!(
        a.points
            .iter()
            .all(|p| p.converged && p.resolved && p.error >= 0.0)
    );
    // neighbours differ by a bounded amount (no jumps): |ΔE| ≤ 0.05 per step here
    let (nk, nw) = (spec.k.count, spec.w.count);
    for iw in 0..nw {
        for ik in 0..nk {
            let e = a.points[iw * nk + ik].error;
            if ik + 1 < nk {
                assert!((a.points[iw * nk + ik + 1].error - e).abs() < 0.05);
            }
            if iw + 1 < nw {
                assert!((a.points[(iw + 1) * nk + ik].error - e).abs() < 0.05);
            }
        }
    }
    // W* is a true minimum of its row: no grid value below it
    for w in &a.wstar {
        let ik = (0..nk).find(|&i| a.points[i].k == w.k).unwrap();
        let row_min = (0..nw)
            .map(|iw| a.points[iw * nk + ik].error)
            .fold(f64::INFINITY, f64::min);
        assert!(
            w.e_min <= row_min + 1e-15,
            "K = {}: {} > {row_min}",
            w.k,
            w.e_min
        );
        let direct = morpher
            .solve(&params(1.0, w.k, w.w_star), None)
            .unwrap()
            .error;
        assert!((direct - w.e_min).abs() < 1e-12);
    }
    // K ≤ 1: the best width is W = 0; K > 1: an interior optimum
    assert!(
        a.wstar
            .iter()
            .filter(|w| w.k <= 1.0)
            .all(|w| w.w_star == 0.0)
    );
    assert!(
        a.wstar
            .iter()
            .filter(|w| w.k > 1.3)
            .all(|w| !w.at_edge && w.w_star > 0.0)
    );
    // the same numbers on one thread
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let fresh = Morpher::new(Target::default(), Resolution::Auto);
    let b = one.install(|| landscape(&fresh, &spec, &|_, _| {}, None).unwrap());
    assert_eq!(a.points, b.points);
    assert_eq!(a.wstar, b.wstar);
}

#[test]
fn bad_input_is_named() {
    let msg = |e: MorphError| e.to_string();
    let e = msg(Target::expression("3*(s+1").unwrap_err());
    assert!(e.contains("position 2"), "{e}");
    let e = msg(Target::expression("3*t").unwrap_err());
    assert!(e.contains("\"t\"") && e.contains("position 2"), "{e}");
    let morpher = Morpher::new(Target::expression("1/s").unwrap(), Resolution::Auto);
    let e = msg(morpher.solve(&params(1.0, 1.0, 0.1), None).unwrap_err());
    assert!(e.contains("not finite at s = 0"), "{e}");
    let e = msg(Target::parse_csv("0,1\n0.5,2\n1,3\n").unwrap_err());
    assert!(e.contains("at least 4"), "{e}");
    let e = msg(Target::parse_csv("0,1\n0.5,2\n0.4,2\n1,3\n").unwrap_err());
    assert!(e.contains("increase"), "{e}");
    let m = Morpher::new(Target::default(), Resolution::Auto);
    for (p, field) in [
        (params(1.0, f64::NAN, 0.1), "K"),
        (params(f64::INFINITY, 1.0, 0.1), "G"),
        (params(1.0, 1.0, 1.5), "W"),
        (params(1.0, 1.0, -0.1), "W"),
        (
            MorphParams {
                wa: Some(2.0),
                ..params(1.0, 1.0, 0.1)
            },
            "Wa",
        ),
    ] {
        let e = msg(m.solve(&p, None).unwrap_err());
        assert!(e.contains(&format!(" {field} ")), "{field}: {e}");
    }
    let e = msg(Axis::parse("K", "2:1:10").unwrap_err());
    assert!(e.contains("axis K"), "{e}");
}

#[test]
fn samples_target_matches_the_expression() {
    // 40 samples of the default target: Floater–Hormann is exact for this cubic
    let s: Vec<f64> = (0..40).map(|i| i as f64 / 39.0).collect();
    let csv: String = s
        .iter()
        .map(|x| format!("{x},{}\n", kappa_default(*x)))
        .collect();
    let sampled = Target::parse_csv(&format!("s,kappa\n{csv}")).unwrap();
    let p = params(2.0, 1.4, 0.15);
    let a = Morpher::new(sampled, Resolution::Auto)
        .solve_converged(&p, None)
        .unwrap();
    let b = Morpher::new(Target::default(), Resolution::Auto)
        .solve_converged(&p, None)
        .unwrap();
    assert!(
        (a.error - b.error).abs() < 1e-11,
        "{} vs {}",
        a.error,
        b.error
    );
}
