//! Robot profiles: one small RON file per robot (`assets/robots/<name>/robot.ron`) that says
//! which URDF to load, how the robot stands in the room, which joints TOC sets per
//! configuration and which the IK solves per goal, the tool frame, the parked joints and the
//! self-collision pairs to skip. Profiles are data: a user adds a robot without code.
//!
//! The shipped profiles are embedded in the binary and named by their folder (`pr2`,
//! `stretch3`, `panda_base`, `jaco2_wheelchair`); any other `robot.ron` is loaded by path.
//! Third-party URDFs and meshes are not shipped: `cache:` paths point into the robot cache
//! that `scripts/fetch-robots.sh` fills ([`robot_cache_dir`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::RobotError;

/// The shipped profiles, by name.
const BUILTIN: [(&str, &str); 4] = [
    ("pr2", include_str!("../../assets/robots/pr2/robot.ron")),
    (
        "stretch3",
        include_str!("../../assets/robots/stretch3/robot.ron"),
    ),
    (
        "panda_base",
        include_str!("../../assets/robots/panda_base/robot.ron"),
    ),
    (
        "jaco2_wheelchair",
        include_str!("../../assets/robots/jaco2_wheelchair/robot.ron"),
    ),
];

/// The URDF reference that means the shipped PR2 model.
pub const BUILTIN_PR2_URDF: &str = "builtin:pr2";

/// Environment variable naming the robot cache folder.
pub const ROBOT_CACHE_VAR: &str = "TOC_ROBOT_CACHE";

/// Where fetched robot packages live: `$TOC_ROBOT_CACHE`, else `$XDG_CACHE_HOME/toc-studio/
/// robots`, else `~/.cache/toc-studio/robots` (`scripts/fetch-robots.sh` uses the same rule).
pub fn robot_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os(ROBOT_CACHE_VAR).filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("toc-studio/robots");
    }
    let home = std::env::var_os("HOME").unwrap_or_else(|| ".".into());
    PathBuf::from(home).join(".cache/toc-studio/robots")
}

/// How the robot stands in the room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Placement {
    /// A planar mobile base: the root link on the floor at the configuration's (x, y, yaw).
    Mobile,
    /// Fixed to an object (an arm on a wheelchair): the root link at (x, y, yaw) in the
    /// object's frame (the scene's `robot.mount` names the object and its region) at the
    /// configuration's height above the floor, which takes the place of the torso value.
    Mounted,
    /// An arm on a box-shaped mobile base the profile describes: the base (`size` m, centred
    /// on the configuration's (x, y), on the floor) with the arm's root at `arm_xyz` on it,
    /// on a vertical lift of `lift` travel (m) when given (then the lift is the torso).
    Pedestal {
        size: [f64; 3],
        arm_xyz: [f64; 3],
        #[serde(default)]
        lift: Option<[f64; 2]>,
    },
}

/// One value the IK solves per goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ArmJoint {
    /// A joint of the URDF.
    Joint(String),
    /// Joints that move together, the value split equally (Stretch's telescoping arm).
    Group(String, Vec<String>),
    /// The base's own travel along its forward axis (m), within the range: a robot with fewer
    /// than six arm DoF drives to reach each goal.
    BaseTravel([f64; 2]),
    /// The base's own turn about the vertical (degrees) within the range.
    BaseTurn([f64; 2]),
}

/// Which IK solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Solver {
    /// The fastest that applies: analytic PR2, closed-form 6R, sampled 7R, else numerical.
    #[default]
    Auto,
    /// The PR2 arm's analytic solver (fails unless the chain is a PR2 arm).
    Pr2,
    /// Closed-form 6R by subproblems (fails unless the arm is in a supported family).
    ClosedForm,
    /// Seeded multi-start damped least squares with joint limits (any chain).
    Numerical,
}

/// A tool frame relative to the chain's tip link: x points where the tool points (as the
/// PR2's `l_gripper_tool_frame`), so the tasks' goal poses mean the same for every robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ToolOffset {
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (degrees), applied as URDF's rpy.
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

