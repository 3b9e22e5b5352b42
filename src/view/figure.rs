//! Draws a `figures::Figure`: its title and notes, then the panels on a grid, each an
//! egui_plot with its series (solid, dashed, dotted, markers), log axes where asked, and
//! heat maps with a colour bar and contour lines.

use super::heat::{cached_texture, colour_bar, viridis};
use crate::figures::{Figure, Heat, Panel, Style};
use egui::{Color32, ColorImage, RichText, Ui, Vec2, vec2};
use egui_plot::{
    Legend, Line, LineStyle, MarkerShape, Plot, PlotBounds, PlotImage, PlotPoint, PlotPoints,
    Points,
};

/// Text with the glyphs egui's default fonts lack replaced (the CSV keeps the originals).
pub fn plain(s: &str) -> String {
    s.replace("ỹ", "y")
        .replace("x̃", "x")
        .replace('∈', "in")
        .replace('″', "''")
        .replace('′', "'")
        .replace('→', "->")
        .replace('←', "<-")
        .replace("⁻¹", "^-1")
        .replace('‖', "|")
        .replace('∞', "inf")
        .replace('₀', "0")
}

/// The whole figure in the space `ui` offers.
pub fn draw_figure(ui: &mut Ui, fig: &Figure) {
    ui.label(RichText::new(plain(&fig.title)).strong().size(16.0));
    for n in &fig.notes {
        ui.label(RichText::new(plain(n)).small());
    }
    let full = ui.available_size();
    let cols = fig.columns.max(1);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let cell = vec2(
        (full.x / cols as f32 - 8.0).floor(),
        (full.y / rows as f32 - 8.0).floor(),
    );
    for r in 0..rows {
        ui.horizontal_top(|ui| {
            for c in 0..cols {
                let i = r * cols + c;
                if let Some(p) = fig.panels.get(i) {
                    ui.vertical(|ui| {
                        ui.set_width(cell.x);
                        panel(ui, &format!("{}_{i}", fig.name), p, cell);
                    });
                }
            }
        });
    }
}

fn colour(c: [u8; 3]) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}

fn transform(p: &Panel, pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    pts.iter()
        .filter(|[x, y]| (!p.log_x || *x > 0.0) && (!p.log_y || *y > 0.0))
        .map(|&[x, y]| {
            [
                if p.log_x { x.log10() } else { x },
                if p.log_y { y.log10() } else { y },
            ]
        })
        .collect()
}

fn panel(ui: &mut Ui, id: &str, p: &Panel, size: Vec2) {
    ui.label(RichText::new(plain(&p.title)).strong());
    let bar_w = if p.heat.is_some() { 70.0 } else { 0.0 };
    let plot_size = vec2(size.x - bar_w, size.y - 22.0);
    ui.horizontal_top(|ui| {
        let log_fmt = |mark: egui_plot::GridMark, _: &std::ops::RangeInclusive<f64>| {
            let v = mark.value;
            if (v - v.round()).abs() < 1e-9 {
                format!("1e{}", v.round() as i32)
            } else {
                String::new()
            }
        };
        let mut plot = Plot::new(id)
            .width(plot_size.x)
            .height(plot_size.y)
            .x_axis_label(plain(&p.x_label))
            .y_axis_label(plain(&p.y_label))
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .legend(Legend::default());
        if p.log_x {
            plot = plot.x_axis_formatter(log_fmt);
        }
        if p.log_y {
            plot = plot.y_axis_formatter(log_fmt);
        }
        if p.equal_aspect {
            plot = plot.data_aspect(1.0);
        }
        if p.heat.is_some() {
            plot = plot.show_grid(false);
        }
        plot.show(ui, |pu| {
            if let Some(h) = &p.heat {
                let (lo, hi) = heat_bounds(h);
                pu.set_plot_bounds(PlotBounds::from_min_max(lo, hi));
                let version = content_hash(h);
                let tex = cached_texture(pu.ctx(), id, version, || heat_image(h));
                let centre = PlotPoint::new(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
                let sz = vec2((hi[0] - lo[0]) as f32, (hi[1] - lo[1]) as f32);
                pu.image(PlotImage::new("", tex.id(), centre, sz));
                for (_, line) in &h.contours {
                    pu.line(
                        Line::new("", PlotPoints::from(line.clone()))
                            .color(Color32::from_gray(20))
                            .width(1.0),
                    );
                }
            }
            for s in &p.series {
                let pts = transform(p, &s.points);
                let c = colour(s.colour);
                match s.style {
                    Style::Markers => pu.points(
                        Points::new(plain(&s.label), PlotPoints::from(pts))
                            .shape(MarkerShape::Diamond)
                            .radius(4.0)
                            .color(c)
                            .filled(true),
                    ),
                    style => {
                        let ls = match style {
                            Style::Dashed => LineStyle::Dashed { length: 7.0 },
                            Style::Dotted => LineStyle::Dotted { spacing: 5.0 },
                            _ => LineStyle::Solid,
                        };
                        pu.line(
                            Line::new(plain(&s.label), PlotPoints::from(pts))
                                .color(c)
                                .style(ls)
                                .width(2.0),
                        );
                    }
                }
            }
        });
        if let Some(h) = &p.heat {
            colour_bar(
                ui,
                &plain(&h.label),
                z_range(h),
                false,
                vec2(bar_w, plot_size.y),
            );
        }
    });
}

fn heat_bounds(h: &Heat) -> ([f64; 2], [f64; 2]) {
    let step = |v: &[f64]| {
        if v.len() > 1 {
            (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
        } else {
            1.0
        }
    };
    let (dx, dy) = (step(&h.x), step(&h.y));
    (
        [h.x[0] - 0.5 * dx, h.y[0] - 0.5 * dy],
        [h.x[h.x.len() - 1] + 0.5 * dx, h.y[h.y.len() - 1] + 0.5 * dy],
    )
}

fn z_range(h: &Heat) -> Option<(f64, f64)> {
    let (lo, hi) =
        h.z.iter()
            .filter(|z| z.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| {
                (a.min(z), b.max(z))
            });
    (hi > lo).then_some((lo, hi))
}

fn heat_image(h: &Heat) -> ColorImage {
    let (nx, ny) = (h.x.len(), h.y.len());
    let range = z_range(h);
    let mut px = Vec::with_capacity(nx * ny);
    for row in 0..ny {
        let iy = ny - 1 - row;
        for ix in 0..nx {
            let z = h.z[iy * nx + ix];
            px.push(match range {
                Some((lo, hi)) if z.is_finite() => viridis((z - lo) / (hi - lo)),
                _ => Color32::from_gray(200),
            });
        }
    }
    ColorImage::new([nx, ny], px)
}

fn content_hash(h: &Heat) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut s = std::collections::hash_map::DefaultHasher::new();
    for v in h.z.iter().chain(&h.x).chain(&h.y) {
        v.to_bits().hash(&mut s);
    }
    s.finish()
}
