//! Shape morphing drawn from plain data: the error landscape E(K, W) as a heat map (log
//! colour scale, colour bar, W*(K) line, marker and path), the achieved and target
//! shapes in equal aspect, and the two side by side as in the paper's SI video 4.

use super::colors::Palette;
use super::heat::{colour_bar, viridis};
use crate::morph::{Landscape, LandscapePoint, MorphSolution};
use egui::{Color32, ColorImage, Ui, Vec2, vec2};
use egui_plot::{
    Legend, Line, LineStyle, MarkerShape, Plot, PlotBounds, PlotImage, PlotPoint, PlotPoints,
    Points,
};

/// One morphing result, ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct MorphView {
    pub achieved: Vec<[f64; 2]>,
    pub target: Vec<[f64; 2]>,
    pub g: f64,
    pub k: f64,
    pub w: f64,
    pub wa: f64,
    pub error: f64,
    pub pinned: bool,
    pub converged: bool,
    pub resolved: bool,
    pub n: usize,
    /// The achieved shape passes through itself (not physical without contact).
    pub self_intersecting: bool,
}

impl MorphView {
    pub fn from_solution(sol: &MorphSolution, count: usize) -> Self {
        let ([achieved, target], error) = sol.curves(count);
        Self {
            achieved,
            target,
            g: sol.params.g,
            k: sol.params.k,
            w: sol.params.w,
            wa: sol.params.wa(),
            error,
            pinned: sol.params.tip == crate::morph::MorphTip::Pinned,
            converged: sol.converged,
            resolved: sol.resolved(),
            n: sol.n(),
            self_intersecting: sol.crossing().is_some(),
        }
    }

    /// One line: the point and its error, or what it is instead.
    pub fn caption(&self) -> String {
        let state = if !self.converged {
            "no equilibrium (Newton did not converge)".to_string()
        } else if !self.resolved {
            format!("E = {:.4e} UNDER-RESOLVED (N = {})", self.error, self.n)
        } else if self.self_intersecting {
            format!(
                "E = {:.4e}, PASSES THROUGH ITSELF (no contact in this model)",
                self.error
            )
        } else {
            format!("E = {:.4e}", self.error)
        };
        let tip = if self.pinned {
            ", tip pinned (external moment)"
        } else {
            ""
        };
        format!("K = {:.3}, W = {:.3}{tip}: {state}", self.k, self.w)
    }
}

/// The landscape on its grid; values arrive line by line (NaN: not yet, or unconverged).
#[derive(Debug, Clone, PartialEq)]
pub struct LandscapeView {
    pub k: Vec<f64>,
    pub w: Vec<f64>,
    /// `error[iw * k.len() + ik]`.
    pub error: Vec<f64>,
    /// Known points (a NaN that is known is an unconverged point).
    pub known: Vec<bool>,
    /// Points whose achieved shape passes through itself.
    pub crossing: Vec<[f64; 2]>,
    pub wstar: Vec<[f64; 2]>,
    pub fit: Option<String>,
    /// Changes whenever the values do (the texture is rebuilt then).
    pub version: u64,
}

