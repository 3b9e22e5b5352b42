//! Which pixels of a frame can differ from the frame before, so that only those are
//! drawn again: consecutive frames of a render share most of their drawing (a plot's
//! grid, axes, labels and branch), and a software rasteriser pays for every line of it.
//!
//! The frame is cut into square tiles. Each tile keeps a hash of the ordered list of
//! triangles whose pixel box (grown by one to two pixels, cut to the triangle's scissor)
//! meets it: their vertices, scissor and texture. A tile whose hash is unchanged is
//! painted by the same triangles in the same order over the same clear colour, so its
//! pixels are those already in the frame, unless one of those triangles samples texels
//! that changed (egui adds glyphs to its font atlas as new text appears): the tiles of
//! every triangle whose texture box meets a changed region (`plan::texel_changes`) are
//! drawn again whatever their hash. The changed tiles are gathered into disjoint
//! rectangles; inside them the frame is cleared and drawn again with every triangle that
//! reaches them, each under its own scissor cut to the rectangle, so every pixel there
//! is rasterised exactly as in a full drawing.

use super::pixels::{Block, scissor, sub_mesh};
use super::solid_fill::SolidRect;
use egui::epaint::{ClippedPrimitive, Mesh, Primitive, Rect, TextureId};

/// A changed part of a texture, in texture coordinates (0…1), grown by a texel.
#[derive(Clone, Copy, Debug)]
pub struct TexelChange {
    pub texture: TextureId,
    pub uv: Rect,
}

/// Tile edge in pixels.
pub const TILE: i64 = 32;
/// More separate groups of changed tiles than this are drawn as one rectangle (the
/// merging below is quadratic in their number).
const MAX_GROUPS: usize = 32;

/// Per-tile hashes of one frame's drawing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TileHashes {
    cols: i64,
    rows: i64,
    hashes: Vec<u64>,
    /// Tiles to draw again whatever their hash: something on them samples changed
    /// texels, or is a callback.
    forced: Vec<bool>,
}

