//! URDF text → validated [`RobotModel`].
//!
//! urdf-rs does the parsing; this module checks what urdf-rs accepts but a kinematic model
//! cannot use (unknown or unsupported joint types, dangling links, cycles, several roots,
//! NaN numbers, inverted limits, bad shapes) and turns every problem into one error that
//! names the file, the element and its line.

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;

use super::RobotError;
use super::mesh::PackagePaths;
use super::model::{Joint, JointKind, Link, RobotModel, Visual};
use super::xml_scan::{self, Scan};
use crate::geometry::{PlacedShape, Pose, Shape};

/// Smallest non-zero joint range (m or rad) the reader accepts.
pub const MIN_JOINT_RANGE: f64 = 1e-4;

const DEFAULT_COLOR: [f32; 4] = [0.7, 0.7, 0.7, 1.0];

/// Where a URDF's mesh files are found.
#[derive(Debug, Clone, Default)]
pub(crate) struct MeshSource {
    pub packages: super::mesh::PackagePaths,
    /// The URDF file's folder (None for a URDF given as text).
    pub urdf_dir: Option<std::path::PathBuf>,
    /// Collision mesh files accepted although not manifold (see [`super::mesh::mesh_hull`]).
    pub non_manifold_ok: Vec<String>,
}

pub(crate) fn load(
    text: &str,
    source_name: &str,
    meshes: &MeshSource,
) -> Result<RobotModel, RobotError> {
    let err = |message: String| RobotError::Urdf {
        source_name: source_name.to_string(),
        message,
    };
    let scan = xml_scan::scan(text).map_err(|e| err(format!("malformed XML: {e}")))?;
    if scan.elements[0].name != "robot" {
        return Err(err(format!(
            "line {}: the root element is <{}>, expected <robot>",
            scan.elements[0].line, scan.elements[0].name
        )));
    }
    check_depth(&scan).map_err(err)?;
    check_joint_tags(&scan).map_err(err)?;
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| err(describe_parse_error(&e, &scan)))?;
    build(&robot, &scan, meshes).map_err(err)
}

/// Deepest element nesting accepted. A URDF needs five levels (robot, link, visual,
/// geometry, box); urdf-rs descends recursively, so thousands of levels overflow the stack.
const MAX_DEPTH: usize = 32;

fn check_depth(scan: &Scan) -> Result<(), String> {
    // Elements come in document order, each after its parent.
    let mut depth = vec![0usize; scan.elements.len()];
    for (i, e) in scan.elements.iter().enumerate() {
        depth[i] = e.parent.map_or(1, |p| depth[p] + 1);
        if depth[i] > MAX_DEPTH {
            return Err(format!(
                "line {}: <{}> is nested more than {MAX_DEPTH} elements deep (a URDF needs about five)",
                e.line, e.name
            ));
        }
    }
    Ok(())
}

/// Joint types are checked on the raw tags: urdf-rs's own message names neither the joint nor
/// the line.
fn check_joint_tags(scan: &Scan) -> Result<(), String> {
    for (i, e) in scan.top_level("joint") {
        let name = e.attr("name").unwrap_or("?");
        let at = format!("joint '{name}' (line {})", e.line);
        match e.attr("type") {
            None => return Err(format!("{at}: missing the 'type' attribute")),
            Some("revolute" | "continuous" | "prismatic" | "fixed") => {}
            Some(t @ ("floating" | "planar" | "spherical")) => {
                return Err(format!(
                    "{at}: joint type '{t}' is not supported (use revolute, continuous, prismatic or fixed)"
                ));
            }
            Some(t) => {
                return Err(format!(
                    "{at}: unknown joint type '{t}' (expected revolute, continuous, prismatic or fixed)"
                ));
            }
        }
        for tag in ["parent", "child"] {
            if !scan
                .children(i)
                .any(|c| c.name == tag && c.attr("link").is_some())
            {
                return Err(format!("{at}: missing <{tag} link=\"...\"/>"));
            }
        }
    }
    Ok(())
}

