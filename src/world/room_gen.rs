//! Test rooms: a scene's fixed furniture as a triangle mesh, clean or made to look like a scan
//! (subdivided, with noise and holes), and the matching scene with one `Mesh` object instead.
//!
//! No room scan with a permissive licence is at hand, so these meshes are the rooms the mesh
//! path is tested and benchmarked on: the primitive scene is the ground truth.

use glam::DVec3;
use rand::{Rng, SeedableRng};

use super::furniture::ObjectKind;
use super::room::{MeshData, MeshUnits, UpAxis};
use super::room_file::DEFAULT_MESH_COLOR;
use super::scene::{Control, EnvState, FloorPose, Placement, Scene, SceneObject};
use crate::geometry::{PlacedShape, Shape};

/// How to make the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct GenOptions {
    /// Longest edge of a face's grid cells (m); 0: faces as they are (two triangles a box
    /// face).
    pub max_edge: f64,
    /// Each vertex moves by up to this much (m) in a random direction (a scan's noise).
    pub noise: f64,
    /// Side of the square holes (m); 0: none. Faces are then gridded at most this fine.
    pub holes: f64,
    /// Fraction of grid cells left out as holes.
    pub hole_rate: f64,
    pub seed: u64,
    /// Add the room's floor (as a scan has; the room fit finds it and drops it).
    pub floor: bool,
    /// Tilt (degrees, about x) and lift (m) of the whole mesh: a scan whose floor is not
    /// z = 0.
    pub tilt_deg: f64,
    pub lift: f64,
    /// Segments of a cylinder's side.
    pub segments: usize,
}

impl Default for GenOptions {
    fn default() -> Self {
        GenOptions {
            max_edge: 0.0,
            noise: 0.0,
            holes: 0.0,
            hole_rate: 0.01,
            seed: 1,
            floor: true,
            tilt_deg: 0.0,
            lift: 0.0,
            segments: 32,
        }
    }
}

/// The objects of a scene that become mesh: fixed in place (control and placement Fixed),
/// not the person's support, not a robot mount, not already a mesh.
pub fn bakeable(scene: &Scene) -> Vec<usize> {
    scene
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| {
            o.control == Control::Fixed
                && o.placement == Placement::Fixed
                && o.name != scene.person.on
                && scene.robot.mount.as_deref() != Some(o.name.as_str())
                && !matches!(o.kind, ObjectKind::Mesh { .. })
        })
        .map(|(i, _)| i)
        .collect()
}

struct Builder<'a> {
    mesh: MeshData,
    opts: &'a GenOptions,
    rng: rand_chacha::ChaCha8Rng,
}

impl Builder<'_> {
    fn vertex(&mut self, p: DVec3) -> u32 {
        let mut p = p;
        if self.opts.noise > 0.0 {
            // Uniform in the ball of radius `noise`.
            loop {
                let d = DVec3::new(
                    self.rng.random_range(-1.0..1.0),
                    self.rng.random_range(-1.0..1.0),
                    self.rng.random_range(-1.0..1.0),
                );
                if d.length_squared() <= 1.0 {
                    p += d * self.opts.noise;
                    break;
                }
            }
        }
        self.mesh.positions.push(p);
        (self.mesh.positions.len() - 1) as u32
    }

    fn cell(&self) -> f64 {
        match (self.opts.max_edge > 0.0, self.opts.holes > 0.0) {
            (true, true) => self.opts.max_edge.min(self.opts.holes),
            (true, false) => self.opts.max_edge,
            (false, true) => self.opts.holes,
            (false, false) => f64::INFINITY,
        }
    }

    /// A planar quad o, o + u, o + u + v, o + v, gridded and holed.
    fn quad(&mut self, o: DVec3, u: DVec3, v: DVec3) {
        let cell = self.cell();
        let n = |e: DVec3| ((e.length() / cell).ceil() as usize).clamp(1, 100_000);
        let (nu, nv) = (n(u), n(v));
        let base = self.mesh.positions.len() as u32;
        for j in 0..=nv {
            for i in 0..=nu {
                let p = o + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64);
                self.vertex(p);
            }
        }
        let at = |i: usize, j: usize| base + (i + j * (nu + 1)) as u32;
        for j in 0..nv {
            for i in 0..nu {
                if self.opts.holes > 0.0 && nu * nv > 4 && self.rng.random_bool(self.opts.hole_rate)
                {
                    continue;
                }
                self.mesh
                    .triangles
                    .push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                self.mesh
                    .triangles
                    .push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }

    fn triangle(&mut self, a: DVec3, b: DVec3, c: DVec3) {
        let i = self.vertex(a);
        let j = self.vertex(b);
        let k = self.vertex(c);
        self.mesh.triangles.push([i, j, k]);
    }

    fn part(&mut self, p: &PlacedShape) -> Result<(), String> {
        let pose = p.pose;
        let w = |l: DVec3| pose.transform_point(l);
        match p.shape {
            Shape::Cuboid { half_extents: h } => {
                let c = |sx: f64, sy: f64, sz: f64| w(DVec3::new(sx * h.x, sy * h.y, sz * h.z));
                // Six faces: origin corner and two edges.
                let faces = [
                    (c(-1., -1., -1.), c(1., -1., -1.), c(-1., 1., -1.)),
                    (c(-1., -1., 1.), c(1., -1., 1.), c(-1., 1., 1.)),
                    (c(-1., -1., -1.), c(1., -1., -1.), c(-1., -1., 1.)),
                    (c(-1., 1., -1.), c(1., 1., -1.), c(-1., 1., 1.)),
                    (c(-1., -1., -1.), c(-1., 1., -1.), c(-1., -1., 1.)),
                    (c(1., -1., -1.), c(1., 1., -1.), c(1., -1., 1.)),
                ];
                for (o, a, b) in faces {
                    self.quad(o, a - o, b - o);
                }
                Ok(())
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                let n = self.opts.segments.max(8);
                // The circumscribed polygon: the mesh holds the cylinder.
                let r = radius / (std::f64::consts::PI / n as f64).cos();
                let ring = |k: usize, z: f64| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    w(DVec3::new(r * a.cos(), r * a.sin(), z))
                };
                for k in 0..n {
                    let (a0, a1) = (ring(k, -half_height), ring(k + 1, -half_height));
                    let b0 = ring(k, half_height);
                    self.quad(a0, a1 - a0, b0 - a0);
                    self.triangle(w(DVec3::new(0.0, 0.0, -half_height)), a0, a1);
                    self.triangle(
                        w(DVec3::new(0.0, 0.0, half_height)),
                        ring(k, half_height),
                        ring(k + 1, half_height),
                    );
                }
                Ok(())
            }
            other => Err(format!(
                "a {other:?} cannot be written as a room mesh (boxes and cylinders only)"
            )),
        }
    }
}

