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

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::body::{Body, MASS_RANGE, STATURE_RANGE, Segments};
pub use super::furniture::ObjectKind;
use super::furniture::{self, BED_HEADREST_MAX_DEG, BED_HEIGHT_MAX, Obstacle};
use super::person::{self, PersonInstance, Posture};
use super::{SceneError, WorldError};
use crate::geometry::Pose;

/// The only scene-file version this build reads and writes.
pub const SCENE_VERSION: u32 = 1;

/// The PR2 torso lift range (m), used to check the torso bounds of scenes with the shipped robot.
const PR2_TORSO_RANGE: [f64; 2] = [0.0, 0.33];

/// Hard limit on neck yaw (rad) when instantiating; the scene's own range may be narrower.
const NECK_YAW_HARD_LIMIT: f64 = std::f64::consts::FRAC_PI_2;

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
    /// `free_neck_yaw_deg` in degrees. The wheelchair uses [-45°, 0, 45°]; the bed just [0].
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

    fn validate(&self) -> Result<(), String> {
        let Some((stature, mass, segments)) = self.measurements() else {
            return Ok(());
        };
        if !(STATURE_RANGE[0]..=STATURE_RANGE[1]).contains(&stature) {
            return Err(format!(
                "person.model.stature = {stature} m is not a plausible adult stature ({}…{} m; \
                 the unit is metres)",
                STATURE_RANGE[0], STATURE_RANGE[1]
            ));
        }
        if !(MASS_RANGE[0]..=MASS_RANGE[1]).contains(&mass) {
            return Err(format!(
                "person.model.mass = {mass} kg is not a plausible adult mass ({}…{} kg)",
                MASS_RANGE[0], MASS_RANGE[1]
            ));
        }
        segments.validate(stature)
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
    pub base_x: [f64; 2],
    pub base_y: [f64; 2],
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

/// Which DoF of the bed a [`DofSpec`] drives.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BedDof {
    Height,
    Headrest,
}

/// Checks a placement's numbers: finite, ordered, a grid of at most [`MAX_REGION_POINTS`].
fn placement_ok(at: &str, p: &Placement) -> Result<(), String> {
    match p {
        Placement::Fixed | Placement::Optional => Ok(()),
        Placement::Region {
            x,
            y,
            step,
            yaw_deg,
        } => {
            range_ok(&format!("{at}: placement.x"), *x, false)?;
            range_ok(&format!("{at}: placement.y"), *y, false)?;
            if x.iter().chain(y).any(|v| v.abs() > 1000.0) {
                return Err(format!("{at}: placement is more than 1 km away"));
            }
            if !(step.is_finite() && *step >= 0.01) {
                return Err(format!(
                    "{at}: placement.step = {step}: the grid step must be at least 0.01 m"
                ));
            }
            let n = |r: [f64; 2]| ((r[1] - r[0]) / step + 1e-9).floor() + 1.0;
            let points = n(*x) * n(*y) * yaw_deg.len().max(1) as f64;
            if points > MAX_REGION_POINTS as f64 {
                return Err(format!(
                    "{at}: placement holds {points} poses (more than {MAX_REGION_POINTS}); \
                     use a larger step or fewer yaws"
                ));
            }
            for (k, a) in yaw_deg.iter().enumerate() {
                if !(a.is_finite() && a.abs() <= 360.0) {
                    return Err(format!(
                        "{at}: placement.yaw_deg[{k}] = {a}: must be within ±360°"
                    ));
                }
            }
            Ok(())
        }
        Placement::Poses(poses) => {
            if poses.is_empty() {
                return Err(format!(
                    "{at}: placement = Poses([]) lists no pose; write at least one, or remove it"
                ));
            }
            for (k, q) in poses.iter().enumerate() {
                floor_pose_ok(&format!("{at}: placement[{k}]"), q)?;
            }
            Ok(())
        }
    }
}

