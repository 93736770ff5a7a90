//! Test inputs shared by the solvers' tests: seeded random vectors and angles, and the
//! arms they are checked on (JACO2, PR2, Puma, Franka Panda).

use super::{Poe6, Poe7, UrdfJoint, rpy_to_mat, wrap_angle};
use glam::{DMat3, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

pub(super) fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub(super) fn rand_vec(g: &mut ChaCha8Rng) -> DVec3 {
    DVec3::new(
        g.random_range(-1.0..1.0),
        g.random_range(-1.0..1.0),
        g.random_range(-1.0..1.0),
    )
}

pub(super) fn rand_unit(g: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let v = rand_vec(g);
        let l = v.length();
        if l > 0.1 && l <= 1.0 {
            return v / l;
        }
    }
}

pub(super) fn rand_angle(g: &mut ChaCha8Rng) -> f64 {
    g.random_range(-PI..PI)
}

pub(super) fn ang_close(a: f64, b: f64, tol: f64) -> bool {
    wrap_angle(a - b).abs() < tol
}

pub(super) fn uj(xyz: [f64; 3], rpy: [f64; 3]) -> UrdfJoint {
    UrdfJoint {
        xyz,
        rpy,
        axis: [0.0, 0.0, 1.0],
    }
}

/// Kinova JACO2 j2s6s200 (6-DoF, spherical wrist) joint origins from
/// kinova-ros `j2s6s200.xacro`; every joint axis is its local z and the
/// end-effector frame is 0.16 m along the last axis.
pub(super) fn jaco2_joints() -> [UrdfJoint; 6] {
    [
        uj([0.0, 0.0, 0.15675], [0.0, PI, 0.0]),
        uj([0.0, 0.0016, -0.11875], [-PI / 2.0, 0.0, PI]),
        uj([0.0, -0.410, 0.0], [0.0, PI, 0.0]),
        uj([0.0, 0.2073, -0.0114], [-PI / 2.0, 0.0, PI]),
        uj([0.0, 0.0, -0.10375], [PI / 2.0, 0.0, PI]),
        uj([0.0, 0.10375, 0.0], [-PI / 2.0, 0.0, PI]),
    ]
}

pub(super) const JACO2_TOOL_XYZ: [f64; 3] = [0.0, 0.0, -0.16];

pub(super) const JACO2_TOOL_RPY: [f64; 3] = [PI, 0.0, PI / 2.0];

pub(super) fn jaco2() -> Poe6 {
    Poe6::from_urdf(&jaco2_joints(), JACO2_TOOL_XYZ, JACO2_TOOL_RPY)
}

/// PR2-like 7R arm: pan z, lift y, upper-arm roll x at the shoulder,
/// elbow flex y 0.4 m on, forearm roll x, wrist flex y and wrist roll x
/// 0.321 m further, tool 0.18 m beyond.
pub(super) fn pr2() -> Poe7 {
    let (x, y, z) = (DVec3::X, DVec3::Y, DVec3::Z);
    Poe7 {
        h: [z, y, x, y, x, y, x],
        p: [
            DVec3::new(0.05, 0.188, 0.3),
            DVec3::ZERO,
            DVec3::ZERO,
            DVec3::new(0.4, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::new(0.321, 0.0, 0.0),
            DVec3::ZERO,
        ],
        p_tool: DVec3::new(0.18, 0.0, 0.0),
        r_tool: DMat3::IDENTITY,
    }
}

/// Puma-560-like: shoulder axes meet, 2 ∥ 3, lateral 0.15 m offset,
/// 0.02 m elbow offset, spherical wrist. In both families.
pub(super) fn puma() -> Poe6 {
    let (y, z) = (DVec3::Y, DVec3::Z);
    Poe6 {
        h: [z, y, y, z, y, z],
        p: [
            DVec3::new(0.0, 0.0, 0.67),
            DVec3::ZERO,
            DVec3::new(0.4318, 0.15, 0.0),
            DVec3::new(0.0203, 0.0, 0.4318),
            DVec3::ZERO,
            DVec3::ZERO,
        ],
        p_tool: DVec3::new(0.0, 0.0, 0.056),
        r_tool: DMat3::from_rotation_x(0.3),
    }
}

/// Franka Emika Panda joint origins from example-robot-data
/// `panda_description/urdf/panda.urdf`; every axis is the local z.
pub(super) fn panda_joints() -> [UrdfJoint; 7] {
    let h = PI / 2.0;
    [
        uj([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
        uj([0.0, 0.0, 0.0], [-h, 0.0, 0.0]),
        uj([0.0, -0.316, 0.0], [h, 0.0, 0.0]),
        uj([0.0825, 0.0, 0.0], [h, 0.0, 0.0]),
        uj([-0.0825, 0.384, 0.0], [-h, 0.0, 0.0]),
        uj([0.0, 0.0, 0.0], [h, 0.0, 0.0]),
        uj([0.088, 0.0, 0.0], [h, 0.0, 0.0]),
    ]
}

/// Tool relative to the joint-7 frame: panda_joint8 (z 0.107), then
/// panda_hand_joint (yaw −π/4), panda_hand_tcp_joint (z 0.1034), then
/// rpy (0, −π/2, 0) so that the tool x axis is the approach axis.
pub(super) fn panda_tool() -> (DMat3, DVec3) {
    let fixed = [
        ([0.0, 0.0, 0.107], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [0.0, 0.0, -PI / 4.0]),
        ([0.0, 0.0, 0.1034], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [0.0, -PI / 2.0, 0.0]),
    ];
    let (mut r, mut t) = (DMat3::IDENTITY, DVec3::ZERO);
    for (xyz, rpy) in fixed {
        t += r * DVec3::from(xyz);
        r *= rpy_to_mat(rpy);
    }
    (r, t)
}

pub(super) const PANDA_LIMITS: [(f64, f64); 7] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];

pub(super) fn panda() -> Poe7 {
    let (tr, tt) = panda_tool();
    Poe7::from_urdf_with_tool(&panda_joints(), tr, tt)
}

pub(super) fn rand_in_limits(g: &mut ChaCha8Rng, lim: &[(f64, f64); 7]) -> [f64; 7] {
    std::array::from_fn(|i| g.random_range(lim[i].0..lim[i].1))
}
