//! The scene file: room, furniture, the person and the robot's search bounds.
//!
//! Scenes are RON (`version: 1`), meant to be read and edited by hand. Lengths are metres;
//! angles people type are degrees and their fields say so (`yaw_deg`, `headrest_deg`).
//! World frame: floor z = 0. Every object stands on the floor at `pose` (x, y, yaw about +z).
//!
//! ```ron
//! (
//!     version: 1,
//!     name: "bed_wall",
//!     description: "Autobed against a wall",
//!     room: (floor_x: (-0.5, 3.5), floor_y: (-2.0, 2.0)),
//!     objects: [
//!         (
//!             name: "wall",
//!             kind: Wall(length: 3.0, height: 2.5, thickness: 0.011),
//!             pose: (x: -0.0925, y: 0.0, yaw_deg: 0.0),
//!         ),
//!         (
//!             name: "bed",
//!             // The bed's setting when Fixed, and the starting point when Controllable.
//!             kind: Bed(height: 0.0, headrest_deg: 0.0),
//!             pose: (x: 0.0, y: 0.0, yaw_deg: 0.0),
//!             // Both DoF join the optimisation; the head-rest only up to 45°.
//!             control: Controllable(height: Full, headrest_deg: Range(0.0, 45.0)),
//!         ),
//!         (
//!             name: "nightstand",
//!             kind: Nightstand(size: (0.45, 0.45, 0.6)),
//!             pose: (x: 0.3, y: 0.8, yaw_deg: 0.0),
//!             // Not under our control: it may stand here or at the listed alternatives.
//!             control: Uncontrollable(poses: [(x: 2.5, y: 0.8, yaw_deg: 90.0)]),
//!         ),
//!     ],
//!     // Lies on the bed (posture from the object's kind); offsets are in the bed's frame.
//!     person: (on: "bed", model: Male50, offset_x: (0.0, 0.0), offset_y: (-0.05, 0.05),
//!              neck_yaw_deg: (-45.0, 45.0)),
//!     // urdf: None = the shipped PR2; otherwise a path relative to this file.
//!     robot: (urdf: None, base_x: (0.3, 3.0), base_y: (-1.7, 1.7), torso: (0.0, 0.3)),
//!     free_neck_yaw_deg: [0.0],
//! )
//! ```
//!
//! Fields with defaults may be left out: `control` (Fixed), `description`, `name`, the person's
//! `model` (Male50), `posture` (Default), offsets (0), `neck_yaw_deg` (±45°), `offset` (where
//! the person is for the view and runs, written by the app: `offset: (dx, dy)`; default 0),
//! `urdf` (None), `base_region_yaw_deg` (0).
//!
//! The person's body is a preset (`Female5`, `Female50`, `Male50`, `Male95`: ANSUR II
//! stature-matched bodies) or measurements, e.g.
//! `model: Custom(stature: 1.62, mass: 58.0, upper_arm: 0.27)` (metres and kilograms; the
//! segments not given follow the stature). In bed the person may lie turned on a bolster:
//! `posture: Turned(20.0)` (degrees toward their left; negative to the right); in the wheelchair
//! the forearms rest on the overlap table or, with `posture: ArmsOnArmrests`, on the arm rests.
//!
//! This file is the format: the types, their serde form, and whole-scene changes (moved,
//! mount resolved). `scene_check` validates a scene, `scene_file` reads and writes scene files
//! (validating both ways), and `instance` turns a scene and an [`EnvState`] into a
//! [`WorldInstance`].

use std::path::{Path, PathBuf};

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::body::{Body, Segments};
pub use super::furniture::ObjectKind;
use super::furniture::Obstacle;
use super::person::PersonInstance;
use crate::geometry::Pose;

/// The only scene-file version this build reads and writes.
pub const SCENE_VERSION: u32 = 1;

/// A whole scene. Angles in the file are degrees except where noted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub version: u32,
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub room: Room,
    pub objects: Vec<SceneObject>,
    pub person: PersonSpec,
    pub robot: RobotPlacement,
    /// Samples of the free parameter b (neck yaw), **radians** in memory; written in the file as
    /// `free_neck_yaw_deg` in degrees. The wheelchair uses `[-45°, 0, 45°]`; the bed just `[0]`.
    #[serde(
        rename = "free_neck_yaw_deg",
        with = "degrees_vec",
        default = "default_free_neck_yaw"
    )]
    pub free_neck_yaw: Vec<f64>,
}

