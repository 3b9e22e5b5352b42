//! `elastica figure` and `elastica replay`: figure data against direct solver calls, the
//! linear/nonlinear agreement of Fig. 1B, the paper convention as an exact rescaling,
//! visible PNGs, the replay against Newton, and bad names.

use elastica::continuation::SweepParam;
mod common;

use elastica::figures::{Figure, FigureOptions, build, names};
use elastica::model::linear::SineSeries;
use elastica::morph::{MorphParams, MorphTip, Morpher, Target};
use elastica::replay::{ReplayOptions, replay};
use elastica::{Convention, Params, Resolution, Solver};

fn stated() -> FigureOptions {
    FigureOptions {
        convention: Convention::Stated,
    }
}

/// The points of the series called `label` in panel `panel`.
fn series<'a>(f: &'a Figure, panel: usize, label: &str) -> &'a [[f64; 2]] {
    &f.panels[panel]
        .series
        .iter()
        .find(|s| s.label == label)
        .unwrap_or_else(|| panic!("{}: no series {label:?}", f.name))
        .points
}

/// Three points spread over a series.
fn three(pts: &[[f64; 2]]) -> [[f64; 2]; 3] {
    [
        pts[pts.len() / 5],
        pts[pts.len() / 2],
        pts[4 * pts.len() / 5],
    ]
}

fn reach(p: Params) -> elastica::Solution {
    Solver::new(Resolution::Auto).reach(&p).unwrap().0
}

#[test]
fn branch_figures_hold_the_solvers_numbers() {
    let f = build("fig2a", &stated()).unwrap();
    for [g, k] in three(series(&f, 0, "W = 0.44")) {
        let s = reach(Params::kernel(g, 1.0, 0.44, 0.0).without_contact());
        assert!(
            (s.kappa0 - k).abs() < 1e-8,
            "fig2a G = {g}: {k} vs {}",
            s.kappa0
        );
    }
    for [g, y] in three(series(&f, 1, "local limit")) {
        let s = reach(Params::kernel(g, 1.0, 0.0, 0.0).without_contact());
        assert!((s.tip_y - y).abs() < 1e-8, "fig2a local G = {g}");
    }
    let f = build("fig1c", &stated()).unwrap();
    for [g, k] in three(series(&f, 0, "nonlinear, A = 1")) {
        let s = reach(Params::kernel(g, 1.0, 0.2, 0.0).without_contact());
        assert!((s.kappa0 - k).abs() < 1e-8, "fig1c G = {g}");
    }
    let f = build("sifig1", &stated()).unwrap();
    for [a, k] in three(series(&f, 2, "G = 2.5")) {
        let s = reach(Params::global(2.5, a).without_contact());
        assert!((s.kappa0 - k).abs() < 1e-8, "sifig1 α = {a}");
    }
}

#[test]
fn kernel_and_shape_figures_hold_independent_numbers() {
    // fig1a: S = K_s κ against an adaptive quadrature of g_w · κ (split at the step)
    let f = build("fig1a", &stated()).unwrap();
    let step = |s: f64| if s < 0.5 { 1.0 } else { 2.0 };
    for [s, v] in three(series(&f, 0, "W_s = 0.05")) {
        let g = |u: f64| common::quadrature::gauss_kernel(s - u, 0.05) * step(u);
        let q = common::quadrature::adaptive_gk_split(&g, 0.0, 1.0, 0.5, 1e-13);
        assert!((q - v).abs() < 1e-8, "s = {s}: {v} vs {q}");
    }
    // fig2b: κ0 on the A = 0.63 branch against direct solves
    let f = build("fig2b", &stated()).unwrap();
    for [g, k] in three(series(&f, 0, "A = 0.63")) {
        let s = reach(Params::kernel(g, 0.63, 0.23, 0.0).without_contact());
        assert!((s.kappa0 - k).abs() < 1e-8, "fig2b G = {g}");
    }
    // fig4c: the fitted lines are c x^ζ through the W* markers' range
    let f = build("fig4c", &stated()).unwrap();
    let pts = series(&f, 0, "G = 1");
    assert!(pts.len() >= 30 && pts.iter().all(|p| p[0] > 0.0 && p[1] > 0.0));
}

