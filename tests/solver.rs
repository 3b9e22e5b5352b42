//! The spectral solver against closed forms, an independent shooting method, symmetry
//! identities, the sine series, and itself at other resolutions.

mod common;

use common::nystrom::nystrom;
use common::quadrature::{adaptive_gk_split, gauss_kernel};
use common::{max_abs_diff, rel, shoot};
use elastica::continuation::{SweepParam, linearize};
use elastica::model::linear::{SineSeries, local_kappa0, local_tip_y};
use elastica::solver::{Operator, System};
use elastica::spectral::{Grid, lobatto_interpolate};
use elastica::{Params, Regime, Resolution, SolveError, Solver, TipBc};
use std::sync::Arc;

fn solve(p: Params, n: Resolution) -> elastica::Solution {
    Solver::new(n)
        .reach(&p)
        .unwrap_or_else(|e| panic!("{p:?}: {e}"))
        .0
}

/// y = M x for a faer matrix and a slice.
fn apply(m: &faer::Mat<f64>, x: &[f64]) -> Vec<f64> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)] * x[j]).sum())
        .collect()
}

/// κ0 and ỹ(1) of `sol` against RK4 shooting for θ'' = g(1 − s) cos θ, θ'(1) = tip, to 1e-8.
fn agrees_with_shooting(sol: &elastica::Solution, g: f64, tip: f64) {
    let (k0, y1) = shoot(g, tip);
    let p = sol.params;
    assert!(
        (sol.kappa0 - k0).abs() < 1e-8 * k0.abs().max(1.0),
        "{p:?}: κ0 {} vs {k0}",
        sol.kappa0
    );
    assert!(
        (sol.tip_y - y1).abs() < 1e-8,
        "{p:?}: ỹ(1) {} vs {y1}",
        sol.tip_y
    );
}