fn default_free_neck_yaw() -> Vec<f64> {
    vec![0.0]
}

/// The floor's extent (m), for drawing and for sanity checks of object positions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    pub floor_x: [f64; 2],
    pub floor_y: [f64; 2],
}

/// An object's place on the floor: position of its reference point and yaw about +z (degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorPose {
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub yaw_deg: f64,
}

impl FloorPose {
    /// The object's frame in the world (on the floor).
    pub fn pose(&self) -> Pose {
        Pose::planar(self.x, self.y, 0.0, self.yaw_deg.to_radians())
    }
}

/// One piece of furniture (or wall) in the room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneObject {
    pub name: String,
    pub kind: ObjectKind,
    pub pose: FloorPose,
    #[serde(default)]
    pub control: Control,
    /// Where the layout optimiser (`design`) may put the object; `Fixed` (the default) keeps it.
    #[serde(default, skip_serializing_if = "Placement::is_fixed")]
    pub placement: Placement,
}

/// The designer's freedom over one object, searched by `design` (never by TOC itself).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum Placement {
    /// Not the designer's to move.
    #[default]
    Fixed,
    /// Its reference point anywhere on a grid over a box of the floor (ends included, `step` m
    /// apart), turned to each of `yaw_deg` (empty: its own yaw).
    Region {
        x: [f64; 2],
        y: [f64; 2],
        step: f64,
        #[serde(default)]
        yaw_deg: Vec<f64>,
    },
    /// One of these poses, or its own.
    Poses(Vec<FloorPose>),
    /// In the room as written, or taken out of it (a wall that could go, a table).
    Optional,
}

impl Placement {
    pub fn is_fixed(&self) -> bool {
        *self == Placement::Fixed
    }
}

/// Most grid points one `Placement::Region` may hold.
pub const MAX_REGION_POINTS: usize = 10_000;

/// Who decides an object's state.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum Control {
    /// Stays as written.
    #[default]
    Fixed,
    /// Its DoF join the optimisation (only the bed has DoF: height and head-rest).
    Controllable {
        #[serde(default)]
        height: DofBounds,
        #[serde(default)]
        headrest_deg: DofBounds,
    },
    /// Not ours to choose: the object may stand at `pose` (variant 0) or at any of `poses`.
    Uncontrollable { poses: Vec<FloorPose> },
}

/// How far one controllable DoF may move.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum DofBounds {
    /// The DoF's whole physical range.
    #[default]
    Full,
    /// A narrower (user-preference) range, in the field's unit.
    Range(f64, f64),
    /// Not optimised: stays at the value in `kind`.
    Fixed,
}

/// The person's body: a preset or measurements (see [`super::body`] for the sources).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum BodyModel {
    /// The authors' 50th-percentile male (stature 1.754 m).
    #[default]
    Male50,
    /// ANSUR II stature-matched bodies: 1.527 m, 1.625 m and 1.867 m.
    Female5,
    Female50,
    Male95,
    /// Measurements: stature (m) and mass (kg), and any segment lengths measured (m, joint
    /// to joint); the rest follows the stature.
    Custom {
        stature: f64,
        mass: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        upper_arm: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        forearm: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        thigh: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shin: Option<f64>,
    },
}