/// splitmix64's finaliser: every input bit reaches every output bit.
fn mix(h: u64, v: u64) -> u64 {
    let mut z = (h ^ v).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The pixels a triangle of `mesh` can touch: its box grown by one to two pixels
/// (rounding and the rasteriser's sub-pixel snapping stay inside; truncation instead of
/// floor and ceiling keeps it cheap), cut to the scissor; a triangle
/// that cannot be read (an index past the vertices, a coordinate not finite) counts as
/// reaching its whole scissor.
fn reach(mesh: &Mesh, k: usize, ppp: f32, scissor: &Block) -> Block {
    let mut b = Block {
        x0: i64::MAX,
        y0: i64::MAX,
        x1: i64::MIN,
        y1: i64::MIN,
    };
    for &i in &mesh.indices[3 * k..3 * k + 3] {
        let Some(v) = mesh.vertices.get(i as usize) else {
            return *scissor;
        };
        let (x, y) = (v.pos.x * ppp, v.pos.y * ppp);
        if !(x.is_finite() && y.is_finite()) {
            return *scissor;
        }
        // trunc(v) − 2 ≤ floor(v) − 1 and trunc(v) + 2 ≥ ceil(v) + 1 for every finite v
        let (xi, yi) = (x as i64, y as i64);
        b.x0 = b.x0.min(xi.saturating_sub(2));
        b.y0 = b.y0.min(yi.saturating_sub(2));
        b.x1 = b.x1.max(xi.saturating_add(2));
        b.y1 = b.y1.max(yi.saturating_add(2));
    }
    b.meet(scissor)
}

/// Whether triangle `k` of `mesh` samples texture coordinates in one of `regions`.
fn samples(mesh: &Mesh, k: usize, regions: &[Rect]) -> bool {
    let uv: Option<Vec<egui::Pos2>> = mesh.indices[3 * k..3 * k + 3]
        .iter()
        .map(|&i| mesh.vertices.get(i as usize).map(|v| v.uv))
        .collect();
    let Some(uv) = uv else {
        return true;
    };
    let b = Rect::from_points(&uv);
    // closed boxes: a triangle touching a changed region's edge samples it
    regions.iter().any(|r| {
        !(b.max.x < r.min.x || b.min.x > r.max.x || b.max.y < r.min.y || b.min.y > r.max.y)
    })
}

/// A texture's id as one word for the hash (managed and user ids apart).
fn texture_word(id: TextureId) -> u64 {
    match id {
        TextureId::Managed(n) => n.wrapping_mul(2),
        TextureId::User(n) => n.wrapping_mul(2) | 1,
    }
}

impl TileHashes {
    /// The tiles of a `size` frame and the hash of what is drawn on each, with the
    /// tiles of triangles that sample a texel in `changes` marked as changed.
    pub fn of(
        primitives: &[ClippedPrimitive],
        ppp: f32,
        size: [u32; 2],
        changes: &[TexelChange],
    ) -> Self {
        let cols = (i64::from(size[0]) + TILE - 1) / TILE;
        let rows = (i64::from(size[1]) + TILE - 1) / TILE;
        let mut tiles = Self {
            cols,
            rows,
            hashes: vec![0; (cols * rows) as usize],
            forced: vec![false; (cols * rows) as usize],
        };
        for prim in primitives {
            let s = scissor(prim.clip_rect, ppp, size);
            let clip = [s.x0, s.y0, s.x1, s.y1]
                .into_iter()
                .fold(0, |h, v| mix(h, v as u64));
            match &prim.primitive {
                // drawn by someone else's code: its tiles always count as changed
                Primitive::Callback(_) => tiles.add(&s, u64::MAX, true),
                Primitive::Mesh(mesh) => {
                    let head = mix(clip, texture_word(mesh.texture_id));
                    let changed: Vec<Rect> = changes
                        .iter()
                        .filter(|c| c.texture == mesh.texture_id)
                        .map(|c| c.uv)
                        .collect();
                    for k in 0..mesh.indices.len() / 3 {
                        let forced = !changed.is_empty() && samples(mesh, k, &changed);
                        let mut h = head;
                        for &i in &mesh.indices[3 * k..3 * k + 3] {
                            h = match mesh.vertices.get(i as usize) {
                                Some(v) => [
                                    v.pos.x.to_bits(),
                                    v.pos.y.to_bits(),
                                    v.uv.x.to_bits(),
                                    v.uv.y.to_bits(),
                                    u32::from_le_bytes(v.color.to_array()),
                                ]
                                .into_iter()
                                .fold(h, |h, w| mix(h, u64::from(w))),
                                None => mix(h, u64::MAX),
                            };
                        }
                        tiles.add(&reach(mesh, k, ppp, &s), h, forced);
                    }
                }
            }
        }
        tiles
    }

    /// Folds `h` into every tile `b` meets, and marks them to be drawn again if `force`.
    fn add(&mut self, b: &Block, h: u64, force: bool) {
        if b.is_empty() {
            return;
        }
        for ty in (b.y0 / TILE).max(0)..((b.y1 - 1) / TILE + 1).min(self.rows) {
            for tx in (b.x0 / TILE).max(0)..((b.x1 - 1) / TILE + 1).min(self.cols) {
                let i = (ty * self.cols + tx) as usize;
                self.hashes[i] = mix(self.hashes[i], h);
                self.forced[i] |= force;
            }
        }
    }

    /// Disjoint pixel rectangles, inside the `size` frame, covering every tile whose
    /// hash differs from `before`'s (everything if the tilings differ).
    pub fn changed_since(&self, before: &TileHashes, size: [u32; 2]) -> Vec<Block> {
        let frame = Block {
            x0: 0,
            y0: 0,
            x1: i64::from(size[0]),
            y1: i64::from(size[1]),
        };
        if (self.cols, self.rows) != (before.cols, before.rows) {
            return vec![frame];
        }
        let dirty = |tx: i64, ty: i64| {
            let i = (ty * self.cols + tx) as usize;
            self.hashes[i] != before.hashes[i] || self.forced[i]
        };
        // bounding boxes (in tiles) of the changed tiles' connected groups
        let mut seen = vec![false; self.hashes.len()];
        let mut boxes: Vec<Block> = Vec::new();
        for ty in 0..self.rows {
            for tx in 0..self.cols {
                if seen[(ty * self.cols + tx) as usize] || !dirty(tx, ty) {
                    continue;
                }
                let mut b = Block {
                    x0: tx,
                    y0: ty,
                    x1: tx + 1,
                    y1: ty + 1,
                };
                let mut stack = vec![(tx, ty)];
                seen[(ty * self.cols + tx) as usize] = true;
                while let Some((x, y)) = stack.pop() {
                    b.x0 = b.x0.min(x);
                    b.y0 = b.y0.min(y);
                    b.x1 = b.x1.max(x + 1);
                    b.y1 = b.y1.max(y + 1);
                    for (nx, ny) in [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)] {
                        if (0..self.cols).contains(&nx) && (0..self.rows).contains(&ny) {
                            let i = (ny * self.cols + nx) as usize;
                            if !seen[i] && dirty(nx, ny) {
                                seen[i] = true;
                                stack.push((nx, ny));
                            }
                        }
                    }
                }
                boxes.push(b);
            }
        }
        if boxes.len() > MAX_GROUPS {
            let all = boxes.iter().fold(boxes[0], |a, b| Block {
                x0: a.x0.min(b.x0),
                y0: a.y0.min(b.y0),
                x1: a.x1.max(b.x1),
                y1: a.y1.max(b.y1),
            });
            boxes = vec![all];
        }
        // boxes that overlap become one, until none do
        let mut merged = true;
        while merged {
            merged = false;
            'outer: for i in 0..boxes.len() {
                for j in i + 1..boxes.len() {
                    if !boxes[i].meet(&boxes[j]).is_empty() {
                        let (a, b) = (boxes[i], boxes.swap_remove(j));
                        boxes[i] = Block {
                            x0: a.x0.min(b.x0),
                            y0: a.y0.min(b.y0),
                            x1: a.x1.max(b.x1),
                            y1: a.y1.max(b.y1),
                        };
                        merged = true;
                        break 'outer;
                    }
                }
            }
        }
        boxes
            .into_iter()
            .map(|b| {
                Block {
                    x0: b.x0 * TILE,
                    y0: b.y0 * TILE,
                    x1: b.x1 * TILE,
                    y1: b.y1 * TILE,
                }
                .meet(&frame)
            })
            .filter(|b| !b.is_empty())
            .collect()
    }
}

