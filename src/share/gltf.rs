//! [`ShareScene`] → glTF 2.0 binary (GLB), written with the `gltf-json` types.
//!
//! Layout: one root node turns the program's Z-up world into glTF's Y-up; under it "room"
//! (one node per object, one per part), "person", "configuration N" (a node tree per robot
//! link, so that a motion animates its joints' nodes), "goals" ("goal 3 (chin)") and
//! "heatmap" (one unlit quad with a PNG texture, nearest sampling). Geometry is stored once
//! and reused: a unit cube, sphere and cylinder scaled per node, each URDF mesh and each
//! convex hull once however many links and configurations use it.

use std::collections::HashMap;

use glam::{DQuat, DVec3};
use gltf_json as json;
use json::validation::{Checked, USize64};

use super::ShareError;
use super::view::ShareScene;
use crate::geometry::{PlacedShape, Pose, Shape};
use crate::world::{Category, Obstacle};

/// What to write.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GlbOptions {
    /// The robot as its collision primitives (mesh hulls as their bounding boxes): for robots
    /// whose mesh licence forbids redistribution.
    pub boxes_only: bool,
}

/// The scene palette the renderer uses, and the colours only the glTF adds.
mod palette {
    pub use crate::colormap::palette::*;
    pub const FLOOR: [f32; 4] = [0.80, 0.80, 0.78, 1.0];
    pub const REACHED: [f32; 4] = [0.12, 0.72, 0.26, 1.0];
    pub const NOT_REACHED: [f32; 4] = [0.86, 0.16, 0.13, 1.0];
    pub const ROBOT_DEFAULT: [f32; 4] = [0.55, 0.57, 0.60, 1.0];
}

/// Length of a goal arrow (m), as the renderer draws it.
const GOAL_ARROW_LENGTH: f64 = 0.12;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum GeomKey {
    Cube,
    Sphere,
    Cylinder,
    Cone,
    Quad,
    Capsule(u64, u64),
    Hull(u32),
    Mesh(u64),
}

#[derive(Debug, Clone, Copy)]
struct Geom {
    positions: json::Index<json::Accessor>,
    normals: Option<json::Index<json::Accessor>>,
    uv: Option<json::Index<json::Accessor>>,
    indices: json::Index<json::Accessor>,
}

struct Builder {
    root: json::Root,
    bin: Vec<u8>,
    geoms: HashMap<GeomKey, Geom>,
    meshes: HashMap<(GeomKey, u32), json::Index<json::Mesh>>,
    materials: HashMap<String, json::Index<json::Material>>,
}

/// sRGB → linear (glTF colour factors are linear).
fn linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn node(name: impl Into<String>) -> json::Node {
    json::Node {
        name: Some(name.into()),
        ..Default::default()
    }
}

fn set_pose(n: &mut json::Node, p: &Pose) {
    let t = p.translation;
    if t != DVec3::ZERO {
        n.translation = Some([t.x as f32, t.y as f32, t.z as f32]);
    }
    let q = p.rotation.normalize();
    if q.angle_between(DQuat::IDENTITY) > 1e-9 {
        n.rotation = Some(json::scene::UnitQuaternion(quat32(q)));
    }
}

fn quat32(q: DQuat) -> [f32; 4] {
    let q = q.normalize();
    let v = [q.x as f32, q.y as f32, q.z as f32, q.w as f32];
    let len = v.iter().map(|c| c * c).sum::<f32>().sqrt();
    v.map(|c| c / len)
}

