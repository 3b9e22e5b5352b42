//! What the offscreen renderer draws for one frame: the tessellated primitives after
//! the solid-fill and changed-tile shortcuts, the blocks it copies before drawing them,
//! and whether it draws over the last frame or clears first. Whenever a shortcut's
//! argument does not hold (a paint callback, a malformed mesh, a freed texture, another
//! clear colour, no last frame, copies too large for one buffer) the frame is drawn
//! whole.

use super::damage::{TexelChange, TileHashes, area_fills, restrict};
use super::pixels::{Block, padded_row};
use super::solid_fill::{MIN_PIXELS, SolidRect, lift_solid_rects};
use egui::epaint::{ClippedPrimitive, Primitive};
use egui::{Color32, Rect, TextureId, TextureOptions, TextureWrapMode, TexturesDelta};
use std::collections::HashMap;

/// Above this share of changed pixels a frame is drawn whole: as cheap, and no
/// primitive is cut into pieces.
pub const MAX_SHARE: f64 = 0.5;

/// One frame's drawing.
pub struct Plan {
    pub primitives: Vec<ClippedPrimitive>,
    /// Copied in order before the drawing (after the clear, or over the last frame).
    pub fills: Vec<SolidRect>,
    /// Whether the drawing goes over the last frame (only the changed areas).
    pub over_last: bool,
    /// Solid-fill blocks taken out of the rasteriser's work (in a frame drawn over the
    /// last, the pieces of them copied into its changed areas).
    pub lifted: usize,
    /// Share of the frame's pixels drawn.
    pub drawn_share: f64,
    tiles: Option<TileHashes>,
    clear: Color32,
}

/// Decides each frame's plan from what it knows of the frames before.
pub struct Planner {
    pub solid_fills: bool,
    pub incremental: bool,
    /// The device's largest buffer: the staging buffer of a frame's copies (the changed
    /// areas' clears, at most a frame, and the blocks' colour regions) must fit in it.
    max_buffer: u64,
    last: Option<(TileHashes, Color32)>,
    /// Sizes and options of the textures egui has set whole, to place its partial updates.
    textures: HashMap<TextureId, ([usize; 2], TextureOptions)>,
}

impl Planner {
    pub fn new(max_buffer: u64) -> Self {
        Self {
            solid_fills: true,
            incremental: true,
            max_buffer,
            last: None,
            textures: HashMap::new(),
        }
    }

    /// Forgets the last frame: the next is drawn whole.
    pub fn forget(&mut self) {
        self.last = None;
    }

    /// The plan for a `size` frame of `primitives` cleared to `clear`, with this frame's
    /// texture updates. The last frame is forgotten until `drawn` confirms this one.
    pub fn plan(
        &mut self,
        primitives: Vec<ClippedPrimitive>,
        textures: &TexturesDelta,
        clear: Color32,
        size: [u32; 2],
    ) -> Plan {
        let changes = texel_changes(textures, &mut self.textures);
        let last = self.last.take();
        let plain = primitives
            .iter()
            .all(|p| matches!(&p.primitive, Primitive::Mesh(m) if m.is_valid()));
        let clears = u64::from(padded_row(size[0])) * u64::from(size[1]);
        let shortcuts = plain && clears <= self.max_buffer;
        let tiles = (self.incremental && shortcuts)
            .then(|| TileHashes::of(&primitives, 1.0, size, &changes));
        let frame = f64::from(size[0]) * f64::from(size[1]);
        let areas = match (&tiles, last) {
            (Some(now), Some((before, was))) if was == clear && textures.free.is_empty() => {
                Some(now.changed_since(&before, size))
            }
            _ => None,
        }
        .filter(|a| a.iter().map(Block::pixels).sum::<u64>() as f64 <= MAX_SHARE * frame);
        let (primitives, blocks) = if self.solid_fills && shortcuts {
            lift_solid_rects(
                primitives,
                1.0,
                size,
                MIN_PIXELS,
                self.max_buffer.saturating_sub(clears),
            )
        } else {
            (primitives, Vec::new())
        };
        match areas {
            None => Plan {
                primitives,
                lifted: blocks.len(),
                fills: blocks,
                over_last: false,
                drawn_share: 1.0,
                tiles,
                clear,
            },
            Some(areas) => {
                let fills = area_fills(&areas, &blocks, [clear.r(), clear.g(), clear.b(), 255]);
                Plan {
                    primitives: restrict(&primitives, 1.0, size, &areas),
                    // the pieces of blocks copied into the areas (after one clear each)
                    lifted: fills.len() - areas.len(),
                    fills,
                    over_last: true,
                    drawn_share: areas.iter().map(Block::pixels).sum::<u64>() as f64 / frame,
                    tiles,
                    clear,
                }
            }
        }
    }

