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

/// Bytes of a row of `width` RGBA pixels in a buffer copy (rows are 256-byte aligned).
pub fn padded_row(width: u32) -> u32 {
    const ALIGN: u32 = 256; // wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
    (4 * width).div_ceil(ALIGN) * ALIGN
}

/// The staging buffer of one-colour copies: a region per colour, as wide and as tall as
/// that colour's largest copy, since a narrower or shorter copy of the colour reads a
/// part of the same rows.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Staging {
    /// (colour, width, height) of each region, in the order laid out.
    regions: Vec<([u8; 4], u32, u32)>,
}

impl Staging {
    /// Makes room for a `width × height` copy in `rgba`.
    pub fn add(&mut self, rgba: [u8; 4], width: u32, height: u32) {
        match self.regions.iter_mut().find(|r| r.0 == rgba) {
            Some(r) => {
                r.1 = r.1.max(width);
                r.2 = r.2.max(height);
            }
            None => self.regions.push((rgba, width, height)),
        }
    }

    /// The buffer's size in bytes.
    pub fn bytes(&self) -> u64 {
        self.regions
            .iter()
            .map(|&(_, w, h)| u64::from(padded_row(w)) * u64::from(h))
            .sum()
    }

    /// Where the colour's region starts and its row length in bytes.
    pub fn region(&self, rgba: [u8; 4]) -> Option<(u64, u32)> {
        let mut offset = 0;
        for &(c, w, h) in &self.regions {
            if c == rgba {
                return Some((offset, padded_row(w)));
            }
            offset += u64::from(padded_row(w)) * u64::from(h);
        }
        None
    }

    /// The buffer's bytes: each region's rows in its colour (padding zero).
    pub fn contents(&self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(self.bytes() as usize);
        for &(rgba, w, h) in &self.regions {
            let mut row = rgba.repeat(w as usize);
            row.resize(padded_row(w) as usize, 0);
            for _ in 0..h {
                bytes.extend_from_slice(&row);
            }
        }
        bytes
    }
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

    #[test]
    fn one_staging_region_per_colour_serves_all_its_copies() {
        let mut s = Staging::default();
        s.add([255; 4], 10, 300); // a row of 40 bytes, padded to 256
        s.add([1, 2, 3, 255], 100, 20); // 400 bytes, padded to 512
        s.add([255; 4], 70, 5); // 280 bytes: the white region widens to 512 a row
        s.add([255; 4], 20, 1); // narrower and shorter: the region keeps its size
        assert_eq!(s.bytes(), 512 * 300 + 512 * 20);
        assert_eq!(s.region([255; 4]), Some((0, 512)));
        assert_eq!(s.region([1, 2, 3, 255]), Some((512 * 300, 512)));
        assert_eq!(s.region([9; 4]), None);
        let bytes = s.contents();
        assert_eq!(bytes.len() as u64, s.bytes());
        assert_eq!(&bytes[..8], &[255; 8]);
        assert_eq!(&bytes[276..280], &[255; 4]);
        assert_eq!(bytes[280], 0, "padding after 70 pixels");
        let second = 512 * 300;
        assert_eq!(&bytes[second..second + 4], &[1, 2, 3, 255]);
        assert_eq!(bytes[second + 400], 0, "padding");
        // the same sizes in other colours are another layout (the buffer is rewritten)
        let mut other = Staging::default();
        other.add([0, 0, 0, 255], 70, 300);
        other.add([1, 2, 3, 255], 100, 20);
        assert_eq!(other.bytes(), s.bytes());
        assert_ne!(other, s);
    }
}