impl BodyModel {
    /// The presets by name, for command lines and the app.
    pub const PRESETS: [(&'static str, BodyModel); 4] = [
        ("Female5", BodyModel::Female5),
        ("Female50", BodyModel::Female50),
        ("Male50", BodyModel::Male50),
        ("Male95", BodyModel::Male95),
    ];

    /// A preset by name (case-insensitive).
    pub fn preset(name: &str) -> Option<BodyModel> {
        Self::PRESETS
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name.trim()))
            .map(|p| p.1)
    }

    pub fn name(&self) -> String {
        match self {
            BodyModel::Male50 => "Male50".into(),
            BodyModel::Female5 => "Female5".into(),
            BodyModel::Female50 => "Female50".into(),
            BodyModel::Male95 => "Male95".into(),
            BodyModel::Custom { stature, mass, .. } => format!("Custom({stature} m, {mass} kg)"),
        }
    }

    /// A measured body (the `Custom` variant) from its parts.
    pub fn custom(stature: f64, mass: f64, s: &Segments) -> BodyModel {
        BodyModel::Custom {
            stature,
            mass,
            upper_arm: s.upper_arm,
            forearm: s.forearm,
            thigh: s.thigh,
            shin: s.shin,
        }
    }

    /// Stature, mass and measured segments of a `Custom` body; None for a preset.
    pub fn measurements(&self) -> Option<(f64, f64, Segments)> {
        match *self {
            BodyModel::Custom {
                stature,
                mass,
                upper_arm,
                forearm,
                thigh,
                shin,
            } => Some((
                stature,
                mass,
                Segments {
                    upper_arm,
                    forearm,
                    thigh,
                    shin,
                },
            )),
            _ => None,
        }
    }

    /// The dimensions the person is built from.
    pub fn body(&self) -> Body {
        if let Some((stature, mass, segments)) = self.measurements() {
            return Body::custom(stature, mass, &segments);
        }
        // Rows of the ANSUR table; Male50 is row 2.
        Body::preset(match self {
            BodyModel::Female5 => 0,
            BodyModel::Female50 => 1,
            BodyModel::Male95 => 3,
            _ => 2,
        })
    }
}

/// How the person lies or sits, where the support allows it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum PostureOption {
    /// Supine in bed; in the wheelchair, forearms on the overlap table.
    #[default]
    Default,
    /// In bed only: turned about the body's long axis by this angle (degrees, positive toward
    /// the person's left), as on a bolster; 15–30° is usual, at most 45°.
    Turned(f64),
    /// In the wheelchair only: the forearms on the arm rests instead of the overlap table.
    ArmsOnArmrests,
}

/// The person: which bed or wheelchair they are on (this sets the posture), and the ranges of
/// what we do not control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonSpec {
    /// Name of a Bed (lying supine, head toward the bed's head end) or a Wheelchair (seated).
    pub on: String,
    #[serde(default)]
    pub model: BodyModel,
    /// How the person lies or sits (default: supine, or seated with the forearms on the table).
    #[serde(default, skip_serializing_if = "is_default_posture")]
    pub posture: PostureOption,
    /// Uncontrollable shift of the whole body (m) along the support's x (along the bed) and y.
    #[serde(default)]
    pub offset_x: [f64; 2],
    #[serde(default)]
    pub offset_y: [f64; 2],
    /// Neck yaw range (degrees), bounds for the free-parameter samples and for editing.
    #[serde(default = "default_neck_yaw_deg")]
    pub neck_yaw_deg: [f64; 2],
    /// Where the person is (m, support frame) for the view and for runs: the app's offset
    /// sliders, kept in the file. None: 0, clamped into `offset_x` / `offset_y`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<[f64; 2]>,
}

fn is_default_posture(p: &PostureOption) -> bool {
    *p == PostureOption::Default
}

fn default_neck_yaw_deg() -> [f64; 2] {
    [-45.0, 45.0]
}

impl PersonSpec {
    /// The neck yaw range in radians.
    pub fn neck_yaw_range(&self) -> [f64; 2] {
        [
            self.neck_yaw_deg[0].to_radians(),
            self.neck_yaw_deg[1].to_radians(),
        ]
    }
}

/// The robot and the box its configuration is searched in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotPlacement {
    /// The robot's profile: a shipped one by name (`pr2`, `stretch3`, `panda_base`,
    /// `jaco2_wheelchair`) or a `robot.ron` path relative to the scene file. None = the PR2
    /// (or `urdf`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// None = the shipped PR2; otherwise a URDF path relative to the scene file (a PR2-like
    /// left arm, planned with the PR2's profile).
    #[serde(default)]
    pub urdf: Option<String>,
    /// For a robot fixed to an object (a `Mounted` profile): the object's name. `base_x` and
    /// `base_y` are then the region of the mount in that object's frame, and it moves with
    /// the object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<String>,
    /// base_footprint x and y bounds (m), in the region's axes (see `base_region_yaw_deg`).
    /// With `base_region: FromRoom` they may be left out: they are computed on loading.
    #[serde(default = "unset_range")]
    pub base_x: [f64; 2],
    #[serde(default = "unset_range")]
    pub base_y: [f64; 2],
    /// `Box` (the default): `base_x` × `base_y` as written. `FromRoom`: the floor of the
    /// scene's mesh room within the robot's reach (1.25 m, the PR2's) of the person, in the
    /// axes of the person's support (so the region turns with the room), computed when the
    /// scene is loaded.
    #[serde(default, skip_serializing_if = "BaseRegion::is_box")]
    pub base_region: BaseRegion,
    /// Torso lift bounds (m).
    pub torso: [f64; 2],
    /// The `base_x` × `base_y` box is drawn in axes turned by this angle (degrees) about the
    /// world origin; 0, the default, is the world's own axes. It lets a room drawn at any
    /// angle keep the same search region.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub base_region_yaw_deg: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn unset_range() -> [f64; 2] {
    [f64::NAN, f64::NAN]
}

