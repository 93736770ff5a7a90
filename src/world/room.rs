//! A triangle mesh (a scan or a CAD model) as a solid the robot cannot pass: [`RoomSolid`].
//!
//! Scans are hollow, holed and unoriented shells: a robot link wholly inside a scanned bed, or
//! passing through a small hole, touches no triangle. The mesh is therefore made solid:
//!
//! 1. The mesh is placed in the world (units, up axis, scale, the floor levelled to z = 0, the
//!    object's pose); the floor's own triangles and the `exclude` boxes are dropped.
//! 2. A voxel grid of edge `h` (`voxel`, default 2 cm) marks every voxel a triangle touches
//!    (*surface*, S; conservatively: the voxels of the boxes of pieces of the triangle no
//!    longer than `h`).
//! 3. Free space is flood-filled (6-connected) from seeds inside the room (the robot's base
//!    region, or the object's `seed`) through voxels whose 3×3×3 neighbourhood holds no
//!    surface voxel, then grown back by one voxel (6-connected) into the non-surface voxels
//!    next to it. What is neither reached nor surface is *interior*, I: solid.
//! 4. Two exact Euclidean distance fields over the voxel centres: to the nearest non-free
//!    voxel (S or I) and to the nearest interior voxel.
//!
//! A query shape `Q` (bounding radius `r`, environment margin `m`) at centre `c`:
//! - if the distance field at `c` is more than `r + m + √3·h` → free (one array read);
//! - if `c` lies in an interior voxel → hit;
//! - otherwise an exact test against the triangles whose boxes come within `m` (parry's
//!   closest points with a `m` margin), and, when `Q` comes near interior voxels and either `c`
//!   is in the surface band or `m` is less than half the sealed hole width, an exact test
//!   against those interior voxel cubes (each inflated by `m`).
//!
//! # The guarantee
//! With voxel edge `h`:
//! - **Holes are sealed** when narrower than `2h` (the largest disc in the hole; 4 cm at the
//!   default 2 cm voxel): crossing the shell, the flood fill needs a `3h` cube clear of
//!   triangles on both sides of the hole, and the one-voxel regrowth crosses at most a `2.2h`
//!   disc. A sealed enclosure (a hollow bed, wardrobe, radiator) is solid.
//! - **A shape in a sealed enclosure collides** when its centre lies in an interior voxel or it
//!   overlaps one (checked exactly); a shape with its centre within the surface band and
//!   smaller than a voxel may be missed; robot links inflated by the 3 cm margin are not.
//! - **Passing a sealed hole**: a shape that passes a hole narrower than `2h` without touching
//!   its rim is narrower than `2h`; with `m ≥ h` (the default margin 3 cm at 2 cm voxels) its
//!   inflated size is at least `2h` and so it touches a triangle, which is tested exactly.
//!   With a smaller margin the interior voxels are tested as well.
//! - **Open space is exact**: away from interior voxels the test is the exact distance to the
//!   triangles against the margin, as for primitive furniture. Interior voxels reach at most
//!   one voxel into concave corners narrower than `2h`.
//! - Everything below the floor (z < 0 after levelling) is ignored, as the primitive world
//!   ignores the floor: the robot stands on it.
//!
//! Built once per file and parameters ([`load`], cached) and shared by every world instance.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use glam::{DQuat, DVec3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use serde::{Deserialize, Serialize};

pub use super::room_file::{MeshData, read_mesh, write_mesh};

/// Length unit of a mesh file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum MeshUnits {
    #[default]
    Metres,
    Centimetres,
    Millimetres,
}

impl MeshUnits {
    pub fn metres(self) -> f64 {
        match self {
            MeshUnits::Metres => 1.0,
            MeshUnits::Centimetres => 0.01,
            MeshUnits::Millimetres => 0.001,
        }
    }
}

/// Which of the file's axes points up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum UpAxis {
    /// CAD, STL and most robotics files.
    #[default]
    Z,
    /// glTF, most phone scans and game engines.
    Y,
}

/// Where the mesh's floor is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FloorMode {
    /// Fit the floor plane from the mesh (its lowest large horizontal surface) and level it
    /// to z = 0 (a scan whose floor is not at z = 0, or slightly tilted).
    #[default]
    Fit,
    /// The file's z = 0 (after `up`) is the floor (a single piece of furniture, a CAD model).
    Keep,
}

/// A box (world frame, metres) whose triangles are dropped: the scan's own bed or chair where
/// the parametric one replaces it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcludeBox {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl ExcludeBox {
    fn contains(&self, p: DVec3) -> bool {
        p.cmpge(DVec3::from_array(self.min)).all() && p.cmple(DVec3::from_array(self.max)).all()
    }
}

/// Default voxel edge (m).
pub const DEFAULT_VOXEL: f64 = 0.02;
/// Triangles wholly below this height (m, after levelling) belong to the floor and are dropped.
pub const FLOOR_CLEARANCE: f64 = 0.02;
/// Most voxels a room grid may have.
pub const MAX_VOXELS: usize = 150_000_000;

