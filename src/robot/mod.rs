//! Robot model: URDF loading, forward kinematics, Jacobians, analytic and numerical IK.
//!
//! - [`RobotModel`]: the link tree of any URDF (revolute, continuous, prismatic, fixed joints),
//!   with primitive collision and visual shapes; [`RobotModel::pr2`] is the shipped PR2.
//! - [`Chain`]: a base→tip path with its forward kinematics and 6×n geometric Jacobian.
//! - [`Pr2ArmIk`]: the complete analytic IK of a PR2 arm (one joint sampled, six in closed form).
//! - [`NumericIk`]: damped least squares with seeded random restarts, for any chain.
//! - [`ik`] (also reachable as `geo_ik`): the closed-form subproblem solvers (6R families,
//!   7R arms with one joint locked and swept), with the files of the two solvers above.
//! - [`RobotProfile`] (`assets/robots/<name>/robot.ron`): which URDF, how the robot stands,
//!   which joints TOC sets and which the IK solves; [`Robot`] is one loaded, with its
//!   [`ArmChain`] (FK, Jacobian, multi-start numerical IK of any arm) and [`ArmSolver`].

pub mod arm;
pub mod ik;
mod loaded;
pub mod mesh;
mod model;
pub mod profile;
mod urdf;
mod xml_scan;

pub use arm::{ArmChain, ArmQ, ArmValue, CartesianWrist, ClosedForm6, Sampled7, Sampled7Any};
pub use ik as geo_ik;
pub use ik::numeric::{NumericIk, NumericIkParams};
pub use ik::pr2::{ArmSide, DEFAULT_IK_STEP, PR2_ARM_JOINTS, PR2_RIGHT_ARM_TUCKED, Pr2ArmIk};
pub use loaded::{ArmSolver, PEDESTAL_LIFT, PEDESTAL_LINK, Robot};
pub use model::{Chain, Joint, JointKind, Link, RobotModel, Visual, axis_motion};
pub use profile::{Placement, RobotProfile};

use crate::geometry::Pose;
use glam::DQuat;

/// Everything that can go wrong while loading a robot or setting up its kinematics.
///
/// URDF problems always name the file (`source_name`) and, inside `message`, the element
/// (e.g. `joint 'l_elbow_flex_joint' (line 12)`).
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("{path}: cannot read the robot file: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{source_name}: {message}")]
    Urdf {
        source_name: String,
        message: String,
    },
    #[error("robot '{robot}' has no link named '{link}'")]
    UnknownLink { robot: String, link: String },
    #[error("robot '{robot}': no kinematic chain from '{base}' to '{tip}': {reason}")]
    NoChain {
        robot: String,
        base: String,
        tip: String,
        reason: String,
    },
    /// The model lacks the structure a solver needs (e.g. not a PR2 arm).
    #[error("robot '{robot}': {message}")]
    Unsupported { robot: String, message: String },
}

/// Rotation angle (rad) between two orientations, accurate down to 1e-16.
///
/// `Pose::angle_to` goes through `acos(w)`, whose resolution near zero is only ~1e-8 rad;
/// the IK tests need 1e-9, so this uses `atan2(|v|, |w|)` of the relative quaternion.
pub fn rotation_distance(a: DQuat, b: DQuat) -> f64 {
    let d = a.conjugate() * b;
    let v = glam::DVec3::new(d.x, d.y, d.z).length();
    2.0 * v.atan2(d.w.abs())
}

/// Position (m) and orientation (rad) distance between two poses.
pub fn pose_distance(a: &Pose, b: &Pose) -> (f64, f64) {
    (
        (a.translation - b.translation).length(),
        rotation_distance(a.rotation, b.rotation),
    )
}

/// Wraps an angle into (-π, π].
pub fn wrap_angle(x: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let y = x.rem_euclid(two_pi);
    if y > std::f64::consts::PI {
        y - two_pi
    } else {
        y
    }
}
