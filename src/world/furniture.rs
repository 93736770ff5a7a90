//! Furniture geometry: every object becomes a few primitive solids in the world frame.
//!
//! The bed is the Autobed of the TOC experiments, the wheelchair a chair with an overlap table.
//! Their outer dimensions are the authors' (bounding boxes of their meshes); the inside is
//! modelled part by part so that the person lies *on* the mattress and the robot can reach
//! between the parts (the authors' frame box would otherwise fill the space of the mattress).

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::room::{ExcludeBox, FloorMode, MeshUnits, RoomSolid, UpAxis};
use crate::geometry::{PlacedShape, Pose, Shape};

/// What an object is, with its size. Every box-like kind stands on the floor, centred on its
/// pose in x and y; `size` is (x, y, z) extent in metres in the object's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ObjectKind {
    /// A thin vertical slab: `length` along the object's y, `thickness` along its x.
    Wall {
        length: f64,
        height: f64,
        thickness: f64,
    },
    Box {
        size: [f64; 3],
    },
    Nightstand {
        size: [f64; 3],
    },
    /// A top of `size` (x, y, height to the top surface) on four legs.
    Table {
        size: [f64; 3],
    },
    Dresser {
        size: [f64; 3],
    },
    /// The Autobed: head end at the pose, running along +x. `height` is the lift (0…0.25 m) and
    /// `headrest_deg` the head-rest angle (0…75°): the setting when Fixed, the start when
    /// Controllable.
    Bed {
        height: f64,
        headrest_deg: f64,
    },
    /// A wheelchair facing +x, its reference point on the floor below the back of the frame.
    Wheelchair {
        #[serde(default = "default_true")]
        overlap_table: bool,
    },
    /// A triangle mesh from a file (a scanned or CAD room, or one piece of furniture):
    /// `Mesh(file: "room.glb", units: Metres, up: Y)`. `file` is relative to the scene file;
    /// OBJ, STL, PLY, GLB and glTF are read. The mesh is made solid (see [`super::room`]):
    /// hollow furniture and holes narrower than two voxels are closed. Its floor is fitted
    /// and levelled to z = 0 (`floor: Keep` uses the file's z = 0); `exclude` drops the
    /// triangles whose centres fall in world-frame boxes (the scan's own bed where the
    /// parametric one replaces it); `seed` is a point of open air (default: the robot's base
    /// region); `voxel` the grid's edge (m); `simplify` (m, 0 = off) merges the vertices
    /// within cells of that edge before the exact tests, the error it makes added to the
    /// margin (the solid itself is built from every triangle).
    Mesh {
        file: String,
        #[serde(default)]
        units: MeshUnits,
        #[serde(default)]
        up: UpAxis,
        #[serde(default = "default_one", skip_serializing_if = "is_one")]
        scale: f64,
        #[serde(default, skip_serializing_if = "is_fit")]
        floor: FloorMode,
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        exclude: Vec<ExcludeBox>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        seed: Option<[f64; 3]>,
        #[serde(default = "default_voxel")]
        voxel: f64,
        #[serde(default, skip_serializing_if = "is_zero")]
        simplify: f64,
        /// The file's path resolved against the scene file (set when the scene is loaded).
        #[serde(skip)]
        resolved: Option<std::path::PathBuf>,
    },
}

fn default_one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_fit(f: &FloorMode) -> bool {
    *f == FloorMode::Fit
}

fn default_voxel() -> f64 {
    super::room::DEFAULT_VOXEL
}

fn default_true() -> bool {
    true
}

impl ObjectKind {
    pub fn kind_name(&self) -> &'static str {
        match self {
            ObjectKind::Wall { .. } => "Wall",
            ObjectKind::Box { .. } => "Box",
            ObjectKind::Nightstand { .. } => "Nightstand",
            ObjectKind::Table { .. } => "Table",
            ObjectKind::Dresser { .. } => "Dresser",
            ObjectKind::Bed { .. } => "Bed",
            ObjectKind::Wheelchair { .. } => "Wheelchair",
            ObjectKind::Mesh { .. } => "Mesh",
        }
    }
}