/// Everything that decides a room's solid.
#[derive(Debug, Clone, PartialEq)]
pub struct RoomParams {
    pub file: PathBuf,
    pub units: MeshUnits,
    pub up: UpAxis,
    pub scale: f64,
    pub floor: FloorMode,
    pub exclude: Vec<ExcludeBox>,
    /// The object's pose on the floor: x, y, yaw (rad).
    pub pose: [f64; 3],
    pub voxel: f64,
    /// Cell edge (m) of the vertex clustering that simplifies the triangles of the exact
    /// tests; 0 keeps them all. See [`simplify`].
    pub simplify: f64,
    /// Flood-fill seeds: one given point, or candidate points (the largest free component
    /// among them is the room's air).
    pub seeds: Seeds,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Seeds {
    /// A point of open air, and points of the robot's base region its air must reach (a
    /// seed inside a closed object would make the object's inside the room).
    Point(DVec3, Vec<DVec3>),
    Candidates(Vec<DVec3>),
}

/// The floor plane found in the mesh (before levelling, in the file's axes after `up`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorFit {
    /// Tilt of the fitted plane from horizontal (degrees).
    pub tilt_deg: f64,
    /// Height of the plane at the mesh origin (m).
    pub height: f64,
    /// Area of the triangles that make it (m²).
    pub area: f64,
}

const S: u8 = 1; // surface
const B: u8 = 2; // within one voxel of the surface (blocked for the flood fill)
const F: u8 = 4; // free (reached)
const I: u8 = 8; // interior (solid)

/// Statistics of one build, for `check` and `bench rooms`.
#[derive(Debug, Clone, Default)]
pub struct RoomStats {
    pub triangles_read: usize,
    pub triangles_kept: usize,
    pub voxels: usize,
    pub interior_voxels: usize,
    pub free_voxels: usize,
    pub read_seconds: f64,
    pub build_seconds: f64,
    /// Bytes held by the solid (triangles, BVH estimate, grid, fields).
    pub bytes: usize,
}

/// A mesh room made solid; see the module doc for the method and its guarantee.
pub struct RoomSolid {
    /// The file as named in messages.
    pub file: String,
    /// World-frame triangles kept for collision.
    pub tris: Vec<[DVec3; 3]>,
    bvh: Bvh,
    origin: DVec3,
    h: f64,
    dims: [usize; 3],
    state: Vec<u8>,
    d_any: Vec<f32>,
    d_int: Vec<f32>,
    /// How far (m) the simplified triangles may lie from the file's ([`simplify`]; 0 when
    /// not simplified): added to the margin of the exact tests.
    pub simplify_error: f64,
    /// Bounds of the triangles and the grid.
    pub min: DVec3,
    pub max: DVec3,
    pub floor: Option<FloorFit>,
    pub stats: RoomStats,
    /// Linear RGB for drawing: the mean of the vertex colours, or the base colour.
    pub color: [f32; 3],
    draw_mesh: OnceLock<Arc<crate::robot::mesh::TriMesh>>,
}

impl std::fmt::Debug for RoomSolid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "RoomSolid({}, {} triangles, {:?} voxels)",
            self.file,
            self.tris.len(),
            self.dims
        )
    }
}

/// Width (m) of the holes the flood fill is guaranteed to seal.
pub fn sealed_hole_width(voxel: f64) -> f64 {
    2.0 * voxel
}

