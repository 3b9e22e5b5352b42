//! The rod in equal aspect, in units of L: the clamp wall at the origin, a gravity arrow,
//! the centreline coloured by curvature or actuation moment (with a colour bar), the
//! kernel footprints along it, and the previous shape as a faint ghost.

use super::colors::{Palette, diverging};
use super::shape::ShapeView;
use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, Ui, Vec2, pos2, vec2};
use serde::{Deserialize, Serialize};

/// The width kept for the curvature colour bar at the right of the rod's panel.
pub(super) const COLOR_BAR_WIDTH: f32 = 56.0;

/// What colours the rod.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColorBy {
    #[default]
    Curvature,
    Moment,
}

/// How to draw the rod.
#[derive(Debug, Clone, Copy)]
pub struct RodStyle {
    pub color_by: ColorBy,
    /// Draw the shape grey (its solve did not converge).
    pub greyed: bool,
    pub show_footprint: bool,
    pub palette: Palette,
    /// Rod thickness in points.
    pub thickness: f32,
    /// Zoom to the shapes drawn (with a margin) instead of the whole reach of the rod.
    pub fit: bool,
    /// Axes in units of L with a grid.
    pub axes: bool,
}

impl Default for RodStyle {
    fn default() -> Self {
        Self {
            color_by: ColorBy::Curvature,
            greyed: false,
            show_footprint: true,
            palette: Palette::default(),
            thickness: 6.0,
            fit: false,
            axes: false,
        }
    }
}

/// The world rectangle around the shapes drawn, the clamp wall included, with a margin
/// and at least 0.6 L on a side.
fn fitted_world(
    shape: Option<&ShapeView>,
    ghost: Option<&ShapeView>,
    overlay: Option<(&[[f64; 2]], &str)>,
) -> Rect {
    let (mut lo, mut hi) = ([-0.05f64, -0.2f64], [0.05f64, 0.2f64]);
    let mut take = |x: f64, y: f64| {
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    };
    for s in shape.into_iter().chain(ghost) {
        for (&x, &y) in s.x.iter().zip(&s.y) {
            take(x, y);
        }
    }
    if let Some((pts, _)) = overlay {
        for p in pts {
            take(p[0], p[1]);
        }
    }
    let pad = 0.15 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(0.6);
    let (mut w, mut h) = (hi[0] - lo[0] + 2.0 * pad, hi[1] - lo[1] + 2.0 * pad);
    let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    w = w.max(0.6);
    h = h.max(0.6);
    Rect::from_center_size(pos2(cx as f32, cy as f32), vec2(w as f32, h as f32))
}

/// Grid lines and tick labels in units of L over the shown rectangle.
fn axes(
    painter: &egui::Painter,
    plot: Rect,
    scale: f32,
    to_screen: &dyn Fn(f64, f64) -> Pos2,
    grid: Color32,
    ink: Color32,
) {
    let origin = to_screen(0.0, 0.0);
    let x_of = |sx: f32| ((sx - origin.x) / scale) as f64;
    let y_of = |sy: f32| ((origin.y - sy) / scale) as f64;
    let (x0, x1) = (x_of(plot.min.x), x_of(plot.max.x));
    let (y0, y1) = (y_of(plot.max.y), y_of(plot.min.y));
    let span = (x1 - x0).max(y1 - y0);
    let step = if span > 2.0 {
        0.5
    } else if span > 0.8 {
        0.2
    } else {
        0.1
    };
    let faint = grid.gamma_multiply(0.35);
    let mut v = (x0 / step).ceil() * step;
    while v <= x1 {
        let p = to_screen(v, 0.0);
        painter.line_segment(
            [pos2(p.x, plot.min.y), pos2(p.x, plot.max.y)],
            Stroke::new(1.0, faint),
        );
        painter.text(
            pos2(p.x, plot.max.y + 4.0),
            Align2::CENTER_TOP,
            format!("{v:.1}"),
            FontId::proportional(11.0),
            ink,
        );
        v += step;
    }
    let mut v = (y0 / step).ceil() * step;
    while v <= y1 {
        let p = to_screen(0.0, v);
        painter.line_segment(
            [pos2(plot.min.x, p.y), pos2(plot.max.x, p.y)],
            Stroke::new(1.0, faint),
        );
        painter.text(
            pos2(plot.min.x - 4.0, p.y),
            Align2::RIGHT_CENTER,
            format!("{v:.1}"),
            FontId::proportional(11.0),
            ink,
        );
        v += step;
    }
    painter.text(
        pos2(plot.max.x - 4.0, plot.max.y + 16.0),
        Align2::RIGHT_TOP,
        "x/L",
        FontId::proportional(12.0),
        ink,
    );
    painter.text(
        pos2(plot.min.x - 40.0, plot.min.y + 2.0),
        Align2::LEFT_TOP,
        "y/L",
        FontId::proportional(12.0),
        ink,
    );
}

