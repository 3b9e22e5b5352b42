//! egui drawn without a window: a pass of the same view code, tessellated, rendered by
//! egui-wgpu into an offscreen texture, copied back and returned as an RGBA image. On a
//! machine without a GPU wgpu finds Mesa's software Vulkan (lavapipe).

use super::damage::{TexelChange, TileHashes, area_fills, restrict};
use super::solid_fill::{Block, MIN_PIXELS, SolidRect, lift_solid_rects};
use egui_wgpu::wgpu;
use image::RgbaImage;
use std::sync::Arc;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter found ({0}). On Debian/Ubuntu install Mesa's software Vulkan: \
         `apt-get install -y mesa-vulkan-drivers` (a GPU driver works too)"
    )]
    NoAdapter(String),
    #[error("frame size {0}×{1} is outside 64…8192 pixels")]
    Size(u32, u32),
    #[error("GPU read-back failed: {0}")]
    Readback(String),
}

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// An offscreen egui target of fixed size.
pub struct Offscreen {
    pub ctx: egui::Context,
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: egui_wgpu::Renderer,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
    /// Whether large opaque rectangles are copied instead of rasterised (`solid_fill`).
    lift_solid: bool,
    /// The rectangles copied into the last frame, and the staging buffer holding their
    /// pixels (rewritten only when they change).
    fills: Vec<SolidRect>,
    fill_buffer: Option<wgpu::Buffer>,
    /// Whether only the tiles that changed since the last frame are drawn (`damage`),
    /// the last frame's tiles, and the share of the last frame's pixels drawn.
    incremental: bool,
    last_tiles: Option<(TileHashes, egui::Color32)>,
    drawn_share: f64,
    /// Sizes of the textures egui has set, to place its partial updates.
    texture_sizes: std::collections::HashMap<egui::TextureId, [usize; 2]>,
    /// Name of the adapter in use (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
    pub adapter: String,
}

impl Offscreen {
    /// Creates the device and the target; fails with an install hint when no adapter exists.
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        if !(64..=8192).contains(&width) || !(64..=8192).contains(&height) {
            return Err(RenderError::Size(width, height));
        }
        let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
        setup.instance_descriptor.backends = wgpu::Backends::VULKAN
            | wgpu::Backends::GL
            | wgpu::Backends::METAL
            | wgpu::Backends::DX12;
        setup.native_adapter_selector = Some(Arc::new(|adapters, _| {
            let mut list: Vec<&wgpu::Adapter> = adapters.iter().collect();
            list.sort_by_key(|a| match a.get_info().backend {
                wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
                _ => 1,
            });
            list.first()
                .map(|a| (*a).clone())
                .ok_or_else(|| "no adapters".to_string())
        }));
        let wgpu_setup = egui_wgpu::WgpuSetup::CreateNew(setup);
        let instance = pollster::block_on(wgpu_setup.new_instance());
        let config = egui_wgpu::WgpuConfiguration {
            wgpu_setup,
            ..Default::default()
        };
        let state = pollster::block_on(egui_wgpu::RenderState::create(
            &config,
            &instance,
            None,
            Default::default(),
        ))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = state.adapter.get_info();
        let adapter = format!("{} ({:?})", info.name, info.backend);
        let device = state.device.clone();
        let queue = state.queue.clone();
        // No dithering: on lavapipe it costs about a tenth of the frame time (measured:
        // 24.7 → 27.7 frames/s at 1280 × 720), and the frames are flat colours and short
        // ramps that do not band.
        let options = egui_wgpu::RendererOptions {
            dithering: false,
            ..Default::default()
        };
        let renderer = egui_wgpu::Renderer::new(&device, FORMAT, options);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("elastica frame"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (4 * width).div_ceil(align) * align;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("elastica readback"),
            size: (padded_row * height) as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let ctx = egui::Context::default();
        ctx.set_visuals(egui::Visuals::light());
        Ok(Self {
            ctx,
            device,
            queue,
            renderer,
            texture,
            view,
            buffer,
            width,
            height,
            padded_row,
            lift_solid: true,
            fills: Vec::new(),
            fill_buffer: None,
            incremental: true,
            last_tiles: None,
            drawn_share: 1.0,
            texture_sizes: Default::default(),
            adapter,
        })
    }

