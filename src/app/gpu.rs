//! The bridge between egui and the 3-D renderer.
//!
//! egui's render pass has no depth buffer, so each viewport renders the scene offscreen (with
//! depth and MSAA, through [`RenderTarget`]) in the paint callback's `prepare`, and `paint`
//! only copies that texture into egui's pass with a full-screen triangle. A frame whose draw
//! list, camera and size are unchanged is not re-rendered: an idle app costs one texture copy.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use eframe::egui_wgpu::{self, CallbackResources, CallbackTrait, ScreenDescriptor};
use eframe::wgpu;

use crate::render::{
    Camera, DrawList, OFFSCREEN_SAMPLES, RenderTarget, Renderer, texture_sampler_layout,
};

const BLIT_SHADER: &str = include_str!("../../shaders/blit.wgsl");

/// What the UI keeps about the GPU: the adapter, and the slot where a failed 3-D frame
/// leaves its error for the status bar.
#[derive(Clone)]
pub struct GpuContext {
    pub adapter_name: String,
    pub error: Arc<Mutex<Option<String>>>,
}

impl GpuContext {
    /// Registers the viewport resources with egui's wgpu renderer (once, at start-up).
    pub fn install(rs: &egui_wgpu::RenderState) -> GpuContext {
        // Keep the texture in the same encoding as egui's target, so the copy is exact.
        let color_format = if rs.target_format.is_srgb() {
            wgpu::TextureFormat::Rgba8UnormSrgb
        } else {
            wgpu::TextureFormat::Rgba8Unorm
        };
        let flags = rs.adapter.get_texture_format_features(color_format).flags;
        let samples = if flags.sample_count_supported(OFFSCREEN_SAMPLES) {
            OFFSCREEN_SAMPLES
        } else {
            1
        };
        let resources = ViewportResources::new(&rs.device, rs.target_format, color_format, samples);
        rs.renderer.write().callback_resources.insert(resources);
        GpuContext {
            adapter_name: rs.adapter.get_info().name,
            error: Arc::new(Mutex::new(None)),
        }
    }

    /// The error of the last failed 3-D frame, if any.
    pub fn last_error(&self) -> Option<String> {
        self.error.lock().ok().and_then(|e| e.clone())
    }
}

/// Per-viewport GPU state: its own renderer (uniform and instance buffers are per frame, so
/// two viewports in one frame cannot share one), target and blit bind group.
struct ViewGpu {
    renderer: Renderer,
    target: RenderTarget,
    bind_group: wgpu::BindGroup,
    /// What the target currently shows.
    shown: Option<(u64, Camera, (u32, u32))>,
}

struct ViewportResources {
    color_format: wgpu::TextureFormat,
    samples: u32,
    blit: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    views: HashMap<u64, ViewGpu>,
}

impl ViewportResources {
    fn new(
        device: &wgpu::Device,
        egui_format: wgpu::TextureFormat,
        color_format: wgpu::TextureFormat,
        samples: u32,
    ) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("viewport blit"),
            source: wgpu::ShaderSource::Wgsl(BLIT_SHADER.into()),
        });
        let blit_layout = texture_sampler_layout(device, "viewport blit");
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("viewport blit"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        let blit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("viewport blit"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: egui_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("viewport blit"),
            // Exact at full resolution (texel centres land on pixel centres), smooth when
            // a reduced-resolution frame is stretched.
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        ViewportResources {
            color_format,
            samples,
            blit,
            blit_layout,
            sampler,
            views: HashMap::new(),
        }
    }

    fn bind_group(&self, device: &wgpu::Device, target: &RenderTarget) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("viewport frame"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(target.resolved_view()),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        })
    }
}

/// One viewport's frame: what to draw and from where.
pub struct ViewportCallback {
    /// Which viewport (each keeps its own GPU state).
    pub id: u64,
    pub list: Arc<DrawList>,
    /// Changes whenever `list` changes.
    pub list_revision: u64,
    pub camera: Camera,
    pub rect: egui::Rect,
    /// Resolution factor (≤ 1): the view renders smaller while the user drags the camera,
    /// so a software rasterizer keeps up, and sharp again once the drag ends.
    pub scale: f32,
    pub error: Arc<Mutex<Option<String>>>,
}

impl CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        screen: &ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(res) = resources.get_mut::<ViewportResources>() else {
            return Vec::new();
        };
        let px = egui::epaint::ViewportInPixels::from_points(
            &self.rect,
            screen.pixels_per_point,
            screen.size_in_pixels,
        );
        let scale = self.scale.clamp(0.1, 1.0);
        let size = (
            ((px.width_px.max(1) as f32 * scale).round() as u32).max(1),
            ((px.height_px.max(1) as f32 * scale).round() as u32).max(1),
        );
        let (color_format, samples) = (res.color_format, res.samples);
        if !res.views.contains_key(&self.id) {
            let renderer = Renderer::new(device, color_format, samples);
            let target = RenderTarget::new(device, size.0, size.1, color_format, samples);
            let bind_group = res.bind_group(device, &target);
            res.views.insert(
                self.id,
                ViewGpu {
                    renderer,
                    target,
                    bind_group,
                    shown: None,
                },
            );
        }
        if res.views[&self.id].target.size() != size {
            let target = RenderTarget::new(device, size.0, size.1, color_format, samples);
            let bind_group = res.bind_group(device, &target);
            let v = res.views.get_mut(&self.id).expect("inserted above");
            v.target = target;
            v.bind_group = bind_group;
            v.shown = None;
        }
        let v = res.views.get_mut(&self.id).expect("inserted above");
        let key = (self.list_revision, self.camera, size);
        if v.shown != Some(key) {
            let result = v.target.draw(
                &mut v.renderer,
                device,
                queue,
                encoder,
                &self.list,
                &self.camera,
            );
            if let Ok(mut slot) = self.error.lock() {
                *slot = result.err().map(|e| e.to_string());
            }
            v.shown = Some(key);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(res) = resources.get::<ViewportResources>() else {
            return;
        };
        let Some(v) = res.views.get(&self.id) else {
            return;
        };
        pass.set_pipeline(&res.blit);
        pass.set_bind_group(0, &v.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// Adds the viewport's paint callback to the painter.
pub fn paint_viewport(painter: &egui::Painter, cb: ViewportCallback) {
    let rect = cb.rect;
    painter.add(egui_wgpu::Callback::new_paint_callback(rect, cb));
}