impl Scene {
    /// Reads, parses and validates a scene file, and checks that its URDF (if any) exists.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            file: file.clone(),
            source,
        })?;
        let scene = Scene::from_ron_str(&text, &file)?;
        if let Some(urdf) = scene.urdf_path(path)
            && !urdf.is_file()
        {
            return Err(SceneError::Invalid {
                file,
                message: format!(
                    "robot.urdf = {:?}: no such file ({} relative to the scene)",
                    scene.robot.urdf.as_deref().unwrap_or_default(),
                    urdf.display()
                ),
            });
        }
        Ok(scene)
    }

    /// Parses and validates scene text; `source_name` names it in error messages.
    pub fn from_ron_str(text: &str, source_name: &str) -> Result<Scene, SceneError> {
        let options = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let parse_error = |e: ron::error::SpannedError| SceneError::Parse {
            file: source_name.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        };
        // Read the version first, so a future file gets a version error, not a field error.
        #[derive(Deserialize)]
        struct VersionOnly {
            version: Option<u32>,
        }
        if let Ok(v) = options.from_str::<VersionOnly>(text) {
            match v.version {
                Some(SCENE_VERSION) => {}
                Some(found) => {
                    return Err(SceneError::Version {
                        file: source_name.to_string(),
                        found,
                    });
                }
                None => {
                    return Err(SceneError::Invalid {
                        file: source_name.to_string(),
                        message: format!("version is missing (write `version: {SCENE_VERSION}`)"),
                    });
                }
            }
        }
        let scene: Scene = options.from_str(text).map_err(parse_error)?;
        scene.validate_as(source_name)?;
        Ok(scene)
    }

    /// The scene as RON text (what [`Scene::save`] writes).
    pub fn to_ron_string(&self) -> Result<String, SceneError> {
        let config = ron::ser::PrettyConfig::new()
            .struct_names(false)
            .depth_limit(3)
            .separate_tuple_members(false)
            .indentor("    ".to_string());
        ron::ser::to_string_pretty(self, config).map_err(|e| SceneError::Invalid {
            file: self.display_name(),
            message: format!("cannot serialise: {e}"),
        })
    }

    /// Validates, then writes atomically: a temporary file in the same directory, fsync, rename.
    pub fn save(&self, path: &Path) -> Result<(), SceneError> {
        let file = path.display().to_string();
        self.validate_as(&file)?;
        let mut text = self.to_ron_string()?;
        text.push('\n');
        let io = |source| SceneError::Io {
            file: file.clone(),
            source,
        };
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let base = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene.ron".to_string());
        let tmp = dir.join(format!(".{base}.tmp{}", std::process::id()));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
            drop(f);
            std::fs::rename(&tmp, path)?;
            // Make the rename itself durable where the platform allows opening a directory.
            if let Ok(d) = std::fs::File::open(&dir) {
                let _ = d.sync_all();
            }
            Ok(())
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result.map_err(io)
    }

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

    /// Checks every value; the error names the field (e.g. `objects[1] "bed": headrest_deg`).
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_as(&self.display_name())
    }

    fn display_name(&self) -> String {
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

    /// The controllable DoF of every object, in object order (bed: height, then head-rest).
    pub fn controllable_dofs(&self) -> Vec<DofSpec> {
        self.dof_map()
            .into_iter()
            .map(|(_, _, spec)| spec)
            .collect()
    }

    /// (object index, which DoF, spec) for every controllable DoF.
    fn dof_map(&self) -> Vec<(usize, BedDof, DofSpec)> {
        let mut out = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            let (
                Control::Controllable {
                    height,
                    headrest_deg,
                },
                ObjectKind::Bed {
                    height: h,
                    headrest_deg: a,
                },
            ) = (&o.control, &o.kind)
            else {
                continue;
            };
            let bounds = |b: &DofBounds, full: [f64; 2]| match *b {
                DofBounds::Full => Some(full),
                DofBounds::Range(lo, hi) => Some([lo, hi]),
                DofBounds::Fixed => None,
            };
            if let Some([lo, hi]) = bounds(height, [0.0, BED_HEIGHT_MAX]) {
                out.push((
                    i,
                    BedDof::Height,
                    DofSpec {
                        name: format!("{}.height", o.name),
                        min: lo,
                        max: hi,
                        default: *h,
                        unit: "m",
                    },
                ));
            }
            if let Some([lo, hi]) = bounds(headrest_deg, [0.0, BED_HEADREST_MAX_DEG]) {
                out.push((
                    i,
                    BedDof::Headrest,
                    DofSpec {
                        name: format!("{}.headrest", o.name),
                        min: lo.to_radians(),
                        max: hi.to_radians(),
                        default: a.to_radians(),
                        unit: "rad",
                    },
                ));
            }
        }
        out
    }

    /// Uncontrollable objects with alternative poses: (object name, number of variants
    /// including `pose`), in object order; the index order of `variants` in
    /// [`Scene::instantiate_variant`].
    pub fn uncontrollable_objects(&self) -> Vec<(String, usize)> {
        self.objects
            .iter()
            .filter_map(|o| match &o.control {
                Control::Uncontrollable { poses } => Some((o.name.clone(), poses.len() + 1)),
                _ => None,
            })
            .collect()
    }

    /// DoF at their defaults, the person at `person.offset` (or 0 clamped into its range),
    /// neck yaw 0 (clamped into the neck range).
    pub fn default_state(&self) -> EnvState {
        let p = &self.person;
        let clamp = |r: [f64; 2]| 0.0f64.max(r[0]).min(r[1]);
        let person_offset = match p.offset {
            Some([x, y]) => DVec2::new(x, y),
            None => DVec2::new(clamp(p.offset_x), clamp(p.offset_y)),
        };
        EnvState {
            dofs: self.controllable_dofs().iter().map(|d| d.default).collect(),
            person_offset,
            neck_yaw: clamp(p.neck_yaw_range()),
            person_yaw: 0.0,
        }
    }

    /// The world for a state, every uncontrollable object at its nominal `pose`.
    pub fn instantiate(&self, state: &EnvState) -> Result<WorldInstance, WorldError> {
        self.instantiate_variant(state, &[])
    }

    /// The world for a state, with uncontrollable object `k` (in
    /// [`Scene::uncontrollable_objects`] order) at its variant `variants[k]` (0 = `pose`,
    /// i = `poses[i-1]`); missing entries mean 0.
    pub fn instantiate_variant(
        &self,
        state: &EnvState,
        variants: &[usize],
    ) -> Result<WorldInstance, WorldError> {
        let map = self.dof_map();
        if state.dofs.len() != map.len() {
            return Err(WorldError::State(format!(
                "expected {} DoF values ({}), got {}",
                map.len(),
                map.iter()
                    .map(|(_, _, d)| d.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                state.dofs.len()
            )));
        }
        for ((_, which, spec), &v) in map.iter().zip(&state.dofs) {
            let (lo, hi) = match which {
                BedDof::Height => (0.0, BED_HEIGHT_MAX),
                BedDof::Headrest => (0.0, BED_HEADREST_MAX_DEG.to_radians()),
            };
            if !(v.is_finite() && v >= lo - 1e-9 && v <= hi + 1e-9) {
                return Err(WorldError::State(format!(
                    "{} = {v} {} is outside the physical range {lo}…{hi}",
                    spec.name, spec.unit
                )));
            }
        }
        if !state.person_offset.is_finite() {
            return Err(WorldError::State(format!(
                "person_offset = {} must be finite",
                state.person_offset
            )));
        }
        if !(state.person_yaw.is_finite() && state.person_yaw.abs() <= NECK_YAW_HARD_LIMIT) {
            return Err(WorldError::State(format!(
                "person_yaw = {} rad must be finite and within ±90°",
                state.person_yaw
            )));
        }
        if !(state.neck_yaw.is_finite() && state.neck_yaw.abs() <= NECK_YAW_HARD_LIMIT) {
            return Err(WorldError::State(format!(
                "neck_yaw = {} rad must be finite and within ±90°",
                state.neck_yaw
            )));
        }
        let uncontrollable = self.uncontrollable_objects();
        if variants.len() > uncontrollable.len() {
            return Err(WorldError::State(format!(
                "{} variant indices given for {} uncontrollable objects",
                variants.len(),
                uncontrollable.len()
            )));
        }
        for (k, &v) in variants.iter().enumerate() {
            if v >= uncontrollable[k].1 {
                return Err(WorldError::State(format!(
                    "object \"{}\": variant {v} does not exist (it has {})",
                    uncontrollable[k].0, uncontrollable[k].1
                )));
            }
        }

        let mut obstacles = Vec::with_capacity(self.objects.len());
        let mut person_support: Option<(Pose, Posture)> = None;
        let mut uncontrollable_index = 0;
        for (i, o) in self.objects.iter().enumerate() {
            let mut floor = o.pose;
            if let Control::Uncontrollable { poses } = &o.control {
                let v = variants.get(uncontrollable_index).copied().unwrap_or(0);
                uncontrollable_index += 1;
                if v > 0 {
                    floor = poses[v - 1];
                }
            }
            let (height, headrest) = match o.kind {
                ObjectKind::Bed {
                    height,
                    headrest_deg,
                } => {
                    let mut h = height;
                    let mut a = headrest_deg.to_radians();
                    for ((oi, which, _), &v) in map.iter().zip(&state.dofs) {
                        if *oi == i {
                            match which {
                                BedDof::Height => h = v,
                                BedDof::Headrest => a = v,
                            }
                        }
                    }
                    (
                        h.clamp(0.0, BED_HEIGHT_MAX),
                        a.clamp(0.0, BED_HEADREST_MAX_DEG.to_radians()),
                    )
                }
                _ => (0.0, 0.0),
            };
            let pose = floor.pose();
            let obstacle = furniture::build(&o.name, &o.kind, &pose, height, headrest);
            if o.name == self.person.on {
                person_support = match o.kind {
                    ObjectKind::Bed { .. } => Some((
                        pose.mul_pose(&Pose::from_translation(glam::DVec3::new(0.0, 0.0, height))),
                        Posture::Supine { headrest },
                    )),
                    ObjectKind::Wheelchair { .. } => Some((
                        pose,
                        if self.person.posture == PostureOption::ArmsOnArmrests {
                            Posture::SeatedArmrests
                        } else {
                            Posture::Seated
                        },
                    )),
                    _ => None,
                };
            }
            obstacles.push(obstacle);
        }
        let (support, posture) = person_support.ok_or_else(|| {
            WorldError::Scene(SceneError::Invalid {
                file: self.display_name(),
                message: format!(
                    "person.on = \"{}\" is not a Bed or Wheelchair of this scene",
                    self.person.on
                ),
            })
        })?;
        let roll = match self.person.posture {
            PostureOption::Turned(deg) => deg.to_radians(),
            PostureOption::Default | PostureOption::ArmsOnArmrests => 0.0,
        };
        let person = person::build(
            &self.person.model.body(),
            posture,
            &support,
            state.person_offset,
            state.neck_yaw,
            state.person_yaw,
            roll,
        );
        Ok(WorldInstance { obstacles, person })
    }

    fn validate_as(&self, file: &str) -> Result<(), SceneError> {
        let err = |message: String| SceneError::Invalid {
            file: file.to_string(),
            message,
        };
        if self.version != SCENE_VERSION {
            return Err(SceneError::Version {
                file: file.to_string(),
                found: self.version,
            });
        }
        range_ok("room.floor_x", self.room.floor_x, true).map_err(err)?;
        range_ok("room.floor_y", self.room.floor_y, true).map_err(err)?;

        let mut names: Vec<&str> = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            let at = format!("objects[{i}] \"{}\"", o.name);
            if o.name.trim().is_empty() {
                return Err(err(format!("objects[{i}]: name is empty")));
            }
            if names.contains(&o.name.as_str()) {
                return Err(err(format!("{at}: name is used by another object")));
            }
            names.push(&o.name);
            floor_pose_ok(&format!("{at}: pose"), &o.pose).map_err(err)?;
            kind_ok(&at, &o.kind).map_err(err)?;
            match &o.control {
                Control::Fixed => {}
                Control::Controllable {
                    height,
                    headrest_deg,
                } => {
                    let ObjectKind::Bed {
                        height: h,
                        headrest_deg: a,
                    } = o.kind
                    else {
                        return Err(err(format!(
                            "{at}: control = Controllable, but a {} has no controllable DoF \
                             (only a Bed has: height, headrest_deg)",
                            o.kind.kind_name()
                        )));
                    };
                    if *height == DofBounds::Fixed && *headrest_deg == DofBounds::Fixed {
                        return Err(err(format!(
                            "{at}: control = Controllable with every DoF Fixed; write `control: Fixed`"
                        )));
                    }
                    bounds_ok(
                        &format!("{at}: control.height"),
                        height,
                        [0.0, BED_HEIGHT_MAX],
                        h,
                    )
                    .map_err(err)?;
                    bounds_ok(
                        &format!("{at}: control.headrest_deg"),
                        headrest_deg,
                        [0.0, BED_HEADREST_MAX_DEG],
                        a,
                    )
                    .map_err(err)?;
                }
                Control::Uncontrollable { poses } => {
                    if poses.is_empty() {
                        return Err(err(format!(
                            "{at}: control = Uncontrollable needs at least one alternative in `poses`"
                        )));
                    }
                    for (k, p) in poses.iter().enumerate() {
                        floor_pose_ok(&format!("{at}: control.poses[{k}]"), p).map_err(err)?;
                    }
                }
            }
            placement_ok(&at, &o.placement).map_err(err)?;
            if o.placement == Placement::Optional && o.name == self.person.on {
                return Err(err(format!(
                    "{at}: placement = Optional, but the person is on it (person.on); \
                     move it with Region or Poses instead"
                )));
            }
        }

        let p = &self.person;
        match self.objects.iter().position(|o| o.name == p.on) {
            None => {
                return Err(err(format!(
                    "person.on = \"{}\": no object has that name (objects: {})",
                    p.on,
                    names.join(", ")
                )));
            }
            Some(i) => {
                let o = &self.objects[i];
                if !matches!(
                    o.kind,
                    ObjectKind::Bed { .. } | ObjectKind::Wheelchair { .. }
                ) {
                    return Err(err(format!(
                        "person.on = \"{}\": objects[{i}] is a {}; the person lies on a Bed or sits in a Wheelchair",
                        p.on,
                        o.kind.kind_name()
                    )));
                }
                if matches!(o.control, Control::Uncontrollable { .. }) {
                    return Err(err(format!(
                        "person.on = \"{}\": the person's support cannot be Uncontrollable \
                         (use person.offset_x / offset_y for an uncertain position)",
                        p.on
                    )));
                }
                if p.posture == PostureOption::ArmsOnArmrests
                    && !matches!(o.kind, ObjectKind::Wheelchair { .. })
                {
                    return Err(err(format!(
                        "person.posture = ArmsOnArmrests: only a person in a wheelchair has arm \
                         rests; \"{}\" is a {}",
                        p.on,
                        o.kind.kind_name()
                    )));
                }
                if let PostureOption::Turned(deg) = p.posture {
                    if !matches!(o.kind, ObjectKind::Bed { .. }) {
                        return Err(err(format!(
                            "person.posture = Turned({deg}): only a person lying in a bed can be \
                             turned; \"{}\" is a {}",
                            p.on,
                            o.kind.kind_name()
                        )));
                    }
                    if !(deg.is_finite() && deg.abs() <= 45.0) {
                        return Err(err(format!(
                            "person.posture = Turned({deg}): the angle must be within ±45° \
                             (a bolster turns a person 15–30°)"
                        )));
                    }
                }
            }
        }
        p.model.validate().map_err(err)?;
        range_ok("person.offset_x", p.offset_x, false).map_err(err)?;
        range_ok("person.offset_y", p.offset_y, false).map_err(err)?;
        for (field, r) in [
            ("person.offset_x", p.offset_x),
            ("person.offset_y", p.offset_y),
        ] {
            if r[0] < -0.5 || r[1] > 0.5 {
                return Err(err(format!(
                    "{field} = ({}, {}) m: offsets beyond ±0.5 m would put the person off the support",
                    r[0], r[1]
                )));
            }
        }
        if let Some(o) = p.offset {
            if !(o[0].is_finite() && o[1].is_finite()) {
                return Err(err(format!(
                    "person.offset = ({}, {}) must be finite numbers",
                    o[0], o[1]
                )));
            }
            if o[0].abs() > 0.5 || o[1].abs() > 0.5 {
                return Err(err(format!(
                    "person.offset = ({}, {}) m: beyond ±0.5 m the person is off the support",
                    o[0], o[1]
                )));
            }
        }
        range_ok("person.neck_yaw_deg", p.neck_yaw_deg, false).map_err(err)?;
        if p.neck_yaw_deg[0] < -90.0 || p.neck_yaw_deg[1] > 90.0 {
            return Err(err(format!(
                "person.neck_yaw_deg = ({}, {}) is outside -90…90",
                p.neck_yaw_deg[0], p.neck_yaw_deg[1]
            )));
        }
        if self.free_neck_yaw.is_empty() {
            return Err(err(
                "free_neck_yaw_deg is empty; list at least one sample (e.g. [0.0])".to_string(),
            ));
        }
        let [lo, hi] = p.neck_yaw_range();
        for (k, &b) in self.free_neck_yaw.iter().enumerate() {
            if !b.is_finite() || b < lo - 1e-9 || b > hi + 1e-9 {
                return Err(err(format!(
                    "free_neck_yaw_deg[{k}] = {} is outside person.neck_yaw_deg {}…{}",
                    degrees_vec::exact_degrees(b),
                    p.neck_yaw_deg[0],
                    p.neck_yaw_deg[1]
                )));
            }
        }

        let r = &self.robot;
        if let Some(p) = &r.profile {
            if p.trim().is_empty() {
                return Err(err(
                    "robot.profile is empty (use None for the shipped PR2)".to_string()
                ));
            }
            if r.urdf.is_some() {
                return Err(err(
                    "robot: give a profile or a urdf, not both (the profile names its URDF)"
                        .to_string(),
                ));
            }
        }
        if let Some(m) = &r.mount
            && !self.objects.iter().any(|o| &o.name == m)
        {
            return Err(err(format!(
                "robot.mount = \"{m}\": no object of that name"
            )));
        }
        if let Some(u) = &r.urdf
            && u.trim().is_empty()
        {
            return Err(err(
                "robot.urdf is an empty path (use None for the shipped PR2)".to_string(),
            ));
        }
        if !r.base_region_yaw_deg.is_finite() {
            return Err(err(format!(
                "robot.base_region_yaw_deg = {} must be a finite angle in degrees",
                r.base_region_yaw_deg
            )));
        }
        range_ok("robot.base_x", r.base_x, false).map_err(err)?;
        range_ok("robot.base_y", r.base_y, false).map_err(err)?;
        range_ok("robot.torso", r.torso, false).map_err(err)?;
        // As for object poses: beyond a kilometre is a typing error, and the search's
        // distances from such bounds overflow to infinity.
        for (field, v) in [
            ("robot.base_x", r.base_x),
            ("robot.base_y", r.base_y),
            ("robot.torso", r.torso),
        ] {
            if v[0].abs() > 1000.0 || v[1].abs() > 1000.0 {
                return Err(err(format!(
                    "{field} = ({}, {}) reaches more than 1 km away",
                    v[0], v[1]
                )));
            }
        }
        if r.torso[0] < 0.0 {
            return Err(err(format!(
                "robot.torso = ({}, {}): the torso lift cannot be negative",
                r.torso[0], r.torso[1]
            )));
        }
        if r.urdf.is_none() && r.profile.is_none() && r.torso[1] > PR2_TORSO_RANGE[1] + 1e-12 {
            return Err(err(format!(
                "robot.torso = ({}, {}) is outside the PR2's torso range {}…{} m",
                r.torso[0], r.torso[1], PR2_TORSO_RANGE[0], PR2_TORSO_RANGE[1]
            )));
        }
        Ok(())
    }
}