    /// Whether large opaque one-colour rectangles are written by a buffer copy instead of
    /// being rasterised (on by default; the frames are the same either way, tested).
    pub fn set_solid_fills(&mut self, on: bool) {
        self.lift_solid = on;
    }

    /// How many rectangles the last frame copied instead of rasterising.
    pub fn solid_fills(&self) -> usize {
        self.fills.len()
    }

    /// Whether a frame draws only the tiles that changed since the frame before (on by
    /// default; the frames are the same either way, tested).
    pub fn set_incremental(&mut self, on: bool) {
        self.incremental = on;
        self.last_tiles = None;
    }

    /// The share of the last frame's pixels that were drawn (1 for a whole frame).
    pub fn drawn_share(&self) -> f64 {
        self.drawn_share
    }

    /// Runs `draw` in a central panel filling the frame and returns the pixels.
    pub fn render(
        &mut self,
        mut draw: impl FnMut(&mut egui::Ui),
    ) -> Result<RgbaImage, RenderError> {
        let size = egui::vec2(self.width as f32, self.height as f32);
        let mut textures = egui::TexturesDelta::default();
        let mut output = None;
        // A second pass lets layouts that measure themselves (plots, text) settle; both
        // passes' texture updates are applied.
        for _ in 0..2 {
            let input = egui::RawInput {
                screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, size)),
                time: Some(0.0),
                ..Default::default()
            };
            let out = self.ctx.run_ui(input, |ui| {
                // The clear colour is the panel colour: no full-screen fill to rasterise.
                egui::CentralPanel::no_frame().show(ui, |ui| {
                    egui::Frame::NONE.inner_margin(8.0).show(ui, |ui| draw(ui));
                });
            });
            textures.append(out.textures_delta.clone());
            output = Some(out);
        }
        let output = output.expect("two passes ran");
        let primitives = self.ctx.tessellate(output.shapes, 1.0);
        let size = [self.width, self.height];
        // the tiles to draw again (all after a failed frame, when none are known)
        let changes = self.texel_changes(&textures);

        let tiles = self
            .incremental
            .then(|| TileHashes::of(&primitives, 1.0, size, &changes));
        let panel = self.ctx.global_style().visuals.panel_fill;
        let areas = match (&tiles, self.last_tiles.take()) {
            (Some(now), Some((before, clear))) if clear == panel => {
                Some(now.changed_since(&before, size))
            }
            _ => None,
        };
        let (primitives, fills) = if self.lift_solid {
            lift_solid_rects(primitives, 1.0, size, MIN_PIXELS)
        } else {
            (primitives, Vec::new())
        };
        let (primitives, fills) = match &areas {
            None => (primitives, fills),
            Some(areas) => (
                restrict(&primitives, 1.0, size, areas),
                area_fills(areas, &fills, [panel.r(), panel.g(), panel.b(), 255]),
            ),
        };
        self.drawn_share = areas.as_ref().map_or(1.0, |a| {
            a.iter().map(Block::pixels).sum::<u64>() as f64
                / (f64::from(self.width) * f64::from(self.height))
        });
        for (id, deltas) in &textures.set {
            for delta in deltas {
                self.renderer
                    .update_texture(&self.device, &self.queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.width, self.height],
            pixels_per_point: 1.0,
        };
        let mut encoder = self.device.create_command_encoder(&Default::default());
        let extra = self.renderer.update_buffers(
            &self.device,
            &self.queue,
            &mut encoder,
            &primitives,
            &screen,
        );
        let bg = panel.to_normalized_gamma_f32();
        let clear = wgpu::Color {
            r: bg[0] as f64,
            g: bg[1] as f64,
            b: bg[2] as f64,
            a: 1.0,
        };
        let load = if areas.is_some() {
            // the frame before stays; the areas are cleared by their copies
            self.copy_fills(&mut encoder, fills);
            wgpu::LoadOp::Load
        } else if fills.is_empty() {
            self.fills.clear();
            wgpu::LoadOp::Clear(clear)
        } else {
            // clear, then the copied rectangles, then everything else drawn over them
            drop(begin_pass(
                &mut encoder,
                &self.view,
                wgpu::LoadOp::Clear(clear),
            ));
            self.copy_fills(&mut encoder, fills);
            wgpu::LoadOp::Load
        };
        {
            let pass = begin_pass(&mut encoder, &self.view, load);
            let mut pass = pass.forget_lifetime();
            self.renderer.render(&mut pass, &primitives, &screen);
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue
            .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
        for id in &textures.free {
            self.renderer.free_texture(id);
        }
        let image = self.read_back()?;
        self.last_tiles = tiles.map(|t| (t, panel));
        Ok(image)
    }

    /// The texels this frame's texture updates change, grown by a texel for the
    /// bilinear filter (a texture replaced whole, or one of unknown size, changes
    /// everywhere); records the sizes of textures set whole.
    fn texel_changes(&mut self, textures: &egui::TexturesDelta) -> Vec<TexelChange> {
        let everywhere = egui::Rect::from_min_max(egui::pos2(-1.0, -1.0), egui::pos2(2.0, 2.0));
        let mut changes = Vec::new();
        for (&texture, deltas) in &textures.set {
            for delta in deltas {
                let uv = match (delta.pos, self.texture_sizes.get(&texture)) {
                    (None, _) => {
                        self.texture_sizes.insert(texture, delta.image.size());
                        everywhere
                    }
                    (Some(pos), Some(&[w, h])) if w > 0 && h > 0 => {
                        let [pw, ph] = delta.image.size();
                        let texel = |x: usize, n: usize| x as f32 / n as f32;
                        egui::Rect::from_min_max(
                            egui::pos2(texel(pos[0], w), texel(pos[1], h)),
                            egui::pos2(texel(pos[0] + pw, w), texel(pos[1] + ph, h)),
                        )
                        .expand2(egui::vec2(1.0 / w as f32, 1.0 / h as f32))
                    }
                    _ => everywhere,
                };
                changes.push(TexelChange { texture, uv });
            }
        }
        for texture in &textures.free {
            self.texture_sizes.remove(texture);
        }
        changes
    }

    /// Writes the rectangles' pixels after the clear: each block of one colour is copied
    /// from a staging buffer, refilled only when the rectangles change.
    fn copy_fills(&mut self, encoder: &mut wgpu::CommandEncoder, fills: Vec<SolidRect>) {
        if fills.is_empty() {
            self.fills = fills;
            return;
        }
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let rows: Vec<u32> = fills
            .iter()
            .map(|f| (4 * f.width).div_ceil(align) * align)
            .collect();
        let total: u64 = fills
            .iter()
            .zip(&rows)
            .map(|(f, r)| u64::from(*r) * u64::from(f.height))
            .sum();
        let stale = self.fill_buffer.as_ref().is_none_or(|b| b.size() < total);
        if stale {
            self.fill_buffer = Some(self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("elastica solid fills"),
                size: total,
                usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        let Some(buffer) = &self.fill_buffer else {
            return;
        };
        if stale || fills != self.fills {
            let mut bytes = Vec::with_capacity(total as usize);
            for (f, &row) in fills.iter().zip(&rows) {
                let mut line: Vec<u8> = f.rgba.repeat(f.width as usize);
                line.resize(row as usize, 0);
                for _ in 0..f.height {
                    bytes.extend_from_slice(&line);
                }
            }
            self.queue.write_buffer(buffer, 0, &bytes);
        }
        let mut offset = 0;
        for (f, &row) in fills.iter().zip(&rows) {
            encoder.copy_buffer_to_texture(
                wgpu::TexelCopyBufferInfo {
                    buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(f.height),
                    },
                },
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: f.x,
                        y: f.y,
                        z: 0,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::Extent3d {
                    width: f.width,
                    height: f.height,
                    depth_or_array_layers: 1,
                },
            );
            offset += u64::from(row) * u64::from(f.height);
        }
        self.fills = fills;
    }

    fn read_back(&mut self) -> Result<RgbaImage, RenderError> {
        let slice = self.buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(std::time::Duration::from_secs(30)),
            })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let mut pixels = Vec::with_capacity((4 * self.width * self.height) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            for row in data
                .chunks(self.padded_row as usize)
                .take(self.height as usize)
            {
                pixels.extend_from_slice(&row[..(4 * self.width) as usize]);
            }
        }
        self.buffer.unmap();
        RgbaImage::from_raw(self.width, self.height, pixels)
            .ok_or_else(|| RenderError::Readback("size mismatch".into()))
    }
}

/// A render pass on the frame's texture that starts with `load`.
fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    load: wgpu::LoadOp<wgpu::Color>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("elastica egui"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
