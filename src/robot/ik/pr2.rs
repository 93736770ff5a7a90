//! Complete analytic inverse kinematics of a PR2 arm.
//!
//! # Structure
//!
//! From base_link, with q = (pan, lift, upper-arm roll, elbow, forearm roll, wrist flex,
//! wrist roll) and torso height h:
//!
//! ```text
//! T = B(h) · Rz(q1) · Tr(a, 0, b) · Ry(q2) · Rx(q3) · Tr(L1, 0, 0) · Ry(q4) · Rx(q5)
//!          · Tr(L2, 0, 0) · Ry(q6) · Rx(q7) · T_tool
//! ```
//!
//! (PR2: a = 0.1, b = 0, L1 = 0.4, L2 = 0.321, T_tool = Tr(0.18, 0, 0)). All numbers are read
//! from the model, which must have exactly this structure.
//!
//! # Why the shoulder pan is the free joint
//!
//! The pan and lift axes do not intersect (offset a = 0.1), so the lift centre S moves on a
//! circle as the pan turns. Fixing the pan fixes S; what remains is a spherical shoulder
//! (lift and roll intersect at S), an elbow, and a spherical wrist centred at W, which has
//! a closed-form solution: |SW| gives the elbow (law of cosines), the direction of SW gives
//! lift and roll (two branches), and the wrist rotation gives three X-Y-X Euler angles (two
//! branches). With the upper-arm roll free instead, S would still depend on the unknown pan
//! and the elbow would need a quartic. Fixing the pan keeps every step an explicit formula.
//!
//! # Completeness
//!
//! For a given target the set of pan angles that admit a solution is computed in closed form
//! (see [`Pr2ArmIk::pan_intervals`]): it is where |SW| fits the elbow range and where W lies
//! close enough to the vertical plane of the upper arm. Each such interval is sampled on the
//! global grid `lo + k·step` *and* just inside both of its ends, so a solution family narrower
//! than the step is still found, and an unreachable target costs only this test.

use glam::{DMat3, DQuat, DVec3};

use crate::geometry::Pose;
use crate::robot::model::{Chain, JointKind, RobotModel};
use crate::robot::{RobotError, wrap_angle};

/// Default sampling step of the shoulder pan (rad).
pub const DEFAULT_IK_STEP: f64 = 0.05;

/// Arm joint names without the `l_`/`r_` prefix, in IK order.
pub const PR2_ARM_JOINTS: [&str; 7] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "upper_arm_roll_joint",
    "elbow_flex_joint",
    "forearm_roll_joint",
    "wrist_flex_joint",
    "wrist_roll_joint",
];

/// The right arm's parking pose (IK joint order): folded in front of the torso, as in the
/// PR2's usual "tuck arms" posture. In the shipped model no right-arm link touches a link
/// more than two movable joints away in this pose.
pub const PR2_RIGHT_ARM_TUCKED: [f64; 7] = [
    -0.023593, 1.10728, -1.5566882, -2.124408, -1.4175, -1.8417, 0.21436,
];

/// Joint values within this of a limit are clamped onto it (pose change ≤ 1e-10 m).
const LIMIT_TOL: f64 = 1e-10;
/// Two solutions closer than this (max over joints, rad) are one solution.
const DUPLICATE_TOL: f64 = 1e-7;
/// End samples sit this far inside each feasible pan interval (rad).
const END_INSET: f64 = 1e-7;
/// Cosine/sine arguments may exceed ±1 by this much from rounding before a branch is dropped.
const TRIG_TOL: f64 = 1e-12;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArmSide {
    Left,
    Right,
}

impl ArmSide {
    pub fn prefix(self) -> &'static str {
        match self {
            ArmSide::Left => "l_",
            ArmSide::Right => "r_",
        }
    }
}