/// A finite `[min, max]` with min ≤ max (min < max when `strict`).
fn range_ok(field: &str, r: [f64; 2], strict: bool) -> Result<(), String> {
    if !(r[0].is_finite() && r[1].is_finite()) {
        return Err(format!(
            "{field} = ({}, {}) must be finite numbers",
            r[0], r[1]
        ));
    }
    if r[0] > r[1] || (strict && r[0] == r[1]) {
        return Err(format!(
            "{field} = ({}, {}): the minimum must be {} the maximum",
            r[0],
            r[1],
            if strict { "below" } else { "at most" }
        ));
    }
    Ok(())
}

fn floor_pose_ok(at: &str, p: &FloorPose) -> Result<(), String> {
    for (name, v) in [("x", p.x), ("y", p.y), ("yaw_deg", p.yaw_deg)] {
        if !v.is_finite() {
            return Err(format!("{at}.{name} = {v} must be a finite number"));
        }
    }
    if p.x.abs() > 1000.0 || p.y.abs() > 1000.0 {
        return Err(format!("{at} = ({}, {}) is more than 1 km away", p.x, p.y));
    }
    Ok(())
}

fn positive(at: &str, field: &str, v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{at}: {field} = {v} must be a finite number"));
    }
    if v <= 0.0 {
        return Err(format!("{at}: {field} = {v} must be greater than 0"));
    }
    if v > 100.0 {
        return Err(format!("{at}: {field} = {v} m is implausibly large"));
    }
    Ok(())
}