impl Builder {
    fn new() -> Builder {
        let mut root = json::Root::default();
        root.asset.generator = Some(format!("TOC Studio {}", env!("CARGO_PKG_VERSION")));
        Builder {
            root,
            bin: Vec::new(),
            geoms: HashMap::new(),
            meshes: HashMap::new(),
            materials: HashMap::new(),
        }
    }

    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    fn floats<const N: usize>(
        &mut self,
        data: &[[f32; N]],
        kind: json::accessor::Type,
        with_bounds: bool,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = data
            .iter()
            .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
            .collect();
        let view = self.view(&bytes, target);
        let (min, max) = if with_bounds {
            let mut lo = [f32::INFINITY; N];
            let mut hi = [f32::NEG_INFINITY; N];
            for v in data {
                for k in 0..N {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            (
                Some(json::Value::from(lo.to_vec())),
                Some(json::Value::from(hi.to_vec())),
            )
        } else {
            (None, None)
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(data.len()),
            component_type: Checked::Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// Triangle indices, as u16 when every index fits (half the bytes).
    fn indices(&mut self, tris: &[[u32; 3]]) -> json::Index<json::Accessor> {
        let small = tris.iter().flatten().all(|&i| i < u32::from(u16::MAX));
        let bytes: Vec<u8> = if small {
            tris.iter()
                .flat_map(|t| t.iter().flat_map(|&i| (i as u16).to_le_bytes()))
                .collect()
        } else {
            tris.iter()
                .flat_map(|t| t.iter().flat_map(|i| i.to_le_bytes()))
                .collect()
        };
        let view = self.view(&bytes, Some(json::buffer::Target::ElementArrayBuffer));
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(tris.len() * 3),
            component_type: Checked::Valid(json::accessor::GenericComponentType(if small {
                json::accessor::ComponentType::U16
            } else {
                json::accessor::ComponentType::U32
            })),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(json::accessor::Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn geom(&mut self, key: GeomKey) -> Result<Geom, ShareError> {
        if let Some(g) = self.geoms.get(&key) {
            return Ok(*g);
        }
        let t = match key {
            GeomKey::Cube => cube(),
            GeomKey::Sphere => sphere_rings(&[], 16, 24),
            GeomKey::Cylinder => frustum(1.0, 1.0, 24),
            GeomKey::Cone => frustum(1.0, 0.0, 24),
            GeomKey::Quad => quad(),
            GeomKey::Capsule(r, h) => capsule(f64::from_bits(r), f64::from_bits(h), 12, 24),
            GeomKey::Hull(id) => {
                let hull = crate::geometry::hulls::get(id).ok_or_else(|| {
                    ShareError::new(format!("convex hull {id} is not registered"))
                })?;
                let (points, tris) = hull.poly.to_trimesh();
                Tess {
                    positions: points
                        .iter()
                        .map(|p| [p.x as f32, p.y as f32, p.z as f32])
                        .collect(),
                    normals: Vec::new(),
                    uv: Vec::new(),
                    tris,
                }
            }
            GeomKey::Mesh(_) => {
                return Err(ShareError::new("a mesh must be added with its triangles"));
            }
        };
        Ok(self.store(key, &t))
    }

    /// A triangle mesh's geometry (vertices welded), stored once per mesh.
    fn mesh_geom(&mut self, mesh: &crate::robot::mesh::TriMesh) -> Geom {
        let key = GeomKey::Mesh(mesh.id);
        if let Some(g) = self.geoms.get(&key) {
            return *g;
        }
        let (positions, tris) = weld(&mesh.positions, &mesh.triangles);
        let t = Tess {
            positions,
            normals: Vec::new(),
            uv: Vec::new(),
            tris,
        };
        self.store(key, &t)
    }

    fn store(&mut self, key: GeomKey, t: &Tess) -> Geom {
        use json::accessor::Type;
        use json::buffer::Target::ArrayBuffer;
        let positions = self.floats(&t.positions, Type::Vec3, true, Some(ArrayBuffer));
        let normals = (!t.normals.is_empty())
            .then(|| self.floats(&t.normals, Type::Vec3, false, Some(ArrayBuffer)));
        let uv =
            (!t.uv.is_empty()).then(|| self.floats(&t.uv, Type::Vec2, false, Some(ArrayBuffer)));
        let indices = self.indices(&t.tris);
        let g = Geom {
            positions,
            normals,
            uv,
            indices,
        };
        self.geoms.insert(key, g);
        g
    }

    fn material(&mut self, name: &str, srgb: [f32; 4]) -> json::Index<json::Material> {
        let key = format!("{name}|{srgb:?}");
        if let Some(m) = self.materials.get(&key) {
            return *m;
        }
        let c = [
            linear(srgb[0]),
            linear(srgb[1]),
            linear(srgb[2]),
            srgb[3].clamp(0.0, 1.0),
        ];
        let m = self.root.push(json::Material {
            name: Some(name.to_string()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(c),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.8),
                ..Default::default()
            },
            alpha_mode: Checked::Valid(if c[3] < 1.0 {
                json::material::AlphaMode::Blend
            } else {
                json::material::AlphaMode::Opaque
            }),
            ..Default::default()
        });
        self.materials.insert(key, m);
        m
    }

    fn mesh(
        &mut self,
        key: GeomKey,
        geom: Geom,
        material: json::Index<json::Material>,
        name: &str,
    ) -> json::Index<json::Mesh> {
        if let Some(m) = self.meshes.get(&(key, material.value() as u32)) {
            return *m;
        }
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(
            Checked::Valid(json::mesh::Semantic::Positions),
            geom.positions,
        );
        if let Some(n) = geom.normals {
            attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), n);
        }
        if let Some(uv) = geom.uv {
            attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), uv);
        }
        let m = self.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(name.to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(geom.indices),
                material: Some(material),
                mode: Checked::Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        });
        self.meshes.insert((key, material.value() as u32), m);
        m
    }

