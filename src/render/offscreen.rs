//! egui drawn without a window: a pass of the same view code, tessellated, rendered by
//! egui-wgpu into an offscreen texture, copied back and returned as an RGBA image. On a
//! machine without a GPU wgpu finds Mesa's software Vulkan (lavapipe).

use super::pixels::{Staging, padded_row};
use super::plan::Planner;
use super::solid_fill::SolidRect;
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
    /// What each frame draws (the solid-fill and changed-tile shortcuts).
    planner: Planner,
    /// The staging buffer of the copied blocks and its layout (rewritten only when that
    /// changes).
    staging: Staging,
    fill_buffer: Option<wgpu::Buffer>,
    /// Solid-fill blocks of the last frame, and the share of its pixels drawn.
    lifted: usize,
    drawn_share: f64,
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
        let padded_row = padded_row(width);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("elastica readback"),
            size: (padded_row * height) as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let ctx = egui::Context::default();
        ctx.set_visuals(egui::Visuals::light());
        let planner = Planner::new(device.limits().max_buffer_size);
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
            planner,
            staging: Staging::default(),
            fill_buffer: None,
            lifted: 0,
            drawn_share: 1.0,
            adapter,
        })
    }

    /// Whether large opaque one-colour rectangles are written by a buffer copy instead of
    /// being rasterised (on by default; the frames are the same either way, tested).
    pub fn set_solid_fills(&mut self, on: bool) {
        self.planner.solid_fills = on;
    }

    /// How many solid-fill blocks the last frame copied instead of rasterising (in a
    /// frame drawn over the one before, the pieces of them inside its changed areas).
    pub fn solid_fills(&self) -> usize {
        self.lifted
    }

    /// Whether a frame draws only the tiles that changed since the frame before (on by
    /// default; the frames are the same either way, tested).
    pub fn set_incremental(&mut self, on: bool) {
        self.planner.incremental = on;
        self.planner.forget();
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
            let mut out = out;
            textures.append(std::mem::take(&mut out.textures_delta));
            output = Some(out);
        }
        let output = output.expect("two passes ran");
        let primitives = self.ctx.tessellate(output.shapes, 1.0);
        let panel = self.ctx.global_style().visuals.panel_fill;
        let mut plan = self
            .planner
            .plan(primitives, &textures, panel, [self.width, self.height]);
        self.lifted = plan.lifted;
        self.drawn_share = plan.drawn_share;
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
            &plan.primitives,
            &screen,
        );
        let bg = panel.to_normalized_gamma_f32();
        let clear = wgpu::Color {
            r: bg[0] as f64,
            g: bg[1] as f64,
            b: bg[2] as f64,
            a: 1.0,
        };
        let fills = std::mem::take(&mut plan.fills);
        let load = if plan.over_last {
            // the frame before stays; the changed areas are cleared by their copies
            self.copy_fills(&mut encoder, fills);
            wgpu::LoadOp::Load
        } else if fills.is_empty() {
            wgpu::LoadOp::Clear(clear)
        } else {
            // clear, then the copied blocks, then everything else drawn over them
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
            self.renderer.render(&mut pass, &plan.primitives, &screen);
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
        textures.clear();
        let image = self.read_back()?;
        self.planner.drawn(plan);
        Ok(image)
    }

    /// Writes the blocks' pixels after the clear (or over the last frame): each is
    /// copied from its colour's region of a staging buffer, rewritten only when the
    /// regions change.
    fn copy_fills(&mut self, encoder: &mut wgpu::CommandEncoder, fills: Vec<SolidRect>) {
        let mut staging = Staging::default();
        for f in &fills {
            staging.add(f.rgba, f.width, f.height);
        }
        if fills.is_empty() {
            return;
        }
        let total = staging.bytes();
        let stale = self.fill_buffer.as_ref().is_none_or(|b| b.size() < total);
        if stale {
            self.fill_buffer = None;
        }
        let device = &self.device;
        let buffer = self.fill_buffer.get_or_insert_with(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("elastica solid fills"),
                size: total,
                usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        if stale || staging != self.staging {
            self.queue.write_buffer(buffer, 0, &staging.contents());
        }
        for f in &fills {
            let Some((offset, row)) = staging.region(f.rgba) else {
                continue; // every colour was laid out above
            };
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
        }
        self.staging = staging;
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
