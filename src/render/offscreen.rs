//! Headless rendering: a device of its own, an MSAA target and a read-back to an image.

use super::camera::Camera;
use super::renderer::{DEPTH_FORMAT, Renderer};
use super::{DrawList, RenderError, overlay};
use image::RgbaImage;

/// The colour format of offscreen images (sRGB, so the PNG bytes come straight out).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Multisampling of offscreen renders.
pub const OFFSCREEN_SAMPLES: u32 = 4;

/// Colour (multisampled + resolved) and depth textures of one size, reusable frame to frame.
/// The app can show `resolved_view()` as a texture; the offscreen path copies it to memory.
pub struct RenderTarget {
    width: u32,
    height: u32,
    msaa_view: Option<wgpu::TextureView>,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
}

impl RenderTarget {
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> RenderTarget {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let tex = |label, samples, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let resolved = tex(
            "resolved colour",
            1,
            format,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let msaa_view = (sample_count > 1).then(|| {
            tex(
                "msaa colour",
                sample_count,
                format,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth = tex(
            "depth",
            sample_count,
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        RenderTarget {
            width,
            height,
            msaa_view,
            resolved_view: resolved.create_view(&Default::default()),
            resolved,
            depth_view: depth.create_view(&Default::default()),
        }
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The single-sample colour texture holding the finished frame.
    pub fn resolved_texture(&self) -> &wgpu::Texture {
        &self.resolved
    }

    pub fn resolved_view(&self) -> &wgpu::TextureView {
        &self.resolved_view
    }

    /// Records prepare + a render pass (cleared colour and depth) drawing `list`.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &self,
        renderer: &mut Renderer,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        list: &DrawList,
        camera: &Camera,
    ) -> Result<(), RenderError> {
        renderer.prepare(
            device,
            queue,
            encoder,
            list,
            camera,
            self.width,
            self.height,
        )?;
        let (view, resolve_target) = match &self.msaa_view {
            Some(msaa) => (msaa, Some(&self.resolved_view)),
            None => (&self.resolved_view, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Discard,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        renderer.paint(&mut pass);
        Ok(())
    }
}

/// A device of its own plus a [`Renderer`], drawing to images with no window or display.
pub struct OffscreenRenderer {
    adapter_info: wgpu::AdapterInfo,
    max_size: u32,
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: Renderer,
    target: Option<RenderTarget>,
    readback: Option<(wgpu::Buffer, u64)>,
}

impl OffscreenRenderer {
    /// Requests an adapter, preferring a software rasterizer (Mesa lavapipe), which makes
    /// images identical from machine to machine; `WGPU_BACKEND` (vulkan, gl, ...) limits the
    /// backends. Fails with [`RenderError::NoAdapter`] naming the packages to install.
    pub fn new() -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
        let fallback = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::LowPower,
            force_fallback_adapter: true,
            compatible_surface: None,
            apply_limit_buckets: false,
        }));
        let adapter = match fallback {
            Ok(a) => a,
            Err(first) => pollster::block_on(instance.request_adapter(
                &wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::LowPower,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                },
            ))
            .map_err(|e| {
                RenderError::NoAdapter(format!(
                    "backends {backends:?}: no software adapter ({first}), no other adapter ({e})"
                ))
            })?,
        };
        let adapter_info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("toc-studio offscreen"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device {
            adapter: adapter_info.name.clone(),
            message: e.to_string(),
        })?;
        let flags = adapter.get_texture_format_features(OFFSCREEN_FORMAT).flags;
        let samples = if flags.sample_count_supported(OFFSCREEN_SAMPLES) {
            OFFSCREEN_SAMPLES
        } else {
            1
        };
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let renderer = Renderer::new(&device, OFFSCREEN_FORMAT, samples);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(format!("building the pipelines: {e}")));
        }
        Ok(OffscreenRenderer {
            adapter_info,
            max_size: limits.max_texture_dimension_2d,
            device,
            queue,
            renderer,
            target: None,
            readback: None,
        })
    }

