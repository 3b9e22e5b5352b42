//! A branch from `elastica sweep` as a figure: κ0 and ỹ(1) against the swept parameter,
//! stable solid, unstable dashed, jumps dotted and folds as markers, in the colours the
//! window draws branches with.

use super::branches::observable;
use super::data::{BRANCH_RGB, FOLD_RGB, Figure, JUMP_RGB, Panel, Style, UNSTABLE_RGB};
use crate::continuation::{Branch, BranchPoint};

/// The two panels of a swept branch, titled `title`.
pub fn sweep_figure(branch: &Branch, title: &str, notes: Vec<String>) -> Figure {
    let param = branch.param.to_string();
    let panels = [(false, "κ0"), (true, "ỹ(1)")]
        .into_iter()
        .map(|(tip, name)| {
            let mut panel = Panel::new(&format!("{name} against {param}"), &param, name);
            add_styled(&mut panel, &branch.points, tip);
            panel
        })
        .collect();
    Figure {
        name: "sweep".into(),
        title: title.into(),
        notes,
        panels,
        columns: 2,
    }
}

/// The converged points as runs of one stability (each run starts at the previous
/// point so the curve is unbroken), jumps as dotted segments, folds as markers.
fn add_styled(panel: &mut Panel, points: &[BranchPoint], tip: bool) {
    let xy = |p: &BranchPoint| [p.value, observable(p, tip)];
    let mut runs: Vec<(bool, Vec<[f64; 2]>)> = Vec::new();
    let mut jumps: Vec<[[f64; 2]; 2]> = Vec::new();
    let mut prev: Option<&BranchPoint> = None;
    for p in points.iter().filter(|p| p.converged) {
        let unstable = p.is_unstable();
        match (prev, runs.last_mut()) {
            (Some(q), _) if p.jump => {
                jumps.push([xy(q), xy(p)]);
                runs.push((unstable, vec![xy(p)]));
            }
            (_, Some((u, pts))) if *u == unstable => pts.push(xy(p)),
            (q, _) => {
                let mut pts: Vec<[f64; 2]> = q.map(xy).into_iter().collect();
                pts.push(xy(p));
                runs.push((unstable, pts));
            }
        }
        prev = Some(p);
    }
    for (unstable, pts) in runs {
        if unstable {
            panel.add(
                "unstable",
                "unstable equilibria",
                pts,
                Style::Dashed,
                UNSTABLE_RGB,
            );
        } else {
            panel.add(
                "stable",
                "stable (or unclassified) equilibria",
                pts,
                Style::Solid,
                BRANCH_RGB,
            );
        }
    }
    for seg in jumps {
        panel.add(
            "jump",
            "a jump off an ended branch",
            seg.to_vec(),
            Style::Dotted,
            JUMP_RGB,
        );
    }
    let folds: Vec<[f64; 2]> = points.iter().filter(|p| p.fold).map(xy).collect();
    if !folds.is_empty() {
        panel.add(
            "fold",
            "folds (limit points)",
            folds,
            Style::Markers,
            FOLD_RGB,
        );
    }
}