    /// The frame of `plan` is in the texture: the next may be drawn over it.
    pub fn drawn(&mut self, plan: Plan) {
        self.last = plan.tiles.map(|t| (t, plan.clear));
    }
}

/// The texels this frame's texture updates change, grown by a texel for the bilinear
/// filter, and to the end of the texture coordinates where a patch touches a clamped
/// edge (beyond it the edge texels are sampled). A texture set whole, one of unknown
/// size, one that wraps (a patch's texels recur across the coordinates), and a patch that
/// changes the texture's options (egui-wgpu then remakes its sampler) change everywhere.
/// Records the sizes and options of textures set whole and forgets freed ones.
pub fn texel_changes(
    textures: &TexturesDelta,
    known: &mut HashMap<TextureId, ([usize; 2], TextureOptions)>,
) -> Vec<TexelChange> {
    let mut changes = Vec::new();
    for (&texture, deltas) in &textures.set {
        for delta in deltas {
            let before = known.get(&texture).copied();
            let size = match (delta.pos, before) {
                (None, _) => delta.image.size(),
                (Some(_), Some((size, _))) => size,
                (Some(_), None) => [0, 0],
            };
            known.insert(texture, (size, delta.options));
            let same = before.is_some_and(|(_, o)| o == delta.options);
            let clamped = delta.options.wrap_mode == TextureWrapMode::ClampToEdge;
            let uv = match delta.pos {
                Some(pos) if same && clamped && size[0] > 0 && size[1] > 0 => {
                    patch_region(pos, delta.image.size(), size)
                }
                _ => Rect::EVERYTHING,
            };
            changes.push(TexelChange { texture, uv });
        }
    }
    for texture in &textures.free {
        known.remove(texture);
    }
    changes
}