/// Where the robot's base region comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum BaseRegion {
    #[default]
    Box,
    FromRoom,
}

impl BaseRegion {
    pub fn is_box(&self) -> bool {
        *self == BaseRegion::Box
    }
}

/// The robot's reach (m) from its base centre that `base_region: FromRoom` allows around
/// the person (the PR2's arm reach plus its shoulder offset, with room to spare).
pub const FROM_ROOM_REACH: f64 = 1.25;

impl RobotPlacement {
    fn region_rotation(&self) -> (f64, f64) {
        self.base_region_yaw_deg.to_radians().sin_cos()
    }

    /// A point of the region's axes (u along `base_x`, v along `base_y`) in the world.
    pub fn region_to_world(&self, u: f64, v: f64) -> (f64, f64) {
        let (s, c) = self.region_rotation();
        (c * u - s * v, s * u + c * v)
    }

    /// A world point in the region's axes.
    pub fn world_to_region(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.region_rotation();
        (c * x + s * y, -s * x + c * y)
    }

    /// Is the world point (x, y) inside the base region?
    pub fn region_contains(&self, x: f64, y: f64) -> bool {
        let (u, v) = self.world_to_region(x, y);
        let eps = 1e-9;
        u >= self.base_x[0] - eps
            && u <= self.base_x[1] + eps
            && v >= self.base_y[0] - eps
            && v <= self.base_y[1] + eps
    }

    /// The world point of the region nearest to (x, y) along the region's axes.
    pub fn clamp_to_region(&self, x: f64, y: f64) -> (f64, f64) {
        let (u, v) = self.world_to_region(x, y);
        self.region_to_world(
            u.clamp(self.base_x[0], self.base_x[1]),
            v.clamp(self.base_y[0], self.base_y[1]),
        )
    }

    /// The region's corners in the world, counter-clockwise.
    pub fn region_corners(&self) -> [(f64, f64); 4] {
        let (x, y) = (self.base_x, self.base_y);
        [
            self.region_to_world(x[0], y[0]),
            self.region_to_world(x[1], y[0]),
            self.region_to_world(x[1], y[1]),
            self.region_to_world(x[0], y[1]),
        ]
    }

    /// The world-axis bounding box of the region: (x range, y range).
    pub fn region_bounds(&self) -> ([f64; 2], [f64; 2]) {
        bounds_of(self.region_corners())
    }
}

/// The world-axis bounding box of planar points: (x range, y range).
fn bounds_of(points: impl IntoIterator<Item = (f64, f64)>) -> ([f64; 2], [f64; 2]) {
    let mut bx = [f64::INFINITY, f64::NEG_INFINITY];
    let mut by = bx;
    for (x, y) in points {
        bx = [bx[0].min(x), bx[1].max(x)];
        by = [by[0].min(y), by[1].max(y)];
    }
    (bx, by)
}

/// One controllable degree of freedom, in SI units (m, rad).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DofSpec {
    /// `<object>.<dof>`, e.g. "bed.height", "bed.headrest".
    pub name: String,
    pub min: f64,
    pub max: f64,
    pub default: f64,
    /// "m" or "rad".
    pub unit: &'static str,
}

/// Everything that varies between instantiations of one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    /// Values of [`Scene::controllable_dofs`], in that order and unit.
    pub dofs: Vec<f64>,
    /// The person's shift (m) in the support's frame (x along the bed / chair).
    pub person_offset: DVec2,
    /// Neck yaw (rad): about the torso axis on the bed, about the vertical in the wheelchair.
    pub neck_yaw: f64,
    /// Yaw (rad) of the whole body about the vertical through the pelvis: a person sitting
    /// turned in the chair (an error the authors' evaluation draws). 0 = square on the support.
    #[serde(default)]
    pub person_yaw: f64,
}

