//! Task models: a care task is a list of 6-DoF tool goal poses, each relative to a named body
//! frame of the person, so the goals move with the person, the bed and the neck.
//!
//! A goal may leave the tool some freedom ([`Freedom`]): a free roll about the tool axis, the
//! axis anywhere in a cone, or only the position. Scoring then samples the freedom
//! ([`Freedom::samples`]) and keeps the best sample; a goal without freedom is scored exactly as
//! before.
//!
//! Tasks are data (`assets/tasks/*.ron`). The nine tasks of the paper are embedded in the binary;
//! any other task file is loaded by path, so a new task needs no code.

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::geometry::Pose;
use crate::world::BodyFrame;

pub mod stroke;
pub use stroke::{STROKE_STEP, STROKE_TURN_DEG, Stroke};

/// The shipped tasks, in the order the paper lists them.
const BUILTIN: [(&str, &str); 9] = [
    ("shaving", include_str!("../../assets/tasks/shaving.ron")),
    ("feeding", include_str!("../../assets/tasks/feeding.ron")),
    (
        "wiping-mouth",
        include_str!("../../assets/tasks/wiping-mouth.ron"),
    ),
    (
        "cleaning-arms",
        include_str!("../../assets/tasks/cleaning-arms.ron"),
    ),
    (
        "cleaning-legs",
        include_str!("../../assets/tasks/cleaning-legs.ron"),
    ),
    (
        "scratch-left-upper-arm",
        include_str!("../../assets/tasks/scratch-left-upper-arm.ron"),
    ),
    (
        "scratch-right-upper-arm",
        include_str!("../../assets/tasks/scratch-right-upper-arm.ron"),
    ),
    (
        "scratch-left-knee",
        include_str!("../../assets/tasks/scratch-left-knee.ron"),
    ),
    (
        "scratch-right-knee",
        include_str!("../../assets/tasks/scratch-right-knee.ron"),
    ),
];

/// Shipped tasks beyond the paper's nine, using goal freedom (not part of `all`, so the
/// paper's evaluations stay as they were; run them by name).
const EXTRA: [(&str, &str); 4] = [
    (
        "sponge-bath-forearms",
        include_str!("../../assets/tasks/sponge-bath-forearms.ron"),
    ),
    (
        "sponge-bath-shins",
        include_str!("../../assets/tasks/sponge-bath-shins.ron"),
    ),
    (
        "wiping-forearms",
        include_str!("../../assets/tasks/wiping-forearms.ron"),
    ),
    (
        "pulling-sleeves",
        include_str!("../../assets/tasks/pulling-sleeves.ron"),
    ),
];

#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    #[error("{source_name}:{line}:{column}: {message}")]
    Parse {
        source_name: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{source_name}: {message}")]
    Invalid {
        source_name: String,
        message: String,
    },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("unknown task '{0}'; known tasks: {known} (or give the path of a task .ron file)", known = builtin_names().into_iter().chain(extra_names()).collect::<Vec<_>>().join(", "))]
    Unknown(String),
}

/// A user preference that narrows the configuration space for this task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Preference {
    /// Keep a controllable DoF (e.g. `bed.headrest`) within [min, max]: angles in degrees,
    /// lengths in metres.
    DofRange { dof: String, min: f64, max: f64 },
    /// The robot base must stay out of this floor rectangle (x, y in metres) in the frame of
    /// `frame`: the object the person is on (the bed or the wheelchair) by default, another
    /// object of the scene by name, a body frame ("head", "left_knee", ... projected on the
    /// floor), or "world". The zone turns and moves with what it belongs to.
    KeepOut {
        x: [f64; 2],
        y: [f64; 2],
        #[serde(default, skip_serializing_if = "Option::is_none")]
        frame: Option<String>,
    },
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct GoalFile {
    frame: String,
    position: (f64, f64, f64),
    /// x, y, z, w; normalised on load.
    quaternion: (f64, f64, f64, f64),
    #[serde(default)]
    freedom: Freedom,
}

/// Sampling step (degrees) of a free roll about the tool axis: 24 rolls a turn.
pub const ROLL_STEP_DEG: f64 = 15.0;
/// Largest angle (degrees) between neighbouring tool axes in a cone: its rings are at most this
/// far apart in tilt, and a ring's axes at most this far apart along the ring.
pub const CONE_STEP_DEG: f64 = 10.0;
/// The coarser steps (degrees) of [`Freedom::Position`], whose samples cover every direction:
/// axes 30° apart over the sphere and rolls 30° apart (576 samples instead of 13,000 at the
/// cone's and roll's steps).
pub const POSITION_STEP_DEG: f64 = 30.0;