/// A robot profile (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// `builtin:pr2`, `cache:<path in the robot cache>`, or a path relative to the profile.
    pub urdf: String,
    /// Where the URDF's `package://NAME` meshes are: NAME → folder (same forms as `urdf`).
    #[serde(default)]
    pub packages: Vec<(String, String)>,
    /// What to run when a `cache:` file is missing (named in the error).
    #[serde(default)]
    pub fetch: String,
    /// Licence of the fetched files, for the record.
    #[serde(default)]
    pub licence: String,
    /// Does that licence let the mesh files be handed on? An exported GLB and a shared page
    /// embed them; when `false`, `export --glb` and `share` draw the robot from its collision
    /// primitives (`--boxes-only`) and say why.
    #[serde(default = "redistribute_default")]
    pub redistribute_meshes: bool,
    pub placement: Placement,
    /// The frame the configuration's (x, y, yaw) places (the URDF root unless given).
    #[serde(default)]
    pub root_link: Option<String>,
    /// The link the tool is fixed to, and the tool frame on it.
    pub tip_link: String,
    #[serde(default)]
    pub tool: ToolOffset,
    /// The prismatic joint TOC sets per configuration (a torso or lift), if any.
    #[serde(default)]
    pub torso: Option<String>,
    /// The values the IK solves per goal, base to tip (at most seven).
    pub arm: Vec<ArmJoint>,
    /// Joints held at a value (the PR2's right arm tucked); others off the arm stay at 0.
    #[serde(default)]
    pub parked: Vec<(String, f64)>,
    /// Link pairs that may touch (skipped in self-collision).
    #[serde(default)]
    pub skip_pairs: Vec<(String, String)>,
    /// Collision mesh files (names or trailing paths) that may be non-manifold: each is
    /// otherwise an error, as a fault of the export that its convex hull would hide.
    #[serde(default)]
    pub non_manifold_ok: Vec<String>,
    #[serde(default)]
    pub solver: Solver,
    /// Torso or mount-height range (m) a scene gets by default.
    #[serde(default)]
    pub torso_range: Option<[f64; 2]>,
    /// A mounted robot's default region (x range, y range, m) in the frame of the object the
    /// person is on, used when a scene does not declare `robot.mount` itself.
    #[serde(default)]
    pub mount_region: Option<([f64; 2], [f64; 2])>,
    /// The arm's ready pose, where every task's motion starts and ends: arm value name →
    /// value (rad or m). Values not named are 0, clamped into their limits.
    #[serde(default)]
    pub ready: Vec<(String, f64)>,
}

/// Largest number of values the IK solves per goal.
pub const MAX_ARM_VALUES: usize = 7;

/// Where a profile came from, for errors and for resolving its relative paths.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedProfile {
    pub profile: RobotProfile,
    /// "assets/robots/stretch3/robot.ron (built in)" or the file path.
    pub source: String,
    /// The folder relative paths are resolved from (None for built-in profiles).
    pub dir: Option<PathBuf>,
}

fn redistribute_default() -> bool {
    true
}

fn profile_error(source: &str, message: String) -> RobotError {
    RobotError::Urdf {
        source_name: source.to_string(),
        message,
    }
}

