//! The spectral solver against closed forms, an independent shooting method, symmetry
//! identities, the sine series, and itself at other resolutions.

mod common;

use common::{rel, shoot};
use elastica::model::linear::{SineSeries, local_kappa0, local_tip_y};
use elastica::{Params, Regime, Resolution, SolveError, Solver, TipBc};

fn solve(p: Params, n: Resolution) -> elastica::Solution {
    Solver::new(n)
        .reach(&p)
        .unwrap_or_else(|e| panic!("{p:?}: {e}"))
        .0
}

#[test]
fn linear_limit_matches_closed_form() {
    let g = 1e-5;
    for a in [0.0, 0.7] {
        let sol = solve(Params::kernel(g, a, 0.0, 0.0), Resolution::Fixed(32));
        assert!(
            rel(sol.kappa0, local_kappa0(g, a)) < 1e-10,
            "{}",
            sol.kappa0
        );
        assert!(rel(sol.tip_y, local_tip_y(g, a)) < 1e-10, "{}", sol.tip_y);
    }
}

#[test]
fn local_regime_collapses_onto_g_eff() {
    let a = solve(Params::kernel(8.0, 1.0, 0.0, 0.0), Resolution::Fixed(64));
    let b = solve(Params::kernel(4.0, 0.0, 0.0, 0.0), Resolution::Fixed(64));
    assert!((a.kappa0 - b.kappa0).abs() < 1e-12);
    assert!((a.tip_y - b.tip_y).abs() < 1e-12);
    assert!((a.tip_x - b.tip_x).abs() < 1e-12);
    // the actuation moment of local feedback is A κ
    for (m, k) in a.moment.iter().zip(&a.kappa) {
        assert!((m - k).abs() < 1e-12);
    }
}

#[test]
fn agrees_with_shooting_in_local_and_global_regimes() {
    for g in [0.5, 5.0, 20.0, 50.0] {
        // local regime with gain A = 0.5 is the passive rod at G_eff = G / 1.5
        let local = solve(Params::kernel(g, 0.5, 0.0, 0.0), Resolution::Auto);
        let (k0, y1) = shoot(g / 1.5, 0.0);
        assert!(
            (local.kappa0 - k0).abs() < 1e-8 * k0.abs().max(1.0),
            "local G={g}: {} vs {k0}",
            local.kappa0
        );
        assert!(
            (local.tip_y - y1).abs() < 1e-8,
            "local G={g}: {} vs {y1}",
            local.tip_y
        );
        assert!(local.kappa0 < 0.0 && local.tip_y < 0.0, "sagging branch");
        // global regime with a prescribed tip curvature
        let alpha = 1.5;
        let global = solve(Params::global(g, alpha), Resolution::Auto);
        let (k0, y1) = shoot(g, alpha);
        assert!(
            (global.kappa0 - k0).abs() < 1e-8 * k0.abs().max(1.0),
            "global G={g}: {} vs {k0}",
            global.kappa0
        );
        assert!(
            (global.tip_y - y1).abs() < 1e-8,
            "global G={g}: {} vs {y1}",
            global.tip_y
        );
        let n = global.n;
        assert!((global.kappa[n] - alpha).abs() < 1e-10);
    }
}

#[test]
fn sensing_and_actuation_kernels_are_interchangeable() {
    let n = Resolution::Fixed(64);
    let s = solve(Params::kernel(8.0, 1.5, 0.22, 0.0), n);
    let a = solve(Params::kernel(8.0, 1.5, 0.0, 0.22), n);
    assert_eq!(s.params.regime(), Regime::Mixed);
    assert!((s.kappa0 - a.kappa0).abs() < 1e-12);
    assert!((s.tip_y - a.tip_y).abs() < 1e-12);
    for (x, y) in s.moment.iter().zip(&a.moment) {
        assert!((x - y).abs() < 1e-12);
    }
    // …but what is sensed differs: K θ' with nonlocal sensing, θ' itself with local sensing.
    let gap = s
        .sensing
        .iter()
        .zip(&a.sensing)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(gap > 1e-2, "{gap}");
}

#[test]
fn truncated_convolutions_do_not_commute() {
    let n = Resolution::Fixed(64);
    let ab = solve(Params::kernel(8.0, 2.0, 0.1, 0.3), n);
    let ba = solve(Params::kernel(8.0, 2.0, 0.3, 0.1), n);
    assert_eq!(ab.params.regime(), Regime::Nonlocal);
    assert!(
        (ab.kappa0 - ba.kappa0).abs() > 1e-3,
        "{} {}",
        ab.kappa0,
        ba.kappa0
    );
    assert!(
        (ab.tip_y - ba.tip_y).abs() > 1e-4,
        "{} {}",
        ab.tip_y,
        ba.tip_y
    );
}