    /// A node drawing a primitive shape placed at `pose` in its parent's frame.
    fn shape_node(
        &mut self,
        name: String,
        shape: &Shape,
        pose: &Pose,
        material: (&str, [f32; 4]),
    ) -> Result<json::Index<json::Node>, ShareError> {
        let (key, scale) = match *shape {
            Shape::Cuboid { half_extents: h } => (GeomKey::Cube, (h * 2.0).to_array()),
            Shape::Sphere { radius } => (GeomKey::Sphere, [radius; 3]),
            Shape::Cylinder {
                radius,
                half_height,
            } => (GeomKey::Cylinder, [radius, radius, half_height]),
            Shape::Capsule {
                radius,
                half_height,
            } => (
                GeomKey::Capsule(radius.to_bits(), half_height.to_bits()),
                [1.0; 3],
            ),
            Shape::Hull { id, .. } => (GeomKey::Hull(id), [1.0; 3]),
        };
        let geom = self.geom(key)?;
        let mat = self.material(material.0, material.1);
        let mesh = self.mesh(key, geom, mat, material.0);
        let mut n = node(name);
        set_pose(&mut n, pose);
        if scale != [1.0; 3] {
            n.scale = Some(scale.map(|v| v.max(1e-6) as f32));
        }
        n.mesh = Some(mesh);
        Ok(self.root.push(n))
    }

    fn group(
        &mut self,
        name: &str,
        pose: &Pose,
        children: Vec<json::Index<json::Node>>,
    ) -> json::Index<json::Node> {
        let mut n = node(name);
        set_pose(&mut n, pose);
        if !children.is_empty() {
            n.children = Some(children);
        }
        self.root.push(n)
    }
}

/// Triangles with optional normals and texture coordinates.
struct Tess {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uv: Vec<[f32; 2]>,
    tris: Vec<[u32; 3]>,
}

/// One vertex per distinct position (mesh files often repeat a vertex for every triangle that
/// uses it); degenerate triangles dropped. The meshes carry no normals (viewers shade them
/// flat), so nothing is lost, and a GLB of meshes is several times smaller.
fn weld(positions: &[[f32; 3]], tris: &[[u32; 3]]) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut out = Vec::new();
    let mut remap = Vec::with_capacity(positions.len());
    for p in positions {
        let key = p.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
        let i = *index.entry(key).or_insert_with(|| {
            out.push(*p);
            (out.len() - 1) as u32
        });
        remap.push(i);
    }
    let tris = tris
        .iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|i| remap.get(i as usize).copied());
            let (a, b, c) = (a?, b?, c?);
            (a != b && b != c && a != c).then_some([a, b, c])
        })
        .collect();
    (out, tris)
}

/// A unit cube (half extent 0.5), flat faces.
fn cube() -> Tess {
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    let mut t = Tess {
        positions: Vec::new(),
        normals: Vec::new(),
        uv: Vec::new(),
        tris: Vec::new(),
    };
    for (n, u, v) in faces {
        let base = t.positions.len() as u32;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            t.positions
                .push(std::array::from_fn(|k| 0.5 * (n[k] + a * u[k] + b * v[k])));
            t.normals.push(n);
        }
        t.tris.push([base, base + 1, base + 2]);
        t.tris.push([base, base + 2, base + 3]);
    }
    t
}

