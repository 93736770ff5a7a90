//! Scene editing helpers: new objects with sensible sizes, unique names, footprints, and
//! snapping a dragged object to the grid and flush against walls.

use glam::{DVec2, DVec3};

use crate::geometry::Pose;
use crate::render::Bounds;
use crate::world::furniture;
use crate::world::{
    BodyModel, Control, FloorPose, ObjectKind, PersonSpec, RobotPlacement, Room, SCENE_VERSION,
    Scene, SceneObject,
};

/// Kinds the "Add" menu offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NewObject {
    Wall,
    Nightstand,
    Table,
    Dresser,
    Box,
    Bed,
    Wheelchair,
}

impl NewObject {
    pub const ALL: [NewObject; 7] = [
        NewObject::Wall,
        NewObject::Nightstand,
        NewObject::Table,
        NewObject::Dresser,
        NewObject::Box,
        NewObject::Bed,
        NewObject::Wheelchair,
    ];

    pub fn label(self) -> &'static str {
        match self {
            NewObject::Wall => "Wall",
            NewObject::Nightstand => "Nightstand",
            NewObject::Table => "Table",
            NewObject::Dresser => "Dresser",
            NewObject::Box => "Box",
            NewObject::Bed => "Bed",
            NewObject::Wheelchair => "Wheelchair",
        }
    }

    fn base_name(self) -> &'static str {
        match self {
            NewObject::Wall => "wall",
            NewObject::Nightstand => "nightstand",
            NewObject::Table => "table",
            NewObject::Dresser => "dresser",
            NewObject::Box => "box",
            NewObject::Bed => "bed",
            NewObject::Wheelchair => "wheelchair",
        }
    }

    pub fn kind(self) -> ObjectKind {
        match self {
            NewObject::Wall => ObjectKind::Wall {
                length: 3.0,
                height: 2.5,
                thickness: 0.1,
            },
            NewObject::Nightstand => ObjectKind::Nightstand {
                size: [0.45, 0.45, 0.6],
            },
            NewObject::Table => ObjectKind::Table {
                size: [0.8, 0.6, 0.75],
            },
            NewObject::Dresser => ObjectKind::Dresser {
                size: [1.2, 0.5, 0.9],
            },
            NewObject::Box => ObjectKind::Box {
                size: [0.5, 0.5, 0.5],
            },
            NewObject::Bed => ObjectKind::Bed {
                height: 0.0,
                headrest_deg: 0.0,
            },
            NewObject::Wheelchair => ObjectKind::Wheelchair {
                overlap_table: true,
            },
        }
    }
}

/// `base`, or `base 2`, `base 3`, … : the first name no object of `scene` uses.
pub fn unique_name(scene: &Scene, base: &str) -> String {
    let taken = |n: &str| scene.objects.iter().any(|o| o.name == n);
    if !taken(base) {
        return base.to_string();
    }
    (2..)
        .map(|k| format!("{base} {k}"))
        .find(|n| !taken(n))
        .unwrap_or_else(|| base.to_string())
}

/// A new object with a unique name, placed in the room where it overlaps least.
pub fn new_object(scene: &Scene, what: NewObject) -> SceneObject {
    let kind = what.kind();
    let name = unique_name(scene, what.base_name());
    let fp = local_footprint(&kind);
    let room = &scene.room;
    let occupied: Vec<(DVec2, DVec2)> = scene
        .objects
        .iter()
        .map(|o| world_footprint_aabb(&o.kind, &o.pose))
        .collect();
    // Scan a coarse grid of the room for the spot whose footprint overlaps least, preferring
    // the room's centre.
    let centre = DVec2::new(
        0.5 * (room.floor_x[0] + room.floor_x[1]),
        0.5 * (room.floor_y[0] + room.floor_y[1]),
    );
    let mut best = (f64::INFINITY, centre);
    let step = 0.25;
    let nx = ((room.floor_x[1] - room.floor_x[0]) / step).floor() as i64;
    let ny = ((room.floor_y[1] - room.floor_y[0]) / step).floor() as i64;
    for i in 0..=nx.max(0) {
        for j in 0..=ny.max(0) {
            let p = DVec2::new(
                room.floor_x[0] + i as f64 * step,
                room.floor_y[0] + j as f64 * step,
            );
            let lo = p + fp.0;
            let hi = p + fp.1;
            if lo.x < room.floor_x[0]
                || lo.y < room.floor_y[0]
                || hi.x > room.floor_x[1]
                || hi.y > room.floor_y[1]
            {
                continue;
            }
            let overlap: f64 = occupied
                .iter()
                .map(|(a, b)| {
                    let w = (hi.x.min(b.x) - lo.x.max(a.x)).max(0.0);
                    let h = (hi.y.min(b.y) - lo.y.max(a.y)).max(0.0);
                    w * h
                })
                .sum();
            let cost = overlap * 100.0 + (p - centre).length() * 0.01;
            if cost < best.0 {
                best = (cost, p);
            }
        }
    }
    SceneObject {
        name,
        kind,
        pose: FloorPose {
            x: round_to(best.1.x, 0.05),
            y: round_to(best.1.y, 0.05),
            yaw_deg: 0.0,
        },
        control: Control::Fixed,
        placement: Default::default(),
    }
}