/// Upper end of the bed's lift (m).
pub const BED_HEIGHT_MAX: f64 = 0.25;
/// Upper end of the head-rest angle (degrees).
pub const BED_HEADREST_MAX_DEG: f64 = 75.0;
/// Head-rest hinge in the bed frame at lift 0: (x, z); it turns about +y.
pub const BED_HINGE: [f64; 2] = [0.755, 0.53];
/// Top of the flat mattress sections (m, lift 0).
pub const BED_MATTRESS_TOP: f64 = 0.53;
/// Top of the head-rest section (m, lift 0, flat), a little above the hinge: where the back of
/// the head lies in the authors' flat posture (their chest lies 2 cm higher), so the person
/// rests on the head rest instead of 3 cm into it.
pub const BED_HEADREST_TOP: f64 = 0.545;
/// Half width of the mattress (m).
pub const BED_MATTRESS_HALF_WIDTH: f64 = 0.438;
/// Thickness of a table's top (m).
pub const TABLE_TOP_THICKNESS: f64 = 0.03;
/// Top of the wheelchair's overlap table (m): the forearms rest on it, and the thigh goals of
/// the leg-cleaning task (20 cm above the thigh axis) fall inside the board.
pub const WHEELCHAIR_TABLE_TOP: f64 = 0.92;
/// Top of the wheelchair's arm rests (m) and their centre line's distance from the middle.
pub const WHEELCHAIR_ARMREST_TOP: f64 = 0.80;
pub const WHEELCHAIR_ARMREST_Y: f64 = 0.30;
/// Top of the wheelchair's footrest plate (m): a long shin opens the knee to rest on it.
pub const WHEELCHAIR_FOOTREST_TOP: f64 = 0.22;

/// What an obstacle is, for colouring and for rules that treat kinds differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Category {
    Wall,
    Furniture,
    Bed,
    Wheelchair,
    /// A mesh room or mesh furniture.
    Room,
}

/// A shared room solid, compared by identity.
#[derive(Debug, Clone)]
pub struct RoomRef(pub std::sync::Arc<RoomSolid>);

impl PartialEq for RoomRef {
    fn eq(&self, o: &RoomRef) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &o.0)
    }
}

/// One scene object as solids in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    pub name: String,
    pub category: Category,
    pub parts: Vec<PlacedShape>,
    /// A mesh object's solid (its `parts` are empty).
    pub mesh: Option<RoomRef>,
}

/// An axis-aligned box in the object's frame from its min and max corners.
fn aabox(min: [f64; 3], max: [f64; 3]) -> PlacedShape {
    let lo = DVec3::from_array(min);
    let hi = DVec3::from_array(max);
    PlacedShape {
        pose: Pose::from_translation((lo + hi) * 0.5),
        shape: Shape::Cuboid {
            half_extents: (hi - lo) * 0.5,
        },
    }
}

/// A cylinder whose axis runs along the object's y (a wheel).
fn wheel(center: [f64; 3], radius: f64, half_width: f64) -> PlacedShape {
    PlacedShape {
        pose: Pose::new(
            DVec3::from_array(center),
            DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2),
        ),
        shape: Shape::Cylinder {
            radius,
            half_height: half_width,
        },
    }
}

/// Builds an object at `pose` (its frame on the floor). `height` and `headrest` (rad) are the
/// bed's lift and head-rest angle; other kinds ignore them.
pub fn build(name: &str, kind: &ObjectKind, pose: &Pose, height: f64, headrest: f64) -> Obstacle {
    let (category, local) = match kind {
        ObjectKind::Wall {
            length,
            height: h,
            thickness,
        } => (
            Category::Wall,
            vec![aabox(
                [-thickness / 2.0, -length / 2.0, 0.0],
                [thickness / 2.0, length / 2.0, *h],
            )],
        ),
        ObjectKind::Box { size }
        | ObjectKind::Nightstand { size }
        | ObjectKind::Dresser { size } => (
            Category::Furniture,
            vec![aabox(
                [-size[0] / 2.0, -size[1] / 2.0, 0.0],
                [size[0] / 2.0, size[1] / 2.0, size[2]],
            )],
        ),
        ObjectKind::Table { size } => (Category::Furniture, table_parts(*size)),
        ObjectKind::Bed { .. } => (Category::Bed, bed_parts(height, headrest)),
        ObjectKind::Wheelchair { overlap_table } => {
            (Category::Wheelchair, wheelchair_parts(*overlap_table))
        }
        // The solid is attached by the instance (it needs the scene's seeds).
        ObjectKind::Mesh { .. } => (Category::Room, Vec::new()),
    };
    Obstacle {
        name: name.to_string(),
        category,
        parts: local
            .into_iter()
            .map(|p| PlacedShape {
                pose: pose.mul_pose(&p.pose),
                shape: p.shape,
            })
            .collect(),
        mesh: None,
    }
}