/// How much of a goal's orientation is free. The position is always kept.
///
/// In a task file: `freedom: AboutToolAxis`, `freedom: Cone(20)`, `freedom: ConeAboutToolAxis(20)`
/// or `freedom: Position`; without it the goal is a full 6-DoF pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Freedom {
    /// The full pose is required (the paper's goals).
    #[default]
    Fixed,
    /// Any roll about the tool's x (approach) axis: a sponge or a round tool whose turn on
    /// the skin does not matter.
    AboutToolAxis,
    /// The tool axis anywhere within this half-angle (degrees, 0 to 90) of the nominal axis,
    /// tilted by the smallest rotation: the roll is not free, so `Cone(0)` is the 6-DoF goal.
    Cone(ConeDeg),
    /// A cone and a free roll: a tool pressed roughly along the skin's normal, turned any way.
    ConeAboutToolAxis(ConeDeg),
    /// Only the position: any orientation.
    Position,
}

/// A cone's half-angle in degrees, checked while the file is read so the error names its line:
/// finite and within [0, 90] (a wider cone would let the tool point away from the skin).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct ConeDeg(f64);

impl ConeDeg {
    pub fn new(deg: f64) -> Result<ConeDeg, String> {
        if deg.is_finite() && (0.0..=90.0).contains(&deg) {
            Ok(ConeDeg(deg))
        } else {
            Err(format!(
                "freedom: a cone's half-angle of {deg}° is not a number of degrees from 0 to 90"
            ))
        }
    }

    pub fn degrees(self) -> f64 {
        self.0
    }
}

impl TryFrom<f64> for ConeDeg {
    type Error = String;
    fn try_from(deg: f64) -> Result<ConeDeg, String> {
        ConeDeg::new(deg)
    }
}

impl From<ConeDeg> for f64 {
    fn from(c: ConeDeg) -> f64 {
        c.0
    }
}

/// One sample of a goal's freedom: the tool turned, in its own frame, by a tilt of the axis
/// (toward `azimuth_deg` about x, 0 = toward the tool's y) and then a roll about the axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ToolTurn {
    pub tilt_deg: f64,
    pub azimuth_deg: f64,
    pub roll_deg: f64,
}

impl ToolTurn {
    pub fn is_nominal(&self) -> bool {
        self.tilt_deg == 0.0 && self.roll_deg == 0.0
    }

    /// The rotation to apply on the right of the goal's orientation (tool frame).
    pub fn rotation(&self) -> DQuat {
        let (psi, theta) = (self.azimuth_deg.to_radians(), self.tilt_deg.to_radians());
        // Tilting toward (0, cos ψ, sin ψ) turns about the perpendicular (0, −sin ψ, cos ψ).
        let tilt = DQuat::from_axis_angle(DVec3::new(0.0, -psi.sin(), psi.cos()), theta);
        tilt * DQuat::from_rotation_x(self.roll_deg.to_radians())
    }
}

impl Freedom {
    /// The samples scoring tries, nominal first, then coarse to fine: each next sample is the
    /// one farthest (in rotation angle) from all before it, so a reach test that stops at the
    /// first reached sample covers the whole freedom early. Steps: rolls [`ROLL_STEP_DEG`]
    /// apart; cone axes in rings [`CONE_STEP_DEG`] apart in tilt, each ring's axes at most that
    /// far apart; [`Freedom::Position`] at [`POSITION_STEP_DEG`]. `Fixed` and `Cone(0)` give
    /// the nominal alone.
    pub fn samples(&self) -> Vec<ToolTurn> {
        let (cone, roll) = match *self {
            Freedom::Fixed => (0.0, false),
            Freedom::AboutToolAxis => (0.0, true),
            Freedom::Cone(c) => (c.0, false),
            Freedom::ConeAboutToolAxis(c) => (c.0, true),
            Freedom::Position => (180.0, true),
        };
        let step = if matches!(self, Freedom::Position) {
            POSITION_STEP_DEG
        } else {
            CONE_STEP_DEG
        };
        let roll_step = if matches!(self, Freedom::Position) {
            POSITION_STEP_DEG
        } else {
            ROLL_STEP_DEG
        };
        let mut axes = vec![(0.0, 0.0)];
        let rings = (cone / step).ceil() as usize;
        for j in 1..=rings {
            let tilt = cone * j as f64 / rings as f64;
            let around = 360.0 * tilt.to_radians().sin();
            let n = ((around / step).ceil() as usize).max(1);
            for i in 0..n {
                axes.push((tilt, 360.0 * i as f64 / n as f64));
            }
        }
        let rolls: Vec<f64> = if roll {
            let n = (360.0 / roll_step).round() as usize;
            (0..n).map(|i| 360.0 * i as f64 / n as f64).collect()
        } else {
            vec![0.0]
        };
        let all: Vec<ToolTurn> = axes
            .iter()
            .flat_map(|&(tilt_deg, azimuth_deg)| {
                rolls.iter().map(move |&roll_deg| ToolTurn {
                    tilt_deg,
                    azimuth_deg,
                    roll_deg,
                })
            })
            .collect();
        coarse_to_fine(all)
    }
}