impl RobotProfile {
    /// Names of the shipped profiles.
    pub fn builtin_names() -> impl Iterator<Item = &'static str> {
        BUILTIN.iter().map(|(n, _)| *n)
    }

    /// A shipped profile by name, or a `robot.ron` path (a folder holding one works too).
    pub fn resolve(
        name_or_path: &str,
        relative_to: Option<&Path>,
    ) -> Result<LoadedProfile, RobotError> {
        if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            let source = format!("assets/robots/{name}/robot.ron (built in)");
            return Self::parse(text, &source).map(|profile| LoadedProfile {
                profile,
                source,
                dir: None,
            });
        }
        let mut path = PathBuf::from(name_or_path);
        if path.is_relative()
            && let Some(dir) = relative_to
        {
            path = dir.join(path);
        }
        if path.is_dir() {
            path = path.join("robot.ron");
        }
        if !path.exists() && !name_or_path.contains('/') && !name_or_path.ends_with(".ron") {
            let known: Vec<&str> = Self::builtin_names().collect();
            return Err(profile_error(
                name_or_path,
                format!(
                    "no such robot profile (the shipped ones: {}; or give a robot.ron path)",
                    known.join(", ")
                ),
            ));
        }
        let source = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| RobotError::Io {
            path: source.clone(),
            source: e,
        })?;
        let profile = Self::parse(&text, &source)?;
        Ok(LoadedProfile {
            profile,
            source,
            dir: path.parent().map(Path::to_path_buf),
        })
    }

    /// Parses and validates profile text; errors name `source`, the line and the field.
    pub fn parse(text: &str, source: &str) -> Result<RobotProfile, RobotError> {
        let p: RobotProfile = ron::from_str(text).map_err(|e| {
            profile_error(source, format!("line {}: {}", e.span.start.line, e.code))
        })?;
        p.validate().map_err(|m| profile_error(source, m))?;
        Ok(p)
    }

    fn validate(&self) -> Result<(), String> {
        if self.name.trim().is_empty() {
            return Err("name is empty".into());
        }
        if self.urdf.trim().is_empty() {
            return Err("urdf is empty".into());
        }
        if self.tip_link.trim().is_empty() {
            return Err("tip_link is empty".into());
        }
        if self.arm.is_empty() {
            return Err("arm lists no joints: the IK needs at least one".into());
        }
        let values = self.arm.len();
        if values > MAX_ARM_VALUES {
            return Err(format!(
                "arm has {values} values; at most {MAX_ARM_VALUES} are supported"
            ));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        for (i, (name, v)) in self.ready.iter().enumerate() {
            if !v.is_finite() {
                return Err(format!("ready[{i}]: '{name}' = {v} is not a finite number"));
            }
            if self.ready[..i].iter().any(|(n, _)| n == name) {
                return Err(format!("ready[{i}]: '{name}' is named twice"));
            }
        }
        let mut seen_joint = false;
        for (i, a) in self.arm.iter().enumerate() {
            match a {
                ArmJoint::BaseTravel(r) | ArmJoint::BaseTurn(r) => {
                    if seen_joint {
                        return Err(format!(
                            "arm[{i}]: BaseTravel and BaseTurn come before the URDF joints (the base moves first)"
                        ));
                    }
                    if !finite(r) || r[0] > r[1] {
                        return Err(format!(
                            "arm[{i}]: range ({}, {}) must be finite, low ≤ high",
                            r[0], r[1]
                        ));
                    }
                }
                ArmJoint::Group(name, joints) => {
                    seen_joint = true;
                    if joints.len() < 2 || name.trim().is_empty() {
                        return Err(format!(
                            "arm[{i}]: a Group needs a name and at least two joints"
                        ));
                    }
                }
                ArmJoint::Joint(j) => {
                    seen_joint = true;
                    if j.trim().is_empty() {
                        return Err(format!("arm[{i}]: empty joint name"));
                    }
                }
            }
        }
        if !seen_joint {
            return Err("arm lists no URDF joint".into());
        }
        if !finite(&self.tool.xyz) || !finite(&self.tool.rpy_deg) {
            return Err("tool: xyz and rpy_deg must be finite".into());
        }
        for (j, v) in &self.parked {
            if !v.is_finite() {
                return Err(format!("parked '{j}' = {v} must be finite"));
            }
        }
        if let Placement::Pedestal {
            size,
            arm_xyz,
            lift,
        } = &self.placement
        {
            if !finite(size) || size.iter().any(|&s| s <= 0.0) {
                return Err("placement: Pedestal size must be positive".into());
            }
            if !finite(arm_xyz) {
                return Err("placement: Pedestal arm_xyz must be finite".into());
            }
            if let Some(l) = lift
                && (!finite(l) || l[0] > l[1])
            {
                return Err("placement: Pedestal lift must be finite, low ≤ high".into());
            }
            if self.torso.is_some() && lift.is_some() {
                return Err(
                    "torso: a Pedestal with a lift uses the lift as its torso; leave torso out"
                        .into(),
                );
            }
        }
        if let Some((x, y)) = self.mount_region
            && (!finite(&x) || !finite(&y) || x[0] > x[1] || y[0] > y[1])
        {
            return Err("mount_region must be finite ranges, low ≤ high".into());
        }
        if self.placement == Placement::Mounted && self.torso.is_some() {
            return Err("torso: a Mounted robot's configuration height is its mount height; leave torso out".into());
        }
        if let Some(r) = self.torso_range
            && (!finite(&r) || r[0] > r[1])
        {
            return Err("torso_range must be finite, low ≤ high".into());
        }
        Ok(())
    }
}

impl LoadedProfile {
    /// A path of the profile (`urdf`, a package folder) on this machine.
    pub fn locate(&self, reference: &str, field: &str) -> Result<PathBuf, RobotError> {
        let path = if let Some(rest) = reference.strip_prefix("cache:") {
            robot_cache_dir().join(rest)
        } else {
            let p = PathBuf::from(reference);
            match (&self.dir, p.is_relative()) {
                (Some(d), true) => d.join(p),
                _ => p,
            }
        };
        if !path.exists() {
            let hint = if reference.starts_with("cache:") {
                let fetch = if self.profile.fetch.is_empty() {
                    "scripts/fetch-robots.sh".to_string()
                } else {
                    self.profile.fetch.clone()
                };
                format!(
                    " (not in the robot cache {}: run `{fetch}`, or set {ROBOT_CACHE_VAR})",
                    robot_cache_dir().display()
                )
            } else {
                String::new()
            };
            return Err(profile_error(
                &self.source,
                format!(
                    "{field} = \"{reference}\": {} does not exist{hint}",
                    path.display()
                ),
            ));
        }
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_profile_parses() {
        for name in RobotProfile::builtin_names() {
            let p = RobotProfile::resolve(name, None).expect(name);
            assert_eq!(p.profile.name, name);
        }
    }

    #[test]
    fn bad_profiles_name_the_field_and_line() {
        let e = RobotProfile::parse("(name: \"x\", urdf: 3)", "r.ron").unwrap_err();
        assert!(e.to_string().starts_with("r.ron: line 1"), "{e}");
        let text = r#"(name: "x", urdf: "a.urdf", placement: Mobile, tip_link: "t",
            arm: [Joint("a"), BaseTravel((0.0, 1.0))])"#;
        let e = RobotProfile::parse(text, "r.ron").unwrap_err().to_string();
        assert!(e.contains("arm[1]") && e.contains("before"), "{e}");
        let e = RobotProfile::resolve("no_such_robot", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no such robot profile") && e.contains("stretch3"),
            "{e}"
        );
    }
}
