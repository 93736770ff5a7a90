//! GPU pipelines and per-frame buffers: `prepare` uploads a draw list (and renders the
//! shadow map), `paint` draws into a caller's render pass. Owns GPU resources only.

use super::camera::{Bounds, Camera};
use super::mesh::{self, MeshKind, Vertex};
use super::{DrawList, FloorHeatmap, RenderError, srgb_to_linear};
use crate::colormap::viridis;
use crate::geometry::Shape;
use bytemuck::{Pod, Zeroable};
use glam::dcamera::rh::{proj::directx::orthographic, view::look_at_mat4};
use glam::{DMat4, DQuat, DVec3};
use std::ops::Range;
use wgpu::util::DeviceExt;

/// Depth attachment format every pass drawing with a [`Renderer`] must use.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Side of the square shadow map (texels).
const SHADOW_SIZE: u32 = 1024;
const SHADER: &str = include_str!("../../shaders/scene.wgsl");

/// Scene colours and light (linear light unless noted). One place to tune the look.
mod style {
    /// Background gradient, sRGB: top of the image, bottom of the image.
    pub const BG_TOP: [f32; 3] = [0.925, 0.937, 0.953];
    pub const BG_BOTTOM: [f32; 3] = [0.776, 0.800, 0.835];
    /// Floor and grid lines, sRGB.
    pub const FLOOR: [f32; 3] = [0.86, 0.85, 0.82];
    pub const GRID: [f32; 3] = [0.70, 0.69, 0.66];
    /// Direction toward the key light: high, from the iso camera's side (+x, −y), so the
    /// faces the camera sees are lit (unequally, to show shape) and shadows fall behind.
    pub const LIGHT_DIR: [f64; 3] = [0.6, -0.4, 1.0];
    pub const KEY: [f32; 3] = [0.80, 0.77, 0.72];
    pub const SKY: [f32; 3] = [0.36, 0.38, 0.42];
    pub const GROUND: [f32; 3] = [0.17, 0.16, 0.15];
    pub const SHADOW_STRENGTH: f32 = 0.75;
    pub const HEATMAP_OPACITY: f32 = 0.88;
    /// Floor margin around the scene's footprint (metres).
    pub const FLOOR_MARGIN: f64 = 0.6;
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    key_color: [f32; 4],
    sky_color: [f32; 4],
    ground_color: [f32; 4],
    floor_rect: [f32; 4],
    floor_color: [f32; 4],
    grid_color: [f32; 4],
    bg_top: [f32; 4],
    bg_bottom: [f32; 4],
    heat_rect: [f32; 4],
    heat_params: [f32; 4],
    viewport: [f32; 4],
    params: [f32; 4],
}

/// One instance of a unit mesh: pose (rotation + translation), scale, linear colour.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Instance {
    model: [[f32; 4]; 4],
    /// xyz scale; w = capsule half height.
    scale: [f32; 4],
    color: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// Which mesh a batch draws: a unit primitive or a triangle mesh of the draw list (by id).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum MeshRef {
    Unit(MeshKind),
    Custom(u64),
}

#[derive(Debug, Clone)]
struct Batch {
    mesh: MeshRef,
    instances: Range<u32>,
}

/// An instance waiting for upload, with its sort keys.
#[derive(Debug, Clone, Copy)]
struct Pending {
    mesh: MeshRef,
    instance: Instance,
    translucent: bool,
    /// Squared distance from the eye (for back-to-front order).
    depth: f64,
}

struct Pipelines {
    background: wgpu::RenderPipeline,
    floor: wgpu::RenderPipeline,
    opaque: wgpu::RenderPipeline,
    translucent: wgpu::RenderPipeline,
    translucent_depth: wgpu::RenderPipeline,
    heatmap: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
}