#[test]
fn spectral_convergence_in_n() {
    for p in [
        Params::kernel(8.0, 1.5, 0.22, 0.0),
        Params::kernel(8.0, 2.0, 0.1, 0.3),
        Params::kernel(5.0, 1.0, 0.5, 1.0),
    ] {
        let base = solve(p, Resolution::Fixed(96));
        for n in [48, 64] {
            let s = solve(p, Resolution::Fixed(n));
            assert!(
                (s.kappa0 - base.kappa0).abs() < 1e-10,
                "N={n} {p:?}: {} vs {}",
                s.kappa0,
                base.kappa0
            );
            assert!((s.tip_y - base.tip_y).abs() < 1e-10, "N={n} {p:?}");
        }
    }
}

#[test]
fn automatic_resolution_for_a_narrow_kernel() {
    let p = Params::kernel(8.0, 1.0, 0.01, 0.0);
    let auto = solve(p, Resolution::Auto);
    let fixed = solve(p, Resolution::Fixed(256));
    assert!(
        (auto.kappa0 - fixed.kappa0).abs() < 1e-8,
        "{} vs {}",
        auto.kappa0,
        fixed.kappa0
    );
    assert!((auto.tip_y - fixed.tip_y).abs() < 1e-8);
    assert!(auto.n >= 192 && auto.n <= 400, "auto chose N = {}", auto.n);
    assert!(auto.tail <= elastica::solver::AUTO_TAIL_TOL);
    // an under-resolved grid is visibly wrong, so the test above has teeth
    let coarse = solve(p, Resolution::Fixed(64));
    assert!((coarse.kappa0 - fixed.kappa0).abs() > 1e-4);
    assert!(coarse.tail > 1e-8);
}

#[test]
fn narrowest_kernel_is_resolved_automatically() {
    let p = Params::kernel(4.0, 0.5, 0.005, 0.0);
    let auto = solve(p, Resolution::Auto);
    let finer = solve(p, Resolution::Fixed(768));
    assert!(auto.n >= 384 && auto.n <= 768, "N = {}", auto.n);
    assert!(
        (auto.kappa0 - finer.kappa0).abs() < 1e-8,
        "{} vs {}",
        auto.kappa0,
        finer.kappa0
    );
}

#[test]
fn sine_series_matches_the_weakly_nonlinear_solution() {
    let (g, a, w) = (0.01, 0.01, 0.2);
    let sol = solve(Params::kernel(g, a, w, 0.0), Resolution::Fixed(64));
    let series = SineSeries::solve(g, a, w, 64);
    assert!(
        rel(series.tip_y(), sol.tip_y) < 1e-4,
        "{} vs {}",
        series.tip_y(),
        sol.tip_y
    );
    // κ0 = Σ a_n k_n converges slowly (a_n ~ n⁻³): the error falls steadily with the terms.
    let errors: Vec<f64> = [8, 16, 32, 64]
        .iter()
        .map(|&m| (SineSeries::solve(g, a, w, m).kappa0() - sol.kappa0).abs())
        .collect();
    assert!(errors.windows(2).all(|e| e[1] < 0.6 * e[0]), "{errors:?}");
    assert!(
        rel(SineSeries::solve(g, a, w, 64).kappa0(), sol.kappa0) < 1e-2,
        "{errors:?}"
    );
    // the feedback matters here: the series without it is farther away
    let passive = SineSeries::solve(g, 0.0, w, 64);
    assert!(rel(passive.tip_y(), sol.tip_y) > 1e-3);
}

#[test]
fn global_with_zero_alpha_is_the_passive_rod() {
    for g in [2.0, 15.0] {
        let glob = solve(Params::global(g, 0.0), Resolution::Fixed(64));
        let passive = solve(Params::kernel(g, 0.0, 0.0, 0.0), Resolution::Fixed(64));
        assert!((glob.kappa0 - passive.kappa0).abs() < 1e-12);
        assert!((glob.tip_y - passive.tip_y).abs() < 1e-12);
    }
}

#[test]
fn tip_conditions_coincide_locally_and_differ_nonlocally() {
    let n = Resolution::Fixed(64);
    let local = Params::kernel(8.0, 1.5, 0.0, 0.0);
    let a = solve(local, n);
    let b = solve(local.with_bc(TipBc::Moment), n);
    assert!((a.kappa0 - b.kappa0).abs() < 1e-12 && (a.tip_y - b.tip_y).abs() < 1e-12);
    let mixed = Params::kernel(8.0, 1.5, 0.22, 0.0);
    let c = solve(mixed, n);
    let d = solve(mixed.with_bc(TipBc::Moment), n);
    assert!(
        (c.kappa0 - d.kappa0).abs() > 1e-3,
        "{} {}",
        c.kappa0,
        d.kappa0
    );
    // each satisfies its own tip condition
    let tip = d.n;
    assert!((d.kappa[tip] + d.moment[tip]).abs() < 1e-10);
    assert!(c.kappa[tip].abs() < 1e-10);
}