/// A scene made concrete: obstacles and the person, all in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldInstance {
    pub obstacles: Vec<Obstacle>,
    pub person: PersonInstance,
}

impl Scene {
    /// The same scene moved as a whole: every object and its alternative poses, the room and
    /// the robot's base region turned by `yaw_deg` about the world origin, then shifted by
    /// (dx, dy). Nothing else changes (the person's offsets are in the support's own frame).
    pub fn transformed(&self, dx: f64, dy: f64, yaw_deg: f64) -> Scene {
        let yaw_deg_turn = yaw_deg;
        let (s, c) = yaw_deg.to_radians().sin_cos();
        let map = |x: f64, y: f64| (c * x - s * y + dx, s * x + c * y + dy);
        let move_pose = |p: &FloorPose| {
            let (x, y) = map(p.x, p.y);
            FloorPose {
                x,
                y,
                yaw_deg: p.yaw_deg + yaw_deg,
            }
        };
        let mut out = self.clone();
        for o in &mut out.objects {
            o.pose = move_pose(&o.pose);
            if let ObjectKind::Mesh { seed, exclude, .. } = &mut o.kind {
                if let Some(p) = seed {
                    (p[0], p[1]) = map(p[0], p[1]);
                }
                // World-axis boxes: the box around each turned box.
                for b in exclude.iter_mut() {
                    let (bx, by) = bounds_of(
                        [
                            (b.min[0], b.min[1]),
                            (b.max[0], b.min[1]),
                            (b.max[0], b.max[1]),
                            (b.min[0], b.max[1]),
                        ]
                        .map(|(x, y)| map(x, y)),
                    );
                    (b.min[0], b.max[0], b.min[1], b.max[1]) = (bx[0], bx[1], by[0], by[1]);
                }
            }
            if let Control::Uncontrollable { poses } = &mut o.control {
                for p in poses.iter_mut() {
                    *p = move_pose(p);
                }
            }
            match &mut o.placement {
                Placement::Poses(poses) => {
                    for p in poses.iter_mut() {
                        *p = move_pose(p);
                    }
                }
                // A world-axis box: exact for turns by multiples of 90° (its grid maps onto
                // itself when the box spans whole steps), the box around it otherwise.
                Placement::Region { x, y, yaw_deg, .. } => {
                    let (bx, by) = bounds_of(
                        [(x[0], y[0]), (x[1], y[0]), (x[1], y[1]), (x[0], y[1])]
                            .map(|(x, y)| map(x, y)),
                    );
                    (*x, *y) = (bx, by);
                    for a in yaw_deg.iter_mut() {
                        *a += yaw_deg_turn;
                    }
                }
                Placement::Fixed | Placement::Optional => {}
            }
        }
        let (fx, fy) = (self.room.floor_x, self.room.floor_y);
        let (bx, by) = bounds_of(
            [
                (fx[0], fy[0]),
                (fx[1], fy[0]),
                (fx[1], fy[1]),
                (fx[0], fy[1]),
            ]
            .map(|(x, y)| map(x, y)),
        );
        out.room = Room {
            floor_x: bx,
            floor_y: by,
        };
        // The region keeps its box in its own axes, turned with the room; the shift becomes a
        // shift of the box in the new axes.
        let r = &mut out.robot;
        if r.mount.is_some() {
            // The region is in the mount object's frame: it moved with the object.
            return out;
        }
        r.base_region_yaw_deg = self.robot.base_region_yaw_deg + yaw_deg;
        let (du, dv) = r.world_to_region(dx, dy);
        r.base_x = [r.base_x[0] + du, r.base_x[1] + du];
        r.base_y = [r.base_y[0] + dv, r.base_y[1] + dv];
        out
    }

    /// The same scene with a mounted robot's region (in its object's frame) written in the
    /// world's terms: the region's axes turned with the object and the box shifted to it.
    /// Scenes without a mount are returned as they are.
    pub fn with_mount_resolved(&self) -> Result<Scene, String> {
        let Some(name) = &self.robot.mount else {
            return Ok(self.clone());
        };
        let object = self
            .objects
            .iter()
            .find(|o| &o.name == name)
            .ok_or_else(|| format!("robot.mount = \"{name}\": no object of that name"))?;
        let mut out = self.clone();
        let r = &mut out.robot;
        r.mount = None;
        r.base_region_yaw_deg += object.pose.yaw_deg;
        let (ou, ov) = r.world_to_region(object.pose.x, object.pose.y);
        r.base_x = [r.base_x[0] + ou, r.base_x[1] + ou];
        r.base_y = [r.base_y[0] + ov, r.base_y[1] + ov];
        Ok(out)
    }

