//! SI Fig. 1: the global regime, κ0 and ỹ(1) against G for four tip curvatures α and
//! against α for four G.

use super::FigureOptions;
use super::branches::{add_branch, branch};
use super::data::{COLOURS, Figure, Panel};
use crate::continuation::SweepParam;
use crate::model::Params;
use anyhow::Result;

pub fn sifig1(_opts: &FigureOptions) -> Result<Figure> {
    let mut kg = Panel::new("κ0 against G", "G", "κ0");
    let mut yg = Panel::new("ỹ(1) against G", "G", "ỹ(1)");
    for (i, &alpha) in [0.1, 3.4, 6.7, 10.0].iter().enumerate() {
        let b = branch(
            &Params::global(0.0, alpha).without_contact(),
            SweepParam::G,
            0.0,
            10.0,
            101,
        )?;
        let m = format!("global regime, α = {alpha}, arclength in G");
        add_branch(
            &mut kg,
            &b,
            false,
            &format!("α = {alpha}"),
            &format!("κ0, {m}"),
            COLOURS[i],
        );
        add_branch(
            &mut yg,
            &b,
            true,
            &format!("α = {alpha}"),
            &format!("ỹ(1), {m}"),
            COLOURS[i],
        );
    }
    let mut ka = Panel::new("κ0 against α", "α", "κ0");
    let mut ya = Panel::new("ỹ(1) against α", "α", "ỹ(1)");
    for (i, &g) in [0.5, 2.5, 5.0, 7.5].iter().enumerate() {
        let b = branch(
            &Params::global(g, 0.0).without_contact(),
            SweepParam::Alpha,
            0.0,
            10.0,
            101,
        )?;
        let m = format!("global regime, G = {g}, arclength in α");
        add_branch(
            &mut ka,
            &b,
            false,
            &format!("G = {g}"),
            &format!("κ0, {m}"),
            COLOURS[i],
        );
        add_branch(
            &mut ya,
            &b,
            true,
            &format!("G = {g}"),
            &format!("ỹ(1), {m}"),
            COLOURS[i],
        );
    }
    Ok(Figure {
        name: "sifig1".into(),
        title: "SI Fig. 1: global regime θ″ = G(1 − s) cos θ, θ′(1) = α".into(),
        notes: vec!["chosen: G ∈ [0, 10], α ∈ [0, 10]".into()],
        panels: vec![kg, yg, ka, ya],
        columns: 2,
    })
}
