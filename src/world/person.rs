//! The person: a jointed skeleton, lying on the bed or sitting in the wheelchair, with the named
//! body frames that task goals are written in. Its dimensions come from a [`Body`]: the
//! authors' 50th-percentile male, or another body scaled from it ([`super::body`]).
//!
//! Segment lengths are the authors' human model (neck base → mid torso 0.351, mid → lower
//! torso 0.151, shoulders ±0.175, upper arm 0.282 (0.286 with its outward slant), forearm 0.251,
//! hips ±0.086, thigh 0.427, shin 0.414). The posture angles were fitted so that the frames land
//! where the authors' model puts them (bed flat, head-rest 45° and 75°, wheelchair), within a
//! few millimetres; `tests/world.rs` checks this. On the bed the upper body bends at the lumbar
//! and thoracic joints as the head rest rises, like the authors' piecewise-linear schedule; the
//! authors' body does not stay on the raised head rest either, it sits up ahead of it.
//!
//! Frame conventions (every frame right-handed):
//! - trunk frames (hips, torso, neck, shoulders) and the head: x anterior (out of the chest or
//!   face), y to the person's left, z cranial (toward the crown);
//! - limb frames (upper_arm at the shoulder, forearm at the elbow, hand at the wrist, thigh at
//!   the hip, shin at the knee, foot at the ankle): x along the limb toward its distal end
//!   (the foot: toward the toes), y anterior (straight up when supine; the foot: its top),
//!   z = x × y;
//! - knee and elbow: origin at the joint, x pointing back up the distal segment (−x runs down
//!   the shin toward the foot, or down the forearm toward the hand; for a straight leg x points
//!   toward the hip), y anterior;
//! - mouth and chin: the head's orientation at the mouth and chin surface points.

use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;
use std::str::FromStr;

use glam::{DMat3, DQuat, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::body::Body;
use crate::geometry::{PlacedShape, Pose, Shape};

/// A named frame on the body that task goals are expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyFrame {
    Head,
    Mouth,
    Chin,
    Neck,
    Torso,
    Hips,
    LeftShoulder,
    RightShoulder,
    LeftUpperArm,
    RightUpperArm,
    LeftElbow,
    RightElbow,
    LeftForearm,
    RightForearm,
    LeftHand,
    RightHand,
    LeftThigh,
    RightThigh,
    LeftKnee,
    RightKnee,
    LeftShin,
    RightShin,
    LeftFoot,
    RightFoot,
}

