//! Mesh geometry of URDF files: `package://` and relative file names resolved by our own rules
//! (never by shelling out to `rospack`), STL, COLLADA (.dae) and OBJ read with `mesh-loader`,
//! and each mesh reduced to the box that bounds it along its principal axes. The box is
//! conservative (it contains the mesh), so a collision is never missed; it is what the rest of
//! the program (closed-form collision tests, the renderer) already handles.

use std::path::{Path, PathBuf};

use glam::{DMat3, DQuat, DVec3};

use crate::geometry::{PlacedShape, Pose, Shape};

/// Environment variable of folders that hold ROS packages (each package a sub-folder), like
/// `ROS_PACKAGE_PATH`; separated by `:`.
pub const PACKAGE_PATH_VAR: &str = "TOC_PACKAGE_PATH";

/// Thinnest box side (m) a flat mesh gets.
const MIN_THICKNESS: f64 = 1e-3;

/// Where `package://NAME/...` points: explicit `NAME=DIR` pairs first, then the folders of
/// [`PACKAGE_PATH_VAR`] (a package is a sub-folder named NAME), then the URDF's own folder and
/// its parents (a package checked out next to the URDF).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackagePaths {
    pub explicit: Vec<(String, PathBuf)>,
    pub search: Vec<PathBuf>,
}

impl PackagePaths {
    /// The explicit pairs given, and the search folders of [`PACKAGE_PATH_VAR`].
    pub fn new(explicit: Vec<(String, PathBuf)>) -> PackagePaths {
        let search = std::env::var_os(PACKAGE_PATH_VAR)
            .map(|v| {
                std::env::split_paths(&v)
                    .filter(|p| !p.as_os_str().is_empty())
                    .collect()
            })
            .unwrap_or_default();
        PackagePaths { explicit, search }
    }

    /// Parses `NAME=DIR` (the `--package-path` flag).
    pub fn parse_pair(s: &str) -> Result<(String, PathBuf), String> {
        match s.split_once('=') {
            Some((n, d)) if !n.trim().is_empty() && !d.trim().is_empty() => {
                Ok((n.trim().to_string(), PathBuf::from(d.trim())))
            }
            _ => Err(format!(
                "--package-path '{s}': write NAME=DIR, e.g. pr2_description=/opt/pr2_description"
            )),
        }
    }

    /// The file a URDF mesh name refers to. `urdf_dir` is the URDF file's folder (None when
    /// the URDF came from a string).
    pub fn resolve(&self, name: &str, urdf_dir: Option<&Path>) -> Result<PathBuf, String> {
        if let Some(rest) = name.strip_prefix("package://") {
            let (pkg, rel) = rest.split_once('/').ok_or_else(|| {
                format!("mesh '{name}': a package:// name needs a package and a path")
            })?;
            let mut tried = Vec::new();
            let mut candidates: Vec<PathBuf> = self
                .explicit
                .iter()
                .filter(|(n, _)| n == pkg)
                .map(|(_, d)| d.join(rel))
                .collect();
            candidates.extend(self.search.iter().map(|d| d.join(pkg).join(rel)));
            if let Some(dir) = urdf_dir {
                for a in dir.ancestors() {
                    if a.file_name().is_some_and(|f| f == pkg) {
                        candidates.push(a.join(rel));
                    }
                    candidates.push(a.join(pkg).join(rel));
                }
            }
            for c in candidates {
                if c.is_file() {
                    return Ok(c);
                }
                tried.push(c.display().to_string());
            }
            let known = self.explicit.iter().any(|(n, _)| n == pkg);
            return Err(
                if known || self.search.iter().any(|d| d.join(pkg).is_dir()) {
                    format!(
                        "mesh '{name}': no such file (looked in {})",
                        tried.join(", ")
                    )
                } else {
                    format!(
                        "mesh '{name}': package '{pkg}' is not known; give --package-path {pkg}=DIR \
                     or add the folder that holds it to {PACKAGE_PATH_VAR}"
                    )
                },
            );
        }
        let path = match name.strip_prefix("file://") {
            Some(p) => PathBuf::from(p),
            None => {
                let p = PathBuf::from(name);
                match (p.is_absolute(), urdf_dir) {
                    (true, _) => p,
                    (false, Some(d)) => d.join(p),
                    (false, None) => {
                        return Err(format!(
                            "mesh '{name}': a relative mesh path needs the URDF's folder (load the URDF from a file)"
                        ));
                    }
                }
            }
        };
        if path.is_file() {
            Ok(path)
        } else {
            Err(format!("mesh '{name}': no such file {}", path.display()))
        }
    }
}