/// Pipelines, unit meshes, uniform/instance buffers, shadow map and heatmap texture.
///
/// Use: `prepare` once per frame (uploads, records the shadow pass into `encoder`), then
/// `paint` inside a render pass whose colour target has `color_format` and `sample_count`
/// and whose depth attachment is [`DEPTH_FORMAT`] (cleared to 1.0).
pub struct Renderer {
    color_format: wgpu::TextureFormat,
    sample_count: u32,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    shadow_bind_group: wgpu::BindGroup,
    heat_layout: wgpu::BindGroupLayout,
    heat_sampler: wgpu::Sampler,
    heat_texture: wgpu::Texture,
    heat_bind_group: wgpu::BindGroup,
    meshes: Vec<GpuMesh>,
    /// GPU copies of the draw list's triangle meshes, by id (those of the last frame).
    custom: std::collections::HashMap<u64, GpuMesh>,
    instance_buffer: wgpu::Buffer,
    instance_capacity: usize,
    shadow_view: wgpu::TextureView,
    pipelines: Pipelines,
    // Per-frame state, buffers reused across frames.
    pending: Vec<Pending>,
    instances: Vec<Instance>,
    heat_texels: Vec<u8>,
    opaque: Vec<Batch>,
    translucent: Vec<Batch>,
    heat_enabled: bool,
}

impl Renderer {
    /// Builds every pipeline for a colour target of `color_format` with `sample_count`
    /// samples (1 or 4). Non-sRGB targets get sRGB encoding in the shader.
    pub fn new(
        device: &wgpu::Device,
        color_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let uniform_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: vf,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let main_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals+shadow"),
            entries: &[
                uniform_entry,
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[uniform_entry],
        });
        let heat_layout = texture_sampler_layout(device, "heatmap");

        let shadow_texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d {
                width: SHADOW_SIZE,
                height: SHADOW_SIZE,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let shadow_view = shadow_texture.create_view(&wgpu::TextureViewDescriptor::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals+shadow"),
            layout: &main_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: globals.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let shadow_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals (shadow pass)"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let heat_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("heatmap sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..Default::default()
        });
        let heat_texture = heat_texture(device, 1, 1);
        let heat_bind_group = heat_bind_group(device, &heat_layout, &heat_texture, &heat_sampler);