/// A room with one bed and the person lying on it (File → New).
pub fn empty_scene() -> Scene {
    Scene {
        version: SCENE_VERSION,
        name: "untitled".into(),
        description: String::new(),
        room: Room {
            floor_x: [-0.5, 3.5],
            floor_y: [-2.0, 2.0],
        },
        objects: vec![SceneObject {
            name: "bed".into(),
            kind: NewObject::Bed.kind(),
            pose: FloorPose {
                x: 0.0,
                y: 0.0,
                yaw_deg: 0.0,
            },
            control: Control::Controllable {
                height: Default::default(),
                headrest_deg: Default::default(),
            },
            placement: Default::default(),
        }],
        person: PersonSpec {
            on: "bed".into(),
            model: BodyModel::Male50,
            posture: Default::default(),
            offset_x: [0.0, 0.0],
            offset_y: [0.0, 0.0],
            neck_yaw_deg: [-45.0, 45.0],
            offset: None,
        },
        robot: RobotPlacement {
            profile: None,
            urdf: None,
            mount: None,
            base_x: [0.3, 3.0],
            base_y: [-1.7, 1.7],
            torso: [0.0, 0.3],
            base_region_yaw_deg: 0.0,
            base_region: Default::default(),
        },
        free_neck_yaw: vec![0.0],
    }
}

pub fn round_to(v: f64, step: f64) -> f64 {
    if step > 0.0 {
        ((v / step).round() * step * 1e9).round() / 1e9
    } else {
        v
    }
}

/// The object's extent on the floor in its own frame: (min corner, max corner).
pub fn local_footprint(kind: &ObjectKind) -> (DVec2, DVec2) {
    let b = local_bounds(kind);
    (b.min.truncate(), b.max.truncate())
}

/// The object's 3-D bounds in its own frame (bed flat at lift 0).
pub fn local_bounds(kind: &ObjectKind) -> Bounds {
    let o = furniture::build("", kind, &Pose::IDENTITY, 0.0, 0.0);
    let mut b = Bounds::EMPTY;
    for p in &o.parts {
        b.include_shape(p);
    }
    if b.is_valid() {
        b
    } else {
        Bounds::new(DVec3::splat(-0.1), DVec3::splat(0.1))
    }
}

/// Axis-aligned bounds of the object's footprint in the world.
pub fn world_footprint_aabb(kind: &ObjectKind, pose: &FloorPose) -> (DVec2, DVec2) {
    let (lo, hi) = local_footprint(kind);
    let (s, c) = pose.yaw_deg.to_radians().sin_cos();
    let mut a = DVec2::splat(f64::INFINITY);
    let mut b = DVec2::splat(f64::NEG_INFINITY);
    for p in [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)] {
        let w = DVec2::new(pose.x + c * p.x - s * p.y, pose.y + s * p.x + c * p.y);
        a = a.min(w);
        b = b.max(w);
    }
    (a, b)
}

/// How dragging snaps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snap {
    /// Grid step (m); 0 = off.
    pub grid: f64,
    /// Distance (m) within which an object's side jumps flush against a wall; 0 = off.
    pub wall: f64,
}

impl Default for Snap {
    fn default() -> Self {
        Snap {
            grid: 0.05,
            wall: 0.10,
        }
    }
}