/// A triangle mesh read from a file (scaled, in the file's frame), for drawing. `id` is unique
/// per load, so a renderer can keep its GPU copy.
#[derive(Debug, PartialEq)]
pub struct TriMesh {
    pub id: u64,
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

static NEXT_MESH_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl TriMesh {
    /// A mesh with a fresh id.
    pub fn new(positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>) -> TriMesh {
        TriMesh {
            id: NEXT_MESH_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            positions,
            triangles,
        }
    }
}

/// Reads a mesh file (STL, COLLADA, OBJ), scaled; errors name the file.
/// Appends a loaded mesh's faces, their vertex indices shifted by `base`, after checking each
/// names one of the mesh's `n` vertices (the error names the file).
pub(crate) fn push_faces(
    path: &Path,
    faces: &[[u32; 3]],
    n: u32,
    base: u32,
    out: &mut Vec<[u32; 3]>,
) -> Result<(), String> {
    for f in faces {
        if f.iter().any(|&i| i >= n) {
            return Err(format!(
                "{}: a face names vertex {} of {n}",
                path.display(),
                f.iter().max().copied().unwrap_or(0)
            ));
        }
        out.push([f[0] + base, f[1] + base, f[2] + base]);
    }
    Ok(())
}

pub fn load_mesh(path: &Path, scale: [f64; 3]) -> Result<TriMesh, String> {
    let scene = mesh_loader::Loader::default()
        .merge_meshes(true)
        .load(path)
        .map_err(|e| format!("{}: cannot read the mesh: {e}", path.display()))?;
    let s = scale.map(|v| v as f32);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for m in &scene.meshes {
        let base = positions.len() as u32;
        positions.extend(
            m.vertices
                .iter()
                .map(|v| [v[0] * s[0], v[1] * s[1], v[2] * s[2]]),
        );
        push_faces(
            path,
            &m.faces,
            m.vertices.len() as u32,
            base,
            &mut triangles,
        )?;
    }
    if positions.is_empty() {
        return Err(format!("{}: the mesh has no vertices", path.display()));
    }
    if positions.iter().flatten().any(|v| !v.is_finite()) {
        return Err(format!(
            "{}: the mesh has a vertex that is not a finite number",
            path.display()
        ));
    }
    Ok(TriMesh {
        id: NEXT_MESH_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        positions,
        triangles,
    })
}

/// Edges shared by more than two triangles, and the midpoint of one of them. Vertices at the
/// same position are merged first, and degenerate and repeated triangles dropped (CAD exports
/// repeat them freely), so only a real fin, T-junction or pinched edge counts. Open edges
/// (one triangle) are allowed: a hull does not need a closed surface.
pub fn non_manifold_edges(mesh: &TriMesh) -> (usize, Option<[f32; 3]>) {
    use std::collections::{HashMap, HashSet};
    let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
    let weld: Vec<u32> = mesh
        .positions
        .iter()
        .map(|v| {
            let key = v.map(|x| (x + 0.0).to_bits());
            let next = ids.len() as u32;
            *ids.entry(key).or_insert(next)
        })
        .collect();
    let mut seen = HashSet::new();
    let mut edges: HashMap<(u32, u32), (u32, u32, u8)> = HashMap::new();
    for t in &mesh.triangles {
        let w = t.map(|i| weld[i as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            continue;
        }
        let mut sorted = w;
        sorted.sort_unstable();
        if !seen.insert(sorted) {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            let e = edges
                .entry((a.min(b), a.max(b)))
                .or_insert((t[k], t[(k + 1) % 3], 0));
            e.2 = e.2.saturating_add(1);
        }
    }
    let mut count = 0;
    let mut at = None;
    for &(a, b, n) in edges.values() {
        if n > 2 {
            count += 1;
            let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
            let mid = [0, 1, 2].map(|i| 0.5 * (pa[i] + pb[i]));
            // The lowest midpoint, so the message does not depend on hash order.
            if at.is_none_or(|m: [f32; 3]| mid < m) {
                at = Some(mid);
            }
        }
    }
    (count, at)
}

/// The vertices of a mesh file, scaled; errors name the file.
pub fn load_vertices(path: &Path, scale: [f64; 3]) -> Result<Vec<DVec3>, String> {
    Ok(vertices_of(&load_mesh(path, scale)?))
}

fn vertices_of(mesh: &TriMesh) -> Vec<DVec3> {
    mesh.positions
        .iter()
        .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect()
}

/// Eigenvectors (columns) of a symmetric 3×3 matrix, by Jacobi rotations.
fn symmetric_eigenvectors(m: DMat3) -> DMat3 {
    let mut a = [
        [m.x_axis.x, m.y_axis.x, m.z_axis.x],
        [m.x_axis.y, m.y_axis.y, m.z_axis.y],
        [m.x_axis.z, m.y_axis.z, m.z_axis.z],
    ];
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let (mut p, mut q, mut big) = (0, 1, 0.0);
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            if a[i][j].abs() > big {
                (p, q, big) = (i, j, a[i][j].abs());
            }
        }
        if big < 1e-15 {
            break;
        }
        let theta = 0.5 * (2.0 * a[p][q]).atan2(a[q][q] - a[p][p]);
        let (s, c) = theta.sin_cos();
        for row in a.iter_mut() {
            let (akp, akq) = (row[p], row[q]);
            row[p] = c * akp - s * akq;
            row[q] = s * akp + c * akq;
        }
        let (rp, rq) = (a[p], a[q]);
        for (k, (apk, aqk)) in rp.iter().zip(rq.iter()).enumerate() {
            a[p][k] = c * apk - s * aqk;
            a[q][k] = s * apk + c * aqk;
        }
        for row in v.iter_mut() {
            let (vp, vq) = (row[p], row[q]);
            row[p] = c * vp - s * vq;
            row[q] = s * vp + c * vq;
        }
    }
    DMat3::from_cols(
        DVec3::new(v[0][0], v[1][0], v[2][0]),
        DVec3::new(v[0][1], v[1][1], v[2][1]),
        DVec3::new(v[0][2], v[1][2], v[2][2]),
    )
}

