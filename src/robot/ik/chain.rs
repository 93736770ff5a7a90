//! Serial chains of revolute joints in product-of-exponentials form: built from URDF
//! joints, read backwards, and the line geometry their classification rests on.

use super::subproblems::{GEOM_TOL, rot};
use glam::{DMat3, DVec3};

/// A serial chain of `N` revolute joints in product-of-exponentials form.
///
/// All vectors are in the base frame with the chain at its zero
/// configuration:
/// * `h[i]`: unit axis of joint `i + 1`,
/// * `p[0]`: base origin → a point on axis 1,
/// * `p[i]` (`1 ≤ i < N`): a point on axis `i` → a point on axis `i + 1`,
/// * `p_tool`: the point on axis `N` → tool origin (IK-Geo's `p[N]`; kept
///   as a separate field because `[DVec3; N + 1]` is not expressible with
///   stable const generics),
/// * `r_tool`: tool orientation at the zero configuration.
///
/// The points on the axes can slide along their axes without changing the
/// kinematics; the solvers exploit this to make wrist and shoulder offsets
/// exactly zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Poe<const N: usize> {
    /// Unit joint axes, base frame.
    pub h: [DVec3; N],
    /// Offsets between consecutive axis points (see the type doc).
    pub p: [DVec3; N],
    /// Offset from the point on the last axis to the tool origin.
    pub p_tool: DVec3,
    /// Tool rotation at the zero configuration.
    pub r_tool: DMat3,
}

/// A 6R chain.
pub type Poe6 = Poe<6>;
/// A 7R chain.
pub type Poe7 = Poe<7>;

/// A joint in URDF style: origin relative to the parent joint's frame
/// (`xyz`, then roll-pitch-yaw `rpy` with `R = Rz(yaw) Ry(pitch) Rx(roll)`)
/// and the joint axis in the child frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrdfJoint {
    /// Translation of the joint frame relative to the previous joint frame.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw of the joint frame relative to the previous one.
    pub rpy: [f64; 3],
    /// Joint axis in the joint (child) frame.
    pub axis: [f64; 3],
}

/// URDF roll-pitch-yaw to a rotation matrix (`Rz(y) Ry(p) Rx(r)`).
pub fn rpy_to_mat(rpy: [f64; 3]) -> DMat3 {
    DMat3::from_rotation_z(rpy[2]) * DMat3::from_rotation_y(rpy[1]) * DMat3::from_rotation_x(rpy[0])
}

impl<const N: usize> Poe<N> {
    /// Forward kinematics: `R = rot(h1,q1)…rot(hN,qN)·r_tool`,
    /// `t = p0 + rot(h1,q1)(p1 + rot(h2,q2)(p2 + …))`.
    ///
    /// Uses the first `N` entries of `q`; missing entries count as zero
    /// (so the function cannot panic on a short slice).
    pub fn fk(&self, q: &[f64]) -> (DMat3, DVec3) {
        debug_assert!(q.len() >= N, "fk: need {N} joint values");
        let mut r = DMat3::IDENTITY;
        let mut t = if N > 0 { self.p[0] } else { self.p_tool };
        for i in 0..N {
            let qi = q.get(i).copied().unwrap_or(0.0);
            r *= rot(self.h[i], qi);
            let next = if i + 1 < N {
                self.p[i + 1]
            } else {
                self.p_tool
            };
            t += r * next;
        }
        (r * self.r_tool, t)
    }

    /// Builds a POE chain from URDF-style joints by forward kinematics at
    /// `q = 0`: each joint frame's origin is a point on its axis, and its
    /// axis in world coordinates is the POE axis. `tool_xyz`/`tool_rpy` give
    /// the tool frame relative to the last joint frame.
    pub fn from_urdf(joints: &[UrdfJoint; N], tool_xyz: [f64; 3], tool_rpy: [f64; 3]) -> Self {
        Self::from_urdf_with_tool(joints, rpy_to_mat(tool_rpy), DVec3::from(tool_xyz))
    }

    /// As [`Poe::from_urdf`], with the tool given as an arbitrary transform
    /// `(tool_r, tool_t)` relative to the last joint frame.
    ///
    /// Real tools are often a stack of fixed URDF joints plus an extra
    /// rotation whose roll-pitch-yaw is gimbal-locked (e.g. pitch −90°), so
    /// taking the composed matrix avoids a lossy round trip through RPY.
    pub fn from_urdf_with_tool(joints: &[UrdfJoint; N], tool_r: DMat3, tool_t: DVec3) -> Self {
        let mut h = [DVec3::ZERO; N];
        let mut p = [DVec3::ZERO; N];
        let mut r = DMat3::IDENTITY;
        let mut pos = DVec3::ZERO;
        let mut prev = DVec3::ZERO;
        for (i, j) in joints.iter().enumerate() {
            pos += r * DVec3::from(j.xyz);
            r *= rpy_to_mat(j.rpy);
            h[i] = (r * DVec3::from(j.axis)).normalize_or_zero();
            p[i] = pos - prev;
            prev = pos;
        }
        let tool_pos = pos + r * tool_t;
        Self {
            h,
            p,
            p_tool: tool_pos - prev,
            r_tool: r * tool_r,
        }
    }