fn table_parts([sx, sy, h]: [f64; 3]) -> Vec<PlacedShape> {
    let (hx, hy) = (sx / 2.0, sy / 2.0);
    let t = TABLE_TOP_THICKNESS;
    let leg = 0.05f64.min(sx / 4.0).min(sy / 4.0);
    let inset = 0.03f64.min(sx / 8.0).min(sy / 8.0);
    let mut parts = vec![aabox([-hx, -hy, h - t], [hx, hy, h])];
    for (ux, uy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        let cx = ux * (hx - inset - leg / 2.0);
        let cy = uy * (hy - inset - leg / 2.0);
        parts.push(aabox(
            [cx - leg / 2.0, cy - leg / 2.0, 0.0],
            [cx + leg / 2.0, cy + leg / 2.0, h - t],
        ));
    }
    parts
}

/// The Autobed in its own frame: head end at x ≈ 0, running along +x, centred on y = 0.
///
/// The base (caster swept volume) stays on the floor; the frame, mattress and hinge rise by
/// `lift`. The frame is a platform under the mattress plus a head- and a footboard, so nothing
/// of it fills the space above the mattress.
pub fn bed_parts(lift: f64, headrest: f64) -> Vec<PlacedShape> {
    let z = lift;
    let w = BED_MATTRESS_HALF_WIDTH;
    let mut parts = vec![
        // Base with casters, fixed on the floor.
        aabox([-0.06, -0.491, 0.0], [2.20, 0.491, 0.43]),
        // Frame: platform below the mattress, headboard, footboard.
        aabox([-0.04, -0.472, 0.08 + z], [2.16, 0.472, 0.32 + z]),
        aabox([-0.04, -0.472, 0.32 + z], [0.0, 0.472, 0.67 + z]),
        aabox([2.12, -0.472, 0.32 + z], [2.16, 0.472, 0.67 + z]),
        // Seat section and the two leg rests (flat).
        aabox(
            [BED_HINGE[0], -w, 0.32 + z],
            [1.035, w, BED_MATTRESS_TOP + z],
        ),
        aabox([1.035, -w, 0.32 + z], [1.405, w, BED_MATTRESS_TOP + z]),
        aabox([1.405, -w, 0.32 + z], [2.055, w, BED_MATTRESS_TOP + z]),
    ];
    // Head rest: built flat, then turned about the hinge (positive angle raises the head end).
    let flat = aabox(
        [0.075, -w, 0.32 + z],
        [BED_HINGE[0], w, BED_HEADREST_TOP + z],
    );
    parts.push(PlacedShape {
        pose: headrest_transform(lift, headrest).mul_pose(&flat.pose),
        shape: flat.shape,
    });
    parts
}

/// The rigid motion of the head rest in the bed frame: rotation about +y through the hinge.
pub fn headrest_transform(lift: f64, headrest: f64) -> Pose {
    let hinge = DVec3::new(BED_HINGE[0], 0.0, BED_HINGE[1] + lift);
    let r = DQuat::from_rotation_y(headrest);
    Pose::new(hinge - r * hinge, r)
}