#[test]
fn paper_convention_figures_hold_the_paper_solvers_numbers() {
    let paper = FigureOptions {
        convention: Convention::Paper,
    };
    let f = build("fig1c", &paper).unwrap();
    for [g, k] in three(series(&f, 0, "nonlinear, A = 1")) {
        let s = reach(
            Params::kernel(g, 1.0, 0.2, 0.0)
                .without_contact()
                .with_convention(Convention::Paper),
        );
        assert!((s.kappa0 - k).abs() < 1e-8, "fig1c paper G = {g}");
    }
    let c = 2.0 * (2.0 * std::f64::consts::PI).sqrt() * 0.2;
    let k1 = SineSeries::solve(1.0, c, 0.2, 40).kappa0();
    for [g, k] in three(series(&f, 0, "linear, A = 1")) {
        assert!((g * k1 - k).abs() < 1e-10);
    }
    assert!(
        f.notes
            .iter()
            .any(|n| n.contains("kernel convention: paper"))
    );
}

#[test]
fn linear_figures_hold_the_series_numbers() {
    let f = build("fig1b", &stated()).unwrap();
    let nonlinear = series(&f, 0, "nonlinear, A = 0.01");
    let linear = series(&f, 0, "linear, A = 0.01");
    // At G = 0.5 the two differ by 2.3e-3 of the curve's size: the nonlinearity (cos θ
    // against 1, θ up to 0.08 rad), not the series, since the gap falls as G² (below).
    let scale = nonlinear.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
    let gap = |n: &[[f64; 2]], l: &[[f64; 2]]| {
        n.iter()
            .zip(l)
            .map(|(a, b)| (a[1] - b[1]).abs())
            .fold(0.0, f64::max)
    };
    let rel = gap(nonlinear, linear) / scale;
    assert!(rel < 3e-3 && rel > 1e-3, "relative gap {rel:e}");
    let small = reach(Params::kernel(0.05, 0.01, 0.2, 0.0).without_contact());
    let lin = SineSeries::solve(0.05, 0.01, 0.2, 160);
    let (mut worst, mut size) = (0.0f64, 0.0f64);
    for i in 0..=100 {
        let s = i as f64 / 100.0;
        let t = elastica::spectral::lobatto_interpolate(small.s(), &small.theta, s);
        worst = worst.max((t - lin.theta(s)).abs());
        size = size.max(t.abs());
    }
    let rel_small = worst / size;
    assert!(
        rel_small < 3e-5 && (rel / rel_small - 100.0).abs() < 10.0,
        "{rel_small:e}"
    );
    let series40 = SineSeries::solve(0.5, 0.01, 0.2, 160);
    for [s, t] in three(linear) {
        assert!((series40.theta(s) / 0.5 - t).abs() < 1e-12);
    }
    let sol = reach(Params::kernel(0.5, 0.01, 0.2, 0.0).without_contact());
    for [s, t] in three(nonlinear) {
        let theta = elastica::spectral::lobatto_interpolate(sol.s(), &sol.theta, s);
        assert!((theta / 0.5 - t).abs() < 1e-8);
    }
    let f = build("fig1de", &stated()).unwrap();
    let h = f.panels[0].heat.as_ref().unwrap();
    for (ix, iy) in [(0, 3), (10, 12), (23, 25)] {
        let (w, a) = (h.x[ix], h.y[iy]);
        let k = SineSeries::solve(1.0, a, w, 30).kappa0();
        assert!(
            (h.z[iy * h.x.len() + ix] - k).abs() < 1e-10,
            "W = {w}, A = {a}"
        );
    }
    assert!(!h.contours.is_empty());
}

#[test]
fn morphing_figures_hold_the_morphers_numbers() {
    let f = build("fig4b", &stated()).unwrap();
    let h = f.panels[0].heat.as_ref().unwrap();
    let m = Morpher::new(Target::default(), Resolution::Auto);
    for (ix, iy) in [(5, 3), (30, 10), (55, 50)] {
        let (k, w) = (h.x[ix], h.y[iy]);
        let e = m
            .solve(
                &MorphParams {
                    g: 1.0,
                    k,
                    w,
                    wa: None,
                    tip: MorphTip::Free,
                },
                None,
            )
            .unwrap()
            .error;
        assert!(
            (h.z[iy * h.x.len() + ix] - e.log10().max(-8.0)).abs() < 1e-8,
            "K = {k}, W = {w}"
        );
    }
}