    /// Absolute points on the axes (`a[i]` lies on axis `i + 1`) and the
    /// tool point, all at the zero configuration.
    pub(super) fn points(&self) -> ([DVec3; N], DVec3) {
        let mut a = [DVec3::ZERO; N];
        let mut acc = DVec3::ZERO;
        for (ai, pi) in a.iter_mut().zip(&self.p) {
            acc += *pi;
            *ai = acc;
        }
        (a, acc + self.p_tool)
    }

    /// Inverse of [`Poe::points`]: rebuilds the offsets from absolute points.
    pub(super) fn set_points(&mut self, a: &[DVec3; N], tool: DVec3) {
        let mut prev = DVec3::ZERO;
        for (pi, ai) in self.p.iter_mut().zip(a) {
            *pi = *ai - prev;
            prev = *ai;
        }
        self.p_tool = tool - prev;
    }
}

/// Closest point on line `(a, h)` to line `(b, g)` and the length of the
/// common perpendicular; `None` when the lines are parallel (no unique
/// closest point). `h`, `g` unit.
pub(super) fn line_closest(a: DVec3, h: DVec3, b: DVec3, g: DVec3) -> Option<(DVec3, f64)> {
    let c = h.dot(g);
    let den = h.cross(g).length_squared();
    if den < GEOM_TOL * GEOM_TOL {
        return None;
    }
    let d = b - a;
    let hd = h.dot(d);
    let gd = g.dot(d);
    let s = (hd - c * gd) / den;
    let u = (c * hd - gd) / den;
    let pa = a + s * h;
    let pb = b + u * g;
    Some((pa, (pa - pb).length()))
}

/// Distance from point `x` to the line `(a, h)`, `h` unit.
pub(super) fn point_line_dist(x: DVec3, a: DVec3, h: DVec3) -> f64 {
    let d = x - a;
    (d - h * h.dot(d)).length()
}

pub(super) fn parallel(a: DVec3, b: DVec3) -> bool {
    a.cross(b).length() < GEOM_TOL
}