/// Adds "line N, in joint 'x'" to a urdf-rs error by finding the offending value in the tags.
fn describe_parse_error(e: &urdf_rs::UrdfError, scan: &Scan) -> String {
    let msg = e.to_string();
    // urdf-rs quotes the bad value as `[value]` (vectors, shapes) or `value` (variants).
    let token = msg
        .rfind('[')
        .and_then(|a| msg[a + 1..].find(']').map(|b| &msg[a + 1..a + 1 + b]))
        .or_else(|| {
            msg.find('`')
                .and_then(|a| msg[a + 1..].find('`').map(|b| &msg[a + 1..a + 1 + b]))
        })
        .map(str::trim)
        .filter(|t| !t.is_empty());
    if let Some(token) = token {
        for (i, el) in scan.elements.iter().enumerate() {
            if el.attrs.iter().any(|(_, v)| v.trim() == token) {
                let top = &scan.elements[scan.top_ancestor(i)];
                let owner = match top.attr("name") {
                    Some(n) => format!("{} '{n}'", top.name),
                    None => format!("<{}>", top.name),
                };
                return format!("line {}, in {owner}, <{}>: {msg}", el.line, el.name);
            }
        }
    }
    format!("invalid URDF: {msg}")
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn fmt3(v: &[f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

fn pose_of(o: &urdf_rs::Pose, what: &str) -> Result<Pose, String> {
    if !finite3(&o.xyz) {
        return Err(format!(
            "{what}: origin xyz is not finite ({})",
            fmt3(&o.xyz)
        ));
    }
    if !finite3(&o.rpy) {
        return Err(format!(
            "{what}: origin rpy is not finite ({})",
            fmt3(&o.rpy)
        ));
    }
    Ok(Pose::from_xyz_rpy(o.xyz.0, o.rpy.0))
}

/// `Ok(None)` for meshes (skipped with a warning by the caller).
fn shape_of(g: &urdf_rs::Geometry, what: &str) -> Result<Option<Shape>, String> {
    let shape = match g {
        urdf_rs::Geometry::Box { size } => Shape::cuboid(size[0], size[1], size[2]),
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            half_height: length / 2.0,
        },
        // URDF capsule length is the cylindrical part, as in SDF.
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            half_height: length / 2.0,
        },
        urdf_rs::Geometry::Mesh { .. } => return Ok(None),
    };
    if !shape.is_valid() {
        let dims = match g {
            urdf_rs::Geometry::Box { size } => format!("box size {}", fmt3(size)),
            urdf_rs::Geometry::Sphere { radius } => format!("sphere radius {radius}"),
            urdf_rs::Geometry::Cylinder { radius, length } => {
                format!("cylinder radius {radius} length {length}")
            }
            urdf_rs::Geometry::Capsule { radius, length } => {
                format!("capsule radius {radius} length {length}")
            }
            urdf_rs::Geometry::Mesh { .. } => String::new(),
        };
        return Err(format!(
            "{what}: dimensions must be positive and finite ({dims})"
        ));
    }
    Ok(Some(shape))
}

/// `read` applied to a `<mesh>`'s file name and scale (None for a primitive), its error
/// prefixed with `what`.
fn with_mesh<T>(
    g: &urdf_rs::Geometry,
    what: &str,
    read: impl FnOnce(&str, [f64; 3]) -> Result<T, String>,
) -> Result<Option<T>, String> {
    let urdf_rs::Geometry::Mesh { filename, scale } = g else {
        return Ok(None);
    };
    let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
    read(filename, scale)
        .map(Some)
        .map_err(|e| format!("{what}: {e}"))
}

fn build(robot: &urdf_rs::Robot, scan: &Scan, meshes: &MeshSource) -> Result<RobotModel, String> {
    // urdf-rs keeps the file order of links and of joints, so the i-th <link> tag is links[i].
    let link_lines: Vec<usize> = scan.top_level("link").map(|(_, e)| e.line).collect();
    let joint_lines: Vec<usize> = scan.top_level("joint").map(|(_, e)| e.line).collect();
    let at = |kind: &str, name: &str, line: Option<&usize>| match line {
        Some(l) => format!("{kind} '{name}' (line {l})"),
        None => format!("{kind} '{name}'"),
    };
    let link_at = |i: usize| at("link", &robot.links[i].name, link_lines.get(i));
    let joint_at = |i: usize| at("joint", &robot.joints[i].name, joint_lines.get(i));
    if robot.links.is_empty() {
        return Err("the robot has no <link>".to_string());
    }
    let mut warnings = Vec::new();
    let mut mesh_count = 0usize;
    let materials: HashMap<&str, [f32; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), rgba(&c.rgba.0))))
        .collect();

    // Links in file order first; reordered parents-first below.
    let mut index: HashMap<&str, usize> = HashMap::new();
    let mut links = Vec::with_capacity(robot.links.len());
    for (i, l) in robot.links.iter().enumerate() {
        let at = link_at(i);
        if l.name.is_empty() {
            return Err(format!("link number {} has an empty name", i + 1));
        }
        if index.insert(l.name.as_str(), i).is_some() {
            return Err(format!("{at}: a second link with this name"));
        }
        let mut visuals = Vec::new();
        for (k, v) in l.visual.iter().enumerate() {
            let what = format!("{at}: visual {}", k + 1);
            let pose = pose_of(&v.origin, &what)?;
            let read = |name: &str, scale| {
                let dir = meshes.urdf_dir.as_deref();
                super::mesh::mesh_box(name, scale, &pose, &meshes.packages, dir)
            };
            let (placed, mesh) = match with_mesh(&v.geometry, &what, read)? {
                Some((b, m)) => {
                    mesh_count += 1;
                    (b, Some((m, pose)))
                }
                None => match shape_of(&v.geometry, &what)? {
                    Some(shape) => (PlacedShape { pose, shape }, None),
                    None => continue,
                },
            };
            let color = match &v.material {
                Some(m) => match (&m.color, materials.get(m.name.as_str())) {
                    (Some(c), _) => rgba(&c.rgba.0),
                    (None, Some(c)) => *c,
                    (None, None) => {
                        warnings.push(format!(
                            "{what}: material '{}' is not defined; grey used",
                            m.name
                        ));
                        DEFAULT_COLOR
                    }
                },
                None => DEFAULT_COLOR,
            };
            visuals.push(Visual {
                shape: placed,
                color,
                mesh,
            });
        }
        let mut collisions = Vec::new();
        for (k, c) in l.collision.iter().enumerate() {
            let what = format!("{at}: collision {}", k + 1);
            let pose = pose_of(&c.origin, &what)?;
            let read = |name: &str, scale| {
                let dir = meshes.urdf_dir.as_deref();
                super::mesh::mesh_hull(
                    name,
                    scale,
                    &pose,
                    &meshes.packages,
                    dir,
                    &meshes.non_manifold_ok,
                )
            };
            match with_mesh(&c.geometry, &what, read)? {
                Some(b) => {
                    mesh_count += 1;
                    collisions.push(b);
                }
                None => {
                    if let Some(shape) = shape_of(&c.geometry, &what)? {
                        collisions.push(PlacedShape { pose, shape });
                    }
                }
            }
        }
        links.push(Link {
            name: l.name.clone(),
            parent_joint: None,
            child_joints: Vec::new(),
            visuals,
            collisions,
        });
    }

    if mesh_count > 0 {
        warnings.push(format!(
            "{mesh_count} mesh(es): visuals drawn as meshes, collisions checked against each \
             mesh's convex hull (conservative: a collision is never missed)"
        ));
    }
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    let mut joints = Vec::with_capacity(robot.joints.len());
    let mut next_q = 0;
    for (i, j) in robot.joints.iter().enumerate() {
        let at = joint_at(i);
        if j.name.is_empty() {
            return Err(format!("joint number {} has an empty name", i + 1));
        }
        if joint_names.insert(j.name.as_str(), i).is_some() {
            return Err(format!("{at}: a second joint with this name"));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => return Err(format!("{at}: joint type {other:?} is not supported")),
        };
        let parent = *index
            .get(j.parent.link.as_str())
            .ok_or_else(|| format!("{at}: parent link '{}' is not defined", j.parent.link))?;
        let child = *index
            .get(j.child.link.as_str())
            .ok_or_else(|| format!("{at}: child link '{}' is not defined", j.child.link))?;
        if parent == child {
            return Err(format!("{at}: link '{}' is its own parent", j.parent.link));
        }
        if let Some(prev) = links[child].parent_joint {
            return Err(format!(
                "{at}: link '{}' already has the parent joint '{}' (a link has one parent)",
                j.child.link, robot.joints[prev].name
            ));
        }
        let origin = pose_of(&j.origin, &at)?;
        let mut axis = DVec3::X;
        let mut limits = None;
        if kind.is_movable() {
            if !finite3(&j.axis.xyz) {
                return Err(format!("{at}: axis is not finite ({})", fmt3(&j.axis.xyz)));
            }
            let a = DVec3::from_array(j.axis.xyz.0);
            if a.length() < 1e-9 {
                return Err(format!("{at}: axis is zero"));
            }
            axis = a / a.length();
        }
        if matches!(kind, JointKind::Revolute | JointKind::Prismatic) {
            let has_limit = scan
                .top_level("joint")
                .find(|(_, e)| e.attr("name") == Some(j.name.as_str()))
                .is_some_and(|(ji, _)| scan.children(ji).any(|c| c.name == "limit"));
            if !has_limit {
                let kind = format!("{kind:?}").to_lowercase();
                return Err(format!(
                    "{at}: a {kind} joint needs a <limit lower=... upper=...>"
                ));
            }
            let (lo, hi) = (j.limit.lower, j.limit.upper);
            if !lo.is_finite() || !hi.is_finite() {
                return Err(format!(
                    "{at}: limit lower/upper must be finite (got {lo}, {hi})"
                ));
            }
            if lo > hi {
                return Err(format!(
                    "{at}: limit lower ({lo}) is greater than upper ({hi})"
                ));
            }
            // A range of a few micrometres or microradians is a fault of the file (a joint
            // that nothing could use); exactly equal limits lock a joint on purpose.
            if hi > lo && hi - lo < MIN_JOINT_RANGE {
                return Err(format!(
                    "{at}: limit range {lo}…{hi} is degenerate (upper − lower = {:e}, below \
                     {MIN_JOINT_RANGE:e}; set lower = upper to lock the joint)",
                    hi - lo
                ));
            }
            limits = Some((lo, hi));
        }
        if j.mimic.is_some() {
            warnings.push(format!(
                "{at}: <mimic> ignored; the joint moves independently"
            ));
        }
        let q_index = kind.is_movable().then(|| {
            next_q += 1;
            next_q - 1
        });
        links[child].parent_joint = Some(i);
        links[parent].child_joints.push(i);
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent,
            child,
            origin,
            axis,
            limits,
            q_index,
            velocity: (j.limit.velocity.is_finite() && j.limit.velocity > 0.0)
                .then_some(j.limit.velocity),
        });
    }

    // Exactly one root, and every link reachable from it.
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| links[l].parent_joint.is_none())
        .collect();
    match roots.len() {
        0 => {
            return Err(format!(
                "no root link: every link is the child of a joint, so the joints form a cycle ({})",
                describe_cycle(&links, &joints, 0)
            ));
        }
        1 => {}
        _ => {
            let names: Vec<String> = roots.iter().take(3).map(|&r| link_at(r)).collect();
            return Err(format!(
                "{} root links ({}): all links but one must be the child of a joint",
                roots.len(),
                names.join(", ")
            ));
        }
    }
    let mut order = Vec::with_capacity(links.len());
    order.push(roots[0]);
    let mut k = 0;
    while k < order.len() {
        let l = order[k];
        for &j in &links[l].child_joints {
            order.push(joints[j].child);
        }
        k += 1;
    }
    if order.len() < links.len() {
        let stray = (0..links.len()).find(|l| !order.contains(l)).unwrap_or(0);
        return Err(format!(
            "the joints form a cycle not connected to the root '{}' ({})",
            links[roots[0]].name,
            describe_cycle(&links, &joints, stray)
        ));
    }

    // Renumber links parents-first.
    let mut new_index = vec![0; links.len()];
    for (new, &old) in order.iter().enumerate() {
        new_index[old] = new;
    }
    for j in &mut joints {
        j.parent = new_index[j.parent];
        j.child = new_index[j.child];
    }
    let mut slots: Vec<Option<Link>> = links.into_iter().map(Some).collect();
    let links: Vec<Link> = order.iter().filter_map(|&old| slots[old].take()).collect();

    Ok(RobotModel {
        name: robot.name.clone(),
        links,
        joints,
        warnings,
    })
}

