//! Figure 1: what sensors and actuators see (1a), the linear against the nonlinear
//! solution (1b, 1c), and the linear maps of κ0/G and ỹ(1)/G over (W, A) (1de).

use super::FigureOptions;
use super::branches::{add_branch, branch};
use super::data::{BLACK, COLOURS, Figure, Heat, Panel, Style};
use crate::continuation::SweepParam;
use crate::model::linear::SineSeries;
use crate::model::{Params, Resolution};
use crate::solver::Solver;
use crate::spectral::{Grid, lobatto_interpolate};
use anyhow::Result;

const SAMPLES: usize = 301;

fn samples() -> Vec<f64> {
    (0..SAMPLES)
        .map(|i| i as f64 / (SAMPLES - 1) as f64)
        .collect()
}

fn cdf(x: f64) -> f64 {
    0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2))
}

/// The two-step curvature of fig1a: κ = 1 on [0, ½), 2 on [½, 1].
fn step_kappa(s: f64) -> f64 {
    if s < 0.5 { 1.0 } else { 2.0 }
}

/// K_w applied to the two-step profile, in closed form: Σ levels × (Φ differences).
fn sensed_step(s: f64, w: f64) -> f64 {
    let part = |a: f64, b: f64| cdf((s - a) / w) - cdf((s - b) / w);
    part(0.0, 0.5) + 2.0 * part(0.5, 1.0)
}

pub fn fig1a(opts: &FigureOptions) -> Result<Figure> {
    let c = opts.convention;
    let widths = [0.02, 0.05, 0.1, 0.2, 0.4];
    let s = samples();
    let mut sensing = Panel::new("sensing S = K_s κ", "s", "S(s)");
    sensing.add(
        "κ(s)",
        "the two-step curvature κ = 1 on [0, ½), 2 on [½, 1]",
        s.iter().map(|&x| [x, step_kappa(x)]).collect(),
        Style::Solid,
        BLACK,
    );
    for (i, &w) in widths.iter().enumerate() {
        let pts = s
            .iter()
            .map(|&x| [x, c.scale(w) * sensed_step(x, w)])
            .collect();
        sensing.add(
            format!("W_s = {w}"),
            format!("S = K_s κ for W_s = {w} (closed form through the normal CDF)"),
            pts,
            Style::Solid,
            COLOURS[i],
        );
    }
    // the feedback from W_s = 0.1 through K_a, by the library's kernel on a fine grid
    let ws = 0.1;
    let grid = Grid::new(256);
    let sensed: Vec<f64> = grid
        .nodes()
        .iter()
        .map(|&x| c.scale(ws) * sensed_step(x, ws))
        .collect();
    let mut feedback = Panel::new("actuation K_a S (from W_s = 0.1)", "s", "K_a S(s)");
    feedback.add(
        "S (W_s = 0.1)",
        "the sensed curvature that is fed back",
        s.iter()
            .map(|&x| [x, c.scale(ws) * sensed_step(x, ws)])
            .collect(),
        Style::Dashed,
        BLACK,
    );
    for (i, &wa) in widths.iter().enumerate() {
        let (mut out, _) = crate::model::convolve(&grid, wa, &[&sensed]);
        let f: Vec<f64> = out
            .pop()
            .unwrap_or_default()
            .iter()
            .map(|v| c.scale(wa) * v)
            .collect();
        let pts = s.iter().map(|&x| [x, grid.interpolate(&f, x)]).collect();
        feedback.add(
            format!("W_a = {wa}"),
            format!("K_a S for W_a = {wa}, W_s = 0.1 (Chebyshev N = 256)"),
            pts,
            Style::Solid,
            COLOURS[i],
        );
    }
    // inset: the shape of the two-step curvature and the shapes the sensors report
    let mut shapes = Panel::new("shapes from κ and from S", "x/L", "y/L");
    shapes.equal_aspect = true;
    let shape_of = |kappa: &dyn Fn(f64) -> f64| -> Vec<[f64; 2]> {
        let (mut th, mut x, mut y) = (0.0, 0.0, 0.0);
        let h = 1.0 / 2000.0;
        let mut out = vec![[0.0, 0.0]];
        for i in 0..2000 {
            let sm = (i as f64 + 0.5) * h;
            let thm = th + 0.5 * h * kappa(sm);
            x += h * thm.cos();
            y += h * thm.sin();
            th += h * kappa(sm);
            if (i + 1) % 10 == 0 {
                out.push([x, y]);
            }
        }
        out
    };
    shapes.add(
        "from κ",
        "centreline of the two-step curvature (midpoint rule, 2000 steps)",
        shape_of(&step_kappa),
        Style::Solid,
        BLACK,
    );
    for (i, &w) in widths.iter().enumerate().step_by(2) {
        shapes.add(
            format!("from S, W_s = {w}"),
            format!("centreline whose curvature is S for W_s = {w}"),
            shape_of(&|x| c.scale(w) * sensed_step(x, w)),
            Style::Solid,
            COLOURS[i],
        );
    }
    Ok(Figure {
        name: "fig1a".into(),
        title: "Fig. 1A: sensing and actuation kernels on a two-step curvature".into(),
        notes: vec!["chosen: κ = 1 on [0, ½), 2 on [½, 1]; feedback panel at W_s = 0.1".into()],
        panels: vec![sensing, feedback, shapes],
        columns: 3,
    })
}