/// Versions unique across every landscape view of the process (the texture cache keys
/// on them, so a new view never shows an older one's image).
fn next_version() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl LandscapeView {
    pub fn empty(k: Vec<f64>, w: Vec<f64>) -> Self {
        let n = k.len() * w.len();
        Self {
            k,
            w,
            error: vec![f64::NAN; n],
            known: vec![false; n],
            crossing: Vec::new(),
            wstar: Vec::new(),
            fit: None,
            version: next_version(),
        }
    }

    /// Stores one width's line of points.
    pub fn set_line(&mut self, iw: usize, line: &[LandscapePoint]) {
        let nk = self.k.len();
        for (ik, p) in line.iter().enumerate().take(nk) {
            self.error[iw * nk + ik] = if p.converged { p.error } else { f64::NAN };
            self.known[iw * nk + ik] = true;
            if p.self_intersecting {
                self.crossing.push([p.k, p.w]);
            }
        }
        self.version = next_version();
    }

    pub fn from_landscape(l: &Landscape) -> Self {
        let mut v = Self::empty(l.spec.k.values(), l.spec.w.values());
        let nk = v.k.len();
        for iw in 0..v.w.len() {
            v.set_line(iw, &l.points[iw * nk..(iw + 1) * nk]);
        }
        v.set_wstar(l);
        v
    }

    /// W*(K) and the fit's text from a finished landscape.
    pub fn set_wstar(&mut self, l: &Landscape) {
        self.wstar = l.wstar.iter().map(|w| [w.k, w.w_star]).collect();
        self.fit = l.fit.map(|f| {
            format!(
                "W* ≈ {:.3} (K − {:.3})^{:.2}  (rms log residual {:.1e})",
                f.c, f.k_star, f.zeta, f.residual
            )
        });
        self.version = next_version();
    }

    /// Fraction of the grid computed.
    pub fn progress(&self) -> f64 {
        self.known.iter().filter(|k| **k).count() as f64 / self.known.len().max(1) as f64
    }

    /// The colour scale's ends in log10 E: six decades below the largest value.
    pub fn log_range(&self) -> Option<(f64, f64)> {
        let logs = self
            .error
            .iter()
            .filter(|e| e.is_finite() && **e > 0.0)
            .map(|e| e.log10());
        let (lo, hi) = logs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        hi.is_finite()
            .then(|| (lo.max(hi - 6.0).min(hi - 1e-9), hi))
    }

    fn cell(&self) -> (f64, f64) {
        let step = |v: &[f64]| {
            if v.len() > 1 {
                (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
            } else {
                0.1
            }
        };
        (step(&self.k), step(&self.w))
    }

    /// Plot bounds: the grid cells, each centred on its value.
    fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let (dk, dw) = self.cell();
        let (k0, k1) = (self.k[0], *self.k.last().unwrap());
        let (w0, w1) = (self.w[0], *self.w.last().unwrap());
        (
            [k0 - 0.5 * dk, w0 - 0.5 * dw],
            [k1 + 0.5 * dk, w1 + 0.5 * dw],
        )
    }

    fn image(&self) -> ColorImage {
        let (nk, nw) = (self.k.len(), self.w.len());
        let range = self.log_range();
        let mut pixels = Vec::with_capacity(nk * nw);
        for row in 0..nw {
            let iw = nw - 1 - row; // image rows run top (largest W) to bottom
            for ik in 0..nk {
                let e = self.error[iw * nk + ik];
                pixels.push(match range {
                    Some((lo, hi)) if e.is_finite() && e > 0.0 => {
                        viridis((e.log10() - lo) / (hi - lo))
                    }
                    Some((_, _)) if e == 0.0 => viridis(0.0),
                    _ if self.known[iw * nk + ik] => Color32::from_rgb(255, 255, 255),
                    _ => Color32::from_gray(200),
                });
            }
        }
        ColorImage::new([nk, nw], pixels)
    }
}

/// What the heat map shows.
pub struct HeatMap<'a> {
    pub id: &'a str,
    pub view: &'a LandscapeView,
    pub marker: Option<[f64; 2]>,
    /// A path over the landscape (SI video 4), drawn as a thin line.
    pub path: &'a [[f64; 2]],
    pub size: Vec2,
    /// A click or drag reports the (K, W) under the pointer.
    pub interactive: bool,
    pub palette: Palette,
}

