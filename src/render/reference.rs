//! A small reference rasteriser for the tests of the offscreen renderer's shortcuts:
//! pixel centres, a tie rule that gives a shared edge to exactly one triangle, scissors
//! as egui-wgpu rounds them, premultiplied blending into 8-bit pixels. Slow and plain, so
//! that a frame drawn with a shortcut can be compared with the frame drawn without.

use super::pixels::{cross, scissor};
use super::solid_fill::SolidRect;
use egui::epaint::{
    ClippedPrimitive, ClippedShape, Color32, Pos2, Primitive, Rect, RectShape, Shape, Stroke,
    StrokeKind, TessellationOptions, Tessellator,
};

pub const W: u32 = 320;
pub const H: u32 = 240;

/// The clear colour of the reference frames.
pub const CLEAR: [u8; 4] = [200, 200, 200, 255];

/// Whether a pixel centre on edge a → b (of a triangle oriented so that inside is
/// positive) belongs to it: of two triangles sharing the edge exactly one takes it.
fn takes_edge(a: [f64; 2], b: [f64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    dy > 0.0 || (dy == 0.0 && dx < 0.0)
}

/// Paints the blocks, then the primitives, into a `W × H` frame cleared to `CLEAR`.
pub fn paint(prims: &[ClippedPrimitive], blocks: &[SolidRect], ppp: f32) -> Vec<[u8; 4]> {
    let mut frame = vec![CLEAR; (W * H) as usize];
    paint_onto(&mut frame, prims, blocks, ppp);
    frame
}

/// Paints the blocks, then the primitives, over `frame`.
pub fn paint_onto(
    frame: &mut [[u8; 4]],
    prims: &[ClippedPrimitive],
    blocks: &[SolidRect],
    ppp: f32,
) {
    for b in blocks {
        for y in b.y..b.y + b.height {
            for x in b.x..b.x + b.width {
                frame[(y * W + x) as usize] = b.rgba;
            }
        }
    }
    for prim in prims {
        let Primitive::Mesh(mesh) = &prim.primitive else {
            panic!("no callbacks here")
        };
        let s = scissor(prim.clip_rect, ppp, [W, H]);
        for t in mesh.indices.chunks(3) {
            let v = [t[0], t[1], t[2]].map(|i| mesh.vertices[i as usize]);
            let mut p = v.map(|v| [f64::from(v.pos.x * ppp), f64::from(v.pos.y * ppp)]);
            let mut c = v.map(|v| v.color.to_array().map(f64::from));
            let area = cross(p[0], p[1], p[2]);
            if area == 0.0 {
                continue;
            }
            if area < 0.0 {
                p.swap(1, 2);
                c.swap(1, 2);
            }
            let lo = |k: usize| p.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min);
            let hi = |k: usize| p.iter().map(|q| q[k]).fold(f64::NEG_INFINITY, f64::max);
            let x0 = (lo(0).floor() as i64).max(s.x0);
            let x1 = (hi(0).ceil() as i64).min(s.x1);
            let y0 = (lo(1).floor() as i64).max(s.y0);
            let y1 = (hi(1).ceil() as i64).min(s.y1);
            for y in y0..y1 {
                for x in x0..x1 {
                    let q = [x as f64 + 0.5, y as f64 + 0.5];
                    let e = [0, 1, 2].map(|i| cross(p[(i + 1) % 3], p[(i + 2) % 3], q));
                    let covered = (0..3).all(|i| {
                        e[i] > 0.0 || (e[i] == 0.0 && takes_edge(p[(i + 1) % 3], p[(i + 2) % 3]))
                    });
                    if !covered {
                        continue;
                    }
                    let total = e[0] + e[1] + e[2];
                    let src: [f64; 4] = std::array::from_fn(|k| {
                        (e[0] * c[0][k] + e[1] * c[1][k] + e[2] * c[2][k]) / total
                    });
                    let px = &mut frame[(y as u32 * W + x as u32) as usize];
                    let keep = 1.0 - src[3] / 255.0;
                    *px = std::array::from_fn(|k| {
                        (src[k] + f64::from(px[k]) * keep).round().clamp(0.0, 255.0) as u8
                    });
                }
            }
        }
    }
}

/// egui's tessellation of `shapes`, with or without feathering.
pub fn tessellate(shapes: Vec<ClippedShape>, ppp: f32, feathering: bool) -> Vec<ClippedPrimitive> {
    let options = TessellationOptions {
        feathering,
        ..TessellationOptions::default()
    };
    Tessellator::new(ppp, options, [64, 64], Vec::new()).tessellate_shapes(shapes)
}

/// The whole reference frame, as a clip rectangle.
pub fn screen() -> Rect {
    Rect::from_min_max(Pos2::ZERO, Pos2::new(W as f32, H as f32))
}

/// A plot as egui_plot draws one: a background (egui_plot's has corner radius 2 and a
/// stroke inside it, painted before the fill), clipped to itself, then grid lines and a
/// curve over it.
pub fn plot(rect: Rect, radius: u8, stroke: bool) -> Vec<ClippedShape> {
    let stroke = Stroke::new(if stroke { 1.0 } else { 0.0 }, Color32::from_gray(160));
    let mut shapes = vec![ClippedShape::new(
        rect,
        RectShape::new(rect, radius, Color32::WHITE, stroke, StrokeKind::Inside),
    )];
    for k in 1..6 {
        let x = rect.min.x + rect.width() * k as f32 / 6.0;
        shapes.push(ClippedShape::new(
            rect,
            Shape::line_segment(
                [Pos2::new(x, rect.min.y), Pos2::new(x, rect.max.y)],
                Stroke::new(1.0, Color32::from_black_alpha(40)),
            ),
        ));
    }
    let curve = (0..40)
        .map(|i| {
            let t = i as f32 / 39.0;
            Pos2::new(
                rect.min.x + t * rect.width(),
                rect.center().y + 0.3 * rect.height() * (6.0 * t).sin(),
            )
        })
        .collect();
    shapes.push(ClippedShape::new(
        rect,
        Shape::line(curve, Stroke::new(1.5, Color32::from_rgb(31, 119, 180))),
    ));
    shapes
}
