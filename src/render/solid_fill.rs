//! Large opaque one-colour areas taken out of the rasteriser's work: a software
//! rasteriser (lavapipe) runs egui's whole fragment shader (texture fetch and blend) for
//! every pixel of a plot's background, about 40 % of a 1280 × 720 frame's drawing. The
//! whole pixels well inside such an area are written by a buffer copy instead.
//!
//! An area is a convex fan of triangles in one opaque colour with egui's white texel
//! (how egui fills a rectangle, rounded or not). Its triangles stay in the frame,
//! unchanged, but are drawn only around the copied block: once for each of up to four
//! scissor rectangles that tile the old scissor minus the block. Scissors cut along
//! whole pixels, so every pixel outside the block is rasterised exactly as before, with
//! the rasteriser's own edge rules, and every pixel of the block has its centre strictly
//! inside the fan, where the fan painted its colour. The block is copied after the clear
//! and before any drawing, so it is taken only when nothing painted earlier (in egui's
//! order) can reach it.

use super::pixels::{Block, Staging, cross, scissor, sub_mesh};
use egui::epaint::{ClippedPrimitive, Color32, Mesh, Primitive, Rect, TextureId, WHITE_UV};

/// Areas with fewer copied pixels than this are left to the rasteriser.
pub const MIN_PIXELS: u64 = 4096;

/// Pixels of one colour: columns `x..x + width`, rows `y..y + height` of the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SolidRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
    /// Premultiplied RGBA, opaque (alpha 255).
    pub rgba: [u8; 4],
}

impl SolidRect {
    pub(super) fn new(b: &Block, rgba: [u8; 4]) -> Self {
        Self {
            x: b.x0 as u32,
            y: b.y0 as u32,
            width: (b.x1 - b.x0) as u32,
            height: (b.y1 - b.y0) as u32,
            rgba,
        }
    }

    pub(super) fn block(&self) -> Block {
        Block {
            x0: i64::from(self.x),
            y0: i64::from(self.y),
            x1: i64::from(self.x) + i64::from(self.width),
            y1: i64::from(self.y) + i64::from(self.height),
        }
    }
}

/// An axis-aligned box in frame pixels, reaching a block when they overlap.
#[derive(Clone, Copy, Debug)]
struct PixelBox {
    min: [f64; 2],
    max: [f64; 2],
}

impl PixelBox {
    fn of(points: &[[f64; 2]]) -> Self {
        let mut b = Self {
            min: [f64::INFINITY; 2],
            max: [f64::NEG_INFINITY; 2],
        };
        for p in points {
            for (k, &v) in p.iter().enumerate() {
                b.min[k] = b.min[k].min(v);
                b.max[k] = b.max[k].max(v);
            }
        }
        b
    }

    /// A box that reaches every pixel (for what cannot be read).
    fn everything() -> Self {
        Self {
            min: [f64::NEG_INFINITY; 2],
            max: [f64::INFINITY; 2],
        }
    }

    /// Open overlap: touching a block's whole-pixel edge covers none of its centres.
    fn reaches(&self, b: &Block) -> bool {
        !(self.max[0] <= b.x0 as f64
            || self.min[0] >= b.x1 as f64
            || self.max[1] <= b.y0 as f64
            || self.min[1] >= b.y1 as f64)
    }
}

/// Takes the blocks out of `primitives` (see the module's note) and returns the new
/// primitives with the blocks, in painting order, to be written after the clear and
/// before the drawing. `ppp` is pixels per point and `size` the frame in pixels. Blocks
/// are taken while their staging regions (`Staging`) fit in `budget` bytes.
pub fn lift_solid_rects(
    primitives: Vec<ClippedPrimitive>,
    ppp: f32,
    size: [u32; 2],
    min_pixels: u64,
    budget: u64,
) -> (Vec<ClippedPrimitive>, Vec<SolidRect>) {
    let mut out = Vec::with_capacity(primitives.len());
    let mut state = State {
        painted: Vec::new(),
        blocks: Vec::new(),
        staging: Staging::default(),
        min_pixels,
        budget,
    };
    for prim in primitives {
        let clip = prim.clip_rect;
        match prim.primitive {
            Primitive::Callback(_) => {
                state.painted.push(PixelBox::everything());
                out.push(prim);
            }
            Primitive::Mesh(mesh) => {
                let scissor = scissor(clip, ppp, size);
                lift_from_mesh(mesh, clip, ppp, scissor, &mut state, &mut out);
            }
        }
    }
    (out, state.blocks)
}