#[test]
fn the_paper_convention_is_the_stated_model_with_rescaled_kernels() {
    // Identity (the same operators built two ways, to rounding): in the mixed regime the
    // paper convention at gain A is the stated model at A·2√(2π)W; with two kernels the
    // factors multiply.
    let c = |w: f64| 2.0 * (2.0 * std::f64::consts::PI).sqrt() * w;
    let mut solver = Solver::new(Resolution::Fixed(64));
    for (g, a, ws, wa) in [(8.0, 0.3, 0.22, 0.0), (4.0, 0.2, 0.1, 0.3)] {
        let paper = Params::kernel(g, a, ws, wa)
            .without_contact()
            .with_convention(Convention::Paper);
        let scale = c(ws) * if wa > 0.0 { c(wa) } else { 1.0 };
        let stated = Params::kernel(g, a * scale, ws, wa).without_contact();
        let (p, s) = (
            solver.reach(&paper).unwrap().0,
            solver.reach(&stated).unwrap().0,
        );
        let worst = p
            .theta
            .iter()
            .zip(&s.theta)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst:e}");
        // and it is a different model: the stated solution at A itself differs
        let plain = solver
            .reach(&Params::kernel(g, a, ws, wa).without_contact())
            .unwrap()
            .0;
        assert!((plain.kappa0 - p.kappa0).abs() > 1e-3);
    }
}

#[test]
fn every_figure_draws_a_png_with_content() {
    for name in names() {
        let f = build(name, &stated()).unwrap();
        assert!(
            f.csv().lines().filter(|l| !l.starts_with('#')).count() > 10,
            "{name}"
        );
        let png = elastica::render::figure_png(&f, 800, 450).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgba8();
        let colours: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
        assert!(colours.len() > 30, "{name}: {} colours", colours.len());
    }
}

#[test]
fn figures_draw_visible_pngs_and_bad_names_list_the_valid_ones() {
    let dir = std::env::temp_dir().join(format!("elastica-figures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.display().to_string();
    common::elastica_ok([
        "figure", "fig2b", "--out", &d, "--width", "1200", "--height", "600",
    ]);
    let img = image::open(dir.join("fig2b.png")).unwrap().to_rgba8();
    let mut colours = std::collections::HashSet::new();
    for p in img.pixels() {
        colours.insert(p.0);
    }
    assert!(colours.len() > 50, "{} colours", colours.len());
    // the four series colours are there (tab10 blue, orange, green, red)
    for c in [
        [31u8, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
    ] {
        let n = img.pixels().filter(|p| p.0[..3] == c).count();
        assert!(n > 30, "colour {c:?}: {n} pixels");
    }
    let csv = std::fs::read_to_string(dir.join("fig2b.csv")).unwrap();
    assert!(csv.contains("kernel convention: stated") && csv.contains("panel,series,x,y,z"));
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_elastica"))
        .args(["figure", "fig9"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("fig2a") && err.contains("sifig1"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_replay_converges_where_the_iteration_contracts_and_not_beyond() {
    let base = Params::kernel(8.0, 0.0, 0.22, 0.0)
        .without_contact()
        .with_convention(Convention::Paper);
    let values: Vec<f64> = (0..=10).map(|i| 0.1 * i as f64).collect();
    let pts = replay(&base, SweepParam::A, &values, &ReplayOptions::default());
    let at = |a: f64| pts.iter().find(|p| (p.value - a).abs() < 1e-9).unwrap();
    let ok = at(0.2);
    assert!(ok.converged && ok.contraction.unwrap() < 1.0);
    assert!(
        (ok.kappa0 - ok.newton_kappa0).abs() < 1e-8 && (ok.tip_y - ok.newton_tip_y).abs() < 1e-8
    );
    let bad = at(1.0);
    assert!(!bad.converged && bad.residual > 1.0, "{}", bad.residual);
    assert!(bad.newton_converged && bad.newton_residual < 1e-9);
    assert!(bad.contraction.unwrap() > 1.0, "{:?}", bad.contraction);
    assert_eq!(bad.iterations, ReplayOptions::default().iterations);
    // at the equilibrium itself: below 1 where the iteration converges, above 1 (it cannot
    // reach the equilibrium however long it runs) at A = 1
    assert!(ok.contraction_at_equilibrium.unwrap() < 1.0);
    assert!(bad.contraction_at_equilibrium.unwrap() > 1.0);
    for p in &pts {
        if p.contraction_at_equilibrium.unwrap() > 1.0 {
            assert!(!p.converged, "A = {}", p.value);
        }
    }
    // the replayed state is far from the equilibrium (what was plotted)
    assert!((bad.kappa0 - bad.newton_kappa0).abs() > 0.5);
}