/// Draws the heat map with its colour bar; returns (K, W) under a click or drag.
pub fn heat_map(ui: &mut Ui, h: &HeatMap<'_>) -> Option<[f64; 2]> {
    let view = h.view;
    if view.k.is_empty() || view.w.is_empty() {
        return None;
    }
    let texture = super::heat::cached_texture(ui.ctx(), h.id, view.version, || view.image());
    let bar_w = 64.0;
    let plot_size = vec2((h.size.x - bar_w).max(80.0), h.size.y);
    let (lo, hi) = view.bounds();
    let mut picked = None;
    ui.horizontal_top(|ui| {
        let response = Plot::new(h.id)
            .width(plot_size.x)
            .height(plot_size.y)
            .x_axis_label("K (actuation gain)")
            .y_axis_label("W (kernel width)")
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .show_x(false)
            .show_y(false)
            .show_grid(false)
            .legend(Legend::default().position(egui_plot::Corner::RightTop))
            .show(ui, |pu| {
                pu.set_plot_bounds(PlotBounds::from_min_max(lo, hi));
                let centre = PlotPoint::new(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
                let size = vec2((hi[0] - lo[0]) as f32, (hi[1] - lo[1]) as f32);
                pu.image(PlotImage::new("", texture.id(), centre, size));
                if h.path.len() >= 2 {
                    pu.line(
                        Line::new("path", PlotPoints::from(h.path.to_vec()))
                            .color(Color32::from_rgb(255, 255, 255))
                            .style(LineStyle::Dashed { length: 6.0 })
                            .width(1.5),
                    );
                }
                if !view.crossing.is_empty() {
                    pu.points(
                        Points::new(
                            "passes through itself",
                            PlotPoints::from(view.crossing.clone()),
                        )
                        .shape(MarkerShape::Cross)
                        .radius(2.5)
                        .color(Color32::from_rgba_unmultiplied(255, 255, 255, 150)),
                    );
                }
                if view.wstar.len() >= 2 {
                    pu.line(
                        Line::new("W*(K)", PlotPoints::from(view.wstar.clone()))
                            .color(h.palette.fold)
                            .width(2.5),
                    );
                }
                if let Some(m) = h.marker {
                    pu.points(
                        Points::new("(K, W)", PlotPoints::from(vec![m]))
                            .shape(MarkerShape::Circle)
                            .radius(7.0)
                            .color(Color32::from_rgb(230, 30, 30))
                            .filled(true),
                    );
                }
                pu.pointer_coordinate()
            });
        let r = &response.response;
        if h.interactive && (r.clicked() || r.dragged()) && r.contains_pointer()
            || h.interactive && r.dragged()
        {
            picked = response.inner.map(|p| {
                let k = p.x.clamp(view.k[0], *view.k.last().unwrap());
                let w = p.y.clamp(view.w[0], *view.w.last().unwrap());
                [k, w]
            });
        }
        colour_bar(ui, "E", view.log_range(), true, vec2(bar_w, plot_size.y));
    });
    picked
}

/// The achieved and target centrelines in equal aspect, with a legend and the caption.
pub fn morph_shapes(ui: &mut Ui, id: &str, view: Option<&MorphView>, size: Vec2, palette: Palette) {
    let caption = view.map_or_else(|| "solving…".to_string(), MorphView::caption);
    ui.label(egui::RichText::new(caption).monospace());
    let size = vec2(size.x, (size.y - 24.0).max(60.0));
    let plot = Plot::new(id)
        .width(size.x)
        .height(size.y)
        .data_aspect(1.0)
        .x_axis_label("x / L")
        .y_axis_label("y / L")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .legend(Legend::default().position(egui_plot::Corner::LeftTop));
    plot.show(ui, |pu| {
        // fixed frame: the target's box with a margin (the achieved shape is near it,
        // or the plot says how far it is), the whole rod reach at most
        let frame = view.map_or(([-1.05, -1.05], [1.05, 1.05]), |v| {
            let (mut lo, mut hi) = ([0.0f64, 0.0f64], [0.0f64, 0.0f64]);
            for p in &v.target {
                for d in 0..2 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
            let pad = 0.3;
            (
                [(lo[0] - pad).max(-1.05), (lo[1] - pad).max(-1.05)],
                [(hi[0] + pad).min(1.05), (hi[1] + pad).min(1.05)],
            )
        });
        pu.set_plot_bounds(PlotBounds::from_min_max(frame.0, frame.1));
        let Some(v) = view else { return };
        pu.line(
            Line::new("target", PlotPoints::from(v.target.clone()))
                .color(palette.fold)
                .width(3.0),
        );
        if v.converged {
            let colour = if v.resolved && !v.self_intersecting {
                Color32::from_gray(70)
            } else {
                palette.unstable
            };
            pu.line(
                Line::new("achieved", PlotPoints::from(v.achieved.clone()))
                    .color(colour)
                    .width(3.0),
            );
        }
        pu.points(
            Points::new("", PlotPoints::from(vec![[0.0, 0.0]]))
                .shape(MarkerShape::Square)
                .radius(5.0)
                .color(palette.reference)
                .filled(true),
        );
    });
}

/// One frame of SI video 4.
pub struct MorphFrame<'a> {
    pub title: &'a str,
    pub landscape: &'a LandscapeView,
    pub marker: Option<[f64; 2]>,
    pub path: &'a [[f64; 2]],
    pub shape: Option<&'a MorphView>,
    pub palette: Palette,
}

/// The landscape with the marker on the left, the shapes on the right.
pub fn morph_frame(ui: &mut Ui, f: &MorphFrame<'_>) {
    let full = ui.available_size();
    let left_w = (full.x * 0.52).floor();
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            ui.set_width(left_w);
            ui.label(egui::RichText::new(f.title).strong());
            let fit = f.landscape.fit.clone().unwrap_or_default();
            ui.label(
                egui::RichText::new(format!("shape error E(K, W), log colour scale   {fit}"))
                    .small(),
            );
            heat_map(
                ui,
                &HeatMap {
                    id: "frame_landscape",
                    view: f.landscape,
                    marker: f.marker,
                    path: f.path,
                    size: vec2(left_w - 8.0, full.y - 56.0),
                    interactive: false,
                    palette: f.palette,
                },
            );
        });
        ui.vertical(|ui| {
            let size = ui.available_size();
            morph_shapes(
                ui,
                "frame_shapes",
                f.shape,
                vec2(size.x, size.y - 8.0),
                f.palette,
            );
        });
    });
}