/// What the lifting has found so far, and its limits.
struct State {
    /// Boxes of everything the rasteriser will draw, so far in painting order.
    painted: Vec<PixelBox>,
    blocks: Vec<SolidRect>,
    staging: Staging,
    min_pixels: u64,
    budget: u64,
}

impl State {
    /// Whether `block` can be copied: large enough, reached by nothing painted before,
    /// and its colour's staging region within the budget.
    fn takes(&self, block: &Block, rgba: [u8; 4]) -> bool {
        let mut staging = self.staging.clone();
        staging.add(
            rgba,
            (block.x1 - block.x0) as u32,
            (block.y1 - block.y0) as u32,
        );
        block.pixels() >= self.min_pixels
            && staging.bytes() <= self.budget
            && !self.painted.iter().any(|b| b.reaches(block))
    }
}

/// A run of triangles `start..end` of a mesh forming a convex fan, with its polygon in
/// pixels and its colour.
struct Fan {
    end: usize,
    polygon: Vec<[f64; 2]>,
    color: Color32,
}

fn lift_from_mesh(
    mesh: Mesh,
    clip: Rect,
    ppp: f32,
    scissor: Block,
    state: &mut State,
    out: &mut Vec<ClippedPrimitive>,
) {
    let n = mesh.indices.len() / 3;
    let pixel = |i: u32| {
        mesh.vertices
            .get(i as usize)
            .map(|v| [f64::from(v.pos.x * ppp), f64::from(v.pos.y * ppp)])
    };
    let tri_box = |k: usize| {
        let c: Option<Vec<[f64; 2]>> = mesh.indices[3 * k..3 * k + 3]
            .iter()
            .map(|&i| pixel(i))
            .collect();
        c.map_or(PixelBox::everything(), |c| PixelBox::of(&c))
    };
    let plain = mesh.texture_id == TextureId::default();
    let mut pieces: Vec<(std::ops::Range<usize>, Rect)> = Vec::new();
    let mut segment = 0;
    let mut k = 0;
    while k < n {
        let lifted = plain
            .then(|| fan_at(&mesh, k, ppp))
            .flatten()
            .and_then(|fan| {
                let block = inner_block(&fan.polygon, scissor)?;
                state
                    .takes(&block, fan.color.to_array())
                    .then_some((fan, block))
            });
        let Some((fan, block)) = lifted else {
            state.painted.push(tri_box(k));
            k += 1;
            continue;
        };
        if segment < k {
            pieces.push((segment..k, clip));
        }
        for region in around(scissor, block) {
            pieces.push((k..fan.end, region.clip(ppp)));
        }
        state.painted.extend((k..fan.end).map(tri_box));
        let rect = SolidRect::new(&block, fan.color.to_array());
        state.staging.add(rect.rgba, rect.width, rect.height);
        state.blocks.push(rect);
        k = fan.end;
        segment = k;
    }
    if pieces.is_empty() {
        out.push(ClippedPrimitive {
            clip_rect: clip,
            primitive: Primitive::Mesh(mesh),
        });
        return;
    }
    if segment < n {
        pieces.push((segment..n, clip));
    }
    for (range, clip_rect) in pieces {
        out.push(ClippedPrimitive {
            clip_rect,
            primitive: Primitive::Mesh(sub_mesh(&mesh, range)),
        });
    }
}

/// The convex fan starting at triangle `k`: at least two triangles in one opaque colour
/// with the white texel, sharing one vertex, each the next wedge around it, turning one
/// way through less than a half turn, with a convex outline.
fn fan_at(mesh: &Mesh, k: usize, ppp: f32) -> Option<Fan> {
    let n = mesh.indices.len() / 3;
    let tri = |j: usize| {
        [
            mesh.indices[3 * j],
            mesh.indices[3 * j + 1],
            mesh.indices[3 * j + 2],
        ]
    };
    let color = solid_color(mesh, tri(k))?;
    let same = |j: usize| j < n && solid_color(mesh, tri(j)) == Some(color);
    if !same(k + 1) {
        return None;
    }
    let (first, second) = (tri(k), tri(k + 1));
    let mut best: Option<(usize, Vec<u32>)> = None;
    for c in first.into_iter().filter(|v| second.contains(v)) {
        let others = |t: [u32; 3]| -> Option<[u32; 2]> {
            let o: Vec<u32> = t.into_iter().filter(|&v| v != c).collect();
            (o.len() == 2).then(|| [o[0], o[1]])
        };
        let Some([a, b]) = others(first) else {
            continue;
        };
        let Some(o2) = others(second) else {
            continue;
        };
        // the first wedge's edge shared with the second comes second in the chain
        let mut chain = if o2.contains(&b) {
            vec![a, b]
        } else {
            vec![b, a]
        };
        let mut j = k + 1;
        while same(j) {
            let Some(o) = others(tri(j)) else {
                break;
            };
            let tail = chain[chain.len() - 1];
            let next = if o[0] == tail {
                o[1]
            } else if o[1] == tail {
                o[0]
            } else {
                break;
            };
            chain.push(next);
            j += 1;
        }
        if best.as_ref().is_none_or(|(e, _)| j > *e) {
            let mut poly = vec![c];
            poly.extend(chain);
            best = Some((j, poly));
        }
    }
    let (end, ids) = best?;
    if end < k + 2 {
        return None;
    }
    let polygon: Option<Vec<[f64; 2]>> = ids
        .iter()
        .map(|&i| {
            let p = mesh.vertices.get(i as usize)?.pos;
            Some([f64::from(p.x * ppp), f64::from(p.y * ppp)])
        })
        .collect();
    let polygon = polygon?;
    convex_fan(&polygon).then_some(Fan {
        end,
        polygon,
        color,
    })
}

