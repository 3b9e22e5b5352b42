//! Branch plots (κ0 or ỹ(1) against the swept parameter: stable parts solid, unstable
//! dashed, jumps dotted, folds marked, the current state as a marker) and the profiles
//! θ, κ, S, m_a against s.

use super::colors::Palette;
use super::shape::ShapeView;
use crate::continuation::BranchPoint;
use egui::Ui;
use egui_plot::{Legend, Line, LineStyle, MarkerShape, Plot, PlotPoints, Points};

/// Which observable a branch plot shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observable {
    Kappa0,
    TipY,
}

impl Observable {
    pub fn of(self, p: &BranchPoint) -> f64 {
        match self {
            Observable::Kappa0 => p.kappa0,
            Observable::TipY => p.tip_y,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Observable::Kappa0 => "κ0",
            Observable::TipY => "y(1)",
        }
    }
}

/// Everything one branch plot shows.
pub struct BranchPlot<'a> {
    pub id: &'a str,
    pub points: &'a [BranchPoint],
    pub observable: Observable,
    pub x_label: &'a str,
    /// The current state (parameter, value).
    pub current: Option<[f64; 2]>,
    /// A reference curve drawn dashed (e.g. the linear prediction).
    pub reference: Option<(&'a str, Vec<[f64; 2]>)>,
    /// Points drawn as red crosses that are not equilibria (the replayed published
    /// iteration where it did not converge).
    pub not_equilibria: Option<(&'a str, Vec<[f64; 2]>)>,
    /// Keep this x-range visible (the whole path of a video).
    pub x_range: Option<(f64, f64)>,
    /// Keep this y-range visible (fixed axes across the frames of a video).
    pub y_range: Option<(f64, f64)>,
    pub size: Option<egui::Vec2>,
    pub interactive: bool,
    pub palette: Palette,
}

/// How the segment ending at point `i` is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Segment {
    Stable,
    Unstable,
    Jump,
}

fn segment(prev: &BranchPoint, p: &BranchPoint) -> Segment {
    if p.jump {
        Segment::Jump
    } else if prev.is_unstable() || p.is_unstable() {
        Segment::Unstable
    } else {
        Segment::Stable
    }
}

/// The corner of the plot whose quarter holds the fewest branch points (and not the
/// current marker), so that the legend hides neither the curve nor the marker.
fn emptiest_corner(plot: &BranchPlot<'_>) -> egui_plot::Corner {
    use egui_plot::Corner;
    let pts: Vec<[f64; 2]> = plot
        .points
        .iter()
        .filter(|p| p.converged)
        .map(|p| [p.value, plot.observable.of(p)])
        .chain(plot.current)
        .collect();
    let bounds = |i: usize, fixed: Option<(f64, f64)>| {
        let (lo, hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[i]), b.max(p[i]))
            });
        match fixed {
            Some((a, b)) => (lo.min(a), hi.max(b)),
            None => (lo, hi),
        }
    };
    let ((x0, x1), (y0, y1)) = (bounds(0, plot.x_range), bounds(1, plot.y_range));
    if !(x1 > x0 && y1 > y0) {
        return Corner::RightTop;
    }
    let count = |right: bool, top: bool| {
        pts.iter()
            .filter(|p| {
                let u = (p[0] - x0) / (x1 - x0);
                let v = (p[1] - y0) / (y1 - y0);
                (if right { u > 0.6 } else { u < 0.4 }) && (if top { v > 0.6 } else { v < 0.4 })
            })
            .count()
            + plot
                .current
                .filter(|c| {
                    let u = (c[0] - x0) / (x1 - x0);
                    let v = (c[1] - y0) / (y1 - y0);
                    (if right { u > 0.5 } else { u < 0.5 }) && (if top { v > 0.5 } else { v < 0.5 })
                })
                .map_or(0, |_| 1000)
    };
    [
        (Corner::RightTop, count(true, true)),
        (Corner::LeftTop, count(false, true)),
        (Corner::RightBottom, count(true, false)),
        (Corner::LeftBottom, count(false, false)),
    ]
    .into_iter()
    .min_by_key(|c| c.1)
    .map_or(Corner::RightTop, |c| c.0)
}