/// Analytic IK and closed-form FK/Jacobian of one PR2 arm, base_link → `*_gripper_tool_frame`.
#[derive(Debug, Clone)]
pub struct Pr2ArmIk {
    side: ArmSide,
    /// base_link → torso joint frame (its origin included).
    torso_origin: Pose,
    torso_axis: DVec3,
    torso_limits: (f64, f64),
    /// Torso link → pan joint frame (pan origin included).
    torso_to_pan: Pose,
    /// Lift centre in the pan link frame: (a, 0, b).
    a: f64,
    b: f64,
    l1: f64,
    l2: f64,
    /// Wrist roll link → tool frame, and its inverse.
    tool: Pose,
    tool_inv: Pose,
    limits: [(f64, f64); 7],
    continuous: [bool; 7],
    /// Range of cos(q4) over the elbow limits.
    c4_range: (f64, f64),
}

/// A target expressed in the pan joint frame.
struct Target {
    /// Wrist centre.
    w: DVec3,
    /// Wrist roll frame rotation, row-major.
    rw: [[f64; 3]; 3],
}

impl Pr2ArmIk {
    /// Reads the arm geometry and limits from the model; fails unless the chain
    /// base_link → `{l,r}_gripper_tool_frame` has the PR2 structure (module docs).
    pub fn new(model: &RobotModel, side: ArmSide) -> Result<Pr2ArmIk, RobotError> {
        let tip = format!("{}gripper_tool_frame", side.prefix());
        let chain = model.chain("base_link", &tip)?;
        Self::from_chain(model, &chain, side)
    }

    fn from_chain(
        model: &RobotModel,
        chain: &Chain,
        side: ArmSide,
    ) -> Result<Pr2ArmIk, RobotError> {
        let bad = |message: String| RobotError::Unsupported {
            robot: model.name.clone(),
            message: format!("{} arm is not a PR2 arm: {message}", side_name(side)),
        };
        if chain.dof() != 8 {
            return Err(bad(format!(
                "expected 8 movable joints (torso + 7) from base_link to the tool frame, found {}",
                chain.dof()
            )));
        }
        // Fixed transforms between consecutive movable joints; seg[k] ends with movable k's origin.
        let mut seg = [Pose::IDENTITY; 9];
        let mut k = 0;
        for &j in chain.path() {
            let joint = &model.joints[j];
            seg[k] = seg[k].mul_pose(&joint.origin);
            if joint.kind.is_movable() {
                k += 1;
            }
        }
        let joint = |i: usize| &model.joints[chain.joints[i]];
        let torso = joint(0);
        if torso.kind != JointKind::Prismatic {
            return Err(bad(format!(
                "'{}' should be the prismatic torso joint",
                torso.name
            )));
        }
        let torso_limits = torso.limits.unwrap_or((0.0, 0.0));
        let want = [
            DVec3::Z,
            DVec3::Y,
            DVec3::X,
            DVec3::Y,
            DVec3::X,
            DVec3::Y,
            DVec3::X,
        ];
        let mut limits = [(0.0, 0.0); 7];
        let mut continuous = [false; 7];
        for i in 0..7 {
            let jt = joint(i + 1);
            if jt.kind == JointKind::Prismatic || (jt.axis - want[i]).length() > 1e-9 {
                return Err(bad(format!(
                    "joint '{}' should be revolute about {:?}, found {:?} about {:?}",
                    jt.name, want[i], jt.kind, jt.axis
                )));
            }
            continuous[i] = jt.kind == JointKind::Continuous;
            limits[i] = jt.range();
        }
        let is_translation = |p: &Pose| p.rotation.angle_between(DQuat::IDENTITY) < 1e-9;
        let check = |ok: bool, what: &str| {
            if ok {
                Ok(())
            } else {
                Err(bad(what.to_string()))
            }
        };
        let lift = seg[2];
        check(
            is_translation(&lift) && lift.translation.y.abs() < 1e-9,
            "the lift origin must be a translation (a, 0, b) in the pan frame",
        )?;
        let zero = |p: &Pose| is_translation(p) && p.translation.length() < 1e-9;
        check(zero(&seg[3]), "lift and upper-arm roll axes must intersect")?;
        check(zero(&seg[5]), "elbow and forearm roll axes must intersect")?;
        check(
            zero(&seg[7]),
            "wrist flex and wrist roll axes must intersect",
        )?;
        let along_x = |p: &Pose| {
            is_translation(p) && p.translation.y.abs() < 1e-9 && p.translation.z.abs() < 1e-9
        };
        check(
            along_x(&seg[4]),
            "the elbow must sit on the upper-arm roll axis",
        )?;
        check(
            along_x(&seg[6]),
            "the wrist must sit on the forearm roll axis",
        )?;
        let (l1, l2) = (seg[4].translation.x, seg[6].translation.x);
        check(
            l1 > 1e-6 && l2 > 1e-6,
            "upper arm and forearm lengths must be positive",
        )?;
        let (lo4, hi4) = limits[3];
        let c4_range = cos_range(lo4, hi4);
        Ok(Pr2ArmIk {
            side,
            torso_origin: seg[0],
            torso_axis: torso.axis,
            torso_limits,
            torso_to_pan: seg[1],
            a: lift.translation.x,
            b: lift.translation.z,
            l1,
            l2,
            tool: seg[8],
            tool_inv: seg[8].inverse(),
            limits,
            continuous,
            c4_range,
        })
    }