        let meshes = MeshKind::ALL
            .iter()
            .map(|&k| {
                let data = mesh::build(k);
                GpuMesh {
                    vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("mesh vertices"),
                        contents: bytemuck::cast_slice(&data.vertices),
                        usage: wgpu::BufferUsages::VERTEX,
                    }),
                    indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("mesh indices"),
                        contents: bytemuck::cast_slice(&data.indices),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                    index_count: data.indices.len() as u32,
                }
            })
            .collect();
        let instance_capacity = 256;
        let instance_buffer = instance_buffer(device, instance_capacity);

        let main_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("main"),
            bind_group_layouts: &[Some(&main_layout)],
            immediate_size: 0,
        });
        let heat_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("heatmap"),
            bind_group_layouts: &[Some(&main_layout), Some(&heat_layout)],
            immediate_size: 0,
        });
        let shadow_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&shadow_layout)],
            immediate_size: 0,
        });
        let pipelines = build_pipelines(
            device,
            &shader,
            &main_pl,
            &heat_pl,
            &shadow_pl,
            color_format,
            sample_count,
        );

        Renderer {
            color_format,
            sample_count,
            globals,
            bind_group,
            shadow_bind_group,
            heat_layout,
            heat_sampler,
            heat_texture,
            heat_bind_group,
            meshes,
            custom: std::collections::HashMap::new(),
            instance_buffer,
            instance_capacity,
            shadow_view,
            pipelines,
            pending: Vec::new(),
            instances: Vec::new(),
            heat_texels: Vec::new(),
            opaque: Vec::new(),
            translucent: Vec::new(),
            heat_enabled: false,
        }
    }

    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.color_format
    }

    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// Uploads the draw list and camera for one frame of `width`×`height` pixels and records
    /// the shadow-map pass into `encoder`. Call before [`Renderer::paint`].
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        list: &DrawList,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Result<(), RenderError> {
        list.validate()?;
        if !camera.is_valid() {
            return Err(RenderError::InvalidDrawList(format!(
                "camera {camera:?} is degenerate"
            )));
        }
        let content = list.bounds().unwrap_or(Bounds::new(
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 1.0),
        ));
        let m = style::FLOOR_MARGIN;
        let floor_rect = match &list.floor {
            Some(f) => [f.x[0], f.y[0], f.x[1], f.y[1]],
            None => [
                content.min.x - m,
                content.min.y - m,
                content.max.x + m,
                content.max.y + m,
            ],
        };
        let mut scene = content;
        scene.include_point(DVec3::new(floor_rect[0], floor_rect[1], 0.0));
        scene.include_point(DVec3::new(floor_rect[2], floor_rect[3], 0.0));

        self.upload_meshes(device, list);
        self.collect_instances(list, camera.eye);
        self.upload_instances(device, queue);
        self.heat_enabled = match &list.floor_heatmap {
            Some(h) => {
                self.upload_heatmap(device, queue, h);
                true
            }
            None => false,
        };

        let aspect = width.max(1) as f64 / height.max(1) as f64;
        let view_proj = camera.view_proj(aspect, &scene);
        let light_dir = DVec3::from_array(style::LIGHT_DIR).normalize();
        let light_view_proj = light_matrix(&scene, light_dir);
        let heat = list.floor_heatmap.as_ref();
        let lin = |c: [f32; 3]| {
            [
                srgb_to_linear(c[0]),
                srgb_to_linear(c[1]),
                srgb_to_linear(c[2]),
                1.0,
            ]
        };
        let rgb1 = |c: [f32; 3]| [c[0], c[1], c[2], 1.0];
        let encode = if self.color_format.is_srgb() {
            0.0
        } else {
            1.0
        };
        let globals = Globals {
            view_proj: view_proj.as_mat4().to_cols_array_2d(),
            light_view_proj: light_view_proj.as_mat4().to_cols_array_2d(),
            eye: camera.eye.as_vec3().extend(1.0).to_array(),
            light_dir: light_dir
                .as_vec3()
                .extend(style::SHADOW_STRENGTH)
                .to_array(),
            key_color: rgb1(style::KEY),
            sky_color: rgb1(style::SKY),
            ground_color: rgb1(style::GROUND),
            floor_rect: floor_rect.map(|v| v as f32),
            floor_color: lin(style::FLOOR),
            grid_color: lin(style::GRID),
            bg_top: lin(style::BG_TOP),
            bg_bottom: lin(style::BG_BOTTOM),
            heat_rect: heat
                .map(|h| [h.x[0], h.y[0], h.x[1], h.y[1]].map(|v| v as f32))
                .unwrap_or([0.0; 4]),
            heat_params: heat
                .map(|h| [h.nx as f32, h.ny as f32, style::HEATMAP_OPACITY, 0.0])
                .unwrap_or([1.0, 1.0, 0.0, 0.0]),
            viewport: [width as f32, height as f32, 1.0 / SHADOW_SIZE as f32, 0.0],
            params: [encode, 0.0, 0.0, 0.0],
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));

        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow pass"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.shadow_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipelines.shadow);
        pass.set_bind_group(0, &self.shadow_bind_group, &[]);
        pass.set_vertex_buffer(1, self.instance_buffer.slice(..));
        for b in &self.opaque {
            self.draw_batch(&mut pass, b);
        }
        Ok(())
    }

    /// Draws the prepared frame: floor, opaque items, background, heatmap, translucent items.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_pipeline(&self.pipelines.floor);
        pass.draw(0..6, 0..1);
        pass.set_vertex_buffer(1, self.instance_buffer.slice(..));
        pass.set_pipeline(&self.pipelines.opaque);
        for b in &self.opaque {
            self.draw_batch(pass, b);
        }
        // The background at the far plane after the opaque geometry: only uncovered pixels
        // run its shader (a CPU rasterizer pays for every fragment).
        pass.set_pipeline(&self.pipelines.background);
        pass.draw(0..3, 0..1);
        if self.heat_enabled {
            pass.set_pipeline(&self.pipelines.heatmap);
            pass.set_bind_group(1, &self.heat_bind_group, &[]);
            pass.draw(0..6, 0..1);
        }
        // Translucent items: a depth-only pass first, so each pixel blends only the nearest
        // translucent surface — a ghost robot reads as one translucent body instead of a
        // stack of overlapping links — then colour, back to front, without writing depth.
        if !self.translucent.is_empty() {
            pass.set_pipeline(&self.pipelines.translucent_depth);
            for b in &self.translucent {
                self.draw_batch(pass, b);
            }
            pass.set_pipeline(&self.pipelines.translucent);
            for b in &self.translucent {
                self.draw_batch(pass, b);
            }
        }
    }

    fn draw_batch(&self, pass: &mut wgpu::RenderPass<'_>, b: &Batch) {
        let m = match b.mesh {
            MeshRef::Unit(k) => &self.meshes[k as usize],
            MeshRef::Custom(id) => match self.custom.get(&id) {
                Some(m) => m,
                None => return,
            },
        };
        pass.set_vertex_buffer(0, m.vertices.slice(..));
        pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..m.index_count, 0, b.instances.clone());
    }

    /// Turns items and arrows into instances: opaque grouped by mesh, translucent sorted
    /// far to near (each drawn in that order).
    fn collect_instances(&mut self, list: &DrawList, eye: DVec3) {
        self.pending.clear();
        for item in &list.items {
            let (mesh, scale, cap) = match item.shape.shape {
                Shape::Cuboid { half_extents } => (MeshKind::Cube, half_extents, 0.0),
                Shape::Sphere { radius } => (MeshKind::Sphere, DVec3::splat(radius), 0.0),
                Shape::Cylinder {
                    radius,
                    half_height,
                } => (
                    MeshKind::Cylinder,
                    DVec3::new(radius, radius, half_height),
                    0.0,
                ),
                Shape::Capsule {
                    radius,
                    half_height,
                } => (MeshKind::Capsule, DVec3::splat(radius), half_height),
                // Hulls are collision shapes; drawn (if ever) as their box.
                Shape::Hull { half_extents, .. } => (MeshKind::Cube, half_extents, 0.0),
            };
            let model = item.shape.pose.to_mat4();
            self.pending.push(pending(
                MeshRef::Unit(mesh),
                model,
                scale,
                cap,
                item.color,
                eye,
            ));
        }
        for m in &list.meshes {
            self.pending.push(pending(
                MeshRef::Custom(m.mesh.id),
                m.pose.to_mat4(),
                DVec3::ONE,
                0.0,
                m.color,
                eye,
            ));
        }
        for a in &list.arrows {
            let d = a.to - a.from;
            let len = d.length();
            if len < 1e-6 {
                continue;
            }
            let dir = d / len;
            let rot = DQuat::from_rotation_arc(DVec3::Z, dir);
            let head = (len * 0.35).min(0.06);
            let head_r = (len * 0.15).clamp(0.008, 0.025);
            let shaft_r = head_r * 0.4;
            let shaft = len - head;
            let shaft_mid = a.from + dir * (shaft * 0.5);
            self.pending.push(pending(
                MeshRef::Unit(MeshKind::Cylinder),
                DMat4::from_rotation_translation(rot, shaft_mid),
                DVec3::new(shaft_r, shaft_r, shaft * 0.5),
                0.0,
                a.color,
                eye,
            ));
            self.pending.push(pending(
                MeshRef::Unit(MeshKind::Cone),
                DMat4::from_rotation_translation(rot, a.from + dir * shaft),
                DVec3::new(head_r, head_r, head),
                0.0,
                a.color,
                eye,
            ));
        }
        // Opaque first, grouped by mesh (stable: list order within a group); then translucent
        // back to front.
        self.pending.sort_by(|a, b| {
            a.translucent.cmp(&b.translucent).then_with(|| {
                if a.translucent {
                    b.depth.total_cmp(&a.depth)
                } else {
                    a.mesh.cmp(&b.mesh)
                }
            })
        });
        self.instances.clear();
        self.opaque.clear();
        self.translucent.clear();
        for (i, p) in self.pending.iter().enumerate() {
            self.instances.push(p.instance);
            let i = i as u32;
            let batches = if p.translucent {
                &mut self.translucent
            } else {
                &mut self.opaque
            };
            match batches.last_mut() {
                Some(b) if b.mesh == p.mesh && b.instances.end == i => b.instances.end = i + 1,
                _ => batches.push(Batch {
                    mesh: p.mesh,
                    instances: i..i + 1,
                }),
            }
        }
    }

    /// Uploads the draw list's triangle meshes not yet on the GPU (flat-shaded: each
    /// triangle its own three vertices and its normal) and drops those it no longer has.
    fn upload_meshes(&mut self, device: &wgpu::Device, list: &DrawList) {
        self.custom
            .retain(|id, _| list.meshes.iter().any(|m| m.mesh.id == *id));
        for item in &list.meshes {
            let mesh = &item.mesh;
            if self.custom.contains_key(&mesh.id) {
                continue;
            }
            let mut vertices = Vec::with_capacity(mesh.triangles.len() * 3);
            for t in &mesh.triangles {
                let [a, b, c] = t.map(|i| glam::Vec3::from_array(mesh.positions[i as usize]));
                // Degenerate triangles (zero area or non-finite) are left out.
                let Some(n) = (b - a).cross(c - a).try_normalize() else {
                    continue;
                };
                for p in [a, b, c] {
                    vertices.push(super::mesh::Vertex {
                        pos: [p.x, p.y, p.z, 0.0],
                        normal: [n.x, n.y, n.z, 0.0],
                    });
                }
            }
            if vertices.is_empty() {
                continue;
            }
            let indices: Vec<u32> = (0..vertices.len() as u32).collect();
            self.custom.insert(
                mesh.id,
                GpuMesh {
                    vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("URDF mesh vertices"),
                        contents: bytemuck::cast_slice(&vertices),
                        usage: wgpu::BufferUsages::VERTEX,
                    }),
                    indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("URDF mesh indices"),
                        contents: bytemuck::cast_slice(&indices),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                    index_count: indices.len() as u32,
                },
            );
        }
    }

    fn upload_instances(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        if self.instances.len() > self.instance_capacity {
            self.instance_capacity = self.instances.len().next_power_of_two();
            self.instance_buffer = instance_buffer(device, self.instance_capacity);
        }
        if !self.instances.is_empty() {
            queue.write_buffer(
                &self.instance_buffer,
                0,
                bytemuck::cast_slice(&self.instances),
            );
        }
    }

    fn upload_heatmap(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, h: &FloorHeatmap) {
        let (nx, ny) = (h.nx as u32, h.ny as u32);
        let size = self.heat_texture.size();
        if size.width != nx || size.height != ny {
            self.heat_texture = heat_texture(device, nx, ny);
            self.heat_bind_group = heat_bind_group(
                device,
                &self.heat_layout,
                &self.heat_texture,
                &self.heat_sampler,
            );
        }
        self.heat_texels.clear();
        for (i, &v) in h.values.iter().enumerate() {
            if h.blocked.get(i).copied().unwrap_or(false) {
                self.heat_texels.extend_from_slice(&super::BLOCKED_COLOR);
            } else if v.is_nan() {
                self.heat_texels.extend_from_slice(&[0, 0, 0, 0]);
            } else {
                let c = viridis(h.normalized(v));
                self.heat_texels.extend_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.heat_texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &self.heat_texels,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * nx),
                rows_per_image: Some(ny),
            },
            wgpu::Extent3d {
                width: nx,
                height: ny,
                depth_or_array_layers: 1,
            },
        );
    }
}