/// The box around `points` in the frame whose columns are `axes` (a rotation).
fn box_in(points: &[DVec3], axes: DMat3) -> (PlacedShape, f64) {
    let to_local = axes.transpose();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in points {
        let l = to_local * *p;
        lo = lo.min(l);
        hi = hi.max(l);
    }
    let half = ((hi - lo) * 0.5).max(DVec3::splat(MIN_THICKNESS / 2.0));
    let centre = axes * ((hi + lo) * 0.5);
    let b = PlacedShape {
        pose: Pose::new(centre, DQuat::from_mat3(&axes).normalize()),
        shape: Shape::Cuboid { half_extents: half },
    };
    (b, half.x * half.y * half.z)
}

/// A box around `points`, as a placed shape in the points' frame: the smaller of the box along
/// the mesh's own axes (CAD parts are usually drawn aligned) and the box along the principal
/// axes of its distinct vertices.
pub fn bounding_box(points: &[DVec3]) -> PlacedShape {
    // Distinct vertices: a triangle soup repeats corners unevenly, which tilts the axes.
    let mut unique: Vec<DVec3> = points.to_vec();
    unique.sort_by(|a, b| {
        a.x.total_cmp(&b.x)
            .then(a.y.total_cmp(&b.y))
            .then(a.z.total_cmp(&b.z))
    });
    unique.dedup();
    let n = unique.len().max(1) as f64;
    let mean = unique.iter().copied().sum::<DVec3>() / n;
    let mut cov = DMat3::ZERO;
    for p in &unique {
        let d = *p - mean;
        cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    let mut axes = symmetric_eigenvectors(cov / n);
    if axes.determinant() < 0.0 {
        axes.z_axis = -axes.z_axis;
    }
    let (own, own_volume) = box_in(&unique, DMat3::IDENTITY);
    let (principal, principal_volume) = box_in(&unique, axes);
    if principal_volume < own_volume * (1.0 - 1e-9) {
        principal
    } else {
        own
    }
}

/// A URDF `<mesh>` resolved and read, with its bounding box in the mesh's frame and the
/// file it came from.
fn read_mesh(
    name: &str,
    scale: [f64; 3],
    packages: &PackagePaths,
    urdf_dir: Option<&Path>,
) -> Result<(PathBuf, TriMesh, PlacedShape), String> {
    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
        return Err(format!(
            "mesh '{name}': scale must be finite and non-zero ({scale:?})"
        ));
    }
    let path = packages.resolve(name, urdf_dir)?;
    let mesh = load_mesh(&path, scale)?;
    let b = bounding_box(&vertices_of(&mesh));
    Ok((path, mesh, b))
}

