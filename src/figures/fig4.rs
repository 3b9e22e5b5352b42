//! Figure 4: the morphing error landscape with shapes (4b) and W*(K) against K − K*
//! on log–log axes with the fitted power law (4c).

use super::data::{BLACK, COLOURS, Figure, Heat, Panel, Style};
use crate::model::Resolution;
use crate::morph::{
    Axis, Landscape, LandscapeSpec, MorphParams, MorphTip, Morpher, Target, landscape,
};
use anyhow::Result;

fn spec(g: f64, n: usize) -> LandscapeSpec {
    LandscapeSpec {
        g,
        k: Axis::new(0.5, 2.5, n),
        w: Axis::new(0.0, 0.5, n),
        wa: None,
        tip: MorphTip::Free,
    }
}

fn run(g: f64, n: usize) -> Result<(Morpher, Landscape)> {
    let m = Morpher::new(Target::default(), Resolution::Auto);
    let l = landscape(&m, &spec(g, n), &|_, _| {}, None)?;
    Ok((m, l))
}

pub fn fig4b() -> Result<Figure> {
    let (m, l) = run(1.0, 60)?;
    let nk = l.spec.k.count;
    let (k, w) = (l.spec.k.values(), l.spec.w.values());
    // log10 E on the grid (the paper's colour scale is logarithmic too)
    let mut z = vec![f64::NAN; k.len() * w.len()];
    for (iw, _) in w.iter().enumerate() {
        for ik in 0..nk {
            let p = &l.points[iw * nk + ik];
            if p.converged && p.error > 0.0 {
                z[iw * nk + ik] = p.error.log10().max(-8.0);
            }
        }
    }
    let mut heat = Panel::new("log10 E(K, W), G = 1", "K", "W");
    heat.heat = Some(Heat {
        label: "log10 E".into(),
        x: k.clone(),
        y: w.clone(),
        contours: super::data::contours(&k, &w, &z, 8),
        z,
    });
    heat.add(
        "W*(K)",
        "the width of least error at each K (Brent between grid neighbours)",
        l.wstar.iter().map(|s| [s.k, s.w_star]).collect(),
        Style::Solid,
        [255, 127, 14],
    );
    let picks = [(0.7, 0.3), (1.0, 0.02), (1.6, 0.05), (2.2, 0.35)];
    heat.add(
        "inset points",
        "the (K, W) of the shapes beside",
        picks.iter().map(|&(a, b)| [a, b]).collect(),
        Style::Markers,
        [230, 30, 30],
    );
    let mut shapes = Panel::new("achieved (colours) and target (black)", "x/L", "y/L");
    shapes.equal_aspect = true;
    let mut target_drawn = false;
    for (i, &(kk, ww)) in picks.iter().enumerate() {
        let sol = m.solve_converged(
            &MorphParams {
                g: 1.0,
                k: kk,
                w: ww,
                wa: None,
                tip: MorphTip::Free,
            },
            None,
        )?;
        let ([achieved, target], e) = sol.curves(300);
        if !target_drawn {
            shapes.add(
                "target",
                "the target centreline, κ_t = 3(s+1)³ − (2s−3)²",
                target,
                Style::Solid,
                BLACK,
            );
            target_drawn = true;
        }
        let cross = if sol.crossing().is_some() {
            ", passes through itself"
        } else {
            ""
        };
        shapes.add(
            format!("K = {kk}, W = {ww}"),
            format!("achieved centreline at K = {kk}, W = {ww}: E = {e:.3e}{cross}"),
            achieved,
            Style::Solid,
            COLOURS[i],
        );
    }
    Ok(Figure {
        name: "fig4b".into(),
        title: "Fig. 4B: shape error E(K, W) for the target 3(s+1)³ − (2s−3)², G = 1".into(),
        notes: vec![
            "60 × 60 grid, free tip, W_a = W; log10 E floored at −8 for the colours".into(),
        ],
        panels: vec![heat, shapes],
        columns: 2,
    })
}

pub fn fig4c() -> Result<Figure> {
    let mut panel = Panel::new("W* against K − K*", "K − K*", "W*");
    panel.log_x = true;
    panel.log_y = true;
    let mut notes = vec![
        "60 × 60 landscapes, K ∈ [0.5, 2.5], W ∈ [0, 0.5]; fit W* = c (K − K*)^ζ with K* free"
            .to_string(),
    ];
    for (i, &g) in [1.0, 2.0, 5.0].iter().enumerate() {
        let (_, l) = run(g, 60)?;
        let Some(fit) = l.fit else {
            notes.push(format!("G = {g}: fewer than 3 interior minima, no fit"));
            continue;
        };
        let pts: Vec<[f64; 2]> = l
            .wstar
            .iter()
            .filter(|w| !w.at_edge && w.k > fit.k_star)
            .map(|w| [w.k - fit.k_star, w.w_star])
            .collect();
        panel.add(
            format!("G = {g}"),
            format!("W* against K − K* at G = {g} (K* = {:.4})", fit.k_star),
            pts.clone(),
            Style::Markers,
            COLOURS[i],
        );
        let line: Vec<[f64; 2]> = pts
            .iter()
            .map(|&[x, _]| [x, fit.c * x.powf(fit.zeta)])
            .collect();
        panel.add(
            format!("fit G = {g}: ζ = {:.3}", fit.zeta),
            format!(
                "c (K − K*)^ζ with c = {:.4}, K* = {:.4}, ζ = {:.4}",
                fit.c, fit.k_star, fit.zeta
            ),
            line,
            Style::Dashed,
            COLOURS[i],
        );
        notes.push(format!("G = {g}: c = {:.4}, K* = {:.4}, ζ = {:.3} (rms log residual {:.2e}); the paper reports ζ ≈ 0.5", fit.c, fit.k_star, fit.zeta, fit.residual));
    }
    Ok(Figure {
        name: "fig4c".into(),
        title: "Fig. 4C: optimal width W*(K) on log–log axes".into(),
        notes,
        panels: vec![panel],
        columns: 1,
    })
}