/// Reorders samples (the first kept first) so each next one is the farthest from those before.
fn coarse_to_fine(mut all: Vec<ToolTurn>) -> Vec<ToolTurn> {
    let rots: Vec<DQuat> = all.iter().map(|t| t.rotation()).collect();
    let n = all.len();
    let mut order = Vec::with_capacity(n);
    let mut taken = vec![false; n];
    let mut nearest = vec![f64::INFINITY; n];
    let mut next = 0;
    for _ in 0..n {
        order.push(next);
        taken[next] = true;
        let mut best: Option<(f64, usize)> = None;
        for i in 0..n {
            if taken[i] {
                continue;
            }
            // 1 − |cos(angle/2)|: increasing in the rotation angle between the two.
            let d = 1.0 - rots[i].dot(rots[next]).abs();
            nearest[i] = nearest[i].min(d);
            if best.is_none_or(|(b, _)| nearest[i] > b + 1e-12) {
                best = Some((nearest[i], i));
            }
        }
        match best {
            Some((_, i)) => next = i,
            None => break,
        }
    }
    let picked: Vec<ToolTurn> = order.iter().map(|&i| all[i]).collect();
    all.clear();
    picked
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct TaskFile {
    name: String,
    #[serde(default)]
    title: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    goals: Vec<GoalFile>,
    /// Tool paths followed continuously, after the goals in the goal numbering.
    #[serde(default)]
    strokes: Vec<Stroke>,
    #[serde(default)]
    preferences: Vec<Preference>,
    /// The order the arm visits the goals in (0-based goal indices, each once); default: the
    /// file's order.
    #[serde(default)]
    order: Vec<usize>,
}

/// One tool goal: the pose of the robot's tool frame (x = approach) relative to a body frame,
/// and how much of its orientation may change. A stroke is a goal too (reached only when
/// followed to its end): then `stroke` indexes [`Task::strokes`] and `frame` and `pose` are
/// the stroke's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub frame: BodyFrame,
    pub pose: Pose,
    pub freedom: Freedom,
    pub stroke: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub name: String,
    pub title: String,
    pub description: String,
    /// The goals, then one per stroke.
    pub goals: Vec<Goal>,
    /// The strokes, in file order (goal `goals.len() - strokes.len() + i` is stroke `i`).
    pub strokes: Vec<Stroke>,
    pub preferences: Vec<Preference>,
    /// The order the arm visits the goals in: every goal index once.
    pub order: Vec<usize>,
}

/// Names of the shipped tasks (the paper's nine).
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// Names of the shipped tasks beyond the paper's (goals with freedom).
pub fn extra_names() -> Vec<&'static str> {
    EXTRA.iter().map(|(n, _)| *n).collect()
}