impl RoomSolid {
    /// The kept triangles (world frame, the floor left out) as a mesh for drawing, built on
    /// first use.
    pub fn draw_mesh(&self) -> Arc<crate::robot::mesh::TriMesh> {
        self.draw_mesh
            .get_or_init(|| {
                let mut positions = Vec::with_capacity(self.tris.len() * 3);
                let mut triangles = Vec::with_capacity(self.tris.len());
                for t in &self.tris {
                    let base = positions.len() as u32;
                    positions.extend(t.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]));
                    triangles.push([base, base + 1, base + 2]);
                }
                Arc::new(crate::robot::mesh::TriMesh::new(positions, triangles))
            })
            .clone()
    }

    /// The voxel edge (m).
    /// [`RoomSolid::color`] as sRGB RGBA, the form the renderer and the glTF export draw.
    pub fn display_color(&self) -> [f32; 4] {
        let c = self.color.map(super::room_file::linear_to_srgb);
        [c[0], c[1], c[2], 1.0]
    }

    pub fn voxel(&self) -> f64 {
        self.h
    }

    /// The cell index of a world point, if inside the grid.
    #[inline]
    pub(crate) fn cell(&self, p: DVec3) -> Option<usize> {
        let q = (p - self.origin) / self.h;
        if !(q.x >= 0.0 && q.y >= 0.0 && q.z >= 0.0) {
            return None;
        }
        let (x, y, z) = (q.x as usize, q.y as usize, q.z as usize);
        if x >= self.dims[0] || y >= self.dims[1] || z >= self.dims[2] {
            return None;
        }
        Some(x + self.dims[0] * (y + self.dims[1] * z))
    }

    /// Is world point `p` solid (inside an enclosed region)? Surface voxels count as free.
    pub fn point_is_interior(&self, p: DVec3) -> bool {
        self.cell(p).is_some_and(|i| self.state[i] & I != 0)
    }

    #[inline]
    pub(crate) fn is_interior(&self, i: usize) -> bool {
        self.state[i] & I != 0
    }

    #[inline]
    pub(crate) fn in_band(&self, i: usize) -> bool {
        self.state[i] & F == 0
    }

    /// Lower bound (m) on the distance from `p` (in cell `i`) to any non-free voxel.
    #[inline]
    pub(crate) fn clear_any(&self, i: usize) -> f64 {
        self.d_any[i] as f64 - self.h * 3f64.sqrt()
    }

    /// Lower bound (m) on the distance from `p` (in cell `i`) to any interior voxel.
    #[inline]
    pub(crate) fn clear_interior(&self, i: usize) -> f64 {
        self.d_int[i] as f64 - self.h * 3f64.sqrt()
    }

    /// Visits the triangles whose boxes meet [lo, hi] until `f` returns true.
    #[inline]
    pub(crate) fn any_triangle_near(
        &self,
        lo: DVec3,
        hi: DVec3,
        mut f: impl FnMut(&[DVec3; 3]) -> bool,
    ) -> bool {
        let aabb = Aabb::new(lo, hi);
        for i in self.bvh.intersect_aabb(&aabb) {
            if f(&self.tris[i as usize]) {
                return true;
            }
        }
        false
    }

    /// Centres of the interior voxels within [lo, hi], visited until `f` returns true.
    pub(crate) fn any_interior_in(
        &self,
        lo: DVec3,
        hi: DVec3,
        mut f: impl FnMut(DVec3) -> bool,
    ) -> bool {
        let to = |v: DVec3| (v - self.origin) / self.h;
        let (a, b) = (to(lo), to(hi));
        let clamp = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n.saturating_sub(1));
        if b.x < 0.0 || b.y < 0.0 || b.z < 0.0 {
            return false;
        }
        if a.x >= self.dims[0] as f64 || a.y >= self.dims[1] as f64 || a.z >= self.dims[2] as f64 {
            return false;
        }
        let (x0, x1) = (clamp(a.x, self.dims[0]), clamp(b.x, self.dims[0]));
        let (y0, y1) = (clamp(a.y, self.dims[1]), clamp(b.y, self.dims[1]));
        let (z0, z1) = (clamp(a.z, self.dims[2]), clamp(b.z, self.dims[2]));
        for z in z0..=z1 {
            for y in y0..=y1 {
                let row = self.dims[0] * (y + self.dims[1] * z);
                for x in x0..=x1 {
                    if self.state[row + x] & I != 0 {
                        let c = self.origin
                            + DVec3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5) * self.h;
                        if f(c) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

/// Places raw mesh positions: units and scale, up axis.
fn to_z_up(p: DVec3, k: f64, up: UpAxis) -> DVec3 {
    let p = p * k;
    match up {
        UpAxis::Z => p,
        UpAxis::Y => DVec3::new(p.x, -p.z, p.y),
    }
}

/// Finds the floor: the lowest large horizontal surface. Returns the rotation that levels it
/// and its height after that rotation.
pub fn fit_floor(
    pos: &[DVec3],
    tris: &[[u32; 3]],
    file: &str,
) -> Result<(DQuat, f64, FloorFit), String> {
    // Every triangle: (area, unit normal facing up, centroid).
    let mut all: Vec<(f64, DVec3, DVec3)> = Vec::with_capacity(tris.len());
    let mut total_area = 0.0;
    for t in tris {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        let n = (b - a).cross(c - a);
        let area2 = n.length();
        if area2 <= 0.0 || !area2.is_finite() {
            continue;
        }
        total_area += area2 * 0.5;
        let mut n = n / area2;
        if n.z < 0.0 {
            n = -n;
        }
        all.push((area2 * 0.5, n, (a + b + c) / 3.0));
    }
    let no_floor = || {
        format!(
            "{file}: no floor found in the mesh (no horizontal surface below everything else \
             covering a fifth of its footprint); if the mesh is one piece of furniture or its \
             floor is z = 0 already, set `floor: Keep`"
        )
    };
    let mut n = DVec3::Z;
    let bin = 0.02;
    let mut height = 0.0;
    let mut area = 0.0;
    for iteration in 0..4 {
        // Near-horizontal (about the current estimate; scan noise tilts small triangles a
        // lot, so the cone is wide), their heights along the normal binned by area.
        let cos_tol = if iteration == 0 { 15f64 } else { 30f64 }
            .to_radians()
            .cos();
        let flat: Vec<&(f64, DVec3, DVec3)> = all
            .iter()
            .filter(|(_, tn, _)| tn.dot(n) >= cos_tol)
            .collect();
        if flat.is_empty() {
            return Err(no_floor());
        }
        let hs: Vec<f64> = flat.iter().map(|(_, _, c)| n.dot(*c)).collect();
        let lo = hs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = hs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let nb = (((hi - lo) / bin) as usize + 1).min(100_000);
        let mut bins = vec![0.0; nb + 2];
        for ((a, _, _), h) in flat.iter().map(|t| **t).zip(&hs) {
            let k = (((h - lo) / bin) as usize).min(nb);
            bins[k] += a;
        }
        // Merge each bin with its neighbours (a tilt or noise spreads the floor).
        let merged: Vec<f64> = (0..bins.len())
            .map(|k| {
                bins[k.saturating_sub(2)..(k + 3).min(bins.len())]
                    .iter()
                    .sum()
            })
            .collect();
        let best = merged.iter().copied().fold(0.0, f64::max);
        let Some(k) = merged.iter().position(|&m| m >= 0.3 * best) else {
            return Err(no_floor());
        };
        let h0 = lo + (k as f64 + 0.5) * bin;
        // Least-squares plane through the centroids within the band (centroid noise averages
        // out; normals of noisy triangles do not), in axes where the estimate is vertical.
        let band = if iteration == 0 { 0.08 } else { 0.03 };
        let r = DQuat::from_rotation_arc(n, DVec3::Z);
        let mut m = glam::DMat3::ZERO;
        let mut v = DVec3::ZERO;
        let mut sa = 0.0;
        for ((a, _, c), h) in flat.iter().map(|t| **t).zip(&hs) {
            if (h - h0).abs() <= band {
                let p = r * c;
                let x = DVec3::new(p.x, p.y, 1.0);
                m += glam::DMat3::from_cols(x * x.x, x * x.y, x * x.z) * a;
                v += x * (p.z * a);
                sa += a;
            }
        }
        if sa <= 0.0 || m.determinant().abs() < 1e-12 {
            return Err(no_floor());
        }
        let abc = m.inverse() * v;
        n = (r.inverse() * DVec3::new(-abc.x, -abc.y, 1.0)).normalize();
        let mut sh = 0.0;
        for ((a, _, c), h) in flat.iter().map(|t| **t).zip(&hs) {
            if (h - h0).abs() <= band {
                sh += n.dot(c) * a;
            }
        }
        height = sh / sa;
        area = sa;
    }
    // The floor must be at the bottom: little of the mesh below it.
    let mut below = 0.0;
    for t in tris {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        let ar = (b - a).cross(c - a).length() * 0.5;
        let cz = n.dot((a + b + c) / 3.0);
        if cz < height - 0.05 {
            below += ar;
        }
    }
    // ... and cover a good part of the mesh's footprint (a room's floor, not a table's top).
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in pos {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let footprint = (hi.x - lo.x) * (hi.y - lo.y);
    if area < 0.25 || area < 0.2 * footprint || below > 0.05 * total_area {
        return Err(no_floor());
    }
    let rot = DQuat::from_rotation_arc(n, DVec3::Z);
    Ok((
        rot,
        height,
        FloorFit {
            tilt_deg: n.z.clamp(-1.0, 1.0).acos().to_degrees(),
            height,
            area,
        },
    ))
}

/// Reads and builds a room solid (see the module doc), uncached.
pub fn build(params: &RoomParams) -> Result<RoomSolid, String> {
    let file = params.file.display().to_string();
    let t0 = std::time::Instant::now();
    let data = read_mesh(&params.file)?;
    let read_seconds = t0.elapsed().as_secs_f64();
    build_from(data, params, &file, read_seconds)
}

/// Builds a room solid from a mesh already read.
pub fn build_from(
    data: MeshData,
    params: &RoomParams,
    file: &str,
    read_seconds: f64,
) -> Result<RoomSolid, String> {
    let t1 = std::time::Instant::now();
    if !(params.scale.is_finite() && params.scale > 0.0) {
        return Err(format!("{file}: scale = {} must be positive", params.scale));
    }
    if !(params.voxel.is_finite() && params.voxel >= 0.005 && params.voxel <= 0.2) {
        return Err(format!(
            "{file}: voxel = {} m must be within 0.005…0.2",
            params.voxel
        ));
    }
    let k = params.units.metres() * params.scale;
    let mut pos: Vec<DVec3> = data
        .positions
        .iter()
        .map(|&p| to_z_up(p, k, params.up))
        .collect();
    let mut floor = None;
    if params.floor == FloorMode::Fit {
        let (rot, height, fit) = fit_floor(&pos, &data.triangles, file)?;
        for p in &mut pos {
            *p = rot * *p - DVec3::Z * height;
        }
        floor = Some(fit);
    }
    let (s, c) = params.pose[2].sin_cos();
    for p in &mut pos {
        *p = DVec3::new(
            c * p.x - s * p.y + params.pose[0],
            s * p.x + c * p.y + params.pose[1],
            p.z,
        );
    }
    let mut tris: Vec<[DVec3; 3]> = Vec::with_capacity(data.triangles.len());
    for t in &data.triangles {
        let v = t.map(|i| pos[i as usize]);
        let centroid = (v[0] + v[1] + v[2]) / 3.0;
        if params.exclude.iter().any(|b| b.contains(centroid)) {
            continue;
        }
        if v.iter().all(|p| p.z < FLOOR_CLEARANCE) {
            continue;
        }
        if (v[1] - v[0]).cross(v[2] - v[0]).length_squared() == 0.0 {
            continue;
        }
        tris.push(v);
    }
    if tris.is_empty() {
        return Err(format!(
            "{file}: nothing of the mesh stands above the floor (all {} triangles lie below \
             {FLOOR_CLEARANCE} m or in `exclude` boxes)",
            data.triangles.len()
        ));
    }
    let h = params.voxel;
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for t in &tris {
        for p in t {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    // The grid also covers the seeds (the robot's base region may reach past the mesh).
    let seed_pts: Vec<DVec3> = match &params.seeds {
        Seeds::Point(p, v) => std::iter::once(*p).chain(v.iter().copied()).collect(),
        Seeds::Candidates(v) => v.clone(),
    };
    for p in seed_pts.iter().filter(|p| p.is_finite()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    // Grid: 3 free voxels around the mesh in x, y and above; two layers below the floor.
    let pad = 3.0 * h;
    let zmin = lo.z.min(0.0) - 2.0 * h;
    let origin = DVec3::new(lo.x - pad, lo.y - pad, zmin);
    let top = DVec3::new(hi.x + pad, hi.y + pad, hi.z + pad);
    let dims_f = ((top - origin) / h).ceil();
    let dims = [dims_f.x as usize, dims_f.y as usize, dims_f.z as usize];
    let n = dims[0]
        .checked_mul(dims[1])
        .and_then(|v| v.checked_mul(dims[2]))
        .unwrap_or(usize::MAX);
    if n > MAX_VOXELS {
        return Err(format!(
            "{file}: the room spans {:.1} × {:.1} × {:.1} m, {n} voxels of {h} m (at most \
             {MAX_VOXELS}); check `units` or set a larger `voxel`",
            top.x - origin.x,
            top.y - origin.y,
            top.z - origin.z
        ));
    }
    let idx = |x: usize, y: usize, z: usize| x + dims[0] * (y + dims[1] * z);
    let mut state = vec![0u8; n];
    // 1. Surface voxels.
    let cellf = |p: DVec3| (p - origin) / h;
    let mut stack: Vec<[DVec3; 3]> = Vec::new();
    for t in &tris {
        stack.push(*t);
        while let Some([a, b, c]) = stack.pop() {
            let (ab, bc, ca) = (a.distance(b), b.distance(c), c.distance(a));
            let longest = ab.max(bc).max(ca);
            if longest > h {
                let (p, q, r) = if longest == ab {
                    (a, b, c)
                } else if longest == bc {
                    (b, c, a)
                } else {
                    (c, a, b)
                };
                let m = (p + q) * 0.5;
                stack.push([p, m, r]);
                stack.push([m, q, r]);
                continue;
            }
            let l = cellf(a.min(b).min(c));
            let u = cellf(a.max(b).max(c));
            let r0 = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
            for z in r0(l.z, dims[2])..=r0(u.z, dims[2]) {
                for y in r0(l.y, dims[1])..=r0(u.y, dims[1]) {
                    for x in r0(l.x, dims[0])..=r0(u.x, dims[0]) {
                        state[idx(x, y, z)] |= S;
                    }
                }
            }
        }
    }
    // 2. Blocked: within one voxel (26-neighbourhood) of the surface; below the floor too.
    let floor_layer = ((0.0 - zmin) / h).floor() as usize; // first layer with centre above 0
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                if state[idx(x, y, z)] & S == 0 {
                    continue;
                }
                for dz in z.saturating_sub(1)..=(z + 1).min(dims[2] - 1) {
                    for dy in y.saturating_sub(1)..=(y + 1).min(dims[1] - 1) {
                        for dx in x.saturating_sub(1)..=(x + 1).min(dims[0] - 1) {
                            state[idx(dx, dy, dz)] |= B;
                        }
                    }
                }
            }
        }
    }
    for z in 0..floor_layer.min(dims[2]) {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                state[idx(x, y, z)] |= B;
            }
        }
    }
    // 3. Flood fill from the seeds.
    let seed_cells: Vec<(DVec3, usize)> = {
        let pts: Vec<DVec3> = match &params.seeds {
            Seeds::Point(p, _) => vec![*p],
            Seeds::Candidates(v) => v.clone(),
        };
        pts.into_iter()
            .filter_map(|p| {
                let q = cellf(p);
                if q.x < 0.0 || q.y < 0.0 || q.z < 0.0 {
                    return None;
                }
                let (x, y, z) = (q.x as usize, q.y as usize, q.z as usize);
                (x < dims[0] && y < dims[1] && z < dims[2]).then(|| (p, idx(x, y, z)))
            })
            .collect()
    };
    let neighbours = |i: usize, out: &mut [usize; 6]| -> usize {
        let x = i % dims[0];
        let y = (i / dims[0]) % dims[1];
        let z = i / (dims[0] * dims[1]);
        let mut k = 0;
        if x > 0 {
            out[k] = i - 1;
            k += 1;
        }
        if x + 1 < dims[0] {
            out[k] = i + 1;
            k += 1;
        }
        if y > 0 {
            out[k] = i - dims[0];
            k += 1;
        }
        if y + 1 < dims[1] {
            out[k] = i + dims[0];
            k += 1;
        }
        if z > 0 {
            out[k] = i - dims[0] * dims[1];
            k += 1;
        }
        if z + 1 < dims[2] {
            out[k] = i + dims[0] * dims[1];
            k += 1;
        }
        k
    };
    let mut chosen: Option<usize> = None;
    match &params.seeds {
        Seeds::Point(p, _) => {
            let Some(&(_, c)) = seed_cells.first() else {
                return Err(format!(
                    "{file}: seed ({:.3}, {:.3}, {:.3}) lies outside the mesh's grid",
                    p.x, p.y, p.z
                ));
            };
            if state[c] & B != 0 {
                return Err(format!(
                    "{file}: seed ({:.3}, {:.3}, {:.3}) lies inside solid or within {:.0} cm \
                     of a surface; give a point in the room's open air",
                    p.x,
                    p.y,
                    p.z,
                    2.0 * h * 100.0
                ));
            }
            chosen = Some(c);
        }
        Seeds::Candidates(_) => {
            // Label components among the candidates; keep the one holding most of them.
            let mut best = (0usize, None);
            let mut comp = vec![0u32; n];
            let mut next = 1u32;
            let mut q: Vec<usize> = Vec::new();
            let mut nb = [0usize; 6];
            for &(_, c) in &seed_cells {
                if state[c] & B != 0 || comp[c] != 0 {
                    continue;
                }
                comp[c] = next;
                q.push(c);
                while let Some(i) = q.pop() {
                    let k = neighbours(i, &mut nb);
                    for &j in &nb[..k] {
                        if comp[j] == 0 && state[j] & B == 0 {
                            comp[j] = next;
                            q.push(j);
                        }
                    }
                }
                next += 1;
            }
            let mut counts: HashMap<u32, usize> = HashMap::new();
            for &(_, c) in &seed_cells {
                if comp[c] != 0 {
                    *counts.entry(comp[c]).or_default() += 1;
                }
            }
            for (&l, &cnt) in &counts {
                if cnt > best.0 || (cnt == best.0 && best.1.is_some_and(|b: u32| l < b)) {
                    best = (cnt, Some(l));
                }
            }
            let Some(l) = best.1 else {
                return Err(format!(
                    "{file}: no open air found in the robot's base region (every seed point lies \
                     in solid or next to a surface); give the mesh object a `seed: (x, y, z)` in \
                     the room's open air"
                ));
            };
            for i in 0..n {
                if comp[i] == l {
                    state[i] |= F;
                }
            }
        }
    }
    if let Some(c) = chosen {
        let mut q = vec![c];
        state[c] |= F;
        let mut nb = [0usize; 6];
        while let Some(i) = q.pop() {
            let k = neighbours(i, &mut nb);
            for &j in &nb[..k] {
                if state[j] & (F | B) == 0 {
                    state[j] |= F;
                    q.push(j);
                }
            }
        }
    }
    // A given seed's air must reach the robot's base region.
    if let Seeds::Point(p, region) = &params.seeds {
        let cells: Vec<usize> = region
            .iter()
            .filter_map(|&q| {
                let c = cellf(q);
                if c.x < 0.0 || c.y < 0.0 || c.z < 0.0 {
                    return None;
                }
                let (x, y, z) = (c.x as usize, c.y as usize, c.z as usize);
                (x < dims[0] && y < dims[1] && z < dims[2]).then(|| idx(x, y, z))
            })
            .filter(|&c| state[c] & B == 0)
            .collect();
        let reached = cells.iter().filter(|&&c| state[c] & F != 0).count();
        if !cells.is_empty() && 2 * reached < cells.len() {
            return Err(format!(
                "{file}: seed ({:.3}, {:.3}, {:.3}) lies inside solid: its enclosed space holds \
                 {reached} of the {} open points of the robot's base region; give a point in the room's open air",
                p.x,
                p.y,
                p.z,
                cells.len()
            ));
        }
    }
    // Regrow by one voxel into non-surface voxels.
    let mut grow: Vec<usize> = Vec::new();
    let mut nb = [0usize; 6];
    for i in 0..n {
        if state[i] & (F | S) != 0 {
            continue;
        }
        let k = neighbours(i, &mut nb);
        if nb[..k]
            .iter()
            .any(|&j| state[j] & F != 0 && state[j] & B == 0)
        {
            grow.push(i);
        }
    }
    for i in grow {
        state[i] |= F;
    }
    // Below the floor nothing is solid; interior is what is neither free nor surface.
    let mut interior = 0;
    let mut free = 0;
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let i = idx(x, y, z);
                if z < floor_layer && state[i] & S == 0 {
                    state[i] |= F;
                }
                if state[i] & (F | S) == 0 {
                    state[i] |= I;
                    interior += 1;
                }
                if state[i] & F != 0 {
                    free += 1;
                }
            }
        }
    }
    // 4. Distance fields.
    let d_any = edt(&state, dims, h, |s| s & F == 0);
    let d_int = edt(&state, dims, h, |s| s & I != 0);
    // 5. The exact tests' triangles, simplified (the solid above used them all), and their BVH.
    let simplify_error = if params.simplify > 0.0 {
        let (kept, err) = simplify(&tris, params.simplify);
        tris = kept;
        err
    } else {
        0.0
    };
    let aabbs: Vec<Aabb> = tris
        .iter()
        .map(|t| Aabb::new(t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])))
        .collect();
    let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &aabbs);
    let min = lo.min(origin);
    let max = hi.max(origin + DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64) * h);
    let color = match &data.colors {
        Some(c) if !c.is_empty() => {
            let mut sum = [0f64; 3];
            for v in c {
                for k in 0..3 {
                    sum[k] += v[k] as f64;
                }
            }
            sum.map(|s| (s / c.len() as f64) as f32)
        }
        _ => data.base_color,
    };
    drop(pos);
    let bytes = tris.len() * (72 + 2 * 64) + n * 9;
    let stats = RoomStats {
        triangles_read: data.triangles.len(),
        triangles_kept: tris.len(),
        voxels: n,
        interior_voxels: interior,
        free_voxels: free,
        read_seconds,
        build_seconds: t1.elapsed().as_secs_f64(),
        bytes,
    };
    Ok(RoomSolid {
        file: file.to_string(),
        tris,
        bvh,
        origin,
        h,
        dims,
        state,
        d_any,
        d_int,
        min,
        max,
        floor,
        stats,
        color,
        draw_mesh: OnceLock::new(),
        simplify_error,
    })
}