/// The colour of a triangle drawn in one opaque colour with the white texel.
fn solid_color(mesh: &Mesh, t: [u32; 3]) -> Option<Color32> {
    let mut color = None;
    for i in t {
        let v = mesh.vertices.get(i as usize)?;
        if v.uv != WHITE_UV || v.color.a() != 255 || *color.get_or_insert(v.color) != v.color {
            return None;
        }
    }
    color
}

/// Whether the fan around `p[0]` through `p[1], p[2], …` has wedges of one orientation,
/// stays within a half turn of its first edge, and outlines a convex polygon: then the
/// wedges do not overlap and their union is that polygon.
fn convex_fan(p: &[[f64; 2]]) -> bool {
    let m = p.len();
    let sign = cross(p[0], p[1], p[2]).signum();
    if sign == 0.0 || !sign.is_finite() {
        return false;
    }
    let wedges = (1..m - 1).all(|j| cross(p[0], p[j], p[j + 1]) * sign > 0.0);
    let half_turn = (2..m).all(|j| cross(p[0], p[1], p[j]) * sign >= 0.0);
    let convex = (0..m).all(|j| cross(p[j], p[(j + 1) % m], p[(j + 2) % m]) * sign >= 0.0);
    wedges && half_turn && convex
}

/// Whether `q` lies in the closed convex polygon `p` of orientation `sign`.
fn inside(p: &[[f64; 2]], sign: f64, q: [f64; 2]) -> bool {
    (0..p.len()).all(|j| cross(p[j], p[(j + 1) % p.len()], q) * sign >= 0.0)
}

/// A block of whole pixels inside the convex polygon and the scissor: the polygon's
/// bounding box pulled in by the smallest of a few margins that puts its corners in the
/// polygon (a rounded rectangle's corners need about a third of their radius). Every
/// pixel centre of such a block is strictly inside the polygon.
fn inner_block(polygon: &[[f64; 2]], scissor: Block) -> Option<Block> {
    let sign = cross(polygon[0], polygon[1], polygon[2]).signum();
    let bounds = PixelBox::of(polygon);
    for margin in [1.0, 2.0, 4.0, 8.0, 16.0] {
        let block = Block {
            x0: ((bounds.min[0] + margin).ceil() as i64).max(scissor.x0),
            y0: ((bounds.min[1] + margin).ceil() as i64).max(scissor.y0),
            x1: ((bounds.max[0] - margin).floor() as i64).min(scissor.x1),
            y1: ((bounds.max[1] - margin).floor() as i64).min(scissor.y1),
        };
        if block.is_empty() {
            return None;
        }
        let corners = [
            [block.x0, block.y0],
            [block.x1, block.y0],
            [block.x0, block.y1],
            [block.x1, block.y1],
        ];
        if corners
            .iter()
            .all(|c| inside(polygon, sign, [c[0] as f64, c[1] as f64]))
        {
            return Some(block);
        }
    }
    None
}

/// Up to four blocks tiling `scissor` minus `block` (which lies inside it): full-height
/// strips left and right, and top and bottom between them.
fn around(scissor: Block, block: Block) -> Vec<Block> {
    [
        Block {
            x1: block.x0,
            ..scissor
        },
        Block {
            x0: block.x1,
            ..scissor
        },
        Block {
            y0: scissor.y0,
            y1: block.y0,
            ..block
        },
        Block {
            y0: block.y1,
            y1: scissor.y1,
            ..block
        },
    ]
    .into_iter()
    .filter(|b| !b.is_empty())
    .collect()
}

#[cfg(test)]
mod tests;