/// A floor quad over [0, 1]² (z = 0) with texture coordinates: v = 0 at y = 1 (the image's
/// top row is the heatmap's largest y).
fn quad() -> Tess {
    Tess {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uv: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        tris: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// Rings of a sphere-like surface: for each ring its polar angle and the z offset of its
/// centre (a capsule's two hemispheres); a unit sphere when `rings` is empty.
fn sphere_rings(rings: &[(f64, f64)], stacks: usize, slices: usize) -> Tess {
    let default: Vec<(f64, f64)> = (0..=stacks)
        .map(|i| (std::f64::consts::PI * i as f64 / stacks as f64, 0.0))
        .collect();
    let rings = if rings.is_empty() {
        &default[..]
    } else {
        rings
    };
    let mut t = Tess {
        positions: Vec::new(),
        normals: Vec::new(),
        uv: Vec::new(),
        tris: Vec::new(),
    };
    for &(theta, dz) in rings {
        for j in 0..=slices {
            let phi = std::f64::consts::TAU * j as f64 / slices as f64;
            let n = [
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ];
            t.normals.push(n.map(|v| v as f32));
            t.positions
                .push([n[0] as f32, n[1] as f32, (n[2] + dz) as f32]);
        }
    }
    let w = (slices + 1) as u32;
    for i in 0..rings.len().saturating_sub(1) as u32 {
        for j in 0..slices as u32 {
            let a = i * w + j;
            let b = a + w;
            t.tris.push([a, b, a + 1]);
            t.tris.push([a + 1, b, b + 1]);
        }
    }
    t
}

/// A capsule along z: radius `r`, segment ±`h`.
fn capsule(r: f64, h: f64, stacks: usize, slices: usize) -> Tess {
    let half = stacks / 2;
    let mut rings = Vec::new();
    for i in 0..=half {
        rings.push((
            std::f64::consts::PI * i as f64 / stacks as f64,
            h / r.max(1e-9),
        ));
    }
    for i in half..=stacks {
        rings.push((
            std::f64::consts::PI * i as f64 / stacks as f64,
            -h / r.max(1e-9),
        ));
    }
    let mut t = sphere_rings(&rings, stacks, slices);
    for p in &mut t.positions {
        *p = p.map(|v| v * r as f32);
    }
    t
}

/// A frustum along z from z = −1 (radius `r0`) to z = +1 (radius `r1`), capped.
fn frustum(r0: f64, r1: f64, slices: usize) -> Tess {
    let mut t = Tess {
        positions: Vec::new(),
        normals: Vec::new(),
        uv: Vec::new(),
        tris: Vec::new(),
    };
    let slope = (r0 - r1) / 2.0;
    for j in 0..=slices {
        let phi = std::f64::consts::TAU * j as f64 / slices as f64;
        let (s, c) = phi.sin_cos();
        let n = DVec3::new(c, s, slope).normalize();
        let n = [n.x as f32, n.y as f32, n.z as f32];
        t.positions.push([(r0 * c) as f32, (r0 * s) as f32, -1.0]);
        t.normals.push(n);
        t.positions.push([(r1 * c) as f32, (r1 * s) as f32, 1.0]);
        t.normals.push(n);
    }
    for j in 0..slices as u32 {
        let (b0, t0, b1, t1) = (2 * j, 2 * j + 1, 2 * j + 2, 2 * j + 3);
        t.tris.push([b0, b1, t0]);
        t.tris.push([t0, b1, t1]);
    }
    for (r, z) in [(r1, 1.0f32), (r0, -1.0f32)] {
        if r <= 0.0 {
            continue;
        }
        let centre = t.positions.len() as u32;
        t.positions.push([0.0, 0.0, z]);
        t.normals.push([0.0, 0.0, z]);
        for j in 0..=slices {
            let phi = std::f64::consts::TAU * j as f64 / slices as f64;
            t.positions
                .push([(r * phi.cos()) as f32, (r * phi.sin()) as f32, z]);
            t.normals.push([0.0, 0.0, z]);
        }
        for j in 0..slices as u32 {
            let (a, b) = (centre + 1 + j, centre + 2 + j);
            t.tris.push(if z > 0.0 {
                [centre, a, b]
            } else {
                [centre, b, a]
            });
        }
    }
    t
}

/// An axis-aligned box (in the object's frame) of one part: for colouring beds as the
/// renderer does.
fn part_box(p: &PlacedShape) -> (DVec3, DVec3) {
    let h = p.shape.half_extents();
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for k in 0..8 {
        let c = DVec3::new(
            if k & 1 == 0 { -h.x } else { h.x },
            if k & 2 == 0 { -h.y } else { h.y },
            if k & 4 == 0 { -h.z } else { h.z },
        );
        let w = p.pose.transform_point(c);
        lo = lo.min(w);
        hi = hi.max(w);
    }
    (lo, hi)
}

fn obstacle_colors(o: &Obstacle) -> Vec<[f32; 4]> {
    let boxes: Vec<(DVec3, DVec3)> = o.parts.iter().map(part_box).collect();
    o.parts
        .iter()
        .enumerate()
        .map(|(i, part)| match o.category {
            Category::Wall => palette::WALL,
            Category::Furniture | Category::Room => palette::WOOD,
            Category::Wheelchair => match part.shape {
                Shape::Cylinder { .. } => palette::TYRE,
                _ => palette::WHEELCHAIR,
            },
            Category::Bed => {
                let (lo, hi) = boxes[i];
                let size = hi - lo;
                if lo.z < 0.01 {
                    palette::BED_BASE
                } else if size.x.min(size.y) < 0.1 {
                    palette::BED_FRAME
                } else {
                    let supports = boxes.iter().enumerate().any(|(j, (olo, ohi))| {
                        j != i
                            && (olo.z - hi.z).abs() < 0.01
                            && olo.x < hi.x - 0.01
                            && ohi.x > lo.x + 0.01
                            && olo.y < hi.y - 0.01
                            && ohi.y > lo.y + 0.01
                    });
                    if supports {
                        palette::BED_FRAME
                    } else {
                        palette::MATTRESS
                    }
                }
            }
        })
        .collect()
}

/// The rotation turning +z onto `dir`.
fn z_to(dir: DVec3) -> DQuat {
    DQuat::from_rotation_arc(DVec3::Z, dir.normalize_or(DVec3::Z))
}

/// The robot's link tree under configuration `k`: link nodes (their transform the parent
/// joint's at `q`) with the visuals as children. Returns the configuration node and, per link,
/// its node.
fn robot_nodes(
    b: &mut Builder,
    scene: &ShareScene,
    k: usize,
    opts: &GlbOptions,
) -> Result<(json::Index<json::Node>, Vec<json::Index<json::Node>>), ShareError> {
    let model = &scene.robot.model;
    let c = &scene.configs[k];
    let label = format!("configuration {}", k + 1);
    let mut link_nodes: Vec<Option<json::Index<json::Node>>> = vec![None; model.links.len()];
    // Children first, so every node can list its children when it is pushed: links are
    // stored parents first, so walk them backwards.
    let mut children: Vec<Vec<json::Index<json::Node>>> = vec![Vec::new(); model.links.len()];
    for (li, link) in model.links.iter().enumerate().rev() {
        let mut kids = std::mem::take(&mut children[li]);
        let color0 = link
            .visuals
            .first()
            .map_or(palette::ROBOT_DEFAULT, |v| v.color);
        let material = format!("robot: {}", link.name);
        if opts.boxes_only {
            for (vi, s) in link.collisions.iter().enumerate() {
                let shape = match s.shape {
                    Shape::Hull { half_extents, .. } => Shape::Cuboid { half_extents },
                    other => other,
                };
                kids.push(b.shape_node(
                    format!("{label} / {} / collision {vi}", link.name),
                    &shape,
                    &s.pose,
                    (&material, color0),
                )?);
            }
        } else {
            for (vi, v) in link.visuals.iter().enumerate() {
                let name = format!("{label} / {} / visual {vi}", link.name);
                let node = match &v.mesh {
                    Some((mesh, at)) => {
                        let key = GeomKey::Mesh(mesh.id);
                        let geom = b.mesh_geom(mesh);
                        let mat = b.material(&material, v.color);
                        let m = b.mesh(key, geom, mat, &material);
                        let mut n = node(name);
                        set_pose(&mut n, at);
                        n.mesh = Some(m);
                        b.root.push(n)
                    }
                    None => {
                        b.shape_node(name, &v.shape.shape, &v.shape.pose, (&material, v.color))?
                    }
                };
                kids.push(node);
            }
        }
        let pose = match link.parent_joint {
            Some(j) => {
                let joint = &model.joints[j];
                let v = joint
                    .q_index
                    .and_then(|i| c.q.get(i))
                    .copied()
                    .unwrap_or(0.0);
                joint.transform(v)
            }
            None => Pose::IDENTITY,
        };
        let n = b.group(&format!("{label} / {}", link.name), &pose, kids);
        link_nodes[li] = Some(n);
        if let Some(j) = link.parent_joint {
            let parent = model.joints[j].parent;
            children[parent].insert(0, n);
        }
    }
    let nodes: Vec<json::Index<json::Node>> = link_nodes
        .into_iter()
        .map(|n| n.ok_or_else(|| ShareError::new("a robot link has no node")))
        .collect::<Result<_, _>>()?;
    let top = b.group(&label, &c.root, vec![nodes[0]]);
    Ok((top, nodes))
}

/// The animation of one configuration's motion: every joint whose value changes, and the
/// root when the base drives.
fn motion_animation(
    b: &mut Builder,
    scene: &ShareScene,
    m: &super::view::MotionView,
    top: json::Index<json::Node>,
    links: &[json::Index<json::Node>],
) {
    use json::accessor::Type;
    let model = &scene.robot.model;
    let t0 = m.times[0];
    let times: Vec<[f32; 1]> = m.times.iter().map(|t| [(t - t0) as f32]).collect();
    let input = b.floats(&times, Type::Scalar, true, None);
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    let mut add = |b: &mut Builder,
                   node: json::Index<json::Node>,
                   path: json::animation::Property,
                   output: json::Index<json::Accessor>| {
        let s = json::Index::new(samplers.len() as u32);
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: Default::default(),
            input,
            interpolation: Checked::Valid(json::animation::Interpolation::Linear),
            output,
        });
        channels.push(json::animation::Channel {
            sampler: s,
            target: json::animation::Target {
                extensions: None,
                extras: Default::default(),
                node,
                path: Checked::Valid(path),
            },
            extensions: None,
            extras: Default::default(),
        });
        let _ = b;
    };
    for (li, link) in model.links.iter().enumerate() {
        let Some(j) = link.parent_joint else { continue };
        let joint = &model.joints[j];
        let Some(qi) = joint.q_index else { continue };
        let vals: Vec<f64> =
            m.q.iter()
                .map(|q| q.get(qi).copied().unwrap_or(0.0))
                .collect();
        let (lo, hi) = vals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        if hi - lo < 1e-9 {
            continue;
        }
        let poses: Vec<Pose> = vals.iter().map(|v| joint.transform(*v)).collect();
        if joint.kind == crate::robot::JointKind::Prismatic {
            let out: Vec<[f32; 3]> = poses
                .iter()
                .map(|p| p.translation.to_array().map(|v| v as f32))
                .collect();
            let acc = b.floats(&out, Type::Vec3, false, None);
            add(b, links[li], json::animation::Property::Translation, acc);
        } else {
            let out = continuous_quats(poses.iter().map(|p| p.rotation));
            let acc = b.floats(&out, Type::Vec4, false, None);
            add(b, links[li], json::animation::Property::Rotation, acc);
        }
    }
    let moves = m.root.windows(2).any(|w| {
        (w[0].translation - w[1].translation).length() > 1e-9 || w[0].angle_to(&w[1]) > 1e-9
    });
    if moves {
        let out: Vec<[f32; 3]> = m
            .root
            .iter()
            .map(|p| p.translation.to_array().map(|v| v as f32))
            .collect();
        let acc = b.floats(&out, Type::Vec3, false, None);
        add(b, top, json::animation::Property::Translation, acc);
        let out = continuous_quats(m.root.iter().map(|p| p.rotation));
        let acc = b.floats(&out, Type::Vec4, false, None);
        add(b, top, json::animation::Property::Rotation, acc);
    }
    if channels.is_empty() {
        return;
    }
    b.root.push(json::Animation {
        extensions: None,
        extras: Default::default(),
        channels,
        name: Some(format!("configuration {} motion", m.config + 1)),
        samplers,
    });
}