/// Vertex clustering: every vertex moved to the mean of the vertices in its cell of edge
/// `cell` (so by at most the cell's diagonal, `√3·cell`) and repeats dropped. Every point of
/// a moved triangle lies within `√3·cell` of its original (same barycentric weights), so the
/// exact tests stay conservative when that bound is added to the margin (returned with the
/// triangles). A triangle whose image is a segment or a point is dropped: its points lie
/// within `√3·cell` of that image, an edge or corner of its neighbours' images where the mesh
/// is connected. Only a strip or speck narrower than a cell with no neighbours can leave the
/// exact tests, and the solid (built from every triangle) still holds what it encloses.
pub fn simplify(tris: &[[DVec3; 3]], cell: f64) -> (Vec<[DVec3; 3]>, f64) {
    use std::collections::{HashMap, HashSet};
    let key = |p: DVec3| {
        let c = (p / cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    let mut sums: HashMap<(i64, i64, i64), (DVec3, u32, u32)> = HashMap::new();
    for t in tris {
        for p in t {
            let n = sums.len() as u32;
            let e = sums.entry(key(*p)).or_insert((DVec3::ZERO, 0, n));
            e.0 += *p;
            e.1 += 1;
        }
    }
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for t in tris {
        let ids = t.map(|p| sums[&key(p)].2);
        if ids[0] == ids[1] || ids[1] == ids[2] || ids[0] == ids[2] {
            continue;
        }
        let mut sorted = ids;
        sorted.sort_unstable();
        if !seen.insert(sorted) {
            continue;
        }
        let v = t.map(|p| {
            let (s, n, _) = sums[&key(p)];
            s / n as f64
        });
        if (v[1] - v[0]).cross(v[2] - v[0]).length_squared() == 0.0 {
            continue;
        }
        out.push(v);
    }
    (out, 3f64.sqrt() * cell)
}

/// Exact Euclidean distance (m) from each voxel centre to the nearest voxel where `target`
/// holds (Felzenszwalb–Huttenlocher, separable); f32::MAX-like when there is none.
fn edt(state: &[u8], dims: [usize; 3], h: f64, target: impl Fn(u8) -> bool + Sync) -> Vec<f32> {
    use rayon::prelude::*;
    const INF: f32 = 1e12;
    let [nx, ny, nz] = dims;
    let mut g: Vec<f32> = state
        .par_iter()
        .map(|&s| if target(s) { 0.0 } else { INF })
        .collect();
    // x lines are contiguous.
    g.par_chunks_mut(nx).for_each(|line| {
        let mut buf = Buffers::new(nx);
        buf.run(line);
    });
    // y lines: within each z slice.
    g.par_chunks_mut(nx * ny).for_each(|slice| {
        let mut buf = Buffers::new(ny);
        let mut line = vec![0f32; ny];
        for x in 0..nx {
            for y in 0..ny {
                line[y] = slice[x + nx * y];
            }
            buf.run(&mut line);
            for y in 0..ny {
                slice[x + nx * y] = line[y];
            }
        }
    });
    // z lines.
    let mut buf = Buffers::new(nz);
    let mut line = vec![0f32; nz];
    for y in 0..ny {
        for x in 0..nx {
            for z in 0..nz {
                line[z] = g[x + nx * (y + ny * z)];
            }
            buf.run(&mut line);
            for z in 0..nz {
                g[x + nx * (y + ny * z)] = line[z];
            }
        }
    }
    let hf = h as f32;
    g.par_iter_mut().for_each(|v| *v = v.sqrt() * hf);
    g
}

/// Scratch of the 1-D squared distance transform.
struct Buffers {
    v: Vec<usize>,
    z: Vec<f32>,
    out: Vec<f32>,
}

impl Buffers {
    fn new(n: usize) -> Buffers {
        Buffers {
            v: vec![0; n],
            z: vec![0.0; n + 1],
            out: vec![0.0; n],
        }
    }

    /// In place: f[q] ← min_p (q − p)² + f[p].
    fn run(&mut self, f: &mut [f32]) {
        let n = f.len();
        if n == 0 {
            return;
        }
        const INF: f32 = 1e30;
        let (v, z) = (&mut self.v, &mut self.z);
        let mut k = 0usize;
        v[0] = 0;
        z[0] = -INF;
        z[1] = INF;
        for q in 1..n {
            loop {
                let p = v[k];
                let s = ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32))
                    / (2.0 * q as f32 - 2.0 * p as f32);
                if s <= z[k] && k > 0 {
                    k -= 1;
                    continue;
                }
                if s <= z[k] {
                    // k == 0: replace.
                    v[0] = q;
                    z[0] = -INF;
                    z[1] = INF;
                    break;
                }
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = INF;
                break;
            }
        }
        k = 0;
        for q in 0..n {
            while z[k + 1] < q as f32 {
                k += 1;
            }
            let d = q as f32 - v[k] as f32;
            self.out[q] = d * d + f[v[k]];
        }
        f.copy_from_slice(&self.out[..n]);
    }
}