/// World window shown: the rod (length 1) stays inside whatever it does.
const WORLD: Rect = Rect {
    min: pos2(-1.1, -1.1),
    max: pos2(1.15, 1.1),
};

/// Paints into a `size` area of `ui` (the available space when `size` is None).
pub fn draw_rod(
    ui: &mut Ui,
    size: Option<Vec2>,
    shape: Option<&ShapeView>,
    ghost: Option<&ShapeView>,
    style: &RodStyle,
) {
    draw_rod_with(ui, size, shape, ghost, None, style);
}

/// [`draw_rod`] with a labelled overlay centreline (x, y points) drawn dashed in red — a
/// state that is not an equilibrium, such as the replayed published iteration.
pub fn draw_rod_with(
    ui: &mut Ui,
    size: Option<Vec2>,
    shape: Option<&ShapeView>,
    ghost: Option<&ShapeView>,
    overlay: Option<(&[[f64; 2]], &str)>,
    style: &RodStyle,
) {
    let size = size.unwrap_or_else(|| ui.available_size());
    let (response, painter) = ui.allocate_painter(size, Sense::hover());
    let rect = response.rect;
    let bar_width = COLOR_BAR_WIDTH;
    let mut plot_rect = Rect::from_min_max(rect.min, pos2(rect.max.x - bar_width, rect.max.y));
    if style.axes {
        // room for the tick labels
        plot_rect.min += vec2(44.0, 0.0);
        plot_rect.max -= vec2(0.0, 30.0);
    }
    let world = if style.fit {
        fitted_world(shape, ghost, overlay)
    } else {
        WORLD
    };
    let scale = (plot_rect.width() / world.width()).min(plot_rect.height() / world.height());
    let centre = plot_rect.center();
    let world_centre = world.center();
    let to_screen = |x: f64, y: f64| -> Pos2 {
        pos2(
            centre.x + (x as f32 - world_centre.x) * scale,
            centre.y - (y as f32 - world_centre.y) * scale,
        )
    };
    let visuals = ui.visuals().clone();
    let ink = visuals.text_color();
    let faint = visuals.weak_text_color();
    if style.axes {
        axes(&painter, plot_rect, scale, &to_screen, faint, ink);
    }
    // horizontal reference line y = 0
    painter.add(Shape::dashed_line(
        &[to_screen(0.0, 0.0), to_screen(1.1, 0.0)],
        Stroke::new(1.0, faint),
        6.0,
        4.0,
    ));
    // clamp wall with hatching
    let (top, bottom) = (to_screen(0.0, 0.18), to_screen(0.0, -0.18));
    painter.line_segment([top, bottom], Stroke::new(3.0, ink));
    let hatch = 0.045 * scale;
    let mut y = top.y;
    while y < bottom.y {
        painter.line_segment(
            [pos2(top.x, y), pos2(top.x - hatch, y + hatch)],
            Stroke::new(1.0, ink),
        );
        y += hatch * 0.8;
    }
    // gravity arrow, near the top-left corner of what is shown
    let (ax, ay) = if style.fit {
        let v = (
            plot_rect.width() / scale * 0.5,
            plot_rect.height() / scale * 0.5,
        );
        (
            world_centre.x as f64 - v.0 as f64 * 0.85,
            world_centre.y as f64 + v.1 as f64 * 0.8,
        )
    } else {
        (-0.85, 0.9)
    };
    let len = if style.fit {
        0.25 * (world.height() as f64).min(1.4)
    } else {
        0.35
    };
    let a0 = to_screen(ax, ay);
    let a1 = to_screen(ax, ay - len);
    painter.arrow(a0, a1 - a0, Stroke::new(2.0, ink));
    painter.text(
        a0 + vec2(10.0, 8.0),
        Align2::LEFT_TOP,
        "g",
        FontId::proportional(16.0),
        ink,
    );
    if let Some(g) = ghost {
        let pts: Vec<Pos2> =
            g.x.iter()
                .zip(&g.y)
                .map(|(&x, &y)| to_screen(x, y))
                .collect();
        painter.add(Shape::line(
            pts,
            Stroke::new(style.thickness * 0.6, faint.gamma_multiply(0.5)),
        ));
    }
    if let Some((pts, label)) = overlay
        && pts.len() >= 2
    {
        let screen: Vec<Pos2> = pts.iter().map(|p| to_screen(p[0], p[1])).collect();
        let red = style.palette.unstable;
        painter.extend(Shape::dashed_line(&screen, Stroke::new(2.0, red), 8.0, 5.0));
        let end = screen[screen.len() - 1];
        painter.text(
            end + vec2(8.0, 0.0),
            Align2::LEFT_CENTER,
            label,
            FontId::proportional(13.0),
            red,
        );
    }
    let Some(shape) = shape else {
        painter.text(
            plot_rect.center(),
            Align2::CENTER_CENTER,
            "no equilibrium yet",
            FontId::proportional(16.0),
            faint,
        );
        return;
    };
    let field = match style.color_by {
        ColorBy::Curvature => &shape.kappa,
        ColorBy::Moment => &shape.moment,
    };
    let range = field.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    if style.show_footprint {
        footprint(&painter, shape, &to_screen, style);
    }
    let pts: Vec<Pos2> = shape
        .x
        .iter()
        .zip(&shape.y)
        .map(|(&x, &y)| to_screen(x, y))
        .collect();
    let colors: Vec<Color32> = field
        .iter()
        .map(|v| {
            if style.greyed {
                faint
            } else {
                diverging(v / range)
            }
        })
        .collect();
    painter.add(Shape::mesh(ribbon(&pts, &colors, style.thickness)));
    painter.circle_filled(pts[0], style.thickness * 0.5, colors[0]);
    if let Some(tip) = pts.last() {
        painter.circle_stroke(*tip, style.thickness * 0.9, Stroke::new(1.5, ink));
    }
    let warn = Color32::from_rgb(220, 40, 40);
    // (text, colour): warnings in red, plain facts in ink
    let mut notes: Vec<(String, Color32)> = Vec::new();
    if shape.params.wall && shape.params.h > 0.0 {
        // the clamp's wall x = 0, hatched on its solid side
        let (top, bottom) = (to_screen(0.0, 1.2), to_screen(0.0, -1.2));
        painter.line_segment([top, bottom], Stroke::new(2.0, ink));
        let mut y = top.y;
        while y < bottom.y {
            painter.line_segment(
                [pos2(top.x, y), pos2(top.x - 8.0, y + 8.0)],
                Stroke::new(1.0, faint),
            );
            y += 12.0;
        }
    }
    if let Some(c) = &shape.contact {
        draw_contact(&painter, c, &to_screen, style, ink);
        notes.push(if c.penetrating() {
            (
                format!(
                    "penetrates {:.1} % of h: the penalty, not the rod, holds it",
                    100.0 * c.penetration / c.h
                ),
                warn,
            )
        } else {
            (
                format!(
                    "rests on itself: contact force {:.3} (h = {})",
                    c.force(),
                    c.h
                ),
                ink,
            )
        });
    }
    if let Some(c) = shape.crossing {
        let p = to_screen(c.x, c.y);
        let r = style.thickness * 1.6;
        painter.circle_stroke(p, r, Stroke::new(2.5, warn));
        painter.line_segment([p - vec2(r, r), p + vec2(r, r)], Stroke::new(2.0, warn));
        painter.line_segment([p + vec2(-r, r), p + vec2(r, -r)], Stroke::new(2.0, warn));
        notes.push((
            if shape.params.h > 0.0 {
                "passes through itself — through the contact penalty".into()
            } else {
                "passes through itself — contact is off (h = 0)".into()
            },
            warn,
        ));
    }
    if !shape.resolved {
        let note = match shape.grid_change {
            Some(d) => format!(
                "under-resolved at N = {} (changes by {d:.1e} on finer grids)",
                shape.n
            ),
            None => format!("under-resolved at N = {}", shape.n),
        };
        notes.push((note, warn));
    }
    if shape.stable == Some(false) {
        notes.push(("unstable state".into(), warn));
    }
    for (i, (text, colour)) in notes.iter().enumerate() {
        painter.text(
            pos2(
                plot_rect.min.x + 10.0,
                plot_rect.max.y - 12.0 - 20.0 * i as f32,
            ),
            Align2::LEFT_BOTTOM,
            text,
            FontId::proportional(15.0),
            *colour,
        );
    }
    colour_bar(
        &painter,
        Rect::from_min_max(
            pos2(rect.max.x - bar_width + 8.0, rect.min.y + 30.0),
            pos2(rect.max.x - bar_width + 22.0, rect.max.y - 30.0),
        ),
        range,
        style,
        ink,
    );
}

