//! Strokes: a tool path on the body, followed continuously (a wipe along the forearm, a sleeve
//! pulled from the hand to the shoulder).
//!
//! A stroke is written as pieces, each in one body frame of the 50th-percentile male (as goals
//! are): a straight `Line`, a list of `Waypoints`, or an `Arc` about an axis. On a person the
//! pieces' poses are placed like goals and joined, and [`Stroke::place`] inserts poses so that
//! neighbouring waypoints are at most [`STROKE_STEP`] apart in position and
//! [`STROKE_TURN_DEG`] in orientation (tighter where the tool turns): the layers the tracker
//! links (see `crate::motion::stroke`).

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::geometry::Pose;
use crate::world::{Body, BodyFrame, PersonInstance};

/// Largest distance (m) between neighbouring waypoints of a placed stroke.
pub const STROKE_STEP: f64 = 0.01;
/// Largest turn (degrees) of the tool between neighbouring waypoints of a placed stroke.
pub const STROKE_TURN_DEG: f64 = 5.0;
/// How far (m) a limb stroke may run past either end of its segment (the joint's rounding).
pub const SEGMENT_SLACK: f64 = 0.03;
/// How far (m) from a limb's axis a stroke may run: the tool frame sits a few centimetres off
/// the skin (the shipped goals: 0.11 m from the forearm's axis).
pub const LIMB_REACH: f64 = 0.25;
/// How far (m) from the origin of a frame that is not a limb (head, torso, a joint) a stroke
/// may run.
pub const FRAME_REACH: f64 = 0.45;

/// One piece of a stroke as written in a task file; checked while the file is read, so an
/// error names its line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PieceFile", into = "PieceFile")]
pub struct Piece {
    file: PieceFile,
    /// The piece as poses in its frame (a line's two ends, an arc every few degrees).
    poses: Vec<Pose>,
    frame: BodyFrame,
}

/// A tool position and orientation (x, y, z, w) in a body frame.
type PoseFile = ((f64, f64, f64), (f64, f64, f64, f64));

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PieceFile {
    /// From `from` to `to` in a straight line; the tool's orientation turns from `quaternion`
    /// to `end_quaternion` (the same when left out).
    Line {
        frame: String,
        from: (f64, f64, f64),
        to: (f64, f64, f64),
        quaternion: (f64, f64, f64, f64),
        #[serde(default, skip_serializing_if = "Option::is_none")]
        end_quaternion: Option<(f64, f64, f64, f64)>,
    },
    /// Tool poses in order, joined by straight lines.
    Waypoints { frame: String, poses: Vec<PoseFile> },
    /// The tool pose (`from`, `quaternion`) turned by `angle_deg` about the axis through
    /// `centre` along `axis` (the tool turns with it: around a limb, it keeps facing the skin).
    Arc {
        frame: String,
        centre: (f64, f64, f64),
        axis: (f64, f64, f64),
        from: (f64, f64, f64),
        quaternion: (f64, f64, f64, f64),
        angle_deg: f64,
    },
}

fn vec3((x, y, z): (f64, f64, f64)) -> DVec3 {
    DVec3::new(x, y, z)
}

fn quat(q: (f64, f64, f64, f64), what: &str) -> Result<DQuat, String> {
    let q = DQuat::from_xyzw(q.0, q.1, q.2, q.3);
    let len = q.length();
    if !(len.is_finite() && len > 1e-9) {
        return Err(format!("{what} must be finite and non-zero"));
    }
    Ok(q / len)
}

fn point(p: (f64, f64, f64), what: &str) -> Result<DVec3, String> {
    let v = vec3(p);
    if !v.is_finite() {
        return Err(format!("{what} must be finite"));
    }
    Ok(v)
}

/// How long the 50th-percentile male's limb segment is (m), for a limb frame (x along the
/// limb from its proximal joint); `None` for the head, the trunk and the joints.
pub fn limb_length(frame: BodyFrame) -> Option<f64> {
    use BodyFrame as F;
    let m = Body::MALE50;
    match frame {
        F::LeftUpperArm | F::RightUpperArm => Some(m.upper_arm),
        F::LeftForearm | F::RightForearm => Some(m.forearm),
        F::LeftHand | F::RightHand => Some(m.hand),
        F::LeftThigh | F::RightThigh => Some(m.thigh),
        F::LeftShin | F::RightShin => Some(m.shin),
        F::LeftFoot | F::RightFoot => Some(m.foot),
        _ => None,
    }
}