#[test]
fn linear_limit_matches_closed_form() {
    let g = 1e-5;
    for a in [0.0, 0.7] {
        let sol = solve(
            Params::kernel(g, a, 0.0, 0.0).without_contact(),
            Resolution::Fixed(32),
        );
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
    let a = solve(
        Params::kernel(8.0, 1.0, 0.0, 0.0).without_contact(),
        Resolution::Fixed(64),
    );
    let b = solve(
        Params::kernel(4.0, 0.0, 0.0, 0.0).without_contact(),
        Resolution::Fixed(64),
    );
    assert!((a.kappa0 - b.kappa0).abs() < 1e-12);
    assert!((a.tip_y - b.tip_y).abs() < 1e-12);
    assert!((a.tip_x - b.tip_x).abs() < 1e-12);
    // the actuation moment of local feedback is A κ
    for (m, k) in a.moment().iter().zip(a.kappa()) {
        assert!((m - k).abs() < 1e-12);
    }
}

#[test]
fn agrees_with_shooting_in_local_and_global_regimes() {
    for g in [0.5, 5.0, 20.0, 50.0] {
        // local regime with gain A = 0.5 is the passive rod at G_eff = G / 1.5
        let local = solve(
            Params::kernel(g, 0.5, 0.0, 0.0).without_contact(),
            Resolution::Auto,
        );
        agrees_with_shooting(&local, g / 1.5, 0.0);
        assert!(local.kappa0 < 0.0 && local.tip_y < 0.0, "sagging branch");
        // global regime with a prescribed tip curvature
        let alpha = 1.5;
        let global = solve(Params::global(g, alpha).without_contact(), Resolution::Auto);
        agrees_with_shooting(&global, g, alpha);
        let n = global.n;
        assert!((global.kappa()[n] - alpha).abs() < 1e-10);
    }
}

#[test]
fn identity_mixed_widths_exchanged_give_the_same_matrices() {
    // Identity: same matrices. (W, 0) builds D·K·D and (0, W) builds D·K·I·D, so this only
    // checks that the operator treats a zero width as the identity on either side; the
    // mixed regime itself is checked against an independent method in
    // `kernel_regimes_agree_with_a_nystrom_method`.
    let n = Resolution::Fixed(64);
    let s = solve(Params::kernel(8.0, 1.5, 0.22, 0.0).without_contact(), n);
    let a = solve(Params::kernel(8.0, 1.5, 0.0, 0.22).without_contact(), n);
    assert_eq!(s.params.regime(), Regime::Mixed);
    assert!((s.kappa0 - a.kappa0).abs() < 1e-12);
    assert!((s.tip_y - a.tip_y).abs() < 1e-12);
    for (x, y) in s.moment().iter().zip(a.moment()) {
        assert!((x - y).abs() < 1e-12);
    }
    // …but what is sensed differs: K θ' with nonlocal sensing, θ' itself with local sensing.
    let gap = s
        .sensing()
        .iter()
        .zip(a.sensing())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(gap > 1e-2, "{gap}");
}

#[test]
fn truncated_convolutions_do_not_commute() {
    let n = Resolution::Fixed(64);
    let ab = solve(Params::kernel(8.0, 2.0, 0.1, 0.3).without_contact(), n);
    let ba = solve(Params::kernel(8.0, 2.0, 0.3, 0.1).without_contact(), n);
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

/// (K_w f)(x) = ∫₀¹ g_w(x − v) f(v) dv by adaptive Gauss–Kronrod, split at the peak.
fn convolve(w: f64, x: f64, f: &dyn Fn(f64) -> f64, tol: f64) -> f64 {
    adaptive_gk_split(&|v| gauss_kernel(x - v, w) * f(v), 0.0, 1.0, x, tol)
}

#[test]
fn moment_operator_senses_first_then_actuates() {
    // m_a / A = K_a K_s θ' for θ = 0.3 sin 2s + 0.2 s², against the double integral
    // ∫₀¹ g_{Wa}(s − u) ∫₀¹ g_{Ws}(u − v) θ'(v) dv du by nested adaptive G7/K15.
    let grid = Arc::new(Grid::new(128));
    let dtheta = |s: f64| 0.6 * (2.0 * s).cos() + 0.4 * s;
    let theta: Vec<f64> = grid
        .nodes()
        .iter()
        .map(|&s| 0.3 * (2.0 * s).sin() + 0.2 * s * s)
        .collect();
    let nodes = grid.nodes();
    for (ws, wa) in [(0.1, 0.3), (0.3, 0.1)] {
        let op = Operator::new(grid.clone(), ws, wa);
        // built with the widths exchanged, this is K_s K_a D: the wrong order
        let wrong_order = Operator::new(grid.clone(), wa, ws);
        let sensed = apply(&op.sensing, &theta);
        let moment = apply(&op.moment, &theta);
        let wrong = apply(&wrong_order.moment, &theta);
        let mut worst = 0.0f64;
        let mut swap_gap = 0.0f64;
        for s in [0.0, 0.25, 0.5, 1.0] {
            let sensed_ref = convolve(ws, s, &dtheta, 1e-14);
            let inner = |u: f64| convolve(ws, u, &dtheta, 1e-14);
            let moment_ref = convolve(wa, s, &inner, 1e-13);
            let got_s = lobatto_interpolate(nodes, &sensed, s);
            let got_m = lobatto_interpolate(nodes, &moment, s);
            let got_w = lobatto_interpolate(nodes, &wrong, s);
            assert!(
                (got_s - sensed_ref).abs() < 1e-10,
                "Ws={ws} Wa={wa} s={s}: K_s θ' = {got_s} vs {sensed_ref}"
            );
            assert!(
                (got_m - moment_ref).abs() < 1e-10,
                "Ws={ws} Wa={wa} s={s}: K_a K_s θ' = {got_m} vs {moment_ref}"
            );
            worst = worst.max((got_m - moment_ref).abs());
            swap_gap = swap_gap.max((got_w - moment_ref).abs());
        }
        // the other order is far outside the tolerance, so a swap cannot pass
        assert!(
            swap_gap > 1e4 * 1e-10,
            "Ws={ws} Wa={wa}: K_s K_a differs by only {swap_gap:e}"
        );
        eprintln!("Ws={ws} Wa={wa}: worst {worst:e}, wrong order off by {swap_gap:e}");
    }
}

#[test]
fn spectral_convergence_in_n() {
    for p in [
        Params::kernel(8.0, 1.5, 0.22, 0.0).without_contact(),
        Params::kernel(8.0, 2.0, 0.1, 0.3).without_contact(),
        Params::kernel(5.0, 1.0, 0.5, 1.0).without_contact(),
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
    let p = Params::kernel(8.0, 1.0, 0.01, 0.0).without_contact();
    let auto = solve(p, Resolution::Auto);
    let fixed = solve(p, Resolution::Fixed(256));
    assert!(
        (auto.kappa0 - fixed.kappa0).abs() < 1e-8,
        "{} vs {}",
        auto.kappa0,
        fixed.kappa0
    );
    assert!((auto.tip_y - fixed.tip_y).abs() < 1e-8);
    // product-integration kernels: the grid is set by θ and m_a, not by the Gaussian
    assert!(auto.n >= 128 && auto.n <= 400, "auto chose N = {}", auto.n);
    assert!(auto.tail <= elastica::solver::AUTO_TAIL_TOL);
    // an under-resolved grid is visibly wrong, so the test above has teeth
    let coarse = solve(p, Resolution::Fixed(64));
    // (with product-integration kernels N = 64 is off by 2.3e-7 and flagged, N = 32 by 3e-4)
    assert!((coarse.kappa0 - fixed.kappa0).abs() > 1e-7 && !coarse.resolved());
    let coarser = solve(p, Resolution::Fixed(32));
    assert!((coarser.kappa0 - fixed.kappa0).abs() > 1e-4 && !coarser.resolved());
    assert!(coarse.tail > 1e-8);
}

#[test]
fn narrowest_kernel_is_resolved_automatically() {
    let p = Params::kernel(4.0, 0.5, 0.005, 0.0).without_contact();
    let auto = solve(p, Resolution::Auto);
    let finer = solve(p, Resolution::Fixed(768));
    assert!(auto.n >= 192 && auto.n <= 768, "N = {}", auto.n);
    assert!(
        (auto.kappa0 - finer.kappa0).abs() < 1e-8,
        "{} vs {}",
        auto.kappa0,
        finer.kappa0
    );
}

#[test]
fn sine_series_matches_the_weakly_nonlinear_solution() {
    // G = A = 0.01, W = 0.2: the feedback moves κ0 by 0.34 % and ỹ(1) by more than 0.1 %;
    // the linearisation itself (cos θ ≈ 1, sin θ ≈ θ) costs ≈ 1.2e-6 relative.
    let (g, a, w) = (0.01, 0.01, 0.2);
    let sol = solve(
        Params::kernel(g, a, w, 0.0).without_contact(),
        Resolution::Fixed(64),
    );
    let series = |a: f64, m: usize| SineSeries::solve(g, a, w, m);
    // measured: ỹ(1) relative error 1.0e-6 with 64 terms
    assert!(
        rel(series(a, 64).tip_y(), sol.tip_y) < 1e-5,
        "{} vs {}",
        series(a, 64).tip_y(),
        sol.tip_y
    );
    // κ0 = Σ a_n k_n converges slowly (a_n ~ n⁻³, so the error is ≈ 0.41/M relative:
    // 5.1e-2, 2.6e-2, 1.3e-2, 6.4e-3, 3.2e-3 for M = 8 … 128), and a partial sum cannot
    // see the 0.34 % feedback effect. The error falls steadily with the terms…
    let kappa0 = |a: f64, m: usize| series(a, m).kappa0();
    let errors: Vec<f64> = [8, 16, 32, 64]
        .iter()
        .map(|&m| (kappa0(a, m) - sol.kappa0).abs())
        .collect();
    assert!(errors.windows(2).all(|e| e[1] < 0.6 * e[0]), "{errors:?}");
    // …and, being c/M + O(1/M²), Richardson extrapolation 2κ0(2M) − κ0(M) removes the
    // leading term: measured relative errors 1.3e-4, 1.7e-5, 1.5e-6, 3.5e-7 for
    // M = 8/16 … 64/128 (beyond that the series' fixed projection quadrature limits it).
    let extrapolated = |a: f64| 2.0 * kappa0(a, 128) - kappa0(a, 64);
    let err = rel(extrapolated(a), sol.kappa0);
    assert!(err < 1e-5, "extrapolated κ0 off by {err:e}");
    // without the feedback term the same extrapolation is ≈ 3.4e-3 away: far outside
    let passive_err = rel(extrapolated(0.0), sol.kappa0);
    eprintln!("extrapolated κ0: {err:.2e} relative; without feedback {passive_err:.2e}");
    assert!(passive_err > 1e-3, "{passive_err:e}");
    // the feedback matters for ỹ(1) too: the series without it is farther away
    let passive = series(0.0, 64);
    assert!(rel(passive.tip_y(), sol.tip_y) > 1e-3);
}

#[test]
fn identity_global_with_zero_alpha_is_the_passive_rod() {
    // Identity: same matrices (the global regime with α = 0 builds exactly the passive
    // system); `global_with_zero_alpha_agrees_with_shooting` checks the numbers.
    for g in [2.0, 15.0] {
        let glob = solve(
            Params::global(g, 0.0).without_contact(),
            Resolution::Fixed(64),
        );
        let passive = solve(
            Params::kernel(g, 0.0, 0.0, 0.0).without_contact(),
            Resolution::Fixed(64),
        );
        assert!((glob.kappa0 - passive.kappa0).abs() < 1e-12);
        assert!((glob.tip_y - passive.tip_y).abs() < 1e-12);
    }
}

#[test]
fn global_with_zero_alpha_agrees_with_shooting() {
    for g in [2.0, 15.0, 40.0] {
        let glob = solve(Params::global(g, 0.0).without_contact(), Resolution::Auto);
        agrees_with_shooting(&glob, g, 0.0);
        assert!(glob.kappa()[glob.n].abs() < 1e-10);
    }
}

#[test]
fn kernel_regimes_agree_with_a_nystrom_method() {
    // The integrated equation solved for κ = θ' by Nyström on composite Gauss–Legendre
    // panels (tests/common/nystrom.rs), against the spectral solution at N = 64 (resolved
    // for W ≥ 0.1). The Nyström result is first checked against itself on a coarser set of
    // panels, which bounds its own error.
    let points = [
        (8.0, 1.5, 0.22, 0.0),
        (8.0, 1.5, 0.0, 0.22),
        (8.0, 2.0, 0.1, 0.3),
        (8.0, 2.0, 0.3, 0.1),
        (5.0, -0.6, 0.3, 0.0),
    ];
    for (g, a, ws, wa) in points {
        for bc in [TipBc::Paper, TipBc::Moment] {
            let p = Params::kernel(g, a, ws, wa).without_contact().with_bc(bc);
            let sol = solve(p, Resolution::Fixed(64));
            let moment = bc == TipBc::Moment;
            let fine = nystrom(g, a, ws, wa, moment, 12, 16);
            let coarse = nystrom(g, a, ws, wa, moment, 8, 16);
            let self_gap = (fine.kappa0 - coarse.kappa0)
                .abs()
                .max((fine.tip_y - coarse.tip_y).abs());
            assert!(self_gap < 1e-11, "{p:?}: Nyström self-gap {self_gap:e}");
            assert!(fine.residual < 1e-12, "{p:?}: {}", fine.residual);
            let dk = (sol.kappa0 - fine.kappa0).abs();
            let dy = (sol.tip_y - fine.tip_y).abs();
            eprintln!(
                "{g} {a} {ws} {wa} {bc}: κ0 {} (Δ {dk:.1e}), ỹ(1) {} (Δ {dy:.1e}), self {self_gap:.1e}",
                sol.kappa0, sol.tip_y
            );
            // measured: Δκ0 ≤ 8.3e-13, Δỹ(1) ≤ 3.4e-13, Nyström self-gap ≤ 3.1e-15
            assert!(dk < 1e-10, "{p:?}: κ0 {} vs {}", sol.kappa0, fine.kappa0);
            assert!(dy < 1e-10, "{p:?}: ỹ(1) {} vs {}", sol.tip_y, fine.tip_y);
        }
    }
}

#[test]
fn tip_conditions_coincide_locally_and_differ_nonlocally() {
    let n = Resolution::Fixed(64);
    let local = Params::kernel(8.0, 1.5, 0.0, 0.0).without_contact();
    let a = solve(local, n);
    let b = solve(local.with_bc(TipBc::Moment), n);
    assert!((a.kappa0 - b.kappa0).abs() < 1e-12 && (a.tip_y - b.tip_y).abs() < 1e-12);
    let mixed = Params::kernel(8.0, 1.5, 0.22, 0.0).without_contact();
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
    assert!((d.kappa()[tip] + d.moment()[tip]).abs() < 1e-10);
    assert!(c.kappa()[tip].abs() < 1e-10);
}

#[test]
fn width_derivative_of_the_residual_matches_finite_differences() {
    // linearize's R_λ for λ = W_s, W_a (exact kernel derivative) against a Richardson-
    // extrapolated central difference of System::residual, at a nonlocal equilibrium, for
    // both tip conditions.
    let mut solver = Solver::new(Resolution::Fixed(64));
    for bc in [TipBc::Paper, TipBc::Moment] {
        let p = Params::kernel(8.0, 2.0, 0.2, 0.3)
            .without_contact()
            .with_bc(bc);
        let sol = solver.reach(&p).unwrap().0;
        let theta = sol.theta.clone();
        let n = sol.n;
        let grid = solver.grid(n);
        for param in [SweepParam::Ws, SweepParam::Wa] {
            let lin = linearize(&mut solver, &p, param, &theta);
            assert!(max_abs_diff(&lin.residual, &vec![0.0; n + 1]) < 1e-9);
            let w = param.get(&p);
            // The residual as System computes it, and its width-dependent part alone:
            // A·D K_a K_s D θ in the collocation rows, A·(K_a K_s D θ)(1) in the
            // zero-moment tip row. The first carries the rounding of D² ~ N⁴ (≈ 1e-9 in
            // R, so ≈ 1e-7 in a difference quotient over h = 1e-3), the second does not.
            let residual_at = |v: f64| {
                let q = param.set(&p, v);
                let op = Operator::new(grid.clone(), q.ws, q.wa);
                System::new(&op, &q).residual(&theta)
            };
            let feedback_part_at = |v: f64| {
                let q = param.set(&p, v);
                let op = Operator::new(grid.clone(), q.ws, q.wa);
                let mut r: Vec<f64> = apply(&op.feedback, &theta)
                    .iter()
                    .map(|x| p.a * x)
                    .collect();
                r[0] = 0.0;
                r[n] = if bc == TipBc::Moment {
                    p.a * apply(&op.moment, &theta)[n]
                } else {
                    0.0
                };
                r
            };
            // central differences at h and h/2, Richardson-extrapolated (error O(h⁴))
            let richardson = |f: &dyn Fn(f64) -> Vec<f64>, h: f64| -> Vec<f64> {
                let central = |h: f64| -> Vec<f64> {
                    let (lo, hi) = (f(w - h), f(w + h));
                    lo.iter()
                        .zip(&hi)
                        .map(|(a, b)| (b - a) / (2.0 * h))
                        .collect()
                };
                let (c1, c2) = (central(h), central(h / 2.0));
                c1.iter()
                    .zip(&c2)
                    .map(|(a, b)| (4.0 * b - a) / 3.0)
                    .collect()
            };
            let of_residual = richardson(&residual_at, 1e-3);
            let of_part = richardson(&feedback_part_at, 1e-3);
            let scale = of_part.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = max_abs_diff(&lin.r_lambda, &of_part);
            let err_r = max_abs_diff(&lin.r_lambda, &of_residual);
            eprintln!(
                "{bc} {param}: |R_λ|∞ = {scale:.3e}, error {err:.1e} (vs FD of R: {err_r:.1e})"
            );
            assert!(
                scale > 1.0,
                "{bc} {param}: R_λ is too small to test ({scale})"
            );
            assert!(err < 1e-8 * scale, "{bc} {param}: {err:e} of {scale:e}");
            assert!(err_r < 1e-6 * scale, "{bc} {param}: {err_r:e} of {scale:e}");
            assert_eq!(lin.r_lambda[0], 0.0);
            // the tip row depends on the widths only through the zero-moment condition
            if bc == TipBc::Moment {
                assert!(lin.r_lambda[n].abs() > 1e-3, "{}", lin.r_lambda[n]);
            } else {
                assert_eq!(lin.r_lambda[n], 0.0);
            }
        }
    }
    // no kernels in the global regime; at a zero width a finite one-sided secant
    let glob = Params::global(4.0, 0.5).without_contact();
    let theta = solver.reach(&glob).unwrap().0.theta;
    for param in [SweepParam::Ws, SweepParam::Wa] {
        let lin = linearize(&mut solver, &glob, param, &theta);
        assert!(lin.r_lambda.iter().all(|&v| v == 0.0));
    }
    let mixed = Params::kernel(8.0, 1.5, 0.22, 0.0).without_contact();
    let theta = solver.reach(&mixed).unwrap().0.theta;
    let lin = linearize(&mut solver, &mixed, SweepParam::Wa, &theta);
    assert!(lin.r_lambda.iter().all(|v| v.is_finite()));
}

#[test]
fn newton_converges_quadratically_from_a_warm_start() {
    // plain Newton (a fresh Jacobian every step); the default first tries chord steps on
    // the kept factorisation, which converge linearly (tests/chord.rs)
    let mut solver = Solver::new(Resolution::Fixed(64));
    solver.newton.chord = false;
    let start = solver
        .reach(&Params::kernel(8.0, 1.5, 0.22, 0.0).without_contact())
        .unwrap()
        .0;
    let sol = solver
        .solve(
            &Params::kernel(9.0, 1.5, 0.22, 0.0).without_contact(),
            Some(&start),
        )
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
    let sol = solve(
        Params::kernel(8.0, 1.5, 0.22, 0.0).without_contact(),
        Resolution::Fixed(64),
    );
    let pts = sol.sample(2001);
    let length: f64 = pts
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum();
    assert!((length - 1.0).abs() < 1e-6, "{length}");
    for (i, &s) in sol.s().iter().enumerate() {
        let p = sol.eval(s);
        assert!((p.y - sol.y()[i]).abs() < 1e-14 && (p.theta - sol.theta[i]).abs() < 1e-14);
    }
    assert_eq!(sol.y()[0], 0.0);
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
        (
            Params::kernel(f64::NAN, 0.0, 0.0, 0.0).without_contact(),
            "G",
        ),
        (
            Params::kernel(1.0, f64::INFINITY, 0.0, 0.0).without_contact(),
            "A",
        ),
        (Params::kernel(1.0, 0.0, -0.1, 0.0).without_contact(), "Ws"),
        (Params::kernel(1.0, 0.0, 0.0, 1.5).without_contact(), "Wa"),
        (
            Params {
                alpha: f64::NAN,
                ..Params::global(1.0, 0.0).without_contact()
            },
            "alpha",
        ),
    ] {
        let e = s.solve(&p, None).unwrap_err();
        assert!(matches!(e, SolveError::Param(_)), "{e}");
        assert!(e.to_string().contains(field), "{e}");
    }
    let e = s
        .reach(&Params::kernel(1.0, -1.0, 0.0, 0.0).without_contact())
        .unwrap_err();
    assert!(e.to_string().contains("A = -1"), "{e}");
    let e = Solver::new(Resolution::Fixed(4))
        .solve(&Params::default(), None)
        .unwrap_err();
    assert!(e.to_string().contains("got 4"), "{e}");
    let e = Solver::new(Resolution::Fixed(3000))
        .solve(&Params::default(), None)
        .unwrap_err();
    assert!(e.to_string().contains("got 3000"), "{e}");
}

#[test]
fn non_convergence_is_typed_and_never_returns_a_shape() {
    let mut s = Solver::new(Resolution::Fixed(32));
    s.newton.max_iterations = 2;
    match s.solve(&Params::kernel(30.0, 0.0, 0.0, 0.0).without_contact(), None) {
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

/// A `Solution` computes κ0 and the tip from one row each and builds its profiles later:
/// the profiles must carry the same numbers, bit for bit (`Profiles::of` puts them in
/// place: this guards that), in every regime and kernel combination, and the values
/// must agree with independent formulas (Clenshaw–Curtis integrals of cos θ and sin θ,
/// the first row of D applied in the test, the sensing and moment operators applied in
/// the test).
#[test]
fn lazily_built_profiles_carry_the_values_computed_up_front() {
    let cases = [
        Params::kernel(3.0, 0.0, 0.0, 0.0),
        Params::kernel(3.0, 1.5, 0.0, 0.0),
        Params::kernel(8.0, 1.2, 0.22, 0.0),
        Params::kernel(8.0, 1.5, 0.0, 0.22),
        Params::kernel(8.0, 2.0, 0.1, 0.3),
        Params::kernel(8.0, 0.0, 0.1, 0.3),
        Params::global(3.0, 0.7),
    ];
    for p in cases {
        let mut solver = Solver::new(Resolution::Fixed(64));
        let sol = solver.reach(&p).unwrap().0;
        let n = sol.n;
        assert_eq!(sol.kappa()[0].to_bits(), sol.kappa0.to_bits(), "{p:?}");
        assert_eq!(sol.x()[n].to_bits(), sol.tip_x.to_bits(), "{p:?}");
        assert_eq!(sol.y()[n].to_bits(), sol.tip_y.to_bits(), "{p:?}");
        assert_eq!((sol.x()[0], sol.y()[0]), (0.0, 0.0));
        let grid = Grid::new(n);
        let cos: Vec<f64> = sol.theta.iter().map(|t| t.cos()).collect();
        let sin: Vec<f64> = sol.theta.iter().map(|t| t.sin()).collect();
        assert!((sol.tip_x - grid.integrate(&cos)).abs() < 1e-13, "{p:?}");
        assert!((sol.tip_y - grid.integrate(&sin)).abs() < 1e-13, "{p:?}");
        // rounding of a product M θ: a few ε times the largest Σ_j |M_ij θ_j|
        let noise = |m: &faer::Mat<f64>| {
            (0..=n)
                .map(|i| {
                    (0..=n)
                        .map(|j| (m[(i, j)] * sol.theta[j]).abs())
                        .sum::<f64>()
                })
                .fold(0.0, f64::max)
                * 1e-14
        };
        let d_theta = apply(grid.d1(), &sol.theta);
        assert!((d_theta[0] - sol.kappa0).abs() <= noise(grid.d1()), "{p:?}");
        let op = Operator::new(Arc::new(grid.clone()), p.ws, p.wa);
        if p.regime() == Regime::Global {
            assert!(sol.moment().iter().all(|&m| m == -p.alpha));
            let total = sol.theta[n] - sol.theta[0];
            assert!(sol.sensing().iter().all(|&s| s == total));
        } else {
            let m: Vec<f64> = apply(&op.moment, &sol.theta)
                .iter()
                .map(|v| p.a * v)
                .collect();
            let tol = noise(&op.moment) * p.a.abs();
            assert!(max_abs_diff(sol.moment(), &m) <= tol, "{p:?}");
            let s = apply(&op.sensing, &sol.theta);
            assert!(
                max_abs_diff(sol.sensing(), &s) <= noise(&op.sensing),
                "{p:?}"
            );
        }
    }
}

/// `reach`'s direct landing refuses saddles by the determinant's sign. At G = 30,
/// A = −3.89, W_s = 0.3 (just before the sagging branch's fold) the equilibria are the
/// sagging state, the middle branch with one growing mode and one with two (deflation
/// may find more). Counted
/// from the eigenvalues, the determinant (from the LU) has the sign
/// `det_sign_without_real_growth` exactly where the real growing modes are even in
/// number — an identity of linear algebra (det S is the product of the eigenvalues,
/// det J = t_N det S), checked here at N − 1 odd and even so that the sign's formula
/// and the LU's sign are both exercised; `Solver::admits_direct_landing` refuses
/// exactly the saddles among them. Then the rule at work: on fresh solvers, at
/// A = −3.60 … −3.89, Newton from the straight rod lands on a saddle at least once (it
/// did at −3.89 after the vectorised cosine changed the rounding; κ0 = −2.352), `reach`
/// then does not report a direct landing, and everywhere it gives the sagging state that
/// the gain's continuation from A = 0 reaches.
#[test]
fn the_direct_landing_refuses_a_saddle_by_its_determinant_sign() {
    let at = |a: f64| Params::kernel(30.0, a, 0.3, 0.0);
    let p = at(-3.89);
    for n in [63, 64] {
        let mut solver = Solver::new(Resolution::Fixed(n));
        let states = elastica::continuation::equilibria(&mut solver, &p).unwrap();
        // deflation finds the three (and, depending on the grid, more far from rest)
        assert!(states.len() >= 3, "N = {n}: {} equilibria", states.len());
        let mut odd = 0;
        for e in &states {
            let sol = &e.solution;
            let op = solver.operator(n, &p);
            let system = System::new(&op, &p);
            let eig = elastica::solver::spectrum_of(&system.jacobian(&sol.theta)).unwrap();
            let real_growing = eig.iter().filter(|z| z.1 == 0.0 && z.0 > 0.0).count();
            let expected = system.det_sign_without_real_growth();
            assert_eq!(
                sol.det_sign == expected,
                real_growing % 2 == 0,
                "N = {n}, κ0 = {}: det sign {}, {real_growing} real growing modes",
                sol.kappa0,
                sol.det_sign
            );
            odd += real_growing % 2;
            // the rule itself, independent of where rounding sends Newton: a saddle is
            // refused, the others (free of contact and crossing here) are admitted
            assert_eq!(
                solver.admits_direct_landing(sol),
                real_growing % 2 == 0 && !sol.touching() && sol.crossing().is_none(),
                "N = {n}, κ0 = {}",
                sol.kappa0
            );
        }
        assert!(odd >= 1, "N = {n}: no saddle among the equilibria");
    }
    // the sagging branch by the gain's continuation from A = 0, in steps of 0.01
    let values = elastica::continuation::grid(0.0, -3.89, 390);
    let mut sweeper = Solver::new(Resolution::Fixed(64));
    let opts = elastica::continuation::SweepOptions {
        stability: false,
        ..Default::default()
    };
    let branch = elastica::continuation::natural(
        &mut sweeper,
        &at(0.0),
        SweepParam::A,
        &values,
        None,
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(branch.failed_count(), 0);
    let mut saddles = 0;
    for (pt, &a) in branch.points.iter().zip(&values).skip(360) {
        let mut fresh = Solver::new(Resolution::Fixed(64));
        let saddle = fresh.solve(&at(a), None).is_ok_and(|direct| {
            let op = fresh.operator(64, &at(a));
            direct.det_sign != System::new(&op, &at(a)).det_sign_without_real_growth()
        });
        let (sol, report) = Solver::new(Resolution::Fixed(64)).reach(&at(a)).unwrap();
        if saddle {
            saddles += 1;
            assert!(!report.direct, "A = {a}: a saddle's landing taken");
        }
        assert!(
            (sol.kappa0 - pt.kappa0).abs() < 1e-8,
            "A = {a}: reach κ0 = {}, the branch {}",
            sol.kappa0,
            pt.kappa0
        );
    }
    // with the AVX2 + FMA copies' rounding Newton lands on a saddle in this range;
    // other rounding may not, and the rule is checked on the equilibria above
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        assert!(saddles >= 1, "no direct landing on a saddle in the scan");
    }
}
