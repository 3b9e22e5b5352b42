//! Figure 2: branches in G at fixed gain for four widths (2a), at fixed width for four
//! gains with shapes (2b), and the mixed-regime transitions over (G, A/W) (2c).

use super::FigureOptions;
use super::branches::{add_branch, branch};
use super::data::{BLACK, COLOURS, Figure, Panel, Style};
use crate::continuation::{Along, PhaseKind, PhaseSpec, Range, SweepParam};
use crate::model::{Params, Resolution, TipBc};
use crate::solver::Solver;
use anyhow::Result;

const G_MAX: f64 = 30.0;

/// κ0 and ỹ(1) panels for branches at the given (A, W) pairs, the local limit in black.
fn g_branches(
    opts: &FigureOptions,
    cases: &[(f64, f64)],
    label: &dyn Fn(f64, f64) -> String,
    a_local: f64,
) -> Result<(Panel, Panel)> {
    use rayon::prelude::*;
    let mut kappa = Panel::new("κ0 against G", "G", "κ0");
    let mut tip = Panel::new("ỹ(1) against G", "G", "ỹ(1)");
    let branches: Vec<_> = cases
        .par_iter()
        .map(|&(a, w)| {
            branch(
                &Params::kernel(0.0, a, w, 0.0)
                    .with_convention(opts.convention)
                    .without_contact(),
                SweepParam::G,
                0.0,
                G_MAX,
                121,
            )
        })
        .collect::<Result<_>>()?;
    for (i, (b, &(a, w))) in branches.iter().zip(cases).enumerate() {
        let name = label(a, w);
        let meaning = format!("A = {a}, W = {w} (mixed: W_s = W, W_a = 0), arclength in G");
        add_branch(
            &mut kappa,
            b,
            false,
            &name,
            &format!("κ0, {meaning}"),
            COLOURS[i],
        );
        add_branch(
            &mut tip,
            b,
            true,
            &name,
            &format!("ỹ(1), {meaning}"),
            COLOURS[i],
        );
    }
    // the local limit: the passive rod at G_eff = G/(1 + A), plotted against G
    let local = branch(
        &Params::kernel(0.0, a_local, 0.0, 0.0).without_contact(),
        SweepParam::G,
        0.0,
        G_MAX,
        121,
    )?;
    let m = format!("local limit W → 0 (the passive rod at G_eff = G/(1 + {a_local}))");
    add_branch(
        &mut kappa,
        &local,
        false,
        "local limit",
        &format!("κ0, {m}"),
        BLACK,
    );
    add_branch(
        &mut tip,
        &local,
        true,
        "local limit",
        &format!("ỹ(1), {m}"),
        BLACK,
    );
    Ok((kappa, tip))
}

pub fn fig2a(opts: &FigureOptions) -> Result<Figure> {
    let cases: Vec<(f64, f64)> = [0.25, 0.44, 0.67, 1.0].iter().map(|&w| (1.0, w)).collect();
    let (k, t) = g_branches(opts, &cases, &|_, w| format!("W = {w}"), 1.0)?;
    Ok(Figure {
        name: "fig2a".into(),
        title: "Fig. 2A: κ0 and ỹ(1) against G at A = 1 for four widths".into(),
        notes: vec![format!(
            "chosen: G ∈ [0, {G_MAX}], tip θ′(1) = 0; stable solid, unstable dashed, folds as diamonds"
        )],
        panels: vec![k, t],
        columns: 2,
    })
}

pub fn fig2b(opts: &FigureOptions) -> Result<Figure> {
    let w = 0.23;
    let gains = [0.09, 0.32, 0.63, 0.92];
    let cases: Vec<(f64, f64)> = gains.iter().map(|&a| (a, w)).collect();
    // the local limit of the strongest gain, as in the paper's black curve
    let (k, t) = g_branches(opts, &cases, &|a, _| format!("A = {a}"), 0.92)?;
    let mut shapes = Panel::new("shapes at A = 0.92, W = 0.23", "x/L", "y/L");
    shapes.equal_aspect = true;
    let mut solver = Solver::new(Resolution::Auto);
    for (i, g) in [2.0, 8.0, 15.0, 30.0].iter().enumerate() {
        let p = Params::kernel(*g, 0.92, w, 0.0)
            .with_convention(opts.convention)
            .without_contact();
        let (sol, _) = solver.reach(&p)?;
        let pts = (0..=200)
            .map(|j| {
                let s = j as f64 / 200.0;
                let at = |v: &[f64]| crate::spectral::lobatto_interpolate(sol.s(), v, s);
                [at(sol.x()), at(sol.y())]
            })
            .collect();
        shapes.add(
            format!("G = {g}"),
            format!("centreline at G = {g}, A = 0.92, W = 0.23 (reached from rest)"),
            pts,
            Style::Solid,
            COLOURS[i],
        );
    }
    Ok(Figure {
        name: "fig2b".into(),
        title: "Fig. 2B: κ0 and ỹ(1) against G at W = 0.23 for four gains".into(),
        notes: vec![format!(
            "chosen: G ∈ [0, {G_MAX}], tip θ′(1) = 0, shapes at G = 2, 8, 15, 30"
        )],
        panels: vec![k, t, shapes],
        columns: 3,
    })
}