impl Task {
    /// Parses a task file's text; `source_name` names it in errors.
    pub fn from_ron_str(text: &str, source_name: &str) -> Result<Task, TaskError> {
        let file: TaskFile =
            ron::Options::default()
                .from_str(text)
                .map_err(|e| TaskError::Parse {
                    source_name: source_name.to_string(),
                    line: e.span.start.line,
                    column: e.span.start.col,
                    message: e.code.to_string(),
                })?;
        let invalid = |message: String| TaskError::Invalid {
            source_name: source_name.to_string(),
            message,
        };
        if file.name.trim().is_empty() {
            return Err(invalid("name is empty".into()));
        }
        if file.goals.is_empty() && file.strokes.is_empty() {
            return Err(invalid(
                "goals: a task needs at least one goal or stroke".into(),
            ));
        }
        let mut goals = Vec::with_capacity(file.goals.len());
        for (i, g) in file.goals.iter().enumerate() {
            let frame: BodyFrame = g.frame.parse().map_err(|_| {
                invalid(format!(
                    "goals[{i}].frame: unknown body frame '{}'; known frames: {}",
                    g.frame,
                    BodyFrame::known_names()
                ))
            })?;
            let (x, y, z) = g.position;
            let (qx, qy, qz, qw) = g.quaternion;
            let pose = Pose::from_array([x, y, z, qx, qy, qz, qw]).ok_or_else(|| {
                invalid(format!(
                    "goals[{i}]: position must be finite and the quaternion finite and non-zero"
                ))
            })?;
            goals.push(Goal {
                frame,
                pose,
                freedom: g.freedom,
                stroke: None,
            });
        }
        for (i, st) in file.strokes.iter().enumerate() {
            goals.push(Goal {
                frame: st.frame(),
                pose: st.start(),
                freedom: Freedom::Fixed,
                stroke: Some(i),
            });
        }
        for (i, p) in file.preferences.iter().enumerate() {
            let ok = match p {
                Preference::DofRange { min, max, .. } => {
                    min.is_finite() && max.is_finite() && min <= max
                }
                Preference::KeepOut { x, y, .. } => {
                    x.iter().chain(y).all(|v| v.is_finite()) && x[0] <= x[1] && y[0] <= y[1]
                }
            };
            if !ok {
                return Err(invalid(format!(
                    "preferences[{i}]: bounds must be finite with min <= max"
                )));
            }
        }
        let n = goals.len();
        let order = match &file.order {
            order if order.is_empty() => (0..n).collect(),
            order => {
                let at = text
                    .lines()
                    .position(|l| l.trim_start().starts_with("order"))
                    .map_or(String::new(), |l| format!(" (line {})", l + 1));
                let mut seen = vec![false; n];
                for (i, &g) in order.iter().enumerate() {
                    if g >= n {
                        return Err(invalid(format!(
                            "order[{i}]{at}: goal {g} does not exist (the task has goals 0 to {})",
                            n - 1
                        )));
                    }
                    if seen[g] {
                        return Err(invalid(format!("order[{i}]{at}: goal {g} is listed twice")));
                    }
                    seen[g] = true;
                }
                if let Some(missing) = seen.iter().position(|s| !s) {
                    return Err(invalid(format!(
                        "order{at}: goal {missing} is missing (the order lists every goal once)"
                    )));
                }
                order.clone()
            }
        };
        Ok(Task {
            order,
            title: if file.title.is_empty() {
                file.name.clone()
            } else {
                file.title
            },
            name: file.name,
            description: file.description,
            goals,
            strokes: file.strokes,
            preferences: file.preferences,
        })
    }

