//! The rod in time, as drawn in frames and the window: κ0(t), ỹ(1)(t) and (where the
//! flow has one) E(t) on fixed axes with a marker at the current time, beside the rod.

use super::colors::Palette;
use super::rod::{RodStyle, draw_rod};
use super::shape::ShapeView;
use crate::dynamics::Sample;
use egui::Ui;
use egui_plot::{Line, MarkerShape, Plot, PlotPoints, Points};

/// One frame of a trajectory.
pub struct MotionFrame<'a> {
    pub title: &'a str,
    /// The whole trajectory (the curves), and the index of the current sample.
    pub samples: &'a [Sample],
    pub current: usize,
    pub shape: Option<&'a ShapeView>,
    /// What happened (e.g. "settled at t = 35.1 τ"), shown from the sample where it did.
    pub status: &'a str,
    /// The ramped parameter's name, when one moves.
    pub ramp: Option<&'a str>,
    pub rod: RodStyle,
}

/// What a time plot shows of a sample (None: not defined, e.g. E without a gradient).
type Observed = fn(&Sample) -> Option<f64>;

/// The time plots alone (also the window's small dynamics plot): κ0, ỹ(1) and E
/// against t, each `height` high, the current sample marked.
pub fn time_plots(
    ui: &mut Ui,
    id: &str,
    samples: &[Sample],
    current: Option<usize>,
    width: f32,
    height: f32,
    palette: Palette,
) {
    let t_max = samples.last().map_or(1.0, |s| s.t);
    let t_min = samples.first().map_or(0.0, |s| s.t);
    let series: [(&str, Observed); 3] = [
        ("κ0", |s| Some(s.kappa0)),
        ("y(1)", |s| Some(s.tip_y)),
        ("E", |s| s.energy),
    ];
    for (k, (name, get)) in series.into_iter().enumerate() {
        let pts: Vec<[f64; 2]> = samples
            .iter()
            .filter_map(|s| get(s).map(|v| [s.t, v]))
            .collect();
        if pts.is_empty() {
            continue;
        }
        Plot::new(format!("{id}_{k}"))
            .width(width)
            .height(height)
            .x_axis_label("t / τ")
            .y_axis_label(name)
            .allow_scroll(false)
            .allow_zoom(false)
            .allow_drag(false)
            .allow_boxed_zoom(false)
            .include_x(t_min)
            .include_x(t_max)
            .show(ui, |pu| {
                pu.line(
                    Line::new(name, PlotPoints::from(pts.clone()))
                        .width(2.0)
                        .color(palette.branch),
                );
                if let Some(c) = current
                    .and_then(|i| samples.get(i))
                    .and_then(|s| get(s).map(|v| [s.t, v]))
                {
                    pu.points(
                        Points::new("now", PlotPoints::from(vec![c]))
                            .shape(MarkerShape::Circle)
                            .radius(6.0)
                            .color(palette.marker)
                            .filled(true),
                    );
                }
            });
    }
}

/// Lays a motion frame out in the space `ui` offers.
pub fn motion_frame(ui: &mut Ui, f: &MotionFrame<'_>) {
    let full = ui.available_size();
    let left_w = (full.x * 0.42).floor();
    let plots = if f.samples.iter().any(|s| s.energy.is_some()) {
        3.0
    } else {
        2.0
    };
    let plot_h = ((full.y - 40.0) / plots - 8.0).floor().max(50.0);
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            ui.set_width(left_w);
            ui.label(egui::RichText::new(f.title).strong());
            time_plots(
                ui,
                "motion",
                f.samples,
                Some(f.current),
                left_w - 8.0,
                plot_h,
                f.rod.palette,
            );
        });
        ui.vertical(|ui| {
            let size = ui.available_size();
            let top = ui.cursor().min;
            draw_rod(ui, Some(size), f.shape, None, &f.rod);
            if let Some(s) = f.samples.get(f.current) {
                let mut text = format!(
                    "t = {:.2} τ\nκ0 = {:.4}\ny(1) = {:.4}",
                    s.t, s.kappa0, s.tip_y
                );
                if let Some(name) = f.ramp {
                    text += &format!("\n{name} = {:.4}", s.value);
                }
                if let Some(e) = s.energy {
                    text += &format!("\nE = {e:.5}");
                }
                if !s.resolved() {
                    text += &format!("\nUNDER-RESOLVED (tail {:.0e})", s.tail);
                }
                if !f.status.is_empty() {
                    text += &format!("\n{}", f.status);
                }
                super::frame::value_box(ui, egui::Rect::from_min_size(top, size), 0.5, text);
            }
        });
    });
}