/// Contact points (dots) and the force on each touching stretch (arrows, the longest
/// 48 px): equal and opposite on the two stretches of a self-contact.
fn draw_contact(
    painter: &egui::Painter,
    c: &crate::solver::ContactReport,
    to_screen: &dyn Fn(f64, f64) -> Pos2,
    style: &RodStyle,
    ink: Color32,
) {
    let colour = style.palette.contact;
    let largest = c
        .zones
        .iter()
        .map(|z| z.fx.hypot(z.fy))
        .fold(0.0f64, f64::max);
    for z in &c.zones {
        let p = to_screen(z.x, z.y);
        painter.circle_filled(p, style.thickness * 0.7, colour);
        painter.circle_stroke(p, style.thickness * 0.7, Stroke::new(1.0, ink));
        let f = z.fx.hypot(z.fy);
        if largest > 0.0 && f > 0.0 {
            let len = 48.0 * (f / largest) as f32;
            // screen y points down
            let dir = vec2(z.fx as f32, -z.fy as f32) / f as f32;
            painter.arrow(p, dir * len, Stroke::new(2.5, colour));
        }
    }
}

/// The arcs s ∈ [½ − W/2, ½ + W/2] over which one sensor (green) and one actuator
/// (orange) average, drawn as translucent bands along the rod.
fn footprint(
    painter: &egui::Painter,
    shape: &ShapeView,
    to_screen: &dyn Fn(f64, f64) -> Pos2,
    style: &RodStyle,
) {
    let p = &shape.params;
    if p.global {
        return;
    }
    for (w, color, width) in [
        (p.ws, style.palette.sensing, 4.0),
        (p.wa, style.palette.actuation, 2.6),
    ] {
        if w <= 0.0 {
            continue;
        }
        let (lo, hi) = ((0.5 - w / 2.0).max(0.0), (0.5 + w / 2.0).min(1.0));
        let pts: Vec<Pos2> = shape
            .s
            .iter()
            .zip(shape.x.iter().zip(&shape.y))
            .filter(|(s, _)| **s >= lo && **s <= hi)
            .map(|(_, (&x, &y))| to_screen(x, y))
            .collect();
        if pts.len() >= 2 {
            painter.add(Shape::line(
                pts,
                Stroke::new(style.thickness * width, color),
            ));
        }
    }
}