/// Unit quaternions with consecutive ones in the same hemisphere, so that linear
/// interpolation takes the short way.
fn continuous_quats(qs: impl Iterator<Item = DQuat>) -> Vec<[f32; 4]> {
    let mut out: Vec<[f32; 4]> = Vec::new();
    let mut prev: Option<DQuat> = None;
    for q in qs {
        let mut q = q.normalize();
        if let Some(p) = prev
            && p.dot(q) < 0.0
        {
            q = -q;
        }
        prev = Some(q);
        out.push(quat32(q));
    }
    out
}

/// The heatmap as an RGBA image, the top row at the largest y: viridis over [vmin, vmax];
/// cells without data and cells where the base cannot stand (under the furniture, mostly)
/// transparent, so the floor and the furniture show through.
fn heatmap_image(h: &super::view::SharedHeatmap) -> image::RgbaImage {
    image::RgbaImage::from_fn(h.nx as u32, h.ny as u32, |i, row| {
        let j = h.ny - 1 - row as usize;
        let i = i as usize;
        let v = h.values[j * h.nx + i];
        if v.is_finite() && !h.is_blocked(i, j) {
            let c = crate::colormap::viridis(((v - h.vmin) / (h.vmax - h.vmin)).clamp(0.0, 1.0));
            image::Rgba([c[0], c[1], c[2], 255])
        } else {
            image::Rgba([0, 0, 0, 0])
        }
    })
}