/// Follows parent joints from `start` until a link repeats and lists the joints on the loop.
fn describe_cycle(links: &[Link], joints: &[Joint], start: usize) -> String {
    let mut seen = vec![false; links.len()];
    let mut l = start;
    while !seen[l] {
        seen[l] = true;
        match links[l].parent_joint {
            Some(j) => l = joints[j].parent,
            None => return format!("link '{}'", links[start].name),
        }
    }
    // `l` is on the cycle: walk it once.
    let first = l;
    let mut names = Vec::new();
    while let Some(j) = links[l].parent_joint {
        names.push(format!("'{}'", joints[j].name));
        l = joints[j].parent;
        if l == first || names.len() > links.len() {
            break;
        }
    }
    format!("joints {}", names.join(" → "))
}

fn rgba(c: &[f64; 4]) -> [f32; 4] {
    c.map(|v| v.clamp(0.0, 1.0) as f32)
}

/// Reading a model from URDF (here, so the model does not depend on its reader).
impl RobotModel {
    /// A URDF file; its meshes are found by [`PackagePaths::new`] with no explicit package
    /// (the `TOC_PACKAGE_PATH` folders, then beside the URDF).
    pub fn from_urdf_file(path: &Path) -> Result<RobotModel, RobotError> {
        Self::from_urdf_file_with(path, &PackagePaths::new(Vec::new()))
    }