/// Where object `index` goes when dragged to `target` (its reference point): on the grid,
/// then flush against any wall one of its sides comes within `snap.wall` of.
pub fn snap_position(scene: &Scene, index: usize, target: DVec2, snap: Snap) -> DVec2 {
    let mut p = DVec2::new(round_to(target.x, snap.grid), round_to(target.y, snap.grid));
    let Some(obj) = scene.objects.get(index) else {
        return p;
    };
    if snap.wall <= 0.0 || matches!(obj.kind, ObjectKind::Wall { .. }) {
        return p;
    }
    let (lo, hi) = local_footprint(&obj.kind);
    let yaw = obj.pose.yaw_deg.to_radians();
    for (k, w) in scene.objects.iter().enumerate() {
        let ObjectKind::Wall {
            length, thickness, ..
        } = w.kind
        else {
            continue;
        };
        if k == index {
            continue;
        }
        let wyaw = w.pose.yaw_deg.to_radians();
        let n = DVec2::new(wyaw.cos(), wyaw.sin()); // wall normal (its local x)
        let t = DVec2::new(-wyaw.sin(), wyaw.cos()); // along the wall (its local y)
        let wc = DVec2::new(w.pose.x, w.pose.y);
        // The object's footprint corners relative to its reference point, in the world.
        let rel = yaw - wyaw;
        let (s, c) = rel.sin_cos();
        let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        let along_n: Vec<f64> = corners.iter().map(|q| c * q.x - s * q.y).collect();
        let along_t: Vec<f64> = corners.iter().map(|q| s * q.x + c * q.y).collect();
        let (nmin, nmax) = min_max(&along_n);
        let (tmin, tmax) = min_max(&along_t);
        let d = (p - wc).dot(n);
        let u = (p - wc).dot(t);
        // Only when the object overlaps the wall's span along its length.
        if u + tmax < -length / 2.0 || u + tmin > length / 2.0 {
            continue;
        }
        let half = thickness / 2.0;
        // On the +n side the object's nearest side is at d + nmin; on the −n side at d + nmax.
        let gap_pos = (d + nmin) - half;
        let gap_neg = -half - (d + nmax);
        if d >= 0.0 && gap_pos.abs() < snap.wall {
            p += n * (-gap_pos);
        } else if d < 0.0 && gap_neg.abs() < snap.wall {
            p += n * gap_neg;
        }
    }
    p
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::state::builtin_default_scene;

    #[test]
    fn names_are_unique() {
        let mut s = builtin_default_scene();
        assert_eq!(unique_name(&s, "table"), "table");
        assert_eq!(unique_name(&s, "wall"), "wall 2");
        let o = new_object(&s, NewObject::Wall);
        s.objects.push(o);
        assert_eq!(unique_name(&s, "wall"), "wall 3");
        s.validate().expect("still valid");
    }

    #[test]
    fn new_objects_land_inside_the_room_and_validate() {
        let mut s = builtin_default_scene();
        for what in NewObject::ALL {
            let o = new_object(&s, what);
            let (lo, hi) = world_footprint_aabb(&o.kind, &o.pose);
            assert!(
                lo.x >= s.room.floor_x[0] - 1e-9 && hi.x <= s.room.floor_x[1] + 1e-9,
                "{what:?}"
            );
            assert!(
                lo.y >= s.room.floor_y[0] - 1e-9 && hi.y <= s.room.floor_y[1] + 1e-9,
                "{what:?}"
            );
            s.objects.push(o);
            s.validate().expect("valid");
        }
    }

    #[test]
    fn grid_snap_rounds() {
        let s = builtin_default_scene();
        let snap = Snap {
            grid: 0.05,
            wall: 0.0,
        };
        let p = snap_position(&s, 1, DVec2::new(1.234, -0.476), snap);
        assert!((p - DVec2::new(1.25, -0.5)).length() < 1e-9, "{p}");
    }

    #[test]
    fn a_nightstand_snaps_flush_against_the_wall() {
        let mut s = builtin_default_scene();
        s.objects.push(SceneObject {
            name: "ns".into(),
            kind: ObjectKind::Nightstand {
                size: [0.4, 0.4, 0.6],
            },
            pose: FloorPose {
                x: 1.0,
                y: 1.0,
                yaw_deg: 0.0,
            },
            control: Control::Fixed,
            placement: Default::default(),
        });
        let i = s.objects.len() - 1;
        // The wall's +x face is at -0.0925 + 0.0055 = -0.087; the nightstand's half depth is 0.2.
        let p = snap_position(&s, i, DVec2::new(0.16, 1.0), Snap::default());
        assert!((p.x - (-0.087 + 0.2)).abs() < 1e-9, "{p}");
        // Far from the wall: grid only.
        let p = snap_position(&s, i, DVec2::new(1.52, 1.0), Snap::default());
        assert!((p.x - 1.5).abs() < 1e-9, "{p}");
        // Beyond the wall's end (it spans y ∈ [-1.5, 1.5]): no wall snap.
        let p = snap_position(&s, i, DVec2::new(0.16, 1.9), Snap::default());
        assert!((p.x - 0.15).abs() < 1e-9, "{p}");
    }
}