/// What is copied into a frame drawn again only in `areas`, before the drawing: each
/// area in the clear colour `clear`, then the parts of the lifted blocks inside it.
pub fn area_fills(areas: &[Block], lifted: &[SolidRect], clear: [u8; 4]) -> Vec<SolidRect> {
    let mut out: Vec<SolidRect> = areas.iter().map(|a| SolidRect::new(a, clear)).collect();
    for a in areas {
        for f in lifted {
            let b = f.block().meet(a);
            if !b.is_empty() {
                out.push(SolidRect::new(&b, f.rgba));
            }
        }
    }
    out
}

/// The drawing restricted to the disjoint rectangles `areas`: for each area, every
/// primitive whose scissor meets it, with only the triangles that can reach it and its
/// scissor cut to it. Drawn after clearing the areas, this paints each of their pixels
/// as the whole drawing would.
pub fn restrict(
    primitives: &[ClippedPrimitive],
    ppp: f32,
    size: [u32; 2],
    areas: &[Block],
) -> Vec<ClippedPrimitive> {
    // the areas are disjoint, so the order among them does not matter
    let mut out = Vec::new();
    for prim in primitives {
        let s = scissor(prim.clip_rect, ppp, size);
        let cuts: Vec<Block> = areas
            .iter()
            .map(|a| s.meet(a))
            .filter(|c| !c.is_empty())
            .collect();
        if cuts.is_empty() {
            continue;
        }
        match &prim.primitive {
            Primitive::Callback(c) => out.extend(cuts.iter().map(|cut| ClippedPrimitive {
                clip_rect: cut.clip(ppp),
                primitive: Primitive::Callback(c.clone()),
            })),
            Primitive::Mesh(mesh) => {
                let reaches: Vec<Block> = (0..mesh.indices.len() / 3)
                    .map(|k| reach(mesh, k, ppp, &s))
                    .collect();
                for cut in &cuts {
                    let keep = (0..reaches.len()).filter(|&k| !reaches[k].meet(cut).is_empty());
                    let sub = sub_mesh(mesh, keep);
                    if !sub.indices.is_empty() {
                        out.push(ClippedPrimitive {
                            clip_rect: cut.clip(ppp),
                            primitive: Primitive::Mesh(sub),
                        });
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests;