    /// A URDF file whose `package://` meshes are found by `packages`.
    pub fn from_urdf_file_with(
        path: &Path,
        packages: &PackagePaths,
    ) -> Result<RobotModel, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let meshes = MeshSource {
            packages: packages.clone(),
            urdf_dir: path.parent().map(Path::to_path_buf),
            non_manifold_ok: Vec::new(),
        };
        load(&text, &path.display().to_string(), &meshes)
    }

    /// URDF text read from `path` (its meshes resolved from there), `source_name` naming it;
    /// the collision meshes in `non_manifold_ok` may be non-manifold.
    pub fn from_urdf_text(
        text: &str,
        source_name: &str,
        path: Option<&Path>,
        packages: &PackagePaths,
        non_manifold_ok: &[String],
    ) -> Result<RobotModel, RobotError> {
        let meshes = MeshSource {
            packages: packages.clone(),
            urdf_dir: path.and_then(Path::parent).map(Path::to_path_buf),
            non_manifold_ok: non_manifold_ok.to_vec(),
        };
        load(text, source_name, &meshes)
    }

    /// Parses and validates URDF text; `source_name` (usually the file path) prefixes every error.
    /// Relative mesh names cannot be resolved without a file (an error names them).
    pub fn from_urdf_str(text: &str, source_name: &str) -> Result<RobotModel, RobotError> {
        let meshes = MeshSource {
            packages: PackagePaths::new(Vec::new()),
            urdf_dir: None,
            non_manifold_ok: Vec::new(),
        };
        load(text, source_name, &meshes)
    }
}
