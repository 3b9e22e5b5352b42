//! Turning continuation results into series: stable parts solid, unstable dashed, folds
//! as markers.

use super::data::{Panel, Style};
use crate::continuation::{
    ArclengthBounds, Branch, BranchPoint, SweepOptions, SweepParam, arclength,
};
use crate::model::{Params, Resolution};
use crate::solver::Solver;
use anyhow::Result;

/// κ0 or ỹ(1) of a point.
pub fn observable(p: &BranchPoint, tip: bool) -> f64 {
    if tip { p.tip_y } else { p.kappa0 }
}

/// A branch in `param` from `from` to `to` by pseudo-arclength (folds followed), with
/// stability, from rest at the first value.
pub fn branch(
    base: &Params,
    param: SweepParam,
    from: f64,
    to: f64,
    steps: usize,
) -> Result<Branch> {
    let mut solver = Solver::new(Resolution::Auto);
    let opts = SweepOptions {
        stability: true,
        // a figure draws the branch its bounds ask for, not one cut short by a guess
        stop_at_accumulating_folds: false,
        ..SweepOptions::default()
    };
    let bounds = ArclengthBounds {
        from,
        to,
        steps,
        max_points: 20 * steps,
    };
    Ok(arclength(
        &mut solver,
        base,
        param,
        bounds,
        None,
        &opts,
        &mut |_, _| {},
    )?)
}

/// Adds the branch to the panel: runs of stable points solid, unstable dashed, folds as
/// markers; `meaning` says what the series is.
pub fn add_branch(
    panel: &mut Panel,
    b: &Branch,
    tip: bool,
    label: &str,
    meaning: &str,
    colour: [u8; 3],
) {
    let mut runs: Vec<(bool, Vec<[f64; 2]>)> = Vec::new();
    let mut prev: Option<&BranchPoint> = None;
    for p in b.points.iter().filter(|p| p.converged) {
        let unstable = p.is_unstable();
        let xy = [p.value, observable(p, tip)];
        match runs.last_mut() {
            Some((u, pts)) if *u == unstable => pts.push(xy),
            _ => {
                let mut pts = Vec::new();
                if let Some(q) = prev {
                    pts.push([q.value, observable(q, tip)]);
                }
                pts.push(xy);
                runs.push((unstable, pts));
            }
        }
        prev = Some(p);
    }
    let count = |u: bool| runs.iter().filter(|r| r.0 == u).count();
    let (mut ns, mut nu) = (0, 0);
    let (total_s, total_u) = (count(false), count(true));
    for (unstable, pts) in runs {
        let (kind, n, total) = if unstable {
            nu += 1;
            ("unstable", nu, total_u)
        } else {
            ns += 1;
            ("stable", ns, total_s)
        };
        let name = if total > 1 {
            format!("{label} ({kind}, part {n})")
        } else if unstable {
            format!("{label} (unstable)")
        } else {
            label.to_string()
        };
        let style = if unstable {
            Style::Dashed
        } else {
            Style::Solid
        };
        panel.add(
            name,
            format!("{meaning}, {kind} equilibria"),
            pts,
            style,
            colour,
        );
    }
    let folds: Vec<[f64; 2]> = b
        .points
        .iter()
        .filter(|p| p.fold)
        .map(|p| [p.value, observable(p, tip)])
        .collect();
    if !folds.is_empty() {
        panel.add(
            format!("{label} folds"),
            format!("{meaning}: folds (limit points)"),
            folds,
            Style::Markers,
            colour,
        );
    }
}
