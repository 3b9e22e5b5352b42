//! Pixel rectangles and the small pieces of mesh geometry the offscreen renderer's
//! shortcuts share: egui-wgpu's scissor rounding, sub-meshes, an exact orientation test.

use egui::epaint::{Mesh, Pos2, Rect};

/// Pixel rectangle `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
}

impl Block {
    pub fn is_empty(&self) -> bool {
        self.x1 <= self.x0 || self.y1 <= self.y0
    }

    /// The pixels in both (empty if none).
    pub fn meet(&self, o: &Block) -> Block {
        Block {
            x0: self.x0.max(o.x0),
            y0: self.y0.max(o.y0),
            x1: self.x1.min(o.x1),
            y1: self.y1.min(o.y1),
        }
    }

    pub fn pixels(&self) -> u64 {
        if self.is_empty() {
            0
        } else {
            ((self.x1 - self.x0) * (self.y1 - self.y0)) as u64
        }
    }

    /// The clip rectangle (in points) that egui-wgpu turns back into this block.
    pub fn clip(&self, ppp: f32) -> Rect {
        let p = |x: i64, y: i64| Pos2::new(x as f32 / ppp, y as f32 / ppp);
        Rect::from_min_max(p(self.x0, self.y0), p(self.x1, self.y1))
    }
}

/// egui-wgpu's scissor rectangle for a clip rectangle.
pub fn scissor(clip: Rect, ppp: f32, size: [u32; 2]) -> Block {
    let round = |v: f32, hi: u32| i64::from(((ppp * v).round() as u32).min(hi));
    let (x0, y0) = (round(clip.min.x, size[0]), round(clip.min.y, size[1]));
    Block {
        x0,
        y0,
        x1: round(clip.max.x, size[0]).max(x0),
        y1: round(clip.max.y, size[1]).max(y0),
    }
}

/// The triangles `triangles` (indices into the mesh's triangle list, in order) of `mesh`
/// with only the vertices they use.
pub fn sub_mesh(mesh: &Mesh, triangles: impl IntoIterator<Item = usize>) -> Mesh {
    let mut remap = vec![u32::MAX; mesh.vertices.len()];
    let mut sub = Mesh::with_texture(mesh.texture_id);
    for k in triangles {
        let t = &mesh.indices[3 * k..3 * k + 3];
        if t.iter().any(|&i| i as usize >= mesh.vertices.len()) {
            continue;
        }
        for &i in t {
            let slot = &mut remap[i as usize];
            if *slot == u32::MAX {
                *slot = sub.vertices.len() as u32;
                sub.vertices.push(mesh.vertices[i as usize]);
            }
            sub.indices.push(*slot);
        }
    }
    sub
}

/// (b − a) × (c − a): exact in f64 for f32 inputs, so its sign is right.
pub fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// egui-wgpu 0.37's `ScissorRect::new`, restated: scale, round, clamp to the target.
    fn egui_wgpu_scissor(clip: Rect, ppp: f32, size: [u32; 2]) -> [u32; 4] {
        let r = |v: f32| (ppp * v).round() as u32;
        let (x0, y0) = (
            r(clip.min.x).clamp(0, size[0]),
            r(clip.min.y).clamp(0, size[1]),
        );
        let x1 = r(clip.max.x).clamp(x0, size[0]);
        let y1 = r(clip.max.y).clamp(y0, size[1]);
        [x0, y0, x1 - x0, y1 - y0]
    }

    #[test]
    fn scissors_round_as_egui_wgpu_does() {
        let p = |x: f32, y: f32| Pos2::new(x, y);
        let cases = [
            (
                Rect::from_min_max(p(-3.0, 10.5), p(100.49, f32::NAN)),
                1.0,
                Block {
                    x0: 0,
                    y0: 11,
                    x1: 64,
                    y1: 11,
                },
            ),
            (
                Rect::from_min_max(p(2.5, 3.49), p(20.5, 30.51)),
                1.0,
                Block {
                    x0: 3,
                    y0: 3,
                    x1: 21,
                    y1: 31,
                },
            ),
            (
                Rect::from_min_max(p(1.25, 1.75), p(10.2, 500.0)),
                1.5,
                Block {
                    x0: 2,
                    y0: 3,
                    x1: 15,
                    y1: 64,
                },
            ),
            (
                Rect::from_min_max(p(50.0, 40.0), p(10.0, 20.0)),
                1.0,
                Block {
                    x0: 50,
                    y0: 40,
                    x1: 50,
                    y1: 40,
                },
            ),
        ];
        for (clip, ppp, expected) in cases {
            let got = scissor(clip, ppp, [64, 64]);
            assert_eq!(got, expected, "{clip:?} at {ppp}");
            let [x, y, w, h] = egui_wgpu_scissor(clip, ppp, [64, 64]);
            assert_eq!(
                [got.x0, got.y0, got.x1 - got.x0, got.y1 - got.y0],
                [x, y, w, h].map(i64::from)
            );
        }
    }
}