    pub fn load(path: &Path) -> Result<Task, TaskError> {
        let text = std::fs::read_to_string(path).map_err(|source| TaskError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Task::from_ron_str(&text, &path.display().to_string())
    }

    /// A shipped task by name.
    pub fn builtin(name: &str) -> Result<Task, TaskError> {
        let (n, text) = BUILTIN
            .iter()
            .chain(&EXTRA)
            .find(|(n, _)| *n == name)
            .ok_or_else(|| TaskError::Unknown(name.to_string()))?;
        Task::from_ron_str(text, &format!("assets/tasks/{n}.ron"))
    }

    /// All shipped tasks of the paper.
    pub fn all_builtin() -> Result<Vec<Task>, TaskError> {
        BUILTIN.iter().map(|(n, _)| Task::builtin(n)).collect()
    }

    /// The shipped tasks beyond the paper's (see [`extra_names`]).
    pub fn all_extra() -> Result<Vec<Task>, TaskError> {
        EXTRA.iter().map(|(n, _)| Task::builtin(n)).collect()
    }

    /// A shipped task name, or the path of a task file (anything ending in `.ron`).
    pub fn resolve(name_or_path: &str) -> Result<Task, TaskError> {
        if name_or_path.ends_with(".ron") || Path::new(name_or_path).is_file() {
            Task::load(Path::new(name_or_path))
        } else {
            Task::builtin(name_or_path)
        }
    }

    /// The distinct body frames the goals and strokes refer to, in first-use order.
    pub fn frames(&self) -> Vec<BodyFrame> {
        let mut out: Vec<BodyFrame> = Vec::new();
        for g in &self.goals {
            let frames = match g.stroke {
                Some(i) => self.strokes[i].frames(),
                None => vec![g.frame],
            };
            for f in frames {
                if !out.contains(&f) {
                    out.push(f);
                }
            }
        }
        out
    }

    /// The stroke goal `k` is, if it is one.
    pub fn stroke_of(&self, k: usize) -> Option<&Stroke> {
        self.goals[k].stroke.map(|i| &self.strokes[i])
    }

    /// Does the task contain strokes?
    pub fn has_strokes(&self) -> bool {
        !self.strokes.is_empty()
    }

    /// Does any goal leave some of its orientation free?
    pub fn has_freedom(&self) -> bool {
        self.goals.iter().any(|g| g.freedom != Freedom::Fixed)
    }

    /// Approach direction (tool x axis) of goal `k` in its body frame.
    pub fn approach(&self, k: usize) -> DVec3 {
        self.goals[k].pose.rotation * DVec3::X
    }
}

/// Rotation taking the tool's approach axis (x) to `dir`, used by tests and task authoring.
pub fn rotation_x_to(dir: DVec3) -> DQuat {
    DQuat::from_rotation_arc(DVec3::X, dir.normalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_builtin_tasks_load_with_paper_goal_counts() {
        let counts = [8, 3, 3, 6, 8, 2, 2, 4, 4];
        let tasks = Task::all_builtin().unwrap();
        assert_eq!(tasks.len(), 9);
        for (t, n) in tasks.iter().zip(counts) {
            assert_eq!(t.goals.len(), n, "{}", t.name);
            assert_eq!(Task::builtin(&t.name).unwrap().name, t.name);
            for g in &t.goals {
                assert!((g.pose.rotation.length() - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn sponge_bath_tasks_leave_the_roll_and_a_cone_free() {
        let tasks: Vec<Task> = Task::all_extra()
            .unwrap()
            .into_iter()
            .filter(|t| t.name.starts_with("sponge"))
            .collect();
        let counts: Vec<(&str, usize)> = tasks
            .iter()
            .map(|t| (t.name.as_str(), t.goals.len()))
            .collect();
        assert_eq!(
            counts,
            [("sponge-bath-forearms", 6), ("sponge-bath-shins", 4)]
        );
        for t in &tasks {
            assert!(t.has_freedom());
            for g in &t.goals {
                assert_eq!(g.freedom, Freedom::ConeAboutToolAxis(ConeDeg(15.0)));
                assert!((g.pose.rotation * DVec3::X + DVec3::Y).length() < 1e-9);
            }
        }
        assert!(
            Task::all_builtin()
                .unwrap()
                .iter()
                .all(|t| !t.has_freedom())
        );
    }

    #[test]
    fn stroke_tasks_have_one_goal_per_stroke_on_their_limbs() {
        for (name, frames) in [
            (
                "wiping-forearms",
                vec![vec!["left_forearm"], vec!["right_forearm"]],
            ),
            (
                "pulling-sleeves",
                vec![
                    vec!["left_hand", "left_forearm", "left_upper_arm"],
                    vec!["right_hand", "right_forearm", "right_upper_arm"],
                ],
            ),
        ] {
            let t = Task::builtin(name).unwrap();
            assert_eq!(t.goals.len(), t.strokes.len(), "{name}");
            assert!(t.has_strokes() && !t.has_freedom());
            for (i, (g, s)) in t.goals.iter().zip(&t.strokes).enumerate() {
                assert_eq!(g.stroke, Some(i));
                assert_eq!((g.frame, g.pose), (s.frame(), s.start()));
                let f: Vec<String> = s.frames().iter().map(|f| f.to_string()).collect();
                assert_eq!(f, frames[i], "{name}");
                // Every pose points the tool onto the limb (-y of its frame).
                for (_, p) in &s.waypoints {
                    assert!((p.rotation * DVec3::X + DVec3::Y).length() < 1e-9);
                }
            }
        }
        assert!(
            Task::all_builtin()
                .unwrap()
                .iter()
                .all(|t| !t.has_strokes())
        );
    }

    #[test]
    fn limb_goals_point_down_onto_the_limb() {
        // L = Rz(-90°)·Rx(90°): the tool's x axis is the limb frame's -y.
        let t = Task::builtin("cleaning-arms").unwrap();
        for k in 0..t.goals.len() {
            assert!((t.approach(k) + DVec3::Y).length() < 1e-9);
        }
        // Face tasks point the tool back at the face (-x of the head frame).
        let t = Task::builtin("feeding").unwrap();
        assert!((t.approach(0) + DVec3::X).length() < 1e-9);
    }

    #[test]
    fn shaving_tools_point_toward_the_face() {
        let t = Task::builtin("shaving").unwrap();
        for k in 0..t.goals.len() {
            let p = t.goals[k].pose.translation;
            // The tool points roughly from its position back toward the head centre.
            assert!(t.approach(k).dot(-p.normalize()) > 0.5, "goal {k}");
        }
    }

    #[test]
    fn freedom_samples_are_nominal_first_and_cover_the_freedom() {
        let cone = |d| ConeDeg::new(d).unwrap();
        assert_eq!(Freedom::Fixed.samples(), vec![ToolTurn::default()]);
        assert_eq!(
            Freedom::Cone(cone(0.0)).samples(),
            vec![ToolTurn::default()]
        );
        let roll = Freedom::AboutToolAxis.samples();
        assert_eq!(roll.len(), 24);
        assert!(roll[0].is_nominal());
        // Coarse to fine: the second sample is the opposite roll, then the quarter turns.
        assert_eq!(roll[1].roll_deg, 180.0);
        assert_eq!([roll[2].roll_deg, roll[3].roll_deg], [90.0, 270.0]);
        let c = Freedom::Cone(cone(20.0)).samples();
        assert_eq!(c.len(), 1 + 7 + 13);
        for t in &c {
            let axis = t.rotation() * DVec3::X;
            let angle = axis.dot(DVec3::X).clamp(-1.0, 1.0).acos().to_degrees();
            assert!((angle - t.tilt_deg).abs() < 1e-9 && angle <= 20.0 + 1e-9);
            assert_eq!(t.roll_deg, 0.0);
        }
        assert_eq!(
            Freedom::ConeAboutToolAxis(cone(20.0)).samples().len(),
            21 * 24
        );
        assert_eq!(Freedom::Position.samples().len(), 48 * 12);
        for s in [roll, c] {
            for (i, a) in s.iter().enumerate() {
                for b in &s[..i] {
                    assert!(
                        a.rotation().dot(b.rotation()).abs() < 1.0 - 1e-9,
                        "{a:?} twice"
                    );
                }
            }
        }
    }

    #[test]
    fn bad_task_files_name_the_problem() {
        let e = Task::from_ron_str("(name: \"x\", goals: [", "t.ron").unwrap_err();
        assert!(matches!(e, TaskError::Parse { line: 1, .. }), "{e}");
        let e = Task::from_ron_str(
            "(name: \"x\", goals: [(frame: \"elbowz\", position: (0,0,0), quaternion: (0,0,0,1))])",
            "t.ron",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("goals[0].frame") && e.contains("elbowz"), "{e}");
        let e = Task::from_ron_str(
            "(name: \"x\", goals: [(frame: \"head\", position: (0,0,0), quaternion: (0,0,0,0))])",
            "t.ron",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("goals[0]"), "{e}");
        let e = Task::from_ron_str("(name: \"x\", goals: [])", "t.ron")
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least one goal"), "{e}");
        for (cone, why) in [
            ("120", "over 90"),
            ("-5", "negative"),
            ("NaN", "not a number"),
        ] {
            let text = format!(
                "(name: \"x\", goals: [\n  (frame: \"head\", position: (0,0,0), quaternion: (0,0,0,1)),\n  (frame: \"head\", position: (0,0,0), quaternion: (0,0,0,1), freedom: Cone({cone})),\n])"
            );
            let e = Task::from_ron_str(&text, "t.ron").unwrap_err();
            assert!(matches!(e, TaskError::Parse { line: 3, .. }), "{why}: {e}");
            let e = e.to_string();
            assert!(
                e.starts_with("t.ron:3:")
                    && e.contains("freedom: a cone's half-angle of")
                    && e.contains("0 to 90"),
                "{why}: {e}"
            );
        }
        let e = Task::resolve("shavin").unwrap_err().to_string();
        assert!(
            e.contains("unknown task 'shavin'") && e.contains("shaving"),
            "{e}"
        );
    }
}