/// θ at `count` equally spaced s of a converged nonlinear solution.
fn theta_samples(p: &Params) -> Result<Vec<[f64; 2]>> {
    let (sol, _) = Solver::new(Resolution::Auto).reach(p)?;
    Ok(samples()
        .iter()
        .map(|&x| [x, lobatto_interpolate(sol.s(), &sol.theta, x)])
        .collect())
}

pub fn fig1b(opts: &FigureOptions) -> Result<Figure> {
    let (g, w) = (0.5, 0.2);
    let c = opts.convention;
    let mut panel = Panel::new("θ(s)/G, G = 0.5, W = 0.2 (mixed)", "s", "θ(s)/G");
    for (i, &a) in [0.01, 0.1].iter().enumerate() {
        let p = Params::kernel(g, a, w, 0.0)
            .with_convention(c)
            .without_contact();
        let nonlinear: Vec<[f64; 2]> = theta_samples(&p)?
            .iter()
            .map(|&[s, t]| [s, t / g])
            .collect();
        panel.add(
            format!("nonlinear, A = {a}"),
            format!("θ/G of the converged equilibrium (Chebyshev, auto N), A = {a}"),
            nonlinear,
            Style::Solid,
            COLOURS[i],
        );
        let series = SineSeries::solve(g, a * c.scale(w), w, 160);
        let linear = samples()
            .iter()
            .map(|&s| [s, series.theta(s) / g])
            .collect();
        panel.add(
            format!("linear, A = {a}"),
            format!("θ/G of the small-angle sine series (160 terms), A = {a}"),
            linear,
            Style::Dashed,
            COLOURS[i],
        );
    }
    Ok(Figure {
        name: "fig1b".into(),
        title: "Fig. 1B: linear against nonlinear θ(s)/G in the mixed regime".into(),
        notes: vec!["chosen: W = 0.2 (W_s = W, W_a = 0)".into()],
        panels: vec![panel],
        columns: 1,
    })
}

pub fn fig1c(opts: &FigureOptions) -> Result<Figure> {
    let w = 0.2;
    let c = opts.convention;
    let mut panel = Panel::new("κ0 against G, W = 0.2 (mixed)", "G", "κ0");
    for (i, &a) in [0.01, 1.0].iter().enumerate() {
        let base = Params::kernel(0.0, a, w, 0.0)
            .with_convention(c)
            .without_contact();
        let b = branch(&base, SweepParam::G, 0.0, 10.0, 81)?;
        add_branch(
            &mut panel,
            &b,
            false,
            &format!("nonlinear, A = {a}"),
            &format!("κ0 by arclength continuation in G, A = {a}"),
            COLOURS[i],
        );
        let k1 = SineSeries::solve(1.0, a * c.scale(w), w, 40).kappa0();
        let linear = (0..=50)
            .map(|j| {
                let g = 10.0 * j as f64 / 50.0;
                [g, g * k1]
            })
            .collect();
        panel.add(
            format!("linear, A = {a}"),
            format!("κ0 of the sine series (linear in G), A = {a}"),
            linear,
            Style::Dashed,
            COLOURS[i],
        );
    }
    Ok(Figure {
        name: "fig1c".into(),
        title: "Fig. 1C: κ0 against G, linear against nonlinear".into(),
        notes: vec!["chosen: W = 0.2 (W_s = W, W_a = 0), G ∈ [0, 10]".into()],
        panels: vec![panel],
        columns: 1,
    })
}

pub fn fig1de(opts: &FigureOptions) -> Result<Figure> {
    let c = opts.convention;
    let (nw, na) = (24, 26);
    let ws: Vec<f64> = (0..nw)
        .map(|i| 0.05 + 0.95 * i as f64 / (nw - 1) as f64)
        .collect();
    let gains: Vec<f64> = (0..na).map(|j| 5.0 * j as f64 / (na - 1) as f64).collect();
    use rayon::prelude::*;
    let columns: Vec<Vec<(f64, f64)>> = ws
        .par_iter()
        .map(|&w| {
            let scaled: Vec<f64> = gains.iter().map(|a| a * c.scale(w)).collect();
            SineSeries::solve_gains(1.0, w, &scaled, 30)
                .iter()
                .map(|s| (s.kappa0(), s.tip_y()))
                .collect()
        })
        .collect();
    let mut kz = vec![f64::NAN; nw * na];
    let mut yz = vec![f64::NAN; nw * na];
    for (iw, col) in columns.iter().enumerate() {
        for (ia, &(k, y)) in col.iter().enumerate() {
            // x = W, y = A: z[iy * nx + ix]
            kz[ia * nw + iw] = k;
            yz[ia * nw + iw] = y;
        }
    }
    let heat_panel = |title: &str, label: &str, z: Vec<f64>| {
        let contours = super::data::contours(&ws, &gains, &z, 8);
        let mut p = Panel::new(title, "W", "A");
        p.heat = Some(Heat {
            label: label.into(),
            x: ws.clone(),
            y: gains.clone(),
            z,
            contours,
        });
        p
    };
    Ok(Figure {
        name: "fig1de".into(),
        title: "Fig. 1D–E: linear κ0/G and ỹ(1)/G over (W, A), mixed regime".into(),
        notes: vec!["linear (small-angle) sine series, 30 terms; W ∈ [0.05, 1], A ∈ [0, 5]; contour lines at 8 levels".into()],
        panels: vec![
            heat_panel("κ0 / G", "κ0/G", kz),
            heat_panel("ỹ(1) / G", "ỹ/G", yz),
        ],
        columns: 2,
    })
}