// The extension struct's fields depend on gltf-json's features (another crate may turn on
// more), so its `..Default::default()` stays.
#[allow(clippy::needless_update)]
fn heatmap_node(
    b: &mut Builder,
    h: &super::view::SharedHeatmap,
) -> Result<json::Index<json::Node>, ShareError> {
    let img = heatmap_image(h);
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| ShareError::new(format!("encoding the heatmap texture: {e}")))?;
    let view = b.view(&png, None);
    let image = b.root.push(json::Image {
        buffer_view: Some(view),
        mime_type: Some(json::image::MimeType("image/png".into())),
        name: Some(format!("heatmap: {}", h.label)),
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let sampler = b.root.push(json::texture::Sampler {
        mag_filter: Some(Checked::Valid(json::texture::MagFilter::Nearest)),
        min_filter: Some(Checked::Valid(json::texture::MinFilter::Nearest)),
        name: Some("nearest".into()),
        wrap_s: Checked::Valid(json::texture::WrappingMode::ClampToEdge),
        wrap_t: Checked::Valid(json::texture::WrappingMode::ClampToEdge),
        extensions: None,
        extras: Default::default(),
    });
    let texture = b.root.push(json::Texture {
        name: Some("heatmap".into()),
        sampler: Some(sampler),
        source: image,
        extensions: None,
        extras: Default::default(),
    });
    let material = b.root.push(json::Material {
        name: Some(format!("heatmap: {}", h.label)),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_texture: Some(json::texture::Info {
                index: texture,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            ..Default::default()
        },
        alpha_mode: Checked::Valid(json::material::AlphaMode::Mask),
        alpha_cutoff: Some(json::material::AlphaCutoff(0.5)),
        double_sided: true,
        extensions: Some(json::extensions::material::Material {
            unlit: Some(json::extensions::material::Unlit {}),
            ..Default::default()
        }),
        ..Default::default()
    });
    let geom = b.geom(GeomKey::Quad)?;
    let mesh = b.mesh(GeomKey::Quad, geom, material, "heatmap");
    let mut n = node(format!("heatmap ({})", h.label));
    // Just above the floor, below everything standing on it.
    n.translation = Some([h.x[0] as f32, h.y[0] as f32, 0.002]);
    n.scale = Some([(h.x[1] - h.x[0]) as f32, (h.y[1] - h.y[0]) as f32, 1.0]);
    n.mesh = Some(mesh);
    b.root.extensions_used.push("KHR_materials_unlit".into());
    Ok(b.root.push(n))
}

/// The GLB of a shared scene.
pub fn write_glb(scene: &ShareScene, opts: &GlbOptions) -> Result<Vec<u8>, ShareError> {
    let mut b = Builder::new();
    let mut top = Vec::new();
    // The room: a floor slab under the furniture, then one node per object.
    let mut room = Vec::new();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for o in &scene.world.obstacles {
        if o.category == Category::Wall {
            continue;
        }
        for p in &o.parts {
            let (a, c) = part_box(p);
            lo = lo.min(a);
            hi = hi.max(c);
        }
    }
    for c in &scene.configs {
        lo = lo.min(c.root.translation - DVec3::splat(0.5));
        hi = hi.max(c.root.translation + DVec3::splat(0.5));
    }
    if lo.x.is_finite() {
        let margin = 0.5;
        let size = DVec3::new(hi.x - lo.x + 2.0 * margin, hi.y - lo.y + 2.0 * margin, 0.01);
        let centre = DVec3::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), -0.005);
        room.push(b.shape_node(
            "floor".into(),
            &Shape::Cuboid {
                half_extents: size * 0.5,
            },
            &Pose::from_translation(centre),
            ("room: floor", palette::FLOOR),
        )?);
    }
    for o in &scene.world.obstacles {
        let colors = obstacle_colors(o);
        let mut parts = Vec::new();
        for (i, (p, c)) in o.parts.iter().zip(colors).enumerate() {
            parts.push(b.shape_node(
                format!("{} part {}", o.name, i + 1),
                &p.shape,
                &p.pose,
                (&format!("room: {:?}", o.category).to_lowercase(), c),
            )?);
        }
        if let Some(r) = &o.mesh {
            // A mesh room: its kept triangles (world frame) in its colour.
            let tri = r.0.draw_mesh();
            let key = GeomKey::Mesh(tri.id);
            let geom = b.mesh_geom(&tri);
            let mat = b.material("room: mesh", r.0.display_color());
            let m = b.mesh(key, geom, mat, "room: mesh");
            let mut n = node(format!("{} mesh", o.name));
            n.mesh = Some(m);
            parts.push(b.root.push(n));
        }
        room.push(b.group(&o.name, &Pose::IDENTITY, parts));
    }
    top.push(b.group("room", &Pose::IDENTITY, room));
    let mut person = Vec::new();
    for (f, p) in &scene.world.person.parts {
        person.push(b.shape_node(
            format!("person: {}", f.name()),
            &p.shape,
            &p.pose,
            (&format!("person: {}", f.name()), palette::person(*f)),
        )?);
    }
    top.push(b.group("person", &Pose::IDENTITY, person));
    let mut robots = Vec::new();
    for k in 0..scene.configs.len() {
        let (node, links) = robot_nodes(&mut b, scene, k, opts)?;
        robots.push(node);
        for m in scene.motions.iter().filter(|m| m.config == k) {
            motion_animation(&mut b, scene, m, node, &links);
        }
    }
    top.extend(robots);
    let mut goals = Vec::new();
    for g in &scene.goals {
        let dir = g.pose.transform_vector(DVec3::X);
        let head = 0.025;
        let shaft = GOAL_ARROW_LENGTH - head;
        let from = g.pose.translation - dir * GOAL_ARROW_LENGTH;
        let (mat_name, color) = match g.reached_by {
            Some(_) => ("goal: reached", palette::REACHED),
            None => ("goal: not reached", palette::NOT_REACHED),
        };
        let rot = z_to(dir);
        let s = b.shape_node(
            format!("goal {} ({}) shaft", g.index, g.frame.name()),
            &Shape::Cylinder {
                radius: 0.005,
                half_height: shaft / 2.0,
            },
            &Pose::new(from + dir * (shaft / 2.0), rot),
            (mat_name, color),
        )?;
        let cone_geom = b.geom(GeomKey::Cone)?;
        let mat = b.material(mat_name, color);
        let cone_mesh = b.mesh(GeomKey::Cone, cone_geom, mat, mat_name);
        let mut cone = node(format!("goal {} ({}) head", g.index, g.frame.name()));
        set_pose(
            &mut cone,
            &Pose::new(g.pose.translation - dir * (head / 2.0), rot),
        );
        cone.scale = Some([0.014, 0.014, (head / 2.0) as f32]);
        cone.mesh = Some(cone_mesh);
        let cone = b.root.push(cone);
        let mut parts = vec![s, cone];
        // A stroke: its path on the body, one thin cylinder per step (at most 40).
        let n = g.stroke.len();
        let every = n.div_ceil(40).max(1);
        let pts: Vec<DVec3> = g
            .stroke
            .iter()
            .step_by(every)
            .chain(g.stroke.last().filter(|_| (n - 1) % every != 0))
            .map(|p| p.translation)
            .collect();
        for (j, w) in pts.windows(2).enumerate() {
            let d = w[1] - w[0];
            let len = d.length();
            if len < 1e-6 {
                continue;
            }
            parts.push(b.shape_node(
                format!(
                    "goal {} ({}) stroke step {}",
                    g.index,
                    g.frame.name(),
                    j + 1
                ),
                &Shape::Cylinder {
                    radius: 0.004,
                    half_height: len / 2.0,
                },
                &Pose::new(0.5 * (w[0] + w[1]), z_to(d / len)),
                (mat_name, color),
            )?);
        }
        let label = match g.reached_by {
            Some(k) => format!(
                "goal {} ({}), reached from configuration {}",
                g.index,
                g.frame.name(),
                k + 1
            ),
            None => format!("goal {} ({}), not reached", g.index, g.frame.name()),
        };
        goals.push(b.group(&label, &Pose::IDENTITY, parts));
    }
    top.push(b.group("goals", &Pose::IDENTITY, goals));
    if let Some(h) = &scene.heatmap {
        top.push(heatmap_node(&mut b, h)?);
    }
    // Z-up → Y-up: −90° about x.
    let up = Pose::from_rotation(DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2));
    let root = b.group(
        &format!(
            "{} — {} (Z-up world turned to Y-up)",
            scene.scene_name, scene.task
        ),
        &up,
        top,
    );
    let s = b.root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(scene.scene_name.clone()),
        nodes: vec![root],
    });
    b.root.scene = Some(s);
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let json_text = json::serialize::to_vec(&b.root)
        .map_err(|e| ShareError::new(format!("writing the glTF JSON: {e}")))?;
    let bin = std::mem::take(&mut b.bin);
    glb_bytes(&json_text, &bin)
}

/// A GLB container: header, JSON chunk (padded with spaces), BIN chunk (padded with zeros).
fn glb_bytes(json_text: &[u8], bin: &[u8]) -> Result<Vec<u8>, ShareError> {
    let glb = ::gltf::binary::Glb {
        header: ::gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: std::borrow::Cow::Borrowed(json_text),
        bin: Some(std::borrow::Cow::Borrowed(bin)),
    };
    glb.to_vec()
        .map_err(|e| ShareError::new(format!("writing the GLB container: {e}")))
}