#[test]
fn newton_converges_quadratically_from_a_warm_start() {
    let mut solver = Solver::new(Resolution::Fixed(64));
    let start = solver
        .reach(&Params::kernel(8.0, 1.5, 0.22, 0.0))
        .unwrap()
        .0;
    let sol = solver
        .solve(&Params::kernel(9.0, 1.5, 0.22, 0.0), Some(&start))
        .unwrap();
    let h = &sol.residual_history;
    // keep the part above the rounding floor
    let above: Vec<f64> = h.iter().copied().take_while(|&r| r > 1e-8).collect();
    assert!(above.len() >= 3, "{h:?}");
    for w in above.windows(3) {
        // quadratic: log r_{k+1} / log r_k ratio of decrements grows (r_{k+1} ≈ C r_k²)
        let c1 = w[1] / (w[0] * w[0]);
        let c2 = w[2] / (w[1] * w[1]);
        assert!(c2 < 10.0 * c1.max(1.0), "{h:?}");
        assert!(w[2] / w[1] < 0.1 * (w[1] / w[0]), "{h:?}");
    }
    assert!(*h.last().unwrap() < 1e-8, "{h:?}");
}

#[test]
fn shape_is_arclength_parametrised_and_interpolates() {
    let sol = solve(Params::kernel(8.0, 1.5, 0.22, 0.0), Resolution::Fixed(64));
    let pts = sol.sample(2001);
    let length: f64 = pts
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum();
    assert!((length - 1.0).abs() < 1e-6, "{length}");
    for (i, &s) in sol.s.iter().enumerate() {
        let p = sol.eval(s);
        assert!((p.y - sol.y[i]).abs() < 1e-14 && (p.theta - sol.theta[i]).abs() < 1e-14);
    }
    assert_eq!(sol.y[0], 0.0);
    assert!(sol.theta[0].abs() < 1e-20, "{}", sol.theta[0]);
    // ỹ(1) is ∫ sin θ: compare with Simpson on the interpolant
    let m = 2000;
    let simpson: f64 = (0..=m)
        .map(|i| {
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * sol.eval(i as f64 / m as f64).theta.sin()
        })
        .sum::<f64>()
        / (3.0 * m as f64);
    assert!(
        (simpson - sol.tip_y).abs() < 1e-10,
        "{simpson} vs {}",
        sol.tip_y
    );
}

#[test]
fn bad_input_is_a_named_error() {
    let mut s = Solver::new(Resolution::Fixed(32));
    for (p, field) in [
        (Params::kernel(f64::NAN, 0.0, 0.0, 0.0), "G"),
        (Params::kernel(1.0, f64::INFINITY, 0.0, 0.0), "A"),
        (Params::kernel(1.0, 0.0, -0.1, 0.0), "Ws"),
        (Params::kernel(1.0, 0.0, 0.0, 1.5), "Wa"),
        (
            Params {
                alpha: f64::NAN,
                ..Params::global(1.0, 0.0)
            },
            "alpha",
        ),
    ] {
        let e = s.solve(&p, None).unwrap_err();
        assert!(matches!(e, SolveError::Param(_)), "{e}");
        assert!(e.to_string().contains(field), "{e}");
    }
    let e = s.reach(&Params::kernel(1.0, -1.0, 0.0, 0.0)).unwrap_err();
    assert!(e.to_string().contains("A = -1"), "{e}");
    let e = Solver::new(Resolution::Fixed(4))
        .solve(&Params::default(), None)
        .unwrap_err();
    assert!(e.to_string().contains("got 4"), "{e}");
    let e = Solver::new(Resolution::Fixed(2000))
        .solve(&Params::default(), None)
        .unwrap_err();
    assert!(e.to_string().contains("got 2000"), "{e}");
}

#[test]
fn non_convergence_is_typed_and_never_returns_a_shape() {
    let mut s = Solver::new(Resolution::Fixed(32));
    s.newton.max_iterations = 2;
    match s.solve(&Params::kernel(30.0, 0.0, 0.0, 0.0), None) {
        Err(SolveError::NotConverged {
            iterations,
            residual,
            ..
        }) => {
            assert_eq!(iterations, 2);
            assert!(residual > 1e-6);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}
