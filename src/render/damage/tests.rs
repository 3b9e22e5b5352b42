//! Frames drawn again only where their tiles changed, against the same frames drawn
//! whole, both by the reference rasteriser (`render::reference`).

use super::*;
use crate::render::reference::{CLEAR, H, W, paint, paint_onto, plot, screen, tessellate};
use crate::render::solid_fill::{MIN_PIXELS, lift_solid_rects};
use egui::epaint::{
    ClippedShape, Color32, CornerRadius, Mesh, Pos2, Rect, RectShape, Shape, Stroke,
};

/// A frame like a render's at step `t`: a plot with a marker moving along its curve, a
/// legend box that changes corner half way, and a "rod" polyline that bends with `t`.
fn scene(t: f32) -> Vec<ClippedShape> {
    let rect = Rect::from_min_max(Pos2::new(8.0, 8.0), Pos2::new(180.0, 150.0));
    let mut shapes = plot(rect, 2, true);
    let x = rect.min.x + rect.width() * t / 10.0;
    shapes.push(ClippedShape::new(
        rect,
        Shape::circle_filled(
            Pos2::new(x, 70.0 + 20.0 * t.sin()),
            4.0,
            Color32::DARK_GREEN,
        ),
    ));
    let legend = if t < 5.0 {
        Rect::from_min_size(Pos2::new(12.0, 12.0), egui::vec2(40.0, 20.0))
    } else {
        Rect::from_min_size(Pos2::new(130.0, 12.0), egui::vec2(40.0, 20.0))
    };
    shapes.push(ClippedShape::new(
        rect,
        RectShape::filled(legend, CornerRadius::same(2), Color32::from_gray(240)),
    ));
    let rod = (0..30)
        .map(|i| {
            let s = i as f32 / 29.0;
            Pos2::new(200.0 + 100.0 * s, 60.0 + 0.02 * t * (100.0 * s).powi(2))
        })
        .collect();
    shapes.push(ClippedShape::new(
        screen(),
        Shape::line(rod, Stroke::new(4.0, Color32::from_rgb(200, 60, 40))),
    ));
    shapes
}

/// Draws `next` over the frame `prev` (which shows `before`) only where tiles changed,
/// with or without the solid-fill shortcut; returns the pixels repainted.
fn redraw(
    prev: &mut [[u8; 4]],
    before: &[ClippedPrimitive],
    next: Vec<ClippedPrimitive>,
    lift: bool,
) -> u64 {
    let size = [W, H];
    let areas = TileHashes::of(&next, 1.0, size, &[])
        .changed_since(&TileHashes::of(before, 1.0, size, &[]), size);
    let (prims, fills) = if lift {
        lift_solid_rects(next, 1.0, size, MIN_PIXELS, u64::MAX)
    } else {
        (next, Vec::new())
    };
    let blocks = area_fills(&areas, &fills, CLEAR);
    paint_onto(prev, &restrict(&prims, 1.0, size, &areas), &blocks, 1.0);
    areas.iter().map(Block::pixels).sum()
}

fn first_difference(a: &[[u8; 4]], b: &[[u8; 4]]) -> Option<(u32, u32)> {
    (0..a.len())
        .find(|&i| a[i] != b[i])
        .map(|i| (i as u32 % W, i as u32 / W))
}

#[test]
fn frames_drawn_only_where_they_changed_equal_frames_drawn_whole() {
    for lift in [false, true] {
        let mut before = tessellate(scene(0.0), 1.0, true);
        let mut frame = paint(&before, &[], 1.0);
        let mut repainted = 0;
        for step in 1..=10 {
            let next = tessellate(scene(step as f32), 1.0, true);
            let whole = paint(&next, &[], 1.0);
            repainted += redraw(&mut frame, &before, next.clone(), lift);
            assert_eq!(
                first_difference(&frame, &whole),
                None,
                "step {step}, solid fills {lift}"
            );
            before = next;
        }
        // the grid, axes and most of the plot were not drawn again
        let share = repainted as f64 / (10.0 * f64::from(W * H));
        assert!(share < 0.5, "repainted {share:.2} of the frames");
        assert!(share > 0.05, "the changes were repainted ({share:.2})");
    }
}

#[test]
fn an_unchanged_frame_draws_nothing_and_a_removed_shape_is_painted_over() {
    let size = [W, H];
    let a = tessellate(scene(3.0), 1.0, true);
    let same =
        TileHashes::of(&a, 1.0, size, &[]).changed_since(&TileHashes::of(&a, 1.0, size, &[]), size);
    assert!(same.is_empty(), "{same:?}");
    // the rod taken away: its tiles are repainted in the clear colour
    let mut without = scene(3.0);
    without.pop();
    let b = tessellate(without, 1.0, true);
    let mut frame = paint(&a, &[], 1.0);
    redraw(&mut frame, &a, b.clone(), false);
    assert_eq!(first_difference(&frame, &paint(&b, &[], 1.0)), None);
    // a frame of another size has nothing in common with the last
    let bigger = TileHashes::of(&a, 1.0, [W + 64, H], &[]);
    assert_eq!(
        bigger
            .changed_since(&TileHashes::of(&a, 1.0, size, &[]), [W + 64, H])
            .len(),
        1
    );
}