fn pending(
    mesh: MeshRef,
    model: DMat4,
    scale: DVec3,
    cap: f64,
    color: [f32; 4],
    eye: DVec3,
) -> Pending {
    let centre = model.w_axis.truncate();
    Pending {
        mesh,
        instance: Instance {
            model: model.as_mat4().to_cols_array_2d(),
            scale: [scale.x as f32, scale.y as f32, scale.z as f32, cap as f32],
            color: [
                srgb_to_linear(color[0]),
                srgb_to_linear(color[1]),
                srgb_to_linear(color[2]),
                color[3],
            ],
        },
        translucent: color[3] < 1.0,
        depth: (centre - eye).length_squared(),
    }
}

/// Orthographic light projection covering the scene's bounding sphere.
fn light_matrix(scene: &Bounds, light_dir: DVec3) -> DMat4 {
    let c = scene.center();
    let r = (scene.size().length() * 0.5).max(0.5);
    let up = if light_dir.cross(DVec3::Z).length() < 1e-3 {
        DVec3::Y
    } else {
        DVec3::Z
    };
    let view = look_at_mat4(c + light_dir * (2.0 * r), c, up);
    orthographic(-r, r, -r, r, 0.05 * r, 4.0 * r) * view
}

fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("instances"),
        size: (capacity * std::mem::size_of::<Instance>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn heat_texture(device: &wgpu::Device, nx: u32, ny: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("heatmap"),
        size: wgpu::Extent3d {
            width: nx,
            height: ny,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

fn heat_bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    texture: &wgpu::Texture,
    sampler: &wgpu::Sampler,
) -> wgpu::BindGroup {
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("heatmap"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
        ],
    })
}