/// Why a point is off its frame's segment, if it is.
fn off_segment(frame: BodyFrame, p: DVec3) -> Option<String> {
    match limb_length(frame) {
        Some(len) => {
            if p.x < -SEGMENT_SLACK || p.x > len + SEGMENT_SLACK {
                Some(format!(
                    "the point ({:.3}, {:.3}, {:.3}) leaves the {frame}: x runs along it from 0 to {len:.3} m",
                    p.x, p.y, p.z
                ))
            } else if p.y.hypot(p.z) > LIMB_REACH {
                Some(format!(
                    "the point ({:.3}, {:.3}, {:.3}) is {:.2} m from the {frame}'s axis (at most {LIMB_REACH} m)",
                    p.x,
                    p.y,
                    p.z,
                    p.y.hypot(p.z)
                ))
            } else {
                None
            }
        }
        None => (p.length() > FRAME_REACH).then(|| {
            format!(
                "the point ({:.3}, {:.3}, {:.3}) is {:.2} m from the {frame} frame's origin (at most {FRAME_REACH} m)",
                p.x,
                p.y,
                p.z,
                p.length()
            )
        }),
    }
}

impl TryFrom<PieceFile> for Piece {
    type Error = String;
    fn try_from(file: PieceFile) -> Result<Piece, String> {
        let (name, kind) = match &file {
            PieceFile::Line { frame, .. } => (frame, "Line"),
            PieceFile::Waypoints { frame, .. } => (frame, "Waypoints"),
            PieceFile::Arc { frame, .. } => (frame, "Arc"),
        };
        let frame: BodyFrame = name.parse().map_err(|_| {
            format!(
                "stroke {kind}: unknown body frame '{name}'; known frames: {}",
                BodyFrame::known_names()
            )
        })?;
        let err = |m: String| format!("stroke {kind} in {frame}: {m}");
        let poses = match &file {
            PieceFile::Line {
                from,
                to,
                quaternion,
                end_quaternion,
                ..
            } => {
                let a = point(*from, "from").map_err(err)?;
                let b = point(*to, "to").map_err(err)?;
                let qa = quat(*quaternion, "quaternion").map_err(err)?;
                let qb = match end_quaternion {
                    Some(q) => quat(*q, "end_quaternion").map_err(err)?,
                    None => qa,
                };
                vec![Pose::new(a, qa), Pose::new(b, qb)]
            }
            PieceFile::Waypoints { poses, .. } => {
                if poses.len() < 2 {
                    return Err(err(format!(
                        "a Waypoints piece needs at least two poses ({} given)",
                        poses.len()
                    )));
                }
                let mut out = Vec::with_capacity(poses.len());
                for (i, (p, q)) in poses.iter().enumerate() {
                    out.push(Pose::new(
                        point(*p, &format!("poses[{i}]'s position")).map_err(err)?,
                        quat(*q, &format!("poses[{i}]'s quaternion")).map_err(err)?,
                    ));
                }
                // In order: each waypoint moves on along the way from the first to the last.
                let dir = out[out.len() - 1].translation - out[0].translation;
                if dir.length() > 1e-6 {
                    let along: Vec<f64> = out.iter().map(|p| p.translation.dot(dir)).collect();
                    if let Some(i) = (1..along.len()).find(|&i| along[i] <= along[i - 1]) {
                        return Err(err(format!(
                            "poses[{i}] goes back along the stroke: waypoints must be in order from its start to its end"
                        )));
                    }
                }
                out
            }
            PieceFile::Arc {
                centre,
                axis,
                from,
                quaternion,
                angle_deg,
                ..
            } => {
                let c = point(*centre, "centre").map_err(err)?;
                let axis = point(*axis, "axis").map_err(err)?;
                if axis.length() < 1e-9 {
                    return Err(err("axis must be non-zero".into()));
                }
                let p = point(*from, "from").map_err(err)?;
                let q = quat(*quaternion, "quaternion").map_err(err)?;
                if !(angle_deg.is_finite() && angle_deg.abs() <= 360.0) {
                    return Err(err(format!(
                        "angle_deg {angle_deg} must be a number of degrees from -360 to 360"
                    )));
                }
                let n = (angle_deg.abs() / STROKE_TURN_DEG).ceil().max(1.0) as usize;
                (0..=n)
                    .map(|i| {
                        let r = DQuat::from_axis_angle(
                            axis.normalize(),
                            (angle_deg * i as f64 / n as f64).to_radians(),
                        );
                        Pose::new(c + r * (p - c), r * q)
                    })
                    .collect()
            }
        };
        for p in &poses {
            if let Some(why) = off_segment(frame, p.translation) {
                return Err(err(why));
            }
        }
        Ok(Piece { file, poses, frame })
    }
}

impl Piece {
    /// Its length (m) in its frame.
    fn length(&self) -> f64 {
        self.poses
            .windows(2)
            .map(|w| w[0].translation.distance(w[1].translation))
            .sum()
    }
}