/// The wheelchair in its own frame, facing +x: seat, back, arm rests, wheels, footrest and
/// (optionally) an overlap table across the lap at elbow height, 7 cm above the thighs.
///
/// Outer bounds as the authors' mesh: x −0.067…1.226, y ±0.37, z 0…1.194. The table covers the
/// thighs from above but leaves the face, the forearms on it and the front of the knees open.
pub fn wheelchair_parts(overlap_table: bool) -> Vec<PlacedShape> {
    let mut parts = vec![
        // Seat cushion and the box under it (motors, battery).
        aabox([0.15, -0.25, 0.55], [0.80, 0.25, 0.64]),
        aabox([0.15, -0.22, 0.30], [0.80, 0.22, 0.55]),
        // Backrest.
        aabox([0.12, -0.25, 0.64], [0.22, 0.25, 1.194]),
        // Push handles.
        aabox([-0.067, -0.26, 1.00], [0.12, -0.22, 1.04]),
        aabox([-0.067, 0.22, 1.00], [0.12, 0.26, 1.04]),
        // Arm rests (side panels).
        aabox(
            [0.22, -WHEELCHAIR_ARMREST_Y - 0.03, 0.64],
            [0.62, -WHEELCHAIR_ARMREST_Y + 0.03, WHEELCHAIR_ARMREST_TOP],
        ),
        aabox(
            [0.22, WHEELCHAIR_ARMREST_Y - 0.03, 0.64],
            [0.62, WHEELCHAIR_ARMREST_Y + 0.03, WHEELCHAIR_ARMREST_TOP],
        ),
        // Rear wheels and front casters.
        wheel([0.28, -0.35, 0.30], 0.30, 0.02),
        wheel([0.28, 0.35, 0.30], 0.30, 0.02),
        wheel([0.80, -0.22, 0.075], 0.075, 0.02),
        wheel([0.80, 0.22, 0.075], 0.075, 0.02),
        // Footrest hangers and plate.
        aabox([0.80, -0.22, 0.22], [0.92, -0.18, 0.55]),
        aabox([0.80, 0.18, 0.22], [0.92, 0.22, 0.55]),
        aabox([0.90, -0.22, 0.18], [1.226, 0.22, WHEELCHAIR_FOOTREST_TOP]),
    ];
    if overlap_table {
        parts.push(aabox(
            [0.56, -0.34, WHEELCHAIR_TABLE_TOP - 0.03],
            [1.02, 0.34, WHEELCHAIR_TABLE_TOP],
        ));
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// World-frame AABB of a part (conservative for rotated shapes: uses the box corners).
    fn aabb(p: &PlacedShape) -> (DVec3, DVec3) {
        let h = match p.shape {
            Shape::Cuboid { half_extents } | Shape::Hull { half_extents, .. } => half_extents,
            Shape::Cylinder {
                radius,
                half_height,
            } => DVec3::new(radius, radius, half_height),
            Shape::Sphere { radius } => DVec3::splat(radius),
            Shape::Capsule {
                radius,
                half_height,
            } => DVec3::new(radius, radius, half_height + radius),
        };
        let m = glam::DMat3::from_quat(p.pose.rotation);
        let abs = glam::DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let e = abs * h;
        (p.pose.translation - e, p.pose.translation + e)
    }

    #[test]
    fn wheelchair_fits_the_authors_bounding_box() {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in wheelchair_parts(true) {
            let (a, b) = aabb(&p);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        let want_lo = DVec3::new(-0.067, -0.37, 0.0);
        let want_hi = DVec3::new(1.226, 0.37, 1.194);
        assert!((lo - want_lo).abs().max_element() < 1e-9, "{lo}");
        assert!((hi - want_hi).abs().max_element() < 1e-9, "{hi}");
    }

    #[test]
    fn flat_bed_fits_the_authors_bounding_boxes_and_leaves_the_mattress_top_free() {
        let parts = bed_parts(0.0, 0.0);
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in &parts {
            let (a, b) = aabb(p);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        assert!(
            (lo - DVec3::new(-0.06, -0.491, 0.0)).abs().max_element() < 1e-9,
            "{lo}"
        );
        assert!(
            (hi - DVec3::new(2.20, 0.491, 0.67)).abs().max_element() < 1e-9,
            "{hi}"
        );
        // Nothing rises above the mattress between the head- and footboards.
        for p in &parts {
            let (a, b) = aabb(p);
            if a.x > 0.0 + 1e-9 && b.x < 2.12 - 1e-9 {
                assert!(b.z <= BED_HEADREST_TOP + 1e-9, "{p:?}");
            }
        }
    }

    #[test]
    fn headrest_turns_about_the_hinge() {
        let t = headrest_transform(0.1, 0.5);
        let hinge = DVec3::new(0.755, 0.0, 0.63);
        assert!((t.transform_point(hinge) - hinge).length() < 1e-12);
        // The head end goes up.
        let head_end = DVec3::new(0.075, 0.0, 0.63);
        assert!(t.transform_point(head_end).z > 0.9);
    }
}