    /// The same scene with its base region redrawn as the world-axis box around it (the same
    /// region when it is turned by a multiple of 90°, a larger one otherwise).
    pub fn with_world_axis_region(&self) -> Scene {
        let mut out = self.clone();
        let (x, y) = self.robot.region_bounds();
        out.robot.base_x = x;
        out.robot.base_y = y;
        out.robot.base_region_yaw_deg = 0.0;
        out
    }

    pub(super) fn display_name(&self) -> String {
        if self.name.is_empty() {
            "scene".to_string()
        } else {
            format!("scene \"{}\"", self.name)
        }
    }

    /// Where the scene's URDF is, given the scene file's path (None = the shipped PR2).
    pub fn urdf_path(&self, scene_path: &Path) -> Option<PathBuf> {
        self.robot.urdf.as_ref().map(|u| {
            let dir = scene_path.parent().unwrap_or(Path::new("."));
            dir.join(u)
        })
    }

    /// The object the person is on (validated to exist and to be a Bed or Wheelchair).
    pub fn support(&self) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.name == self.person.on)
    }

    /// The person's posture family, from the kind of the object they are on.
    pub fn posture_kind(&self) -> Option<&'static str> {
        match self.support()?.kind {
            ObjectKind::Bed { .. } => Some("supine"),
            ObjectKind::Wheelchair { .. } => Some("seated"),
            _ => None,
        }
    }
}

/// Radians in memory, degrees in the file, without drift: a value read from the file is
/// written back as the same decimal, so load → save → load is exact.
pub(super) mod degrees_vec {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|&r| exact_degrees(r))
            .collect::<Vec<_>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let deg = Vec::<f64>::deserialize(d)?;
        Ok(deg.into_iter().map(f64::to_radians).collect())
    }

    /// The shortest decimal (in degrees) whose conversion to radians gives back `rad` exactly.
    pub(in crate::world) fn exact_degrees(rad: f64) -> f64 {
        let d = rad.to_degrees();
        if !d.is_finite() {
            return d;
        }
        for digits in 1..=17 {
            if let Ok(c) = format!("{d:.*e}", digits - 1).parse::<f64>()
                && c.to_radians() == rad
            {
                return c;
            }
        }
        // Nearby floats (the conversion is off by at most a few ulps).
        let mut up = d;
        let mut down = d;
        for _ in 0..8 {
            up = up.next_up();
            down = down.next_down();
            if up.to_radians() == rad {
                return up;
            }
            if down.to_radians() == rad {
                return down;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::degrees_vec::exact_degrees;
    use super::*;

    /// The example in this module's documentation is a valid scene.
    #[test]
    fn documented_example_parses() {
        let src = include_str!("scene.rs");
        let start = src.find("//! ```ron\n").expect("example start") + "//! ```ron\n".len();
        let len = src[start..].find("//! ```").expect("example end");
        let text: String = src[start..start + len]
            .lines()
            .map(|l| {
                l.strip_prefix("//!")
                    .unwrap_or(l)
                    .strip_prefix(' ')
                    .unwrap_or("")
            })
            .collect::<Vec<_>>()
            .join("\n");
        let s = Scene::from_ron_str(&text, "example").expect("example parses");
        assert_eq!(s.controllable_dofs().len(), 2);
        assert_eq!(
            s.uncontrollable_objects(),
            vec![("nightstand".to_string(), 2)]
        );
        s.instantiate(&s.default_state()).expect("instantiates");
    }

    #[test]
    fn degrees_round_trip_exactly() {
        for d in [
            0.0,
            45.0,
            -45.0,
            30.0,
            12.345,
            0.1,
            89.999,
            -7.25e-3,
            1.0 / 3.0,
        ] {
            let r = f64::to_radians(d);
            let back = exact_degrees(r);
            assert_eq!(back.to_radians(), r, "{d}");
        }
        assert_eq!(exact_degrees(45f64.to_radians()), 45.0);
    }
}