impl From<Piece> for PieceFile {
    fn from(p: Piece) -> PieceFile {
        p.file
    }
}

/// A stroke as written in a task file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StrokeFile", into = "StrokeFile")]
pub struct Stroke {
    pub name: String,
    /// The pieces' poses in order, each with its body frame (Male50, as goals are written).
    pub waypoints: Vec<(BodyFrame, Pose)>,
    pieces: Vec<Piece>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrokeFile {
    #[serde(default)]
    name: String,
    path: Vec<Piece>,
}

impl TryFrom<StrokeFile> for Stroke {
    type Error = String;
    fn try_from(file: StrokeFile) -> Result<Stroke, String> {
        let label = if file.name.is_empty() {
            "a stroke".to_string()
        } else {
            format!("stroke '{}'", file.name)
        };
        if file.path.is_empty() {
            return Err(format!("{label}: path is empty (give at least one piece)"));
        }
        let waypoints: Vec<(BodyFrame, Pose)> = file
            .path
            .iter()
            .flat_map(|p| p.poses.iter().map(move |q| (p.frame, *q)))
            .collect();
        // Zero length: measured on the Male50 frames at rest would need a person; within
        // each piece's frame is enough (pieces in different frames are apart by construction).
        let length: f64 = file.path.iter().map(Piece::length).sum();
        let turn: f64 = file
            .path
            .iter()
            .flat_map(|p| p.poses.windows(2).map(|w| w[0].angle_to(&w[1])))
            .sum();
        let frames_change = file.path.windows(2).any(|w| w[0].frame != w[1].frame);
        if length < 1e-3 && turn < 1f64.to_radians() && !frames_change {
            return Err(format!(
                "{label} has zero length: its start and end are the same pose (a stroke must move the tool; use a goal for one pose)"
            ));
        }
        Ok(Stroke {
            name: file.name,
            waypoints,
            pieces: file.path,
        })
    }
}

impl From<Stroke> for StrokeFile {
    fn from(s: Stroke) -> StrokeFile {
        StrokeFile {
            name: s.name,
            path: s.pieces,
        }
    }
}

impl Stroke {
    /// The body frame the stroke starts in.
    pub fn frame(&self) -> BodyFrame {
        self.waypoints[0].0
    }

    /// The stroke's first pose in its first frame.
    pub fn start(&self) -> Pose {
        self.waypoints[0].1
    }

    /// The stroke's body frames, in first-use order.
    pub fn frames(&self) -> Vec<BodyFrame> {
        let mut out: Vec<BodyFrame> = Vec::new();
        for (f, _) in &self.waypoints {
            if !out.contains(f) {
                out.push(*f);
            }
        }
        out
    }

    /// The stroke on a person in the world: its poses placed (as goals are) and joined, with
    /// poses inserted so that neighbours are at most [`STROKE_STEP`] and [`STROKE_TURN_DEG`]
    /// apart. Written into `out` (cleared first).
    pub fn place_into(&self, person: &PersonInstance, out: &mut Vec<Pose>) {
        out.clear();
        let turn_step = STROKE_TURN_DEG.to_radians();
        let mut prev: Option<Pose> = None;
        for (f, local) in &self.waypoints {
            let p = person.place(*f, local);
            if let Some(a) = prev {
                let d = a.translation.distance(p.translation);
                let angle = a.angle_to(&p);
                if d < 1e-9 && angle < 1e-9 {
                    continue;
                }
                let n =
                    ((d / STROKE_STEP).ceil().max((angle / turn_step).ceil())).max(1.0) as usize;
                for i in 1..n {
                    let s = i as f64 / n as f64;
                    out.push(Pose::new(
                        a.translation.lerp(p.translation, s),
                        a.rotation.slerp(p.rotation, s),
                    ));
                }
            } else {
                prev = Some(p);
                out.push(p);
                continue;
            }
            out.push(p);
            prev = Some(p);
        }
    }

    /// [`Stroke::place_into`] into a new vector.
    pub fn place(&self, person: &PersonInstance) -> Vec<Pose> {
        let mut out = Vec::new();
        self.place_into(person, &mut out);
        out
    }

    /// The stroke's length (m) as written (the 50th-percentile male's frames, each piece
    /// in its own frame; the short joins between frames left out).
    pub fn nominal_length(&self) -> f64 {
        self.pieces.iter().map(Piece::length).sum()
    }

    /// The stroke's length (m) on a person: the sum of its placed steps.
    pub fn length_on(&self, person: &PersonInstance) -> f64 {
        self.place(person)
            .windows(2)
            .map(|w| w[0].translation.distance(w[1].translation))
            .sum()
    }
}