/// Transition points of phase lines along G as (G, scaled gain) markers, one panel.
fn phase_panel(
    spec: &PhaseSpec,
    title: &str,
    y: &str,
    colour: [u8; 3],
    notes: &mut Vec<String>,
) -> Result<Panel> {
    let lines = spec.run(&|| {})?;
    let pts: Vec<[f64; 2]> = lines
        .iter()
        .flat_map(|l| l.transitions.iter().map(move |t| [t.at, l.fixed[1]]))
        .collect();
    let mut p = Panel::new(title, "G", y);
    if pts.is_empty() {
        notes.push(format!("{title}: no transition on this slice"));
        p.title = format!("{title}: no transition on this slice");
    }
    p.add(
        "transitions",
        format!("(G, {y}) where the morphology changes along G, {title}"),
        pts,
        Style::Markers,
        colour,
    );
    let (g0, g1, a0, a1) = (spec.g.from, spec.g.to, spec.gain.from, spec.gain.to);
    p.add(
        "searched region",
        format!("the (G, {y}) rectangle searched"),
        vec![[g0, a0], [g1, a0], [g1, a1], [g0, a1], [g0, a0]],
        Style::Dashed,
        super::data::BLACK,
    );
    Ok(p)
}

/// One slice: continuation along G ∈ [0.1, 30] (150 steps) for 51 gains in `gain`.
fn slice(kind: PhaseKind, w: f64, gain: (f64, f64), opts: &FigureOptions) -> PhaseSpec {
    PhaseSpec {
        kind,
        g: Range {
            from: 0.1,
            to: 30.0,
            count: 150,
        },
        w: Range {
            from: w,
            to: w,
            count: 1,
        },
        gain: Range {
            from: gain.0,
            to: gain.1,
            count: 51,
        },
        along: Along::G,
        bc: TipBc::Paper,
        resolution: Resolution::Auto,
        convention: opts.convention,
    }
}

pub fn fig2c(opts: &FigureOptions) -> Result<Figure> {
    let mut notes = vec!["transitions found by natural continuation in G (jumps and branch points), A/W ∈ [−20, 5], G ∈ [0.1, 30]".to_string()];
    let mut panels = Vec::new();
    for (i, &w) in [0.1, 0.3, 0.6].iter().enumerate() {
        let spec = slice(PhaseKind::Mixed, w, (-20.0, 5.0), opts);
        panels.push(phase_panel(
            &spec,
            &format!("W = {w}"),
            "A/W",
            COLOURS[i],
            &mut notes,
        )?);
    }
    Ok(Figure {
        name: "fig2c".into(),
        title: "Fig. 2C: mixed-regime transitions over (G, A/W), slices at W = 0.1, 0.3, 0.6"
            .into(),
        notes,
        panels,
        columns: 3,
    })
}

pub fn fig3(opts: &FigureOptions) -> Result<Figure> {
    let mut notes = vec!["transitions by natural continuation in G at W_a = 0.3, A/(W_s W_a) ∈ [−200, 50], G ∈ [0.1, 30]".to_string()];
    let mut panels = Vec::new();
    for (i, &ws) in [0.02, 0.1, 0.5].iter().enumerate() {
        let spec = slice(PhaseKind::Nonlocal { ws }, 0.3, (-200.0, 50.0), opts);
        panels.push(phase_panel(
            &spec,
            &format!("W_s = {ws}, W_a = 0.3"),
            "A/(W_s W_a)",
            COLOURS[i],
            &mut notes,
        )?);
    }
    Ok(Figure {
        name: "fig3".into(),
        title: "Fig. 3: nonlocal transitions over (G, A/(W_s W_a)) at W_s = 0.02, 0.1, 0.5".into(),
        notes,
        panels,
        columns: 3,
    })
}
