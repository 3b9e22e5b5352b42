//! The lifted frame against the unlifted one, both painted by the reference rasteriser
//! (`render::reference`), on shapes tessellated by egui's own tessellator.

use super::*;
use crate::render::pixels::padded_row;
use crate::render::reference::{H, W, paint, plot, screen, tessellate};
use egui::epaint::{ClippedShape, CornerRadius, Pos2, RectShape, Shape};

/// The frame painted with and without lifting; panics where they differ.
fn check(shapes: Vec<ClippedShape>, ppp: f32) -> Vec<SolidRect> {
    check_with(shapes, ppp, true)
}

fn check_with(shapes: Vec<ClippedShape>, ppp: f32, feathering: bool) -> Vec<SolidRect> {
    check_within(shapes, ppp, feathering, u64::MAX)
}

/// `check_with` with a staging budget of `budget` bytes.
fn check_within(
    shapes: Vec<ClippedShape>,
    ppp: f32,
    feathering: bool,
    budget: u64,
) -> Vec<SolidRect> {
    let prims = tessellate(shapes, ppp, feathering);
    let before = paint(&prims, &[], ppp);
    let (lifted, blocks) = lift_solid_rects(prims, ppp, [W, H], MIN_PIXELS, budget);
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
        let (_, blocks) = lift_solid_rects(prims, 1.0, [W, H], MIN_PIXELS, u64::MAX);
        assert!(blocks.is_empty(), "change {change}");
    }
}

#[test]
fn blocks_are_lifted_while_their_colour_regions_fit_the_budget() {
    let rect = |x: f32, y: f32, w: f32, h: f32, c: Color32| {
        let r = Rect::from_min_size(Pos2::new(x, y), egui::vec2(w, h));
        ClippedShape::new(screen(), RectShape::filled(r, CornerRadius::ZERO, c))
    };
    let blue = Color32::from_rgb(30, 60, 90);
    let pair = |second: Color32| {
        vec![
            rect(10.0, 10.0, 150.0, 100.0, Color32::WHITE),
            rect(10.0, 130.0, 120.0, 90.0, second),
        ]
    };
    let all = check_within(pair(blue), 1.0, true, u64::MAX);
    assert_eq!(all.len(), 2);
    let region = |b: &SolidRect| u64::from(padded_row(b.width)) * u64::from(b.height);
    let (first, second) = (region(&all[0]), region(&all[1]));
    // two colours: a region each, counted together
    assert_eq!(check_within(pair(blue), 1.0, true, first + second), all);
    assert_eq!(
        check_within(pair(blue), 1.0, true, first + second - 1),
        all[..1]
    );
    // one colour: the smaller block shares the larger one's region
    let white = check_within(pair(Color32::WHITE), 1.0, true, first);
    assert_eq!(white.len(), 2, "{white:?}");
    // too little for the first block: only the second, in a region of its own size
    let last = check_within(pair(Color32::WHITE), 1.0, true, first - 1);
    assert_eq!(last.len(), 1);
    assert_eq!(
        (last[0].width, last[0].height),
        (all[1].width, all[1].height)
    );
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