impl BodyFrame {
    /// Every frame's name, comma-separated: for errors about an unknown frame.
    pub fn known_names() -> String {
        BodyFrame::ALL
            .iter()
            .map(|f| f.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every frame, in the order [`PersonInstance::frames`] lists them.
    pub const ALL: [BodyFrame; 24] = [
        BodyFrame::Head,
        BodyFrame::Mouth,
        BodyFrame::Chin,
        BodyFrame::Neck,
        BodyFrame::Torso,
        BodyFrame::Hips,
        BodyFrame::LeftShoulder,
        BodyFrame::RightShoulder,
        BodyFrame::LeftUpperArm,
        BodyFrame::RightUpperArm,
        BodyFrame::LeftElbow,
        BodyFrame::RightElbow,
        BodyFrame::LeftForearm,
        BodyFrame::RightForearm,
        BodyFrame::LeftHand,
        BodyFrame::RightHand,
        BodyFrame::LeftThigh,
        BodyFrame::RightThigh,
        BodyFrame::LeftKnee,
        BodyFrame::RightKnee,
        BodyFrame::LeftShin,
        BodyFrame::RightShin,
        BodyFrame::LeftFoot,
        BodyFrame::RightFoot,
    ];

    pub fn name(self) -> &'static str {
        match self {
            BodyFrame::Head => "head",
            BodyFrame::Mouth => "mouth",
            BodyFrame::Chin => "chin",
            BodyFrame::Neck => "neck",
            BodyFrame::Torso => "torso",
            BodyFrame::Hips => "hips",
            BodyFrame::LeftShoulder => "left_shoulder",
            BodyFrame::RightShoulder => "right_shoulder",
            BodyFrame::LeftUpperArm => "left_upper_arm",
            BodyFrame::RightUpperArm => "right_upper_arm",
            BodyFrame::LeftElbow => "left_elbow",
            BodyFrame::RightElbow => "right_elbow",
            BodyFrame::LeftForearm => "left_forearm",
            BodyFrame::RightForearm => "right_forearm",
            BodyFrame::LeftHand => "left_hand",
            BodyFrame::RightHand => "right_hand",
            BodyFrame::LeftThigh => "left_thigh",
            BodyFrame::RightThigh => "right_thigh",
            BodyFrame::LeftKnee => "left_knee",
            BodyFrame::RightKnee => "right_knee",
            BodyFrame::LeftShin => "left_shin",
            BodyFrame::RightShin => "right_shin",
            BodyFrame::LeftFoot => "left_foot",
            BodyFrame::RightFoot => "right_foot",
        }
    }
}

impl fmt::Display for BodyFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The name is not one of [`BodyFrame::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown body frame \"{0}\"")]
pub struct UnknownBodyFrame(pub String);

impl FromStr for BodyFrame {
    type Err = UnknownBodyFrame;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        BodyFrame::ALL
            .iter()
            .copied()
            .find(|f| f.name() == s)
            .ok_or_else(|| UnknownBodyFrame(s.to_string()))
    }
}

/// How the person is posed, set by what they are on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Posture {
    /// Lying on the bed, head toward the bed's head end; `headrest` (rad) raises the upper body.
    Supine { headrest: f64 },
    /// Sitting in the wheelchair, facing its +x, forearms on the overlap table.
    Seated,
    /// Sitting in the wheelchair with the forearms resting on its arm rests.
    SeatedArmrests,
}

/// The person made concrete: every body frame and every solid, in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonInstance {
    /// One entry per [`BodyFrame::ALL`], in that order.
    pub frames: Vec<(BodyFrame, Pose)>,
    /// The solids, each tagged with the segment it belongs to.
    pub parts: Vec<(BodyFrame, PlacedShape)>,
    /// The dimensions it was built from.
    pub body: Body,
}

impl PersonInstance {
    /// A pose written in a body frame of the 50th-percentile male (a task goal) placed on this
    /// body in the world: its offset scaled as the body is ([`Body::frame_scale`]).
    pub fn place(&self, f: BodyFrame, local: &Pose) -> Pose {
        let k = DVec3::from_array(self.body.frame_scale(f));
        self.frame(f)
            .mul_pose(&Pose::new(local.translation * k, local.rotation))
    }

    /// The pose of a body frame in the world.
    pub fn frame(&self, f: BodyFrame) -> Pose {
        if let Some((g, p)) = self.frames.get(f as usize)
            && *g == f
        {
            return *p;
        }
        match self.frames.iter().find(|(g, _)| *g == f) {
            Some((_, p)) => *p,
            // Instances are only built by `build`, which lists every frame.
            None => panic!("PersonInstance lacks body frame {f}"),
        }
    }
}

/// Upper-arm slant away from the body: 0.286 long, 0.282 of it along the body.
const ARM_ABDUCTION_DEG: f64 = 9.6;
/// Mouth and chin surface points in the head frame of the 50th-percentile male.
pub const MOUTH_IN_HEAD: [f64; 3] = Body::MALE50.mouth_in_head;
pub const CHIN_IN_HEAD: [f64; 3] = Body::MALE50.chin_in_head;

/// Joint angles (rad) and the pelvis placement for one posture.
#[derive(Debug, Clone, Copy)]
struct Joints {
    /// Centre between the hip joints, in the support frame.
    pelvis: DVec3,
    /// Pelvis pitch: 0 lying flat (cranial = −x), π/2 upright (cranial = +z).
    pelvis_pitch: f64,
    lumbar: f64,
    thoracic: f64,
    neck_lower: f64,
    neck_upper: f64,
    shoulder_flexion: f64,
    elbow: f64,
    hip_flexion: f64,
    knee: f64,
    /// Plantar flexion: 0 = foot at 90° to the shin.
    ankle: f64,
    /// Neck yaw about the world vertical (seated) or the torso axis (lying).
    yaw_about_vertical: bool,
}

/// Piecewise-linear interpolation through `(x, y)` knots (x increasing), clamped at the ends.
fn interp(knots: &[(f64, f64)], x: f64) -> f64 {
    let first = knots[0];
    if x <= first.0 {
        return first.1;
    }
    for w in knots.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x <= x1 {
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
    }
    knots[knots.len() - 1].1
}

fn joints(posture: Posture, b: &Body) -> Joints {
    // The back (bed) or the seat and backrest (chair) carry the body: a wider pelvis sits the
    // hip joints that much farther from them.
    let hip = b.hips_capsule[0] / Body::MALE50.hips_capsule[0];
    let d = f64::to_radians;
    match posture {
        Posture::Supine { headrest } => {
            let a = headrest.to_degrees();
            // Knots at head-rest 0°, 45°, 75° (degrees → degrees).
            let k = |v: [f64; 3]| d(interp(&[(0.0, v[0]), (45.0, v[1]), (75.0, v[2])], a));
            Joints {
                pelvis: DVec3::new(1.049, 0.0, 0.63 + (hip - 1.0) * 0.08),
                pelvis_pitch: 0.0,
                lumbar: k([0.0, 18.735, 18.767]),
                thoracic: k([0.0, 29.173, 60.92]),
                neck_lower: 0.0,
                neck_upper: k([0.0, 10.46, 43.291]),
                shoulder_flexion: 0.0,
                elbow: k([5.73, 50.4, 68.8]),
                // The thigh sinks 16 mm from hip to knee.
                hip_flexion: -d(2.147),
                knee: 0.0,
                ankle: d(20.0),
                yaw_about_vertical: false,
            }
        }
        Posture::Seated | Posture::SeatedArmrests => Joints {
            // Seat top 0.64, backrest front 0.22 (the wheelchair's own numbers).
            pelvis: DVec3::new(0.22 + 0.286 * hip, 0.0, 0.64 + 0.104 * hip),
            pelvis_pitch: d(51.216),
            lumbar: 0.0,
            thoracic: d(32.1),
            neck_lower: d(73.717),
            neck_upper: -d(49.08),
            // Upper arms forward, forearms level on the overlap table (top 0.92 m).
            shoulder_flexion: d(38.26),
            elbow: d(45.06),
            hip_flexion: d(51.216 - 6.19),
            knee: d(73.81),
            ankle: d(10.0),
            yaw_about_vertical: true,
        },
    }
}

/// Arm angles (shoulder flexion, abduction, elbow) that rest a forearm on the wheelchair's arm
/// rest on side `s` (+1 left): the upper arm a little forward and turned out until the elbow is
/// above the rest's centre line, the elbow bent until the wrist lies on the rest (or the
/// forearm is level, when the rest is higher than the elbow). Two bisections, each on a
/// monotonic function of one angle.
fn armrest_arm(shoulder: &Pose, support: &Pose, s: f64, b: &Body) -> (f64, f64, f64) {
    use super::furniture::{WHEELCHAIR_ARMREST_TOP, WHEELCHAIR_ARMREST_Y};
    let flexion = 15f64.to_radians();
    let local = support.inverse();
    let limb = Pose::from_rotation(limb_base());
    let upper = |abd: f64| {
        shoulder
            .mul_pose(&limb)
            .mul_pose(&rz(flexion))
            .mul_pose(&ry(s * abd))
    };
    let bisect = |lo: f64, hi: f64, f: &dyn Fn(f64) -> f64| {
        let (mut lo, mut hi) = (lo, hi);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    // Elbow outward of the rest's centre line: increasing with the abduction.
    let elbow_out = |abd: f64| {
        let e =
            local.transform_point(upper(abd).transform_point(DVec3::new(b.upper_arm, 0.0, 0.0)));
        s * e.y - WHEELCHAIR_ARMREST_Y
    };
    let abduction = if elbow_out(0.0) >= 0.0 {
        0.0
    } else {
        bisect(0.0, 70f64.to_radians(), &elbow_out)
    };
    let rest = WHEELCHAIR_ARMREST_TOP + b.forearm_radius;
    // Wrist height above the rest: rising as the elbow bends from straight down to level.
    let wrist_up = |bend: f64| {
        let w = upper(abduction)
            .mul_pose(&t(b.upper_arm, 0.0, 0.0))
            .mul_pose(&rz(bend))
            .transform_point(DVec3::new(b.forearm, 0.0, 0.0));
        local.transform_point(w).z - rest
    };
    let level = FRAC_PI_2 + flexion;
    let bend = if wrist_up(level) <= 0.0 {
        level
    } else if wrist_up(0.0) >= 0.0 {
        0.0
    } else {
        bisect(0.0, level, &wrist_up)
    };
    (flexion, abduction, bend)
}

/// Limb frame from the trunk frame: x caudal (−z), y anterior (x), z = x × y (−y).
fn limb_base() -> DQuat {
    DQuat::from_mat3(&DMat3::from_cols(
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, -1.0, 0.0),
    ))
}

fn t(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_translation(DVec3::new(x, y, z))
}

fn ry(a: f64) -> Pose {
    Pose::from_rotation(DQuat::from_rotation_y(a))
}

fn rz(a: f64) -> Pose {
    Pose::from_rotation(DQuat::from_rotation_z(a))
}

/// A capsule along the frame's x from `from` to `to`.
fn capsule_x(frame: &Pose, from: f64, to: f64, radius: f64) -> PlacedShape {
    PlacedShape {
        pose: frame
            .mul_pose(&t((from + to) / 2.0, 0.0, 0.0))
            .mul_pose(&Pose::from_rotation(DQuat::from_rotation_y(FRAC_PI_2))),
        shape: Shape::Capsule {
            radius,
            half_height: (to - from).abs() / 2.0,
        },
    }
}

/// A capsule along the frame's y (across the body), centred at `center`.
fn capsule_y(frame: &Pose, center: DVec3, half_height: f64, radius: f64) -> PlacedShape {
    PlacedShape {
        pose: frame
            .mul_pose(&Pose::from_translation(center))
            .mul_pose(&Pose::from_rotation(DQuat::from_rotation_x(-FRAC_PI_2))),
        shape: Shape::Capsule {
            radius,
            half_height,
        },
    }
}

/// Lowest point of the foot's solid (support frame) for a knee flexion `knee` (rad).
fn foot_bottom(thigh: &Pose, local: &Pose, b: &Body, knee: f64, ankle: f64) -> f64 {
    let foot = thigh
        .mul_pose(&t(b.thigh, 0.0, 0.0))
        .mul_pose(&rz(-knee))
        .mul_pose(&t(b.shin, 0.0, 0.0))
        .mul_pose(&rz(FRAC_PI_2 - ankle));
    let z = |x: f64| {
        local
            .transform_point(foot.transform_point(DVec3::new(x, -0.02, 0.0)))
            .z
    };
    z(-0.01).min(z(b.foot)) - b.foot_radius
}

/// Knee flexion (rad) of a seated leg: the posture's own, unless the foot would go through the
/// wheelchair's footrest plate (long shins), then extended just enough for the sole to rest on
/// it (the foot's lowest point rises monotonically as the knee opens; a bisection).
fn footrest_knee(thigh: &Pose, support: &Pose, b: &Body, knee: f64, ankle: f64) -> f64 {
    use super::furniture::WHEELCHAIR_FOOTREST_TOP;
    let local = support.inverse();
    let above = |k: f64| foot_bottom(thigh, &local, b, k, ankle) - WHEELCHAIR_FOOTREST_TOP;
    if above(knee) >= 0.0 {
        return knee;
    }
    let (mut lo, mut hi) = (knee - 45f64.to_radians(), knee);
    if above(lo) < 0.0 {
        return lo;
    }
    // above(lo) ≥ 0 > above(hi).
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if above(mid) >= 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Builds the person on a support: `support` is the bed frame (raised by the lift) or the
/// wheelchair frame; `offset` shifts the body in the support's x and y; `neck_yaw` (rad) turns
/// the head (positive = toward the person's left); `body_yaw` (rad) turns the whole body about
/// the vertical through the pelvis; `roll` (rad) turns a lying body about its long axis toward
/// its left (positive) or right, as on a bolster.
#[allow(clippy::too_many_arguments)]
pub fn build(
    body: &Body,
    posture: Posture,
    support: &Pose,
    offset: DVec2,
    neck_yaw: f64,
    body_yaw: f64,
    roll: f64,
) -> PersonInstance {
    let b = body;
    let j = joints(posture, b);
    let hips = support
        .mul_pose(&t(offset.x, offset.y, 0.0))
        .mul_pose(&Pose::from_translation(j.pelvis))
        .mul_pose(&rz(body_yaw))
        .mul_pose(&ry(j.pelvis_pitch - FRAC_PI_2))
        .mul_pose(&rz(roll));
    let lumbar = hips
        .mul_pose(&t(0.0, 0.0, b.hip_to_lumbar))
        .mul_pose(&ry(j.lumbar));
    let thorax = lumbar
        .mul_pose(&t(0.0, 0.0, b.lumbar_to_mid))
        .mul_pose(&ry(j.thoracic));
    let neck_base = thorax
        .mul_pose(&t(0.0, 0.0, b.mid_to_neck_base))
        .mul_pose(&ry(j.neck_lower));
    let neck = neck_base.mul_pose(&t(0.0, 0.0, b.neck_base_to_neck));
    let nodded = neck.mul_pose(&ry(j.neck_upper));
    let yaw_axis = if j.yaw_about_vertical {
        DVec3::Z
    } else {
        thorax.rotation * DVec3::Z
    };
    let yaw = DQuat::from_axis_angle(yaw_axis, neck_yaw);
    let head_joint = Pose::new(neck.translation, (yaw * nodded.rotation).normalize());
    let head = head_joint.mul_pose(&t(b.neck_to_head[0], 0.0, b.neck_to_head[1]));
    let mouth = head.mul_pose(&Pose::from_translation(DVec3::from_array(b.mouth_in_head)));
    let chin = head.mul_pose(&Pose::from_translation(DVec3::from_array(b.chin_in_head)));

    let limb = Pose::from_rotation(limb_base());
    let on_armrests = posture == Posture::SeatedArmrests;
    // Index 0 = left (+y), 1 = right.
    let mut shoulder = [Pose::IDENTITY; 2];
    let mut upper_arm = [Pose::IDENTITY; 2];
    let mut elbow = [Pose::IDENTITY; 2];
    let mut forearm = [Pose::IDENTITY; 2];
    let mut hand = [Pose::IDENTITY; 2];
    let mut thigh = [Pose::IDENTITY; 2];
    let mut knee = [Pose::IDENTITY; 2];
    let mut shin = [Pose::IDENTITY; 2];
    let mut foot = [Pose::IDENTITY; 2];
    for (i, s) in [1.0, -1.0].into_iter().enumerate() {
        shoulder[i] = thorax.mul_pose(&t(
            0.0,
            s * b.shoulder_half_width,
            b.mid_to_neck_base - b.shoulder_below_neck_base,
        ));
        // Limb z points to the person's right, so abduction of the left arm is +y rotation.
        let (flexion, abduction, bend) = if on_armrests {
            armrest_arm(&shoulder[i], support, s, b)
        } else {
            (j.shoulder_flexion, ARM_ABDUCTION_DEG.to_radians(), j.elbow)
        };
        upper_arm[i] = shoulder[i]
            .mul_pose(&limb)
            .mul_pose(&rz(flexion))
            .mul_pose(&ry(s * abduction));
        forearm[i] = upper_arm[i]
            .mul_pose(&t(b.upper_arm, 0.0, 0.0))
            .mul_pose(&rz(bend));
        elbow[i] = forearm[i].mul_pose(&ry(PI));
        hand[i] = forearm[i].mul_pose(&t(b.forearm, 0.0, 0.0));
        thigh[i] = hips
            .mul_pose(&t(0.0, s * b.hip_half_width, 0.0))
            .mul_pose(&limb)
            .mul_pose(&rz(j.hip_flexion));
        let knee_flexion = if matches!(posture, Posture::Seated | Posture::SeatedArmrests) {
            footrest_knee(&thigh[i], support, b, j.knee, j.ankle)
        } else {
            j.knee
        };
        shin[i] = thigh[i]
            .mul_pose(&t(b.thigh, 0.0, 0.0))
            .mul_pose(&rz(-knee_flexion));
        knee[i] = shin[i].mul_pose(&ry(PI));
        foot[i] = shin[i]
            .mul_pose(&t(b.shin, 0.0, 0.0))
            .mul_pose(&rz(FRAC_PI_2 - j.ankle));
    }

    let frames = vec![
        (BodyFrame::Head, head),
        (BodyFrame::Mouth, mouth),
        (BodyFrame::Chin, chin),
        (BodyFrame::Neck, neck),
        (BodyFrame::Torso, thorax),
        (BodyFrame::Hips, hips),
        (BodyFrame::LeftShoulder, shoulder[0]),
        (BodyFrame::RightShoulder, shoulder[1]),
        (BodyFrame::LeftUpperArm, upper_arm[0]),
        (BodyFrame::RightUpperArm, upper_arm[1]),
        (BodyFrame::LeftElbow, elbow[0]),
        (BodyFrame::RightElbow, elbow[1]),
        (BodyFrame::LeftForearm, forearm[0]),
        (BodyFrame::RightForearm, forearm[1]),
        (BodyFrame::LeftHand, hand[0]),
        (BodyFrame::RightHand, hand[1]),
        (BodyFrame::LeftThigh, thigh[0]),
        (BodyFrame::RightThigh, thigh[1]),
        (BodyFrame::LeftKnee, knee[0]),
        (BodyFrame::RightKnee, knee[1]),
        (BodyFrame::LeftShin, shin[0]),
        (BodyFrame::RightShin, shin[1]),
        (BodyFrame::LeftFoot, foot[0]),
        (BodyFrame::RightFoot, foot[1]),
    ];

    let mut parts = vec![
        (
            BodyFrame::Hips,
            capsule_y(
                &hips,
                DVec3::new(0.03, 0.0, 0.0),
                b.hips_capsule[1],
                b.hips_capsule[0],
            ),
        ),
        (
            BodyFrame::Torso,
            capsule_y(
                &lumbar,
                DVec3::new(0.03, 0.0, 0.075),
                b.lumbar_capsule[1],
                b.lumbar_capsule[0],
            ),
        ),
        (
            BodyFrame::Torso,
            PlacedShape {
                pose: thorax.mul_pose(&t(b.chest_centre[0], 0.0, b.chest_centre[1])),
                shape: Shape::Cuboid {
                    half_extents: DVec3::from_array(b.chest_half),
                },
            },
        ),
        (
            BodyFrame::Neck,
            PlacedShape {
                pose: neck_base.mul_pose(&t(0.0, 0.0, 0.045)),
                shape: Shape::Capsule {
                    radius: b.neck_radius,
                    half_height: 0.03,
                },
            },
        ),
        (
            BodyFrame::Head,
            PlacedShape {
                pose: head,
                shape: Shape::Capsule {
                    radius: b.head_radius,
                    half_height: b.head_half_height,
                },
            },
        ),
    ];
    let sides = [
        (
            BodyFrame::LeftUpperArm,
            BodyFrame::LeftForearm,
            BodyFrame::LeftHand,
            BodyFrame::LeftThigh,
            BodyFrame::LeftShin,
            BodyFrame::LeftFoot,
        ),
        (
            BodyFrame::RightUpperArm,
            BodyFrame::RightForearm,
            BodyFrame::RightHand,
            BodyFrame::RightThigh,
            BodyFrame::RightShin,
            BodyFrame::RightFoot,
        ),
    ];
    for (i, (ua, fa, ha, th, sh, fo)) in sides.into_iter().enumerate() {
        parts.push((
            ua,
            capsule_x(&upper_arm[i], 0.0, b.upper_arm, b.upper_arm_radius),
        ));
        parts.push((fa, capsule_x(&forearm[i], 0.0, b.forearm, b.forearm_radius)));
        parts.push((ha, capsule_x(&hand[i], 0.03, b.hand, b.hand_radius)));
        parts.push((th, capsule_x(&thigh[i], 0.0, b.thigh, b.thigh_radius)));
        parts.push((sh, capsule_x(&shin[i], 0.0, b.shin, b.shin_radius)));
        parts.push((
            fo,
            capsule_x(
                &foot[i].mul_pose(&t(0.0, -0.02, 0.0)),
                -0.01,
                b.foot,
                b.foot_radius,
            ),
        ));
    }
    PersonInstance {
        frames,
        parts,
        body: *body,
    }
}

/// Body frames on a scaled body (here, beside the frames, so the body does not depend on them).
impl Body {
    /// How a point given in a body frame of the 50th-percentile male maps onto this body, per
    /// axis of that frame: task goals are written for Male50, so a goal on the chin stays on
    /// the chin and one on the forearm stays on the forearm. Limb frames have x along the limb
    /// (scaled by the segment's length) and y, z across it (scaled by its girth).
    pub fn frame_scale(&self, frame: BodyFrame) -> [f64; 3] {
        use BodyFrame as F;
        let m = Body::MALE50;
        let limb = |len: f64, m_len: f64, r: f64, m_r: f64| [len / m_len, r / m_r, r / m_r];
        match frame {
            F::Head | F::Mouth | F::Chin => {
                // As the mouth and chin points are placed: by the head's length.
                let k = self.chin_in_head[2] / m.chin_in_head[2];
                [k, k, k]
            }
            F::Neck => {
                let k = self.neck_radius / m.neck_radius;
                [k, k, self.neck_base_to_neck / m.neck_base_to_neck]
            }
            F::Torso | F::Hips | F::LeftShoulder | F::RightShoulder => [
                self.chest_half[0] / m.chest_half[0],
                self.chest_half[1] / m.chest_half[1],
                self.chest_half[2] / m.chest_half[2],
            ],
            F::LeftUpperArm | F::RightUpperArm => limb(
                self.upper_arm,
                m.upper_arm,
                self.upper_arm_radius,
                m.upper_arm_radius,
            ),
            F::LeftElbow | F::RightElbow | F::LeftForearm | F::RightForearm => limb(
                self.forearm,
                m.forearm,
                self.forearm_radius,
                m.forearm_radius,
            ),
            F::LeftHand | F::RightHand => limb(self.hand, m.hand, self.hand_radius, m.hand_radius),
            F::LeftThigh | F::RightThigh => {
                limb(self.thigh, m.thigh, self.thigh_radius, m.thigh_radius)
            }
            F::LeftKnee | F::RightKnee | F::LeftShin | F::RightShin => {
                limb(self.shin, m.shin, self.shin_radius, m.shin_radius)
            }
            F::LeftFoot | F::RightFoot => limb(self.foot, m.foot, self.foot_radius, m.foot_radius),
        }
    }
}
