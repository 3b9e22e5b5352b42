//! The lifted frame against the unlifted one, both painted by a small reference
//! rasteriser (pixel centres, a top-left tie rule, scissors, premultiplied blending into
//! 8-bit pixels), on shapes tessellated by egui's own tessellator.

use super::*;
use egui::epaint::{
    ClippedShape, CornerRadius, RectShape, Shape, Stroke, StrokeKind, TessellationOptions,
    Tessellator,
};

const W: u32 = 320;
const H: u32 = 240;

fn tessellate(shapes: Vec<ClippedShape>, ppp: f32, feathering: bool) -> Vec<ClippedPrimitive> {
    let options = TessellationOptions {
        feathering,
        ..TessellationOptions::default()
    };
    Tessellator::new(ppp, options, [64, 64], Vec::new()).tessellate_shapes(shapes)
}

/// Whether a pixel centre on edge a → b (of a triangle oriented so that inside is
/// positive) belongs to it: of two triangles sharing the edge exactly one takes it.
fn takes_edge(a: [f64; 2], b: [f64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    dy > 0.0 || (dy == 0.0 && dx < 0.0)
}

/// Paints the blocks, then the primitives, into a frame cleared to grey.
fn paint(prims: &[ClippedPrimitive], blocks: &[SolidRect], ppp: f32) -> Vec<[u8; 4]> {
    let mut frame = vec![[200u8, 200, 200, 255]; (W * H) as usize];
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
            let bx = PixelBox::of(&p);
            let x0 = (bx.min[0].floor() as i64).max(s.x0);
            let x1 = (bx.max[0].ceil() as i64).min(s.x1);
            let y0 = (bx.min[1].floor() as i64).max(s.y0);
            let y1 = (bx.max[1].ceil() as i64).min(s.y1);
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
    frame
}

/// The frame painted with and without lifting; panics where they differ.
fn check(shapes: Vec<ClippedShape>, ppp: f32) -> Vec<SolidRect> {
    check_with(shapes, ppp, true)
}

fn check_with(shapes: Vec<ClippedShape>, ppp: f32, feathering: bool) -> Vec<SolidRect> {
    let prims = tessellate(shapes, ppp, feathering);
    let before = paint(&prims, &[], ppp);
    let (lifted, blocks) = lift_solid_rects(prims, ppp, [W, H], MIN_PIXELS);
    let after = paint(&lifted, &blocks, ppp);
    if let Some(i) = (0..before.len()).find(|&i| before[i] != after[i]) {
        panic!(
            "pixel ({}, {}) is {:?} lifted, {:?} not (blocks {blocks:?})",
            i as u32 % W,
            i as u32 / W,
            after[i],
            before[i]
        );
    }
    blocks
}

fn screen() -> Rect {
    Rect::from_min_max(Pos2::ZERO, Pos2::new(W as f32, H as f32))
}

/// A plot as egui_plot draws one: a background (egui_plot's has corner radius 2 and a
/// stroke inside it, painted before the fill), clipped to itself, then grid lines and a
/// curve over it.
fn plot(rect: Rect, radius: u8, stroke: bool) -> Vec<ClippedShape> {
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

#[test]
fn plots_are_painted_the_same_with_their_backgrounds_copied() {
    // fractional and whole positions, square and rounded corners, two pixel scales
    let mut lifted = 0;
    for (i, &(x, y, w, h, r)) in [
        (10.0, 12.0, 200.0, 100.0, 2),
        (10.3, 12.7, 181.4, 97.9, 2),
        (40.5, 30.5, 120.0, 150.0, 0),
        (5.0, 5.0, 300.0, 220.0, 8),
        (100.25, 60.75, 90.0, 90.0, 20),
    ]
    .iter()
    .enumerate()
    {
        for ppp in [1.0, 1.5] {
            // without feathering nothing is painted around the fill before it, so only
            // the corner test keeps a block inside rounded corners
            for (stroke, feathering) in [(true, true), (false, true), (false, false)] {
                let rect = Rect::from_min_size(Pos2::new(x, y), egui::vec2(w, h) / ppp);
                let blocks = check_with(plot(rect, r, stroke), ppp, feathering);
                lifted += blocks.len();
                assert!(blocks.len() <= 1, "case {i}: {blocks:?}");
            }
        }
    }
    // the test is not vacuous: all but the smallest (a 60 × 60 square at 1.5 pixels per
    // point, whose block is under 4096 pixels) are copied
    assert_eq!(lifted, 27, "backgrounds copied");
}

#[test]
fn a_scissor_cutting_the_background_keeps_the_cut() {
    // the clip rectangle ends inside the background: the block stops at the scissor and
    // the strips outside it are not drawn
    let rect = Rect::from_min_max(Pos2::new(20.0, 20.0), Pos2::new(300.0, 200.0));
    let clip = Rect::from_min_max(Pos2::new(0.0, 30.4), Pos2::new(250.6, 240.0));
    let mut shapes = plot(rect, 2, true);
    for s in &mut shapes {
        s.clip_rect = clip;
    }
    let blocks = check(shapes, 1.0);
    assert_eq!(blocks.len(), 1);
    let b = blocks[0];
    assert_eq!((b.y, b.x + b.width), (30, 251), "{b:?}");
}

#[test]
fn what_was_painted_before_keeps_its_place() {
    // a translucent shape painted before the background and reaching into it: the
    // background is not copied (copying would put it under the shape); one painted
    // before but outside, and one painted after over it, leave it copied
    let rect = Rect::from_min_max(Pos2::new(20.0, 20.0), Pos2::new(220.0, 180.0));
    let blob = |at: Pos2| {
        ClippedShape::new(
            screen(),
            Shape::circle_filled(at, 15.0, Color32::from_rgba_unmultiplied(200, 0, 0, 120)),
        )
    };
    let mut under = vec![blob(Pos2::new(100.0, 100.0))];
    under.extend(plot(rect, 2, true));
    assert!(check(under, 1.0).is_empty());
    let mut beside = vec![blob(Pos2::new(280.0, 100.0))];
    beside.extend(plot(rect, 2, true));
    beside.push(blob(Pos2::new(100.0, 100.0)));
    assert_eq!(check(beside, 1.0).len(), 1);
}

#[test]
fn translucent_small_and_textured_fills_stay_with_the_rasteriser() {
    let rect = Rect::from_min_max(Pos2::new(20.0, 20.0), Pos2::new(220.0, 180.0));
    let fill = |rect: Rect, color: Color32| {
        vec![ClippedShape::new(
            screen(),
            RectShape::filled(rect, CornerRadius::same(2), color),
        )]
    };
    assert!(
        check(
            fill(rect, Color32::from_rgba_unmultiplied(0, 0, 255, 128)),
            1.0
        )
        .is_empty()
    );
    let small = Rect::from_min_size(rect.min, egui::vec2(60.0, 60.0));
    assert!(check(fill(small, Color32::WHITE), 1.0).is_empty());
    assert_eq!(check(fill(rect, Color32::WHITE), 1.0).len(), 1);
    // the same fan with an image's texture, or another texel, is left alone
    for change in 0..2 {
        let mut prims = tessellate(fill(rect, Color32::WHITE), 1.0, true);
        if let Primitive::Mesh(m) = &mut prims[0].primitive {
            match change {
                0 => m.texture_id = TextureId::User(3),
                _ => m
                    .vertices
                    .iter_mut()
                    .for_each(|v| v.uv = Pos2::new(0.5, 0.5)),
            }
        }
        let (_, blocks) = lift_solid_rects(prims, 1.0, [W, H], MIN_PIXELS);
        assert!(blocks.is_empty(), "change {change}");
    }
}

#[test]
fn fans_that_are_not_convex_are_refused() {
    // a concave outline (an arrow head's notch) and a fan winding past a half turn
    let c = [0.0, 0.0];
    let concave = [c, [10.0, 0.0], [3.0, 3.0], [0.0, 10.0]];
    assert!(!convex_fan(&concave));
    let square = [c, [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
    assert!(convex_fan(&square));
    let past_half = [
        [5.0, 5.0],
        [10.0, 5.0],
        [5.0, 10.0],
        [0.0, 5.0],
        [5.0, 0.0],
        [9.0, 1.0],
    ];
    assert!(!convex_fan(&past_half));
}