type Cache = HashMap<String, Arc<RoomSolid>>;

fn cache() -> &'static Mutex<Cache> {
    static C: OnceLock<Mutex<Cache>> = OnceLock::new();
    C.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The solid under a cheap key (the scene's own fields, no file-system calls), else
/// [`load`] of `params()`: instantiating a scene for every candidate stays cheap.
pub fn load_keyed(
    key: &str,
    params: impl FnOnce() -> RoomParams,
) -> Result<Arc<RoomSolid>, String> {
    static L1: OnceLock<Mutex<HashMap<String, Arc<RoomSolid>>>> = OnceLock::new();
    let l1 = L1.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(s) = l1.lock().unwrap_or_else(|p| p.into_inner()).get(key) {
        return Ok(s.clone());
    }
    let solid = load(&params())?;
    let mut m = l1.lock().unwrap_or_else(|p| p.into_inner());
    if m.len() >= 8 {
        m.clear();
    }
    m.insert(key.to_string(), solid.clone());
    Ok(solid)
}

/// The room solid for `params`, built on first use and shared afterwards (keyed by the
/// canonical path, the file's size and modification time, and every parameter).
pub fn load(params: &RoomParams) -> Result<Arc<RoomSolid>, String> {
    if !params.file.is_file() {
        return Err(format!("{}: no such file", params.file.display()));
    }
    let canon = std::fs::canonicalize(&params.file)
        .map_err(|e| format!("{}: {e}", params.file.display()))?;
    let meta = std::fs::metadata(&canon).map_err(|e| format!("{}: {e}", params.file.display()))?;
    let stamp = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    let key = format!(
        "{}|{}|{stamp}|{:?}|{:?}|{}|{:?}|{:?}|{:?}|{}|{:?}",
        canon.display(),
        meta.len(),
        params.units,
        params.up,
        params.scale,
        params.floor,
        params.exclude,
        params.pose,
        params.voxel,
        seeds_key(&params.seeds)
    ) + &format!("|{}", params.simplify);
    let mut c = cache().lock().unwrap_or_else(|p| p.into_inner());
    if let Some(s) = c.get(&key) {
        return Ok(s.clone());
    }
    let big = meta.len() > 20_000_000;
    if big {
        eprintln!(
            "reading room mesh {} ({:.0} MB)…",
            params.file.display(),
            meta.len() as f64 / 1e6
        );
    }
    let solid = Arc::new(build(params)?);
    if big {
        eprintln!(
            "room mesh {}: {} triangles, {} voxels, read {:.1} s, built {:.1} s",
            params.file.display(),
            solid.stats.triangles_read,
            solid.stats.voxels,
            solid.stats.read_seconds,
            solid.stats.build_seconds
        );
    }
    // Keep the cache small: rooms are large.
    if c.len() >= 8 {
        c.clear();
    }
    c.insert(key, solid.clone());
    Ok(solid)
}

fn seeds_key(s: &Seeds) -> String {
    match s {
        Seeds::Point(p, v) => format!(
            "p{:?}{}",
            p.to_array(),
            seeds_key(&Seeds::Candidates(v.clone()))
        ),
        Seeds::Candidates(v) => {
            let mut h: u64 = 1469598103934665603;
            for p in v {
                for c in p.to_array() {
                    h = (h ^ c.to_bits()).wrapping_mul(1099511628211);
                }
            }
            format!("c{}:{h:x}", v.len())
        }
    }
}

/// The resolved path of a mesh file named relative to a scene file.
pub fn resolve(scene_path: Option<&Path>, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        return p.to_path_buf();
    }
    match scene_path.and_then(|s| s.parent()) {
        Some(d) => d.join(p),
        None => p.to_path_buf(),
    }
}