    /// E.g. "llvmpipe (LLVM 15.0.6, 256 bits)" for Mesa lavapipe.
    pub fn adapter_name(&self) -> &str {
        &self.adapter_info.name
    }

    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.adapter_info
    }

    /// True for a CPU rasterizer (llvmpipe, through Vulkan or GL).
    pub fn is_software(&self) -> bool {
        self.adapter_info.device_type == wgpu::DeviceType::Cpu
    }

    /// True for the rasterizer golden images are made with: Mesa lavapipe (llvmpipe through
    /// Vulkan). llvmpipe through GL differs in a few translucent and shadowed pixels.
    pub fn is_canonical(&self) -> bool {
        self.is_software() && self.adapter_info.backend == wgpu::Backend::Vulkan
    }

    pub fn sample_count(&self) -> u32 {
        self.renderer.sample_count()
    }

    fn check_size(&self, width: u32, height: u32) -> Result<(), RenderError> {
        if width == 0 || height == 0 || width > self.max_size || height > self.max_size {
            return Err(RenderError::InvalidSize {
                width,
                height,
                max: self.max_size,
            });
        }
        Ok(())
    }

    fn ensure_target(&mut self, width: u32, height: u32) {
        if self.target.as_ref().map(|t| t.size()) != Some((width, height)) {
            self.target = Some(RenderTarget::new(
                &self.device,
                width,
                height,
                OFFSCREEN_FORMAT,
                self.renderer.sample_count(),
            ));
        }
    }

    /// Records the drawing of `list` into the internal target (sized by the caller) in a new
    /// command encoder, shared by [`OffscreenRenderer::draw`] and the read-back path.
    fn encode_frame(
        &mut self,
        list: &DrawList,
        camera: &Camera,
    ) -> Result<wgpu::CommandEncoder, RenderError> {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let target = self
            .target
            .as_ref()
            .expect("target created by ensure_target");
        target.draw(
            &mut self.renderer,
            &self.device,
            &self.queue,
            &mut encoder,
            list,
            camera,
        )?;
        Ok(encoder)
    }

    /// Renders into the internal texture and waits for the GPU, without reading back
    /// (for frame-rate measurements).
    pub fn draw(
        &mut self,
        list: &DrawList,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Result<(), RenderError> {
        self.check_size(width, height)?;
        self.ensure_target(width, height);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let encoder = self.encode_frame(list, camera)?;
        self.queue.submit([encoder.finish()]);
        self.wait()?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        Ok(())
    }

    /// Renders `list` seen by `camera` into a `width`×`height` image; a heatmap gets its
    /// legend drawn on the image.
    pub fn render(
        &mut self,
        list: &DrawList,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Result<RgbaImage, RenderError> {
        let mut img = self.render_scene(list, camera, width, height)?;
        if let Some(h) = &list.floor_heatmap {
            overlay::draw_legend(&mut img, h);
        }
        Ok(img)
    }

    /// Like [`OffscreenRenderer::render`] without any overlay (the bare 3-D view).
    pub fn render_scene(
        &mut self,
        list: &DrawList,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Result<RgbaImage, RenderError> {
        self.check_size(width, height)?;
        self.ensure_target(width, height);
        let row_bytes = width as u64 * 4;
        let padded = row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64;
        let size = padded * height as u64;
        if self.readback.as_ref().map(|r| r.1) != Some(size) {
            let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            self.readback = Some((buffer, size));
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.encode_frame(list, camera)?;
        let target = self.target.as_ref().expect("target created above");
        let (buffer, _) = self.readback.as_ref().expect("readback created above");
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: target.resolved_texture(),
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded as u32),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        rx.recv()
            .map_err(|_| RenderError::Gpu("read-back callback never ran".into()))?
            .map_err(|e| RenderError::Gpu(format!("mapping the read-back buffer: {e}")))?;
        let mut pixels = Vec::with_capacity((row_bytes * height as u64) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Gpu(format!("reading the read-back buffer: {e}")))?;
            for row in data.chunks_exact(padded as usize) {
                pixels.extend_from_slice(&row[..row_bytes as usize]);
            }
        }
        buffer.unmap();
        RgbaImage::from_raw(width, height, pixels)
            .ok_or_else(|| RenderError::Gpu("read-back size mismatch".into()))
    }

    fn wait(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu(format!("waiting for the GPU: {e}")))
    }
}