/// Draws the plot; returns the parameter value clicked, if any.
pub fn branch_plot(ui: &mut Ui, plot: &BranchPlot<'_>) -> Option<f64> {
    let obs = plot.observable;
    let mut p = Plot::new(plot.id)
        .x_axis_label(plot.x_label)
        .y_axis_label(obs.label())
        .allow_scroll(false)
        .allow_zoom(plot.interactive)
        .allow_drag(plot.interactive)
        .allow_boxed_zoom(plot.interactive)
        .legend(Legend::default().position(emptiest_corner(plot)));
    if let Some(size) = plot.size {
        p = p.width(size.x).height(size.y);
    }
    if let Some((a, b)) = plot.x_range {
        p = p.include_x(a).include_x(b);
    }
    if let Some((a, b)) = plot.y_range {
        p = p.include_y(a).include_y(b);
    }
    let pal = plot.palette;
    let response = p.show(ui, |pu| {
        if let Some((name, pts)) = &plot.reference {
            pu.line(
                Line::new(*name, PlotPoints::from(pts.clone()))
                    .color(pal.reference)
                    .style(LineStyle::Dashed { length: 8.0 })
                    .width(1.5),
            );
        }
        // runs of equal segment style between converged points
        let mut run: Vec<[f64; 2]> = Vec::new();
        let mut style = Segment::Stable;
        let mut prev: Option<&BranchPoint> = None;
        let flush = |pu: &mut egui_plot::PlotUi<'_>, run: &mut Vec<[f64; 2]>, style: Segment| {
            if run.len() >= 2 {
                let (name, color, ls, width) = match style {
                    Segment::Stable => ("stable", pal.branch, LineStyle::Solid, 2.0),
                    Segment::Unstable => (
                        "unstable",
                        pal.unstable,
                        LineStyle::Dashed { length: 6.0 },
                        1.8,
                    ),
                    Segment::Jump => ("jump", pal.jump, LineStyle::Dotted { spacing: 5.0 }, 1.5),
                };
                pu.line(
                    Line::new(name, PlotPoints::from(std::mem::take(run)))
                        .color(color)
                        .style(ls)
                        .width(width),
                );
            }
            run.clear();
        };
        for pt in plot.points {
            if !pt.converged {
                flush(pu, &mut run, style);
                prev = None;
                continue;
            }
            let xy = [pt.value, obs.of(pt)];
            if let Some(q) = prev {
                let s = segment(q, pt);
                if s != style || run.is_empty() {
                    flush(pu, &mut run, style);
                    run.push([q.value, obs.of(q)]);
                    style = s;
                }
                run.push(xy);
            } else {
                run.push(xy);
            }
            prev = Some(pt);
        }
        flush(pu, &mut run, style);
        let folds: Vec<[f64; 2]> = plot
            .points
            .iter()
            .filter(|p| p.fold)
            .map(|p| [p.value, obs.of(p)])
            .collect();
        if !folds.is_empty() {
            pu.points(
                Points::new("fold", PlotPoints::from(folds))
                    .shape(MarkerShape::Diamond)
                    .radius(5.0)
                    .color(pal.fold)
                    .filled(true),
            );
        }
        if let Some((name, pts)) = &plot.not_equilibria
            && !pts.is_empty()
        {
            pu.points(
                Points::new(*name, PlotPoints::from(pts.clone()))
                    .shape(MarkerShape::Cross)
                    .radius(5.0)
                    .color(pal.unstable),
            );
        }
        if let Some(c) = plot.current {
            pu.points(
                Points::new("current", PlotPoints::from(vec![c]))
                    .shape(MarkerShape::Circle)
                    .radius(6.0)
                    .color(pal.marker)
                    .filled(true),
            );
        }
        pu.pointer_coordinate()
    });
    if plot.interactive && response.response.clicked() {
        return response.inner.map(|p| p.x);
    }
    None
}

/// θ, κ, S and m_a against s.
pub fn profiles_plot(ui: &mut Ui, shape: &ShapeView, size: Option<egui::Vec2>) {
    let mut p = Plot::new("profiles")
        .x_axis_label("s")
        .legend(Legend::default());
    if let Some(size) = size {
        p = p.width(size.x).height(size.y);
    }
    p.show(ui, |pu| {
        for (name, v) in [
            ("θ", &shape.theta),
            ("κ", &shape.kappa),
            ("S", &shape.sensing),
            ("m_a", &shape.moment),
        ] {
            let pts: Vec<[f64; 2]> = shape
                .s
                .iter()
                .zip(v.iter())
                .map(|(&s, &y)| [s, y])
                .collect();
            pu.line(Line::new(name, PlotPoints::from(pts)).width(2.0));
        }
    });
}
