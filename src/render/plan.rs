//! What the offscreen renderer draws for one frame: the tessellated primitives after
//! the solid-fill and changed-tile shortcuts, the blocks it copies before drawing them,
//! and whether it draws over the last frame or clears first. Whenever a shortcut's
//! argument does not hold (a paint callback, a malformed mesh, a freed texture, another
//! clear colour, no last frame, copies too large for one buffer) the frame is drawn
//! whole.

use super::damage::{TexelChange, TileHashes, area_fills, restrict};
use super::pixels::Block;
use super::solid_fill::{MIN_PIXELS, SolidRect, lift_solid_rects};
use egui::epaint::{ClippedPrimitive, Primitive};
use egui::{Color32, Rect, TextureId, TextureWrapMode, TexturesDelta};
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
    /// Solid-fill blocks taken out of the rasteriser's work.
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
    /// Whether the copies of a whole frame (area clears and blocks) fit the device's
    /// largest buffer; without that no shortcut is taken.
    copies_fit: bool,
    last: Option<(TileHashes, Color32)>,
    /// Sizes of the textures egui has set whole, to place its partial updates.
    texture_sizes: HashMap<TextureId, [usize; 2]>,
}

impl Planner {
    pub fn new(copies_fit: bool) -> Self {
        Self {
            solid_fills: true,
            incremental: true,
            copies_fit,
            last: None,
            texture_sizes: HashMap::new(),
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
        let changes = texel_changes(textures, &mut self.texture_sizes);
        let last = self.last.take();
        let plain = primitives
            .iter()
            .all(|p| matches!(&p.primitive, Primitive::Mesh(m) if m.is_valid()));
        let shortcuts = self.copies_fit && plain;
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
            lift_solid_rects(primitives, 1.0, size, MIN_PIXELS)
        } else {
            (primitives, Vec::new())
        };
        let lifted = blocks.len();
        match areas {
            None => Plan {
                primitives,
                fills: blocks,
                over_last: false,
                lifted,
                drawn_share: 1.0,
                tiles,
                clear,
            },
            Some(areas) => Plan {
                primitives: restrict(&primitives, 1.0, size, &areas),
                fills: area_fills(&areas, &blocks, [clear.r(), clear.g(), clear.b(), 255]),
                over_last: true,
                lifted,
                drawn_share: areas.iter().map(Block::pixels).sum::<u64>() as f64 / frame,
                tiles,
                clear,
            },
        }
    }

    /// The frame of `plan` is in the texture: the next may be drawn over it.
    pub fn drawn(&mut self, plan: Plan) {
        self.last = plan.tiles.map(|t| (t, plan.clear));
    }
}

/// The texels this frame's texture updates change, grown by a texel for the bilinear
/// filter. A texture set whole, one of unknown size, or one that wraps (where a patch's
/// texels recur across the texture coordinates) changes everywhere. Records the sizes of
/// textures set whole and forgets freed ones.
pub fn texel_changes(
    textures: &TexturesDelta,
    sizes: &mut HashMap<TextureId, [usize; 2]>,
) -> Vec<TexelChange> {
    let mut changes = Vec::new();
    for (&texture, deltas) in &textures.set {
        for delta in deltas {
            if delta.pos.is_none() {
                sizes.insert(texture, delta.image.size());
            }
            let clamped = delta.options.wrap_mode == TextureWrapMode::ClampToEdge;
            let uv = match (delta.pos, sizes.get(&texture)) {
                (Some(pos), Some(&[w, h])) if clamped && w > 0 && h > 0 => {
                    let [pw, ph] = delta.image.size();
                    let at = |x: usize, n: usize| x as f32 / n as f32;
                    Rect::from_min_max(
                        egui::pos2(at(pos[0], w), at(pos[1], h)),
                        egui::pos2(at(pos[0] + pw, w), at(pos[1] + ph, h)),
                    )
                    .expand2(egui::vec2(1.0 / w as f32, 1.0 / h as f32))
                }
                _ => Rect::EVERYTHING,
            };
            changes.push(TexelChange { texture, uv });
        }
    }
    for texture in &textures.free {
        sizes.remove(texture);
    }
    changes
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
        let mut sizes = HashMap::new();
        let mut set = |d: ImageDelta| {
            let mut t = TexturesDelta::default();
            t.set.insert(font, vec![d].into());
            let c = texel_changes(&t, &mut sizes);
            t.clear();
            c
        };
        // a patch before the texture's size is known changes everywhere
        let unknown = set(delta([4, 4], Some([8, 0]), TextureOptions::LINEAR));
        assert_eq!(unknown[0].uv, Rect::EVERYTHING);
        // set whole (1024 × 512): everywhere, and the size is kept
        assert_eq!(
            set(delta([1024, 512], None, TextureOptions::LINEAR))[0].uv,
            Rect::EVERYTHING
        );
        // a 16 × 8 patch at (256, 128): [0.25, 0.2656] × [0.25, 0.2656], grown by a texel
        let patch = set(delta([16, 8], Some([256, 128]), TextureOptions::LINEAR))[0].uv;
        let expected = Rect::from_min_max(
            egui::pos2(255.0 / 1024.0, 127.0 / 512.0),
            egui::pos2(273.0 / 1024.0, 137.0 / 512.0),
        );
        assert!(
            (patch.min - expected.min).length() < 1e-6
                && (patch.max - expected.max).length() < 1e-6,
            "{patch:?}"
        );
        // a texture that repeats: its patch recurs, so it changes everywhere
        let wrapping = TextureOptions {
            wrap_mode: TextureWrapMode::Repeat,
            ..TextureOptions::LINEAR
        };
        assert_eq!(
            set(delta([16, 8], Some([256, 128]), wrapping))[0].uv,
            Rect::EVERYTHING
        );
    }

    #[test]
    fn frames_that_cannot_be_drawn_in_part_are_drawn_whole() {
        use crate::render::reference::{plot, tessellate};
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
        let mut planner = Planner::new(true);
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
        // copies that would not fit one buffer: neither shortcut, ever
        let mut small = Planner::new(false);
        let p = small.plan(prims(), &none, Color32::GRAY, size);
        assert!(!p.over_last && p.lifted == 0);
        small.drawn(p);
        assert!(!small.plan(prims(), &none, Color32::GRAY, size).over_last);
    }
}