/// A ribbon of width `width` along `pts` with per-point colours and a one-pixel feathered
/// edge: one mesh instead of hundreds of stroked segments (much cheaper to rasterise on a
/// software renderer, and the colour varies smoothly).
fn ribbon(pts: &[Pos2], colors: &[Color32], width: f32) -> egui::Mesh {
    let mut mesh = egui::Mesh::default();
    let n = pts.len();
    if n < 2 {
        return mesh;
    }
    let (inner, outer) = (0.5 * width - 0.5, 0.5 * width + 0.5);
    let clear = Color32::from_rgba_premultiplied(0, 0, 0, 0);
    for i in 0..n {
        let a = pts[i.saturating_sub(1)];
        let b = pts[(i + 1).min(n - 1)];
        let t = (b - a).normalized();
        let normal = vec2(-t.y, t.x);
        let c = colors[i];
        for (offset, color) in [(-outer, clear), (-inner, c), (inner, c), (outer, clear)] {
            mesh.colored_vertex(pts[i] + normal * offset, color);
        }
    }
    for i in 0..(n as u32 - 1) {
        let (p, q) = (4 * i, 4 * (i + 1));
        for k in 0..3 {
            mesh.add_triangle(p + k, p + k + 1, q + k);
            mesh.add_triangle(p + k + 1, q + k + 1, q + k);
        }
    }
    mesh
}

fn colour_bar(painter: &egui::Painter, bar: Rect, range: f64, style: &RodStyle, ink: Color32) {
    let steps = 48;
    for k in 0..steps {
        let t0 = k as f32 / steps as f32;
        let t1 = (k + 1) as f32 / steps as f32;
        let r = Rect::from_min_max(
            pos2(bar.min.x, bar.min.y + t0 * bar.height()),
            pos2(bar.max.x, bar.min.y + t1 * bar.height()),
        );
        let value = 1.0 - 2.0 * (t0 + t1) as f64 / 2.0;
        painter.rect_filled(r, 0.0, diverging(value));
    }
    painter.rect_stroke(bar, 0.0, Stroke::new(1.0, ink), egui::StrokeKind::Outside);
    let font = FontId::proportional(12.0);
    let name = match style.color_by {
        ColorBy::Curvature => "κ",
        ColorBy::Moment => "m_a",
    };
    painter.text(
        pos2(bar.center().x, bar.min.y - 6.0),
        Align2::CENTER_BOTTOM,
        name,
        FontId::proportional(14.0),
        ink,
    );
    painter.text(
        pos2(bar.max.x + 3.0, bar.min.y),
        Align2::LEFT_CENTER,
        format!("{range:+.2}"),
        font.clone(),
        ink,
    );
    painter.text(
        pos2(bar.max.x + 3.0, bar.center().y),
        Align2::LEFT_CENTER,
        "0",
        font.clone(),
        ink,
    );
    painter.text(
        pos2(bar.max.x + 3.0, bar.max.y),
        Align2::LEFT_CENTER,
        format!("{:+.2}", -range),
        font,
        ink,
    );
}