fn kind_ok(at: &str, kind: &ObjectKind) -> Result<(), String> {
    let size3 = |s: &[f64; 3]| -> Result<(), String> {
        for (k, v) in s.iter().enumerate() {
            positive(at, &format!("size[{k}]"), *v)?;
        }
        Ok(())
    };
    match kind {
        ObjectKind::Wall {
            length,
            height,
            thickness,
        } => {
            positive(at, "length", *length)?;
            positive(at, "height", *height)?;
            positive(at, "thickness", *thickness)
        }
        ObjectKind::Box { size }
        | ObjectKind::Nightstand { size }
        | ObjectKind::Dresser { size } => size3(size),
        ObjectKind::Table { size } => {
            size3(size)?;
            if size[2] < furniture::TABLE_TOP_THICKNESS + 0.01 {
                return Err(format!(
                    "{at}: size[2] = {} (the table's height) must exceed its top's thickness {} m",
                    size[2],
                    furniture::TABLE_TOP_THICKNESS
                ));
            }
            Ok(())
        }
        ObjectKind::Bed {
            height,
            headrest_deg,
        } => {
            in_range(at, "height", *height, [0.0, BED_HEIGHT_MAX])?;
            in_range(
                at,
                "headrest_deg",
                *headrest_deg,
                [0.0, BED_HEADREST_MAX_DEG],
            )
        }
        ObjectKind::Wheelchair { .. } => Ok(()),
    }
}

fn in_range(at: &str, field: &str, v: f64, r: [f64; 2]) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{at}: {field} = {v} must be a finite number"));
    }
    if v < r[0] || v > r[1] {
        return Err(format!("{at}: {field} = {v} is outside {}…{}", r[0], r[1]));
    }
    Ok(())
}

/// User bounds must lie inside the physical range and contain the kind's (starting) value.
fn bounds_ok(at: &str, b: &DofBounds, full: [f64; 2], value: f64) -> Result<(), String> {
    let DofBounds::Range(lo, hi) = *b else {
        return Ok(());
    };
    range_ok(at, [lo, hi], false)?;
    if lo < full[0] || hi > full[1] {
        return Err(format!(
            "{at} = Range({lo}, {hi}) is outside the physical range {}…{}",
            full[0], full[1]
        ));
    }
    if value < lo || value > hi {
        return Err(format!(
            "{at} = Range({lo}, {hi}) does not contain the starting value {value} given in kind"
        ));
    }
    Ok(())
}

/// Radians in memory, degrees in the file, without drift: a value read from the file is
/// written back as the same decimal, so load → save → load is exact.
mod degrees_vec {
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
    pub(super) fn exact_degrees(rad: f64) -> f64 {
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