/// A URDF `<mesh>`: resolved, read, and reduced to its box, placed in the link frame by
/// `origin`; with the mesh itself (in the frame `origin` places) for drawing.
pub fn mesh_box(
    name: &str,
    scale: [f64; 3],
    origin: &Pose,
    packages: &PackagePaths,
    urdf_dir: Option<&Path>,
) -> Result<(PlacedShape, std::sync::Arc<TriMesh>), String> {
    let (_, mesh, b) = read_mesh(name, scale, packages, urdf_dir)?;
    Ok((
        PlacedShape {
            pose: origin.mul_pose(&b.pose),
            shape: b.shape,
        },
        std::sync::Arc::new(mesh),
    ))
}

/// A URDF collision `<mesh>` as its convex hull, placed in the link frame by `origin`: a
/// [`Shape::Hull`] in the frame of the mesh's bounding box (so its box is that box). A flat
/// mesh (no volume) gets its box, at least `MIN_THICKNESS` thick.
///
/// A collision mesh must be manifold (see [`non_manifold_edges`]) unless its file is in
/// `non_manifold_ok` (file names or trailing paths): an edge shared by three or more triangles
/// is a broken export far more often than a design, and the hull would hide it.
pub fn mesh_hull(
    name: &str,
    scale: [f64; 3],
    origin: &Pose,
    packages: &PackagePaths,
    urdf_dir: Option<&Path>,
    non_manifold_ok: &[String],
) -> Result<PlacedShape, String> {
    let (path, mesh, b) = read_mesh(name, scale, packages, urdf_dir)?;
    if !non_manifold_ok.iter().any(|ok| path.ends_with(ok)) {
        let (count, at) = non_manifold_edges(&mesh);
        if let Some(at) = at {
            return Err(format!(
                "{}: not a manifold mesh: {count} edge(s) shared by more than two triangles \
                 (one at {:.4} {:.4} {:.4} in the mesh's frame, after merging repeated vertices \
                 and triangles). Repair the mesh, or, when its convex hull is a fair collision \
                 shape, list the file in the robot profile's non_manifold_ok",
                path.display(),
                at[0],
                at[1],
                at[2]
            ));
        }
    }
    let placed = |shape| PlacedShape {
        pose: origin.mul_pose(&b.pose),
        shape,
    };
    let Shape::Cuboid { half_extents } = b.shape else {
        return Ok(placed(b.shape));
    };
    // A flat mesh has no volume to hull: its box (given the minimum thickness) instead.
    if half_extents.min_element() <= 0.5 * MIN_THICKNESS * (1.0 + 1e-9) {
        return Ok(placed(b.shape));
    }
    let to_box = b.pose.inverse();
    let local: Vec<DVec3> = vertices_of(&mesh)
        .into_iter()
        .map(|v| to_box.transform_point(v))
        .collect();
    let key = format!("{}|{scale:?}", path.display());
    Ok(placed(
        match crate::geometry::hulls::register(&key, &local) {
            Some(id) => Shape::Hull { id, half_extents },
            None => b.shape,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turned_long_box_is_bounded_along_its_length() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let turn = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let shift = DVec3::new(0.2, -0.1, 0.4);
        let pts: Vec<DVec3> = (0..2000)
            .map(|_| {
                let p = DVec3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.02..0.02),
                );
                turn * p + shift
            })
            .collect();
        let b = bounding_box(&pts);
        let Shape::Cuboid { half_extents: h } = b.shape else {
            panic!()
        };
        let mut s = [h.x, h.y, h.z];
        s.sort_by(f64::total_cmp);
        assert!(
            (s[2] - 0.5).abs() < 0.01 && (s[1] - 0.1).abs() < 0.01 && (s[0] - 0.02).abs() < 0.01,
            "{s:?}"
        );
        assert!((b.pose.translation - shift).length() < 0.01);
        // Every point inside (conservative).
        let inv = b.pose.inverse();
        for p in &pts {
            let l = inv.transform_point(*p);
            assert!(
                l.abs().cmple(h + DVec3::splat(1e-9)).all(),
                "{l} outside {h}"
            );
        }
    }

    #[test]
    fn package_names_resolve_by_the_stated_rules_or_say_what_to_do() {
        let dir = tempfile::tempdir().unwrap();
        let pkg = dir.path().join("share").join("my_robot");
        std::fs::create_dir_all(pkg.join("meshes")).unwrap();
        std::fs::write(pkg.join("meshes/a.stl"), b"solid a\nendsolid a\n").unwrap();
        let explicit = PackagePaths {
            explicit: vec![("my_robot".into(), pkg.clone())],
            search: vec![],
        };
        assert_eq!(
            explicit
                .resolve("package://my_robot/meshes/a.stl", None)
                .unwrap(),
            pkg.join("meshes/a.stl")
        );
        let search = PackagePaths {
            explicit: vec![],
            search: vec![dir.path().join("share")],
        };
        assert!(
            search
                .resolve("package://my_robot/meshes/a.stl", None)
                .is_ok()
        );
        // Next to the URDF.
        let none = PackagePaths::default();
        assert!(
            none.resolve("package://my_robot/meshes/a.stl", Some(&pkg.join("urdf")))
                .is_ok()
        );
        let e = none.resolve("package://other/m.stl", None).unwrap_err();
        assert!(
            e.contains("package 'other' is not known") && e.contains("--package-path"),
            "{e}"
        );
        let e = explicit
            .resolve("package://my_robot/meshes/b.stl", None)
            .unwrap_err();
        assert!(e.contains("no such file"), "{e}");
        assert!(none.resolve("meshes/a.stl", Some(&pkg)).is_ok());
        assert!(
            none.resolve("meshes/a.stl", None)
                .unwrap_err()
                .contains("relative")
        );
        assert!(PackagePaths::parse_pair("a=/x").is_ok());
        assert!(PackagePaths::parse_pair("=/x").is_err());
    }
}