fn build_pipelines(
    device: &wgpu::Device,
    shader: &wgpu::ShaderModule,
    main_pl: &wgpu::PipelineLayout,
    heat_pl: &wgpu::PipelineLayout,
    shadow_pl: &wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    samples: u32,
) -> Pipelines {
    const MESH_ATTRS: [wgpu::VertexAttribute; 2] =
        wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4];
    const INSTANCE_ATTRS: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
        2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4
    ];
    let mesh_buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &MESH_ATTRS,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &INSTANCE_ATTRS,
        }),
    ];
    let depth = |write: bool, compare: wgpu::CompareFunction| {
        Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(compare),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        })
    };
    let multisample = wgpu::MultisampleState {
        count: samples,
        mask: !0,
        alpha_to_coverage_enabled: false,
    };
    let target = |blend: Option<wgpu::BlendState>| {
        [Some(wgpu::ColorTargetState {
            format,
            blend,
            write_mask: wgpu::ColorWrites::ALL,
        })]
    };
    let opaque_t = target(None);
    let blend_t = target(Some(wgpu::BlendState::ALPHA_BLENDING));
    let culled = wgpu::PrimitiveState {
        cull_mode: Some(wgpu::Face::Back),
        ..Default::default()
    };
    #[allow(clippy::too_many_arguments)]
    let make = |label: &str,
                layout: &wgpu::PipelineLayout,
                vs: &str,
                fs: &str,
                buffers: &[Option<wgpu::VertexBufferLayout>],
                primitive: wgpu::PrimitiveState,
                depth_stencil: Option<wgpu::DepthStencilState>,
                targets: &[Option<wgpu::ColorTargetState>]| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some(vs),
                compilation_options: Default::default(),
                buffers,
            },
            primitive,
            depth_stencil,
            multisample,
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some(fs),
                compilation_options: Default::default(),
                targets,
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    use wgpu::CompareFunction::{Less, LessEqual};
    let background = make(
        "background",
        main_pl,
        "vs_background",
        "fs_background",
        &[],
        wgpu::PrimitiveState::default(),
        depth(false, LessEqual),
        &opaque_t,
    );
    let floor = make(
        "floor",
        main_pl,
        "vs_floor",
        "fs_floor",
        &[],
        culled,
        depth(true, Less),
        &opaque_t,
    );
    let opaque = make(
        "opaque meshes",
        main_pl,
        "vs_mesh",
        "fs_opaque",
        &mesh_buffers,
        culled,
        depth(true, Less),
        &opaque_t,
    );
    let translucent = make(
        "translucent meshes",
        main_pl,
        "vs_mesh",
        "fs_translucent",
        &mesh_buffers,
        culled,
        depth(false, LessEqual),
        &blend_t,
    );
    let no_color = [Some(wgpu::ColorTargetState {
        format,
        blend: None,
        write_mask: wgpu::ColorWrites::empty(),
    })];
    let translucent_depth = make(
        "translucent depth pre-pass",
        main_pl,
        "vs_mesh",
        "fs_translucent",
        &mesh_buffers,
        culled,
        depth(true, Less),
        &no_color,
    );
    let heatmap = make(
        "heatmap",
        heat_pl,
        "vs_heatmap",
        "fs_heatmap",
        &[],
        culled,
        depth(false, LessEqual),
        &blend_t,
    );
    let shadow = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow"),
        layout: Some(shadow_pl),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_shadow"),
            compilation_options: Default::default(),
            buffers: &mesh_buffers,
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(Less),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState {
                constant: 2,
                slope_scale: 2.0,
                clamp: 0.0,
            },
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    });
    Pipelines {
        background,
        floor,
        opaque,
        translucent,
        translucent_depth,
        heatmap,
        shadow,
    }
}

/// A bind-group layout for fragment shaders: one filterable 2-D texture (binding 0) and its
/// sampler (binding 1). The heatmap and the app's viewport blit share it.
pub fn texture_sampler_layout(device: &wgpu::Device, label: &str) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}