/// Reverses a chain: the tool frame at the zero configuration becomes the
/// base, the base becomes the tool, and the joints are taken in the order
/// `N, N−1, …, 1`.
///
/// Why: a 7R arm such as the Franka Panda has its spherical group at the
/// *shoulder* (axes 1, 2, 3) and only an intersecting pair at the wrist
/// (axes 5, 6). Read backwards, that is exactly a 6R chain with a spherical
/// wrist and intersecting first axes ([`Family::Intersect12`]), which
/// [`Ik6`] solves in closed form.
///
/// # Mapping
///
/// With `M` the tool transform at `q = 0` (rotation `R_M = r_tool`, origin
/// `t_M`), `T(q)⁻¹ = M⁻¹ e^{−ξ_N q_N} ⋯ e^{−ξ_1 q_1} = e^{−ξ'_1 q_N} ⋯
/// e^{−ξ'_N q_1} M⁻¹` where `ξ'_i` is `ξ_{N+1−i}` expressed in the tool
/// frame. Negating the axes absorbs the minus signs, so the reversed chain
/// has
/// * axis `h'_i = −R_Mᵀ h_{N+1−i}` through the point `R_Mᵀ (a_{N+1−i} − t_M)`,
/// * tool rotation `R_Mᵀ` and tool origin `−R_Mᵀ t_M` (the old base),
///
/// and the joint angles are simply reversed, **not negated**:
/// `fk_reversed([q_N, …, q_1]) = fk([q_1, …, q_N])⁻¹`.
///
/// [`Family::Intersect12`]: super::Family::Intersect12
/// [`Ik6`]: super::Ik6
pub fn reverse<const N: usize>(poe: &Poe<N>) -> Poe<N> {
    let (a, tool) = poe.points();
    let rt = poe.r_tool.transpose();
    let mut h = [DVec3::ZERO; N];
    let mut b = [DVec3::ZERO; N];
    for ((hi, bi), (hs, as_)) in h
        .iter_mut()
        .zip(b.iter_mut())
        .zip(poe.h.iter().zip(a.iter()).rev())
    {
        *hi = -(rt * *hs);
        *bi = rt * (*as_ - tool);
    }
    let mut out = Poe {
        h,
        p: [DVec3::ZERO; N],
        p_tool: DVec3::ZERO,
        r_tool: rt,
    };
    out.set_points(&b, -(rt * tool));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::ik::fixtures::*;
    use crate::robot::ik::pose_error;
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    /// Reference URDF forward kinematics, independent of the POE code:
    /// T = Π (T_origin_i · Rot(axis_i, q_i)) · T_tool.
    fn urdf_fk(joints: &[UrdfJoint], txyz: [f64; 3], trpy: [f64; 3], q: &[f64]) -> (DMat3, DVec3) {
        let mut r = DMat3::IDENTITY;
        let mut t = DVec3::ZERO;
        for (j, &qi) in joints.iter().zip(q) {
            t += r * DVec3::from(j.xyz);
            r = r * rpy_to_mat(j.rpy) * rot(DVec3::from(j.axis).normalize(), qi);
        }
        t += r * DVec3::from(txyz);
        (r * rpy_to_mat(trpy), t)
    }

    #[test]
    fn urdf_poe_matches_urdf_fk() {
        let joints = jaco2_joints();
        let poe = jaco2();
        let mut g = rng(10);
        for _ in 0..1000 {
            let q: [f64; 6] = std::array::from_fn(|_| rand_angle(&mut g));
            let a = poe.fk(&q);
            let b = urdf_fk(&joints, JACO2_TOOL_XYZ, JACO2_TOOL_RPY, &q);
            let (ep, er) = pose_error(a, b);
            assert!(ep < 1e-12 && er < 1e-12, "{ep} {er}");
        }
    }

    /// Joints 1…6 of a 7R chain with frame 6 (origin on axis 7, base axes)
    /// as tool, as used inside `Ik7LastLocked`.
    fn arm6(poe7: &Poe7) -> Poe6 {
        let mut h = [DVec3::ZERO; 6];
        let mut p = [DVec3::ZERO; 6];
        h.copy_from_slice(&poe7.h[..6]);
        p.copy_from_slice(&poe7.p[..6]);
        Poe6 {
            h,
            p,
            p_tool: poe7.p[6],
            r_tool: DMat3::IDENTITY,
        }
    }

    fn inverse(x: (DMat3, DVec3)) -> (DMat3, DVec3) {
        let rt = x.0.transpose();
        (rt, -(rt * x.1))
    }

    #[test]
    fn panda_poe_matches_urdf_fk() {
        let poe = panda();
        let (tr, tt) = panda_tool();
        let mut g = rng(20);
        for _ in 0..1000 {
            let q = rand_in_limits(&mut g, &PANDA_LIMITS);
            let (r0, t0) = urdf_fk(&panda_joints(), [0.0; 3], [0.0; 3], &q);
            let b = (r0 * tr, t0 + r0 * tt);
            let (ep, er) = pose_error(poe.fk(&q), b);
            assert!(ep < 1e-12 && er < 1e-12, "{ep} {er}");
        }
        // tool x axis = hand approach (z) axis
        let (r, _) = poe.fk(&[0.0; 7]);
        let (r0, _) = urdf_fk(&panda_joints(), [0.0; 3], [0.0; 3], &[0.0; 7]);
        assert!((r.x_axis - r0.z_axis).length() < 1e-12);
    }

    #[test]
    fn reverse_fk_is_inverse() {
        let mut g = rng(21);
        let random_chain = |g: &mut ChaCha8Rng| Poe6 {
            h: std::array::from_fn(|_| rand_unit(g)),
            p: std::array::from_fn(|_| rand_vec(g)),
            p_tool: rand_vec(g),
            r_tool: DMat3::from_quat(glam::DQuat::from_scaled_axis(rand_vec(g) * PI).normalize()),
        };
        let mut chains = vec![arm6(&panda()), jaco2(), puma()];
        for _ in 0..20 {
            chains.push(random_chain(&mut g));
        }
        let mut worst = 0.0f64;
        for poe in &chains {
            let rev = reverse(poe);
            for _ in 0..500 {
                let q: [f64; 6] = std::array::from_fn(|_| rand_angle(&mut g));
                let mut qr = q;
                qr.reverse();
                let (ep, er) = pose_error(rev.fk(&qr), inverse(poe.fk(&q)));
                worst = worst.max(ep).max(er);
            }
            // reversing twice gives the same kinematics
            let rr = reverse(&rev);
            let q: [f64; 6] = std::array::from_fn(|_| rand_angle(&mut g));
            let (ep, er) = pose_error(rr.fk(&q), poe.fk(&q));
            worst = worst.max(ep).max(er);
        }
        // 7R too (the function is generic)
        let p7 = panda();
        let r7 = reverse(&p7);
        for _ in 0..500 {
            let q = rand_in_limits(&mut g, &PANDA_LIMITS);
            let mut qr = q;
            qr.reverse();
            let (ep, er) = pose_error(r7.fk(&qr), inverse(p7.fk(&q)));
            worst = worst.max(ep).max(er);
        }
        eprintln!("reverse: worst FK mismatch {worst:.3e}");
        assert!(worst < 1e-12, "{worst}");
    }
}