#[test]
fn a_colour_change_alone_is_a_change() {
    // the same geometry in another colour (a branch turning unstable, say)
    let shape = |c: Color32| {
        vec![ClippedShape::new(
            screen(),
            Shape::line_segment(
                [Pos2::new(20.0, 200.0), Pos2::new(300.0, 210.0)],
                Stroke::new(2.0, c),
            ),
        )]
    };
    let a = tessellate(shape(Color32::RED), 1.0, true);
    let b = tessellate(shape(Color32::BLUE), 1.0, true);
    let mut frame = paint(&a, &[], 1.0);
    let repainted = redraw(&mut frame, &a, b.clone(), false);
    assert!(repainted > 0);
    assert_eq!(first_difference(&frame, &paint(&b, &[], 1.0)), None);
}

#[test]
fn overlapping_groups_merge_into_disjoint_rectangles() {
    // two L-shaped groups of changed tiles whose boxes overlap become one rectangle
    let cols = 8;
    let rows = 6;
    let before = TileHashes {
        cols,
        rows,
        hashes: vec![0; 48],
        forced: vec![false; 48],
    };
    let mut after = before.clone();
    for (x, y) in [(1, 1), (1, 2), (2, 2), (3, 1), (3, 0), (2, 0), (6, 5)] {
        after.hashes[(y * cols + x) as usize] = 1;
    }
    let rects = after.changed_since(&before, [8 * TILE as u32, 6 * TILE as u32]);
    for (i, a) in rects.iter().enumerate() {
        for b in &rects[i + 1..] {
            assert!(a.meet(b).is_empty(), "{a:?} and {b:?} overlap");
        }
    }
    let t = TILE;
    assert!(
        rects.contains(&Block {
            x0: t,
            y0: 0,
            x1: 4 * t,
            y1: 3 * t
        }),
        "{rects:?}"
    );
    assert!(
        rects.contains(&Block {
            x0: 6 * t,
            y0: 5 * t,
            x1: 7 * t,
            y1: 6 * t
        }),
        "{rects:?}"
    );
    assert_eq!(rects.len(), 2);
}

#[test]
fn triangles_sampling_changed_texels_are_drawn_again() {
    // two textured quads; a texture change under the first one's texels repaints its
    // tiles only, one beside both repaints nothing
    let quad = |x: f32, u: f32| {
        let mut m = Mesh::with_texture(TextureId::Managed(0));
        let r = Rect::from_min_size(Pos2::new(x, 40.0), egui::vec2(40.0, 40.0));
        let uv = Rect::from_min_size(Pos2::new(u, 0.0), egui::vec2(0.1, 0.1));
        m.add_rect_with_uv(r, uv, Color32::WHITE);
        ClippedPrimitive {
            clip_rect: screen(),
            primitive: Primitive::Mesh(m),
        }
    };
    let prims = vec![quad(20.0, 0.0), quad(200.0, 0.5)];
    let size = [W, H];
    let before = TileHashes::of(&prims, 1.0, size, &[]);
    let change = |u: f32| TexelChange {
        texture: TextureId::Managed(0),
        uv: Rect::from_min_size(Pos2::new(u, 0.05), egui::vec2(0.01, 0.01)),
    };
    let under_first =
        TileHashes::of(&prims, 1.0, size, &[change(0.02)]).changed_since(&before, size);
    assert_eq!(under_first.len(), 1, "{under_first:?}");
    assert!(
        under_first[0].x1 <= 96,
        "only the first quad's tiles: {under_first:?}"
    );
    let aside = TileHashes::of(&prims, 1.0, size, &[change(0.3)]).changed_since(&before, size);
    assert!(aside.is_empty(), "{aside:?}");
    let other = TexelChange {
        texture: TextureId::User(1),
        ..change(0.02)
    };
    assert!(
        TileHashes::of(&prims, 1.0, size, &[other])
            .changed_since(&before, size)
            .is_empty()
    );
}

#[test]
fn texel_changes_in_consecutive_frames_do_not_hide_a_change() {
    // a glyph-like quad that samples freshly changed texels in two frames running, with
    // a quad drawn after it in the same tile: the second frame must still draw its tile
    let frame = |u: f32, color: Color32| {
        let mut m = Mesh::with_texture(TextureId::Managed(0));
        let glyph = Rect::from_min_size(Pos2::new(40.0, 40.0), egui::vec2(8.0, 12.0));
        m.add_rect_with_uv(
            glyph,
            Rect::from_min_size(Pos2::new(u, 0.0), egui::vec2(0.01, 0.01)),
            color,
        );
        let after = Rect::from_min_size(Pos2::new(50.0, 40.0), egui::vec2(8.0, 12.0));
        m.add_rect_with_uv(
            after,
            Rect::from_min_size(Pos2::ZERO, egui::vec2(0.0, 0.0)),
            Color32::BLACK,
        );
        let change = TexelChange {
            texture: TextureId::Managed(0),
            uv: Rect::from_min_size(Pos2::new(u, 0.0), egui::vec2(0.01, 0.01)),
        };
        let prims = vec![ClippedPrimitive {
            clip_rect: screen(),
            primitive: Primitive::Mesh(m),
        }];
        (prims, change)
    };
    let size = [W, H];
    let (a, ca) = frame(0.2, Color32::RED);
    let (b, cb) = frame(0.4, Color32::BLUE);
    let before = TileHashes::of(&a, 1.0, size, &[ca]);
    let areas = TileHashes::of(&b, 1.0, size, &[cb]).changed_since(&before, size);
    let mut pixels = paint(&a, &[], 1.0);
    let blocks = area_fills(&areas, &[], CLEAR);
    paint_onto(&mut pixels, &restrict(&b, 1.0, size, &areas), &blocks, 1.0);
    assert_eq!(
        first_difference(&pixels, &paint(&b, &[], 1.0)),
        None,
        "{areas:?}"
    );
}