/// The texture coordinates a `patch`-sized update at `pos` of a `size` texture can
/// change under bilinear sampling with clamping.
fn patch_region(pos: [usize; 2], patch: [usize; 2], size: [usize; 2]) -> Rect {
    let span = |k: usize| {
        let n = size[k] as f32;
        let lo = if pos[k] == 0 {
            f32::NEG_INFINITY
        } else {
            (pos[k] as f32 - 1.0) / n
        };
        let hi = if pos[k] + patch[k] >= size[k] {
            f32::INFINITY
        } else {
            (pos[k] + patch[k]) as f32 / n + 1.0 / n
        };
        (lo, hi)
    };
    let ((x0, x1), (y0, y1)) = (span(0), span(1));
    Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::epaint::ImageDelta;
    use egui::{ColorImage, TextureOptions};

    fn delta(size: [usize; 2], pos: Option<[usize; 2]>, options: TextureOptions) -> ImageDelta {
        let image = ColorImage::filled(size, Color32::WHITE);
        match pos {
            None => ImageDelta::full(image, options),
            Some(p) => ImageDelta::partial(p, image, options),
        }
    }

    #[test]
    fn texture_updates_become_the_texels_they_change() {
        let font = TextureId::Managed(0);
        let mut known = HashMap::new();
        let mut set = |d: ImageDelta| {
            let mut t = TexturesDelta::default();
            t.set.insert(font, vec![d].into());
            let c = texel_changes(&t, &mut known);
            t.clear();
            c[0].uv
        };
        let linear = TextureOptions::LINEAR;
        // a patch before the texture's size is known changes everywhere
        assert_eq!(set(delta([4, 4], Some([8, 8]), linear)), Rect::EVERYTHING);
        // set whole (1024 × 512): everywhere, and the size is kept
        assert_eq!(set(delta([1024, 512], None, linear)), Rect::EVERYTHING);
        // a 16 × 8 patch at (256, 128): texels 255…272 × 127…136 with the filter's reach
        let patch = set(delta([16, 8], Some([256, 128]), linear));
        let expected = Rect::from_min_max(
            egui::pos2(255.0 / 1024.0, 127.0 / 512.0),
            egui::pos2(273.0 / 1024.0, 137.0 / 512.0),
        );
        assert!(
            (patch.min - expected.min).length() < 1e-6
                && (patch.max - expected.max).length() < 1e-6,
            "{patch:?}"
        );
        // a patch on the left and bottom edges reaches every coordinate beyond them
        let edge = set(delta([16, 8], Some([0, 504]), linear));
        assert_eq!((edge.min.x, edge.max.y), (f32::NEG_INFINITY, f32::INFINITY));
        assert!(
            (edge.max.x - 17.0 / 1024.0).abs() < 1e-6 && (edge.min.y - 503.0 / 512.0).abs() < 1e-6
        );
        // a texture that repeats: its patch recurs, so it changes everywhere
        let wrapping = TextureOptions {
            wrap_mode: TextureWrapMode::Repeat,
            ..linear
        };
        assert_eq!(
            set(delta([16, 8], Some([256, 128]), wrapping)),
            Rect::EVERYTHING
        );
        // options changed by a patch (the sampler is remade): everywhere, once
        assert_eq!(
            set(delta([16, 8], Some([256, 128]), TextureOptions::NEAREST)),
            Rect::EVERYTHING
        );
        assert_ne!(
            set(delta([16, 8], Some([256, 128]), TextureOptions::NEAREST)),
            Rect::EVERYTHING
        );
    }

    #[test]
    fn frames_that_cannot_be_drawn_in_part_are_drawn_whole() {
        use crate::render::reference::{plot, tessellate};
        use egui::epaint::ClippedPrimitive;
        let prims = || {
            tessellate(
                plot(
                    Rect::from_min_max(egui::pos2(10.0, 10.0), egui::pos2(200.0, 150.0)),
                    2,
                    true,
                ),
                1.0,
                true,
            )
        };
        let size = [320, 240];
        let none = TexturesDelta::default();
        let mut planner = Planner::new(u64::MAX);
        let first = planner.plan(prims(), &none, Color32::GRAY, size);
        assert!(!first.over_last && first.lifted == 1);
        planner.drawn(first);
        let same = planner.plan(prims(), &none, Color32::GRAY, size);
        assert!(same.over_last && same.primitives.is_empty() && same.drawn_share == 0.0);
        planner.drawn(same);
        // another clear colour
        let other = planner.plan(prims(), &none, Color32::LIGHT_GRAY, size);
        assert!(!other.over_last);
        planner.drawn(other);
        // a freed texture
        let mut freed = TexturesDelta::default();
        freed.free.insert(TextureId::Managed(3));
        let after_free = planner.plan(prims(), &freed, Color32::LIGHT_GRAY, size);
        freed.clear();
        assert!(!after_free.over_last);
        planner.drawn(after_free);
        // a malformed mesh: neither shortcut
        let mut bad = prims();
        if let Primitive::Mesh(m) = &mut bad[0].primitive {
            m.indices.push(u32::MAX);
        }
        let malformed = planner.plan(bad, &none, Color32::LIGHT_GRAY, size);
        assert!(!malformed.over_last && malformed.lifted == 0);
        // a paint callback: whole, and nothing lifted
        let mut with_callback = prims();
        with_callback.push(ClippedPrimitive {
            clip_rect: Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(10.0, 10.0)),
            primitive: Primitive::Callback(egui::epaint::PaintCallback {
                rect: Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(10.0, 10.0)),
                callback: std::sync::Arc::new(()),
            }),
        });
        let callback = planner.plan(with_callback, &none, Color32::LIGHT_GRAY, size);
        assert!(!callback.over_last && callback.lifted == 0);
        // more than half the frame changed: whole
        let mut fresh = Planner::new(u64::MAX);
        let small_plot = fresh.plan(prims(), &none, Color32::GRAY, size);
        fresh.drawn(small_plot);
        let big = tessellate(
            plot(
                Rect::from_min_max(egui::pos2(2.0, 2.0), egui::pos2(318.0, 238.0)),
                2,
                true,
            ),
            1.0,
            true,
        );
        let changed = fresh.plan(big, &none, Color32::GRAY, size);
        assert!(!changed.over_last && changed.drawn_share == 1.0 && changed.lifted == 1);
        // a buffer too small for a frame's clears: neither shortcut, ever
        let mut small = Planner::new(1000);
        let p = small.plan(prims(), &none, Color32::GRAY, size);
        assert!(!p.over_last && p.lifted == 0);
        small.drawn(p);
        assert!(!small.plan(prims(), &none, Color32::GRAY, size).over_last);
    }

    #[test]
    fn blocks_share_the_buffer_with_the_clears_and_are_copied_into_changed_areas() {
        use crate::render::reference::{plot, screen, tessellate};
        use egui::epaint::{ClippedShape, RectShape};
        let background = Rect::from_min_max(egui::pos2(10.0, 10.0), egui::pos2(200.0, 150.0));
        let shapes = |marker: bool| {
            let mut s = plot(background, 2, true);
            if marker {
                let r = Rect::from_min_max(egui::pos2(60.0, 40.0), egui::pos2(66.0, 46.0));
                s.push(ClippedShape::new(
                    screen(),
                    RectShape::filled(r, 0, Color32::RED),
                ));
            }
            tessellate(s, 1.0, true)
        };
        let size = [320, 240];
        let none = TexturesDelta::default();
        let clears = u64::from(padded_row(320)) * 240;
        let mut whole = Planner::new(u64::MAX);
        let block = whole.plan(shapes(false), &none, Color32::GRAY, size).fills[0];
        let region = u64::from(padded_row(block.width)) * u64::from(block.height);
        // room for the clears and the block's region; one byte less (measured: a block
        // one row shorter, from fewer of the fan's triangles); the clears alone
        for (room, lifted) in [(clears + region, 1), (clears + region - 1, 1), (clears, 0)] {
            let mut planner = Planner::new(room);
            let first = planner.plan(shapes(false), &none, Color32::GRAY, size);
            assert_eq!(first.lifted, lifted, "room {room}: {:?}", first.fills);
            let staged: u64 = first
                .fills
                .iter()
                .map(|f| u64::from(padded_row(f.width)) * u64::from(f.height))
                .sum();
            assert!(clears + staged <= room, "room {room}: {:?}", first.fills);
            let full = first.fills.first() == Some(&block);
            assert_eq!(full, room == clears + region, "room {room}");
            let lifted_block = first.fills.first().copied();
            planner.drawn(first);
            // the marker changes a few tiles inside the plot: drawn over the last frame,
            // the block's piece under them copied (when there was room for it)
            let next = planner.plan(shapes(true), &none, Color32::GRAY, size);
            assert!(next.over_last && next.drawn_share < 0.1, "room {room}");
            assert_eq!(next.lifted, lifted, "room {room}");
            if let Some(b) = lifted_block {
                let piece = next.fills.last().unwrap();
                assert_eq!(piece.rgba, [255; 4]);
                assert!(piece.block().meet(&b.block()) == piece.block());
                assert!(piece.block().pixels() > 0 && piece.width < b.width);
            }
        }
    }
}