/// The scene's bakeable furniture (see [`bakeable`]) at its default state as one triangle
/// mesh (metres, z up), with the floor when asked.
pub fn furniture_mesh(scene: &Scene, opts: &GenOptions) -> Result<MeshData, String> {
    let state: EnvState = scene.default_state();
    let world = scene
        .instantiate(&state)
        .map_err(|e| format!("the scene cannot be built: {e}"))?;
    let mut b = Builder {
        mesh: MeshData {
            base_color: DEFAULT_MESH_COLOR,
            ..MeshData::default()
        },
        opts,
        rng: rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed),
    };
    for i in bakeable(scene) {
        for p in &world.obstacles[i].parts {
            b.part(p)
                .map_err(|e| format!("object \"{}\": {e}", scene.objects[i].name))?;
        }
    }
    if opts.floor {
        let (fx, fy) = (scene.room.floor_x, scene.room.floor_y);
        let o = DVec3::new(fx[0], fy[0], 0.0);
        b.quad(o, DVec3::X * (fx[1] - fx[0]), DVec3::Y * (fy[1] - fy[0]));
    }
    let mut mesh = b.mesh;
    if mesh.triangles.is_empty() {
        return Err("the scene has no fixed furniture to write".into());
    }
    if opts.tilt_deg != 0.0 || opts.lift != 0.0 {
        let q = glam::DQuat::from_rotation_x(opts.tilt_deg.to_radians());
        for p in &mut mesh.positions {
            *p = q * *p + DVec3::Z * opts.lift;
        }
    }
    Ok(mesh)
}

/// The scene with its bakeable objects replaced by one `Mesh` object named `room` reading
/// `file` (relative to where the scene will be written).
pub fn mesh_scene(scene: &Scene, file: &str, fit_floor: bool) -> Scene {
    let baked = bakeable(scene);
    let mut out = scene.clone();
    out.objects = scene
        .objects
        .iter()
        .enumerate()
        .filter(|(i, _)| !baked.contains(i))
        .map(|(_, o)| o.clone())
        .collect();
    let mut name = "room".to_string();
    while out.objects.iter().any(|o| o.name == name) {
        name.push('_');
    }
    out.objects.insert(
        0,
        SceneObject {
            name,
            kind: ObjectKind::Mesh {
                file: file.to_string(),
                units: MeshUnits::Metres,
                up: UpAxis::Z,
                scale: 1.0,
                floor: if fit_floor {
                    super::room::FloorMode::Fit
                } else {
                    super::room::FloorMode::Keep
                },
                exclude: Vec::new(),
                seed: None,
                voxel: super::room::DEFAULT_VOXEL,
                simplify: 0.0,
                resolved: None,
            },
            pose: FloorPose {
                x: 0.0,
                y: 0.0,
                yaw_deg: 0.0,
            },
            control: Control::Fixed,
            placement: Placement::Fixed,
        },
    );
    if !out.name.is_empty() {
        out.name = format!("{}_mesh", out.name);
    }
    out.description = format!(
        "{} Fixed furniture as the triangle mesh {file}.",
        scene.description
    )
    .trim()
    .to_string();
    out
}
