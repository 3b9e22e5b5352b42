//! One frame in the layout of the paper's videos: κ0 and ỹ(1) against the swept
//! parameter on the left, the rod in equal aspect on the right with a text box.

use super::plots::{BranchPlot, Observable, branch_plot};
use super::rod::{RodStyle, draw_rod};
use super::shape::ShapeView;
use crate::continuation::BranchPoint;
use egui::{Align2, FontId, Ui, vec2};

/// The data of one frame.
pub struct VideoFrame<'a> {
    pub title: &'a str,
    /// Name of the swept parameter (x-axis label).
    pub param: &'a str,
    /// The branch computed so far (up to the whole path).
    pub points: &'a [BranchPoint],
    pub current: Option<&'a BranchPoint>,
    pub shape: Option<&'a ShapeView>,
    pub ghost: Option<&'a ShapeView>,
    /// Dashed reference for ỹ(1) (e.g. the linear prediction), if any.
    pub tip_reference: Option<Vec<[f64; 2]>>,
    pub x_range: (f64, f64),
    /// Fixed y-ranges of the κ0 and ỹ(1) plots (the whole branch's), if any.
    pub y_ranges: Option<[(f64, f64); 2]>,
    pub rod: RodStyle,
}

/// Lays the frame out in the space `ui` offers.
pub fn video_frame(ui: &mut Ui, f: &VideoFrame<'_>) {
    let full = ui.available_size();
    let left_w = (full.x * 0.48).floor();
    let plot_h = ((full.y - 40.0) / 2.0 - 8.0).floor().max(60.0);
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            ui.set_width(left_w);
            ui.label(egui::RichText::new(f.title).strong());
            for (k, (id, obs)) in [
                ("frame_kappa0", Observable::Kappa0),
                ("frame_tip_y", Observable::TipY),
            ]
            .into_iter()
            .enumerate()
            {
                let current = f
                    .current
                    .filter(|p| p.converged)
                    .map(|p| [p.value, obs.of(p)]);
                let reference = match obs {
                    Observable::TipY => f.tip_reference.clone().map(|r| ("linear", r)),
                    Observable::Kappa0 => None,
                };
                branch_plot(
                    ui,
                    &BranchPlot {
                        id,
                        points: f.points,
                        observable: obs,
                        x_label: f.param,
                        current,
                        reference,
                        not_equilibria: None,
                        x_range: Some(f.x_range),
                        y_range: f.y_ranges.map(|r| r[k]),
                        size: Some(vec2(left_w - 8.0, plot_h)),
                        interactive: false,
                        palette: f.rod.palette,
                    },
                );
            }
        });
        ui.vertical(|ui| {
            let size = ui.available_size();
            let top = ui.cursor().min;
            draw_rod(ui, Some(size), f.shape, f.ghost, &f.rod);
            if let Some(p) = f.current {
                let text = if p.converged {
                    format!(
                        "{} = {:.4}\nκ0 = {:.4}\nỹ(1) = {:.4}",
                        f.param, p.value, p.kappa0, p.tip_y
                    )
                } else {
                    format!("{} = {:.4}\nno equilibrium", f.param, p.value)
                };
                value_box(ui, egui::Rect::from_min_size(top, size), 0.55, text);
            }
        });
    });
}

/// Values in a framed monospace box near the top of the rod's `panel`, its left edge at
/// the fraction `at` of the panel's width, moved left as far as it needs to stay clear
/// of the colour bar (a narrow frame used to cut the box off at the edge).
pub(super) fn value_box(ui: &Ui, panel: egui::Rect, at: f32, text: String) {
    let painter = ui.painter();
    let galley = painter.layout_no_wrap(text, FontId::monospace(15.0), ui.visuals().text_color());
    let right = panel.max.x - super::rod::COLOR_BAR_WIDTH - 6.0;
    let x = (panel.min.x + at * panel.width())
        .min(right - galley.size().x - 6.0)
        .max(panel.min.x + 6.0);
    let pos = egui::pos2(x, panel.min.y + 12.0);
    let rect = Align2::LEFT_TOP.anchor_size(pos, galley.size()).expand(6.0);
    painter.rect_filled(rect, 4.0, ui.visuals().extreme_bg_color);
    painter.rect_stroke(
        rect,
        4.0,
        ui.visuals().widgets.noninteractive.bg_stroke,
        egui::StrokeKind::Inside,
    );
    painter.galley(pos, galley, ui.visuals().text_color());
}