    pub fn side(&self) -> ArmSide {
        self.side
    }

    /// Joint limits in IK order (continuous joints: (-π, π)).
    pub fn limits(&self) -> [(f64, f64); 7] {
        self.limits
    }

    pub fn is_continuous(&self) -> [bool; 7] {
        self.continuous
    }

    /// Limits of the prismatic torso joint.
    pub fn torso_limits(&self) -> (f64, f64) {
        self.torso_limits
    }

    /// The pan joint frame in base_link at torso height `torso`.
    fn pan_frame(&self, torso: f64) -> Pose {
        self.torso_origin
            .mul_pose(&Pose::from_translation(self.torso_axis * torso))
            .mul_pose(&self.torso_to_pan)
    }

    /// Tool frame in base_link.
    pub fn fk(&self, q: &[f64; 7], torso: f64) -> Pose {
        let mut frames = [(DVec3::ZERO, DVec3::ZERO); 7];
        self.fk_frames(q, torso, &mut frames)
    }

    /// FK that also records each arm joint's (position, axis) in base_link.
    fn fk_frames(&self, q: &[f64; 7], torso: f64, frames: &mut [(DVec3, DVec3); 7]) -> Pose {
        let axes = [
            DVec3::Z,
            DVec3::Y,
            DVec3::X,
            DVec3::Y,
            DVec3::X,
            DVec3::Y,
            DVec3::X,
        ];
        // Translation applied after joint i (in joint i's rotated frame).
        let after = [
            DVec3::new(self.a, 0.0, self.b),
            DVec3::ZERO,
            DVec3::new(self.l1, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::new(self.l2, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::ZERO,
        ];
        let mut t = self.pan_frame(torso);
        for i in 0..7 {
            frames[i] = (t.translation, t.rotation * axes[i]);
            let r = DQuat::from_axis_angle(axes[i], q[i]);
            t = Pose::new(t.translation + t.rotation * (r * after[i]), t.rotation * r);
        }
        t.mul_pose(&self.tool)
    }

    /// 6×7 geometric Jacobian of the tool frame in base_link (rows vx vy vz wx wy wz).
    pub fn jacobian(&self, q: &[f64; 7], torso: f64) -> [[f64; 7]; 6] {
        let mut frames = [(DVec3::ZERO, DVec3::ZERO); 7];
        let tip = self.fk_frames(q, torso, &mut frames).translation;
        let mut j = [[0.0; 7]; 6];
        for (i, (p, z)) in frames.iter().enumerate() {
            let v = z.cross(tip - *p);
            for (r, x) in [v.x, v.y, v.z, z.x, z.y, z.z].into_iter().enumerate() {
                j[r][i] = x;
            }
        }
        j
    }

    fn prepare(&self, target: &Pose, torso: f64) -> Option<Target> {
        let (tlo, thi) = self.torso_limits;
        if !target.is_finite() || !torso.is_finite() || torso < tlo - 1e-9 || torso > thi + 1e-9 {
            return None;
        }
        let wrist = target.mul_pose(&self.tool_inv);
        let local = self.pan_frame(torso).inverse().mul_pose(&wrist);
        let m = DMat3::from_quat(local.rotation.normalize());
        // glam is column-major: element (row r, col c) = m.col(c)[r].
        let rw = [
            [m.x_axis.x, m.y_axis.x, m.z_axis.x],
            [m.x_axis.y, m.y_axis.y, m.z_axis.y],
            [m.x_axis.z, m.y_axis.z, m.z_axis.z],
        ];
        Some(Target {
            w: local.translation,
            rw,
        })
    }

    /// Every solution for the tool pose `target` (in base_link) at torso height `torso`.
    ///
    /// The pan is sampled at `step` (rad) over its feasible intervals; the other six joints
    /// are solved exactly. `out` is cleared and filled; no allocation once it has capacity.
    /// Returns the number of solutions. A non-positive or non-finite `step`, a non-finite
    /// target, or a torso height outside its limits gives no solution.
    pub fn solve(&self, target: &Pose, torso: f64, step: f64, out: &mut Vec<[f64; 7]>) -> usize {
        out.clear();
        if !(step.is_finite() && step > 0.0) {
            return 0;
        }
        let Some(t) = self.prepare(target, torso) else {
            return 0;
        };
        self.each_pan(&t, step, |q1| self.solve_at_pan(&t, q1, out));
        out.len()
    }

    /// The shoulder-pan values [`Pr2ArmIk::solve`] samples, in its order: per feasible pan
    /// interval its inset ends and the grid points `step` apart between them.
    fn each_pan(&self, t: &Target, step: f64, mut f: impl FnMut(f64)) {
        let mut iv = [(0.0, 0.0); MAX_INTERVALS];
        let n = self.pan_intervals(t, &mut iv);
        let lo = self.limits[0].0;
        for &(ia, ib) in &iv[..n] {
            let inset = END_INSET.min(0.5 * (ib - ia));
            let (first, last) = (ia + inset, ib - inset);
            f(first);
            let gap = 0.25 * step;
            let k0 = ((ia - lo) / step).ceil().max(0.0) as i64;
            let k1 = ((ib - lo) / step).floor() as i64;
            let mut grid_samples = 0;
            for k in k0..=k1 {
                let q1 = lo + k as f64 * step;
                if q1 - first > gap && last - q1 > gap {
                    f(q1);
                    grid_samples += 1;
                }
            }
            if grid_samples == 0 && last - first > 1e-6 {
                f(0.5 * (ia + ib));
            }
            if last > first {
                f(last);
            }
        }
    }

    /// Is one of [`Pr2ArmIk::solve`]'s solutions accepted? The same solutions, solved pan
    /// by pan from the sampled pan nearest `hint` outward and stopped at the first accepted
    /// (whose pan is returned): a reach test need not solve every pan. `pans` and `buf` are
    /// scratch.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_first(
        &self,
        target: &Pose,
        torso: f64,
        step: f64,
        hint: f64,
        pans: &mut Vec<f64>,
        buf: &mut Vec<[f64; 7]>,
        accept: &mut dyn FnMut(&[f64; 7]) -> bool,
    ) -> Option<f64> {
        pans.clear();
        if !(step.is_finite() && step > 0.0) {
            return None;
        }
        let t = self.prepare(target, torso)?;
        self.each_pan(&t, step, |q1| pans.push(q1));
        let n = pans.len();
        let h =
            (0..n).min_by(|&a, &b| (pans[a] - hint).abs().total_cmp(&(pans[b] - hint).abs()))?;
        for i in crate::util::outward(h, n) {
            buf.clear();
            self.solve_at_pan(&t, pans[i], buf);
            if buf.iter().any(&mut *accept) {
                return Some(pans[i]);
            }
        }
        None
    }

    /// The solutions with the pan fixed at `pan` (at most 2×2×2 before limit filtering).
    pub fn solve_with_free(
        &self,
        target: &Pose,
        torso: f64,
        pan: f64,
        out: &mut Vec<[f64; 7]>,
    ) -> usize {
        out.clear();
        let (lo, hi) = self.limits[0];
        if !pan.is_finite() || pan < lo - LIMIT_TOL || pan > hi + LIMIT_TOL {
            return 0;
        }
        if let Some(t) = self.prepare(target, torso) {
            self.solve_at_pan(&t, pan.clamp(lo, hi), out);
        }
        out.len()
    }

    /// Pan intervals (within the pan limits, sorted, disjoint) where a solution may exist.
    ///
    /// With c = cos(q1 − φ), where φ is the azimuth of W about the pan axis and ρ its distance
    /// from it: |SW|² = R² − 2aρc, so cos q4 = α + βc is affine in c, and W's distance from
    /// the upper arm's vertical plane is ρ·|sin(q1 − φ)|, which must not exceed L2·|sin q4|.
    /// Both conditions are (at most) quadratic in c, so the feasible set is a union of at most
    /// two c-intervals, i.e. at most four pan intervals.
    fn pan_intervals(&self, t: &Target, out: &mut [(f64, f64); MAX_INTERVALS]) -> usize {
        let (a, l1, l2) = (self.a, self.l1, self.l2);
        let (wx, wy, wz) = (t.w.x, t.w.y, t.w.z - self.b);
        let rho2 = wx * wx + wy * wy;
        let rho = rho2.sqrt();
        let phi = wy.atan2(wx);
        let r2 = rho2 + wz * wz + a * a;
        let alpha = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        let beta = -a * rho / (l1 * l2);
        const EPS: f64 = 1e-12;
        // Elbow range: c4min ≤ α + βc ≤ c4max.
        let (c4lo, c4hi) = self.c4_range;
        let (mut cl, mut ch) = (-1.0_f64, 1.0_f64);
        if beta.abs() > EPS {
            let (x, y) = ((c4lo - alpha) / beta, (c4hi - alpha) / beta);
            cl = cl.max(x.min(y) - EPS);
            ch = ch.min(x.max(y) + EPS);
        } else if alpha < c4lo - EPS || alpha > c4hi + EPS {
            return 0;
        }
        if cl > ch {
            return 0;
        }
        // Plane distance: G(c) = A c² + B c + C ≥ 0.
        let qa = rho2 - l2 * l2 * beta * beta;
        let qb = -2.0 * l2 * l2 * alpha * beta;
        let qc = l2 * l2 * (1.0 - alpha * alpha) - rho2;
        let mut cs = [(0.0, 0.0); 2];
        let mut ncs = 0;
        let mut push = |lo: f64, hi: f64, cs: &mut [(f64, f64); 2]| {
            let (lo, hi) = (lo.max(cl), hi.min(ch));
            if lo <= hi && ncs < 2 {
                cs[ncs] = (lo, hi);
                ncs += 1;
            }
        };
        let scale = qa.abs().max(qb.abs()).max(qc.abs()).max(1e-300);
        if qa.abs() <= 1e-14 * scale {
            if qb.abs() <= 1e-14 * scale {
                if qc >= -1e-14 {
                    push(cl, ch, &mut cs);
                }
            } else {
                let r = -qc / qb;
                if qb > 0.0 {
                    push(r - EPS, ch, &mut cs);
                } else {
                    push(cl, r + EPS, &mut cs);
                }
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                if qa > 0.0 {
                    push(cl, ch, &mut cs);
                }
            } else {
                let sq = disc.sqrt();
                // Stable roots.
                let qq = -0.5 * (qb + qb.signum() * sq);
                let (mut r1, mut r2) = if qq != 0.0 {
                    (qq / qa, qc / qq)
                } else {
                    (0.0, 0.0)
                };
                if r1 > r2 {
                    std::mem::swap(&mut r1, &mut r2);
                }
                if qa > 0.0 {
                    push(cl, r1 + EPS, &mut cs);
                    push(r2 - EPS, ch, &mut cs);
                } else {
                    push(r1 - EPS, r2 + EPS, &mut cs);
                }
            }
        }
        // c-intervals → pan intervals: q1 − φ = ±acos(c).
        let (lo, hi) = self.limits[0];
        let mut raw = [(0.0, 0.0); MAX_INTERVALS];
        let mut n = 0;
        for &(c0, c1) in &cs[..ncs] {
            let (u0, u1) = (c1.clamp(-1.0, 1.0).acos(), c0.clamp(-1.0, 1.0).acos());
            for (ua, ub) in [(u0, u1), (-u1, -u0)] {
                for k in -2..=2 {
                    let shift = phi + k as f64 * std::f64::consts::TAU;
                    let (x, y) = ((ua + shift).max(lo), (ub + shift).min(hi));
                    if x <= y && n < MAX_INTERVALS {
                        raw[n] = (x, y);
                        n += 1;
                    }
                }
            }
        }
        // Sort (insertion; n ≤ 20) and merge overlaps.
        for i in 1..n {
            let mut j = i;
            while j > 0 && raw[j - 1].0 > raw[j].0 {
                raw.swap(j - 1, j);
                j -= 1;
            }
        }
        let mut m = 0;
        for &(x, y) in &raw[..n] {
            if m > 0 && x <= out[m - 1].1 + 1e-12 {
                out[m - 1].1 = out[m - 1].1.max(y);
            } else {
                out[m] = (x, y);
                m += 1;
            }
        }
        m
    }

    /// Closed-form solution of the six other joints at one pan value; appends to `out`.
    fn solve_at_pan(&self, t: &Target, q1: f64, out: &mut Vec<[f64; 7]>) {
        let (l1, l2) = (self.l1, self.l2);
        let start = out.len();
        let (s1, c1) = q1.sin_cos();
        // W − S in the pan-rotated frame.
        let d = DVec3::new(
            c1 * t.w.x + s1 * t.w.y - self.a,
            -s1 * t.w.x + c1 * t.w.y,
            t.w.z - self.b,
        );
        let c4 = (d.length_squared() - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if c4.abs() > 1.0 + TRIG_TOL {
            return;
        }
        let c4 = c4.clamp(-1.0, 1.0);
        let s4abs = (1.0 - c4 * c4).sqrt();
        // Wrist rotation with the pan undone: Rz(q1)ᵀ · Rw.
        let m1 = rot_z_t_mul(c1, s1, &t.rw);
        for s4 in [-s4abs, s4abs] {
            if s4 == s4abs && s4abs == 0.0 {
                break;
            }
            let Some(q4) = self.fit(3, s4.atan2(c4)) else {
                continue;
            };
            let vx = l1 + l2 * c4;
            let vz = -l2 * s4;
            if vz.abs() < 1e-12 {
                continue; // straight elbow: the roll is undetermined (measure zero)
            }
            let s3 = -d.y / vz;
            if s3.abs() > 1.0 + TRIG_TOL {
                continue;
            }
            let s3 = s3.clamp(-1.0, 1.0);
            let c3abs = (1.0 - s3 * s3).sqrt();
            for c3 in [c3abs, -c3abs] {
                let Some(q3) = self.fit(2, s3.atan2(c3)) else {
                    continue;
                };
                // Rx(q3)·v = (vx, d.y, vz c3); the lift turns it onto d about y.
                let (wx, wz) = (vx, vz * c3);
                let y2 = wz * d.x - wx * d.z;
                let x2 = wx * d.x + wz * d.z;
                let Some(q2) = self.fit(1, y2.atan2(x2)) else {
                    continue;
                };
                let r2 = (x2 * x2 + y2 * y2).sqrt();
                let (c2, s2) = (x2 / r2, y2 / r2);
                // M = Ry(q4)ᵀ Rx(q3)ᵀ Ry(q2)ᵀ Rz(q1)ᵀ Rw = Rx(q5) Ry(q6) Rx(q7).
                let m = rot_y_t_mul(c4, s4, &rot_x_t_mul(c3, s3, &rot_y_t_mul(c2, s2, &m1)));
                let sb_abs = (m[1][0] * m[1][0] + m[2][0] * m[2][0]).sqrt();
                for sign in [-1.0, 1.0] {
                    if sign > 0.0 && sb_abs == 0.0 {
                        break;
                    }
                    let sb = sign * sb_abs;
                    let Some(q6) = self.fit(5, sb.atan2(m[0][0])) else {
                        continue;
                    };
                    let cb = m[0][0];
                    let q5raw = (sign * m[1][0]).atan2(-sign * m[2][0]);
                    let Some(q5) = self.fit(4, q5raw) else {
                        continue;
                    };
                    // q7 from the residual Ry(q6)ᵀ Rx(q5)ᵀ M = Rx(q7), exact even near q6 = 0.
                    let (s5, c5) = q5raw.sin_cos();
                    let sc = sb * m[0][1] + cb * (c5 * m[2][1] - s5 * m[1][1]);
                    let cc = c5 * m[1][1] + s5 * m[2][1];
                    let Some(q7) = self.fit(6, sc.atan2(cc)) else {
                        continue;
                    };
                    let sol = [q1, q2, q3, q4, q5, q6, q7];
                    if !out[start..].iter().any(|o| self.near(o, &sol)) {
                        out.push(sol);
                    }
                }
            }
        }
    }

    /// Puts an angle into joint `i`'s range (wrapping continuous joints, trying ±2π for
    /// revolute ones); `None` if it does not fit.
    #[inline]
    fn fit(&self, i: usize, x: f64) -> Option<f64> {
        if self.continuous[i] {
            return Some(wrap_angle(x));
        }
        let (lo, hi) = self.limits[i];
        let tau = std::f64::consts::TAU;
        [x, x - tau, x + tau]
            .into_iter()
            .find(|&v| v >= lo - LIMIT_TOL && v <= hi + LIMIT_TOL)
            .map(|v| v.clamp(lo, hi))
    }

    fn near(&self, a: &[f64; 7], b: &[f64; 7]) -> bool {
        (0..7).all(|i| {
            let d = a[i] - b[i];
            let d = if self.continuous[i] { wrap_angle(d) } else { d };
            d.abs() < DUPLICATE_TOL
        })
    }
}

const MAX_INTERVALS: usize = 24;

fn side_name(side: ArmSide) -> &'static str {
    match side {
        ArmSide::Left => "left",
        ArmSide::Right => "right",
    }
}

/// [min, max] of cos over [lo, hi].
fn cos_range(lo: f64, hi: f64) -> (f64, f64) {
    use std::f64::consts::{PI, TAU};
    let contains = |x: f64| {
        let k = ((lo - x) / TAU).ceil();
        x + k * TAU <= hi
    };
    let (a, b) = (lo.cos(), hi.cos());
    let max = if contains(0.0) { 1.0 } else { a.max(b) };
    let min = if contains(PI) { -1.0 } else { a.min(b) };
    (min, max)
}

type M3 = [[f64; 3]; 3];

/// Rx(θ)ᵀ · m.
#[inline]
fn rot_x_t_mul(c: f64, s: f64, m: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for j in 0..3 {
        r[0][j] = m[0][j];
        r[1][j] = c * m[1][j] + s * m[2][j];
        r[2][j] = -s * m[1][j] + c * m[2][j];
    }
    r
}

/// Ry(θ)ᵀ · m.
#[inline]
fn rot_y_t_mul(c: f64, s: f64, m: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for j in 0..3 {
        r[0][j] = c * m[0][j] - s * m[2][j];
        r[1][j] = m[1][j];
        r[2][j] = s * m[0][j] + c * m[2][j];
    }
    r
}

/// Rz(θ)ᵀ · m.
#[inline]
fn rot_z_t_mul(c: f64, s: f64, m: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for j in 0..3 {
        r[0][j] = c * m[0][j] + s * m[1][j];
        r[1][j] = -s * m[0][j] + c * m[1][j];
        r[2][j] = m[2][j];
    }
    r
}
