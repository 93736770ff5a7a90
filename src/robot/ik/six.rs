//! The 6R families with a spherical wrist: classification, normalisation and the closed-form
//! solve, the discriminants of the arm's subproblems, and joint limits as arcs.

use super::chain::{Poe6, line_closest, parallel, point_line_dist};
use super::subproblems::{
    GEOM_TOL, Sc, phi_plus_minus, rot_sc, sp1_angle, sp2_line, sp2_sc, sp3_discriminant, sp3_sc,
    sp4_sc, sp4_terms, wrap_angle,
};
use glam::{DMat3, DVec3};
use std::f64::consts::TAU;

/// Maximum pose error for a candidate to be returned by the 6R solvers:
/// position error (length unit) and rotation error (Frobenius norm of the
/// difference of rotation matrices) must both be at most this.
pub const POSE_TOL: f64 = 1e-9;

/// Two candidate solutions closer than this (per joint, after wrapping) are
/// treated as one; duplicates appear when a subproblem sits exactly on the
/// boundary between two and zero solutions.
const DEDUP_TOL: f64 = 1e-8;

/// Maximum number of solutions the 6R solvers can return.
pub const MAX_SOLUTIONS: usize = 16;

/// Kinematic family of a 6R chain with a spherical wrist.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Axes 2 and 3 parallel: q1 from SP4, q3 from SP3, q2 from SP1.
    Parallel23,
    /// Axes 1 and 2 intersect: q3 from SP3, (q1, q2) from SP2.
    Intersect12,
}

/// A 6R chain normalised for one family, ready for repeated solving.
///
/// Construction does the classification and the offset normalisation once;
/// [`Ik6::solve`] is then the pure hot path.
#[derive(Clone, Copy, Debug)]
pub struct Ik6 {
    /// The normalised chain: wrist points at the wrist centre (`p[4]`,
    /// `p[5]` exactly zero) and, for [`Family::Intersect12`], the first two
    /// axis points at the shoulder point (`p[1]` exactly zero). Same
    /// kinematics as the input chain.
    pub poe: Poe6,
    /// The family used to solve.
    pub family: Family,
    /// A unit vector normal to axis 6, used to recover q6 with SP1.
    u6: DVec3,
    /// `h2ᵀ(p1 + p2 + p3)`, the constant of the q1 equation (family a).
    d1: f64,
    /// [`Ik6::arm_discriminants`] prepared for [`Family::Intersect12`].
    discriminants: Option<Intersect12Discriminants>,
}

/// The constants of [`Ik6::arm_discriminants`] for [`Family::Intersect12`],
/// where both subproblems depend on the wrist centre `x` only through
/// `‖x‖²` and `k1ᵀx`: SP3's equation is `a cos q3 + b sin q3 = c0 − ‖x‖²/2`
/// with `a`, `b` fixed, and SP2's `k2ᵀy` is linear in `cos q3`, `sin q3`.
#[derive(Clone, Copy, Debug)]
struct Intersect12Discriminants {
    /// SP3: `a² + b²`, `1 / √(a² + b²)`, the angle of `(a, b)`, and `c0`.
    rho2: f64,
    inv_rho: f64,
    phi: Sc,
    c0: f64,
    /// SP2 with `k1 = −h1`, `k2 = h2`: `k1ᵀk2`, `1 / ‖k1 × k2‖²`, and
    /// `k2ᵀy = y0 + yc cos q3 + ys sin q3`.
    k12: f64,
    inv_s2: f64,
    y0: f64,
    yc: f64,
    ys: f64,
}

impl Intersect12Discriminants {
    fn new(poe: &Poe6) -> Option<Self> {
        let (h, p) = (&poe.h, &poe.p);
        // As `sp3_discriminant(p3, −p2, h3, d²)`, i.e. SP4(−p2, p3, h3, dd).
        let (a, b, c) = sp4_terms(-p[2], p[3], h[2], 0.0);
        let rho2 = a * a + b * b;
        let scale2 = p[2].length_squared() * p[3].length_squared();
        let (k1, k2) = (-h[0], h[1]);
        let kx = k1.cross(k2);
        let s2 = kx.length_squared();
        if rho2 <= 1e-24 * scale2 || s2 < GEOM_TOL * GEOM_TOL {
            return None;
        }
        let rho = rho2.sqrt();
        // y = p2 + rot(h3, q3) p3
        let along = h[2] * h[2].dot(p[3]);
        Some(Self {
            rho2,
            inv_rho: 1.0 / rho,
            phi: Sc {
                s: b / rho,
                c: a / rho,
            },
            c0: 0.5 * (p[3].length_squared() + p[2].length_squared()) + c,
            k12: k1.dot(k2),
            inv_s2: 1.0 / s2,
            y0: k2.dot(p[2] + along),
            yc: k2.dot(p[3] - along),
            ys: k2.dot(h[2].cross(p[3])),
        })
    }

    /// The discriminants at wrist centre `x` (see [`Ik6::arm_discriminants`]);
    /// SP2's radius is taken as `‖x‖`, which SP3 makes `‖y‖` equal to.
    #[inline]
    fn at(&self, x: DVec3, k1x: f64) -> ArmDiscriminants {
        let d2 = x.length_squared();
        let c = self.c0 - 0.5 * d2;
        let first = self.rho2 - c * c;
        let mut second = [f64::NEG_INFINITY; 2];
        let mut first_angles = [Sc::ZERO; 2];
        if first >= 0.0 {
            first_angles = phi_plus_minus(self.phi, c * self.inv_rho, first.sqrt() * self.inv_rho);
            for (g, q3) in second.iter_mut().zip(&first_angles) {
                let a2 = self.y0 + self.yc * q3.c + self.ys * q3.s;
                let alpha = (k1x - self.k12 * a2) * self.inv_s2;
                let beta = (a2 - self.k12 * k1x) * self.inv_s2;
                let x0 = alpha * alpha + beta * beta + 2.0 * self.k12 * alpha * beta;
                *g = (d2 - x0) * self.inv_s2;
            }
        }
        ArmDiscriminants {
            first,
            second,
            first_angles,
        }
    }
}

/// Decides which closed-form family a 6R chain belongs to.
///
/// `h` are the axes and `p` the first six offsets of a [`Poe6`] (the tool
/// offset does not matter). Requires a spherical wrist (axes 4 and 5 not
/// parallel and meeting at a point, axis 6 through that point and not
/// parallel to axis 5), then prefers [`Family::Parallel23`] (axes 2 ∥ 3, axis
/// 1 not parallel to them) over [`Family::Intersect12`] (axes 1 and 2 meet
/// and are not parallel). Tolerance [`GEOM_TOL`]. Returns `None` otherwise.
pub fn classify(h: &[DVec3; 6], p: &[DVec3; 6]) -> Option<Family> {
    let poe = Poe6 {
        h: *h,
        p: *p,
        p_tool: DVec3::ZERO,
        r_tool: DMat3::IDENTITY,
    };
    [Family::Parallel23, Family::Intersect12]
        .into_iter()
        .find(|&f| Ik6::with_family(&poe, f).is_some())
}

impl Ik6 {
    /// Classifies (see [`classify`]) and normalises the chain; `None` when
    /// it is in neither family.
    pub fn new(poe: &Poe6) -> Option<Self> {
        Self::with_family(poe, Family::Parallel23)
            .or_else(|| Self::with_family(poe, Family::Intersect12))
    }

    /// Normalises the chain for a given family, `None` if it does not
    /// belong to it. Useful to force [`Family::Intersect12`] on a chain that
    /// is in both families (e.g. Puma), mainly for testing.
    pub fn with_family(poe: &Poe6, family: Family) -> Option<Self> {
        let mut poe = *poe;
        for h in &mut poe.h {
            let l = h.length();
            if !(l.is_finite() && l > 0.5) {
                return None;
            }
            *h /= l;
        }
        let h = poe.h;
        let (mut a, tool) = poe.points();

        // Spherical wrist: axes 4, 5 meet at c, axis 6 passes through c.
        let (c, d45) = line_closest(a[3], h[3], a[4], h[4])?;
        if d45 >= GEOM_TOL || parallel(h[4], h[5]) || point_line_dist(c, a[5], h[5]) >= GEOM_TOL {
            return None;
        }
        a[3] = c;
        a[4] = c;
        a[5] = c;

        match family {
            Family::Parallel23 => {
                if !parallel(h[1], h[2]) || parallel(h[0], h[1]) {
                    return None;
                }
            }
            Family::Intersect12 => {
                let (s, d12) = line_closest(a[0], h[0], a[1], h[1])?;
                if d12 >= GEOM_TOL {
                    return None;
                }
                a[0] = s;
                a[1] = s;
            }
        }
        poe.set_points(&a, tool);
        let d1 = h[1].dot(poe.p[1] + poe.p[2] + poe.p[3]);
        Some(Self {
            poe,
            family,
            u6: h[5].any_orthonormal_vector(),
            d1,
            discriminants: match family {
                Family::Intersect12 => Intersect12Discriminants::new(&poe),
                Family::Parallel23 => None,
            },
        })
    }

    /// All IK solutions for the tool pose `(r, t)`, wrapped into `(−π, π]`,
    /// written to `out`; returns their count (at most 16, generically ≤ 8).
    ///
    /// Every returned solution reproduces the pose within [`POSE_TOL`]
    /// (checked by forward kinematics), so least-squares branches of the
    /// subproblems never leak out as fake solutions. Unreachable poses give
    /// zero solutions.
    pub fn solve(&self, r: DMat3, t: DVec3, out: &mut [[f64; 6]; MAX_SOLUTIONS]) -> usize {
        self.solve_impl(r, t, None, out)
    }

    /// As [`Ik6::solve`], but only solutions with every joint inside
    /// `limits` (after moving it by 0 or ±2π, the first of `x, x + 2π,
    /// x − 2π` that fits), returned with the shifted values.
    ///
    /// Why: each joint is tested as soon as its subproblem yields it, so a
    /// branch with, say, the elbow out of range is dropped before the wrist
    /// is solved. For arms with limited joints (Panda: q4 spans less than
    /// half a turn) this removes most of the work of a sampled 7R solve.
    pub fn solve_limited(
        &self,
        r: DMat3,
        t: DVec3,
        limits: &[(f64, f64); 6],
        out: &mut [[f64; 6]; MAX_SOLUTIONS],
    ) -> usize {
        self.solve_impl(r, t, Some(&LimitArcs::new(limits)), out)
    }

    /// [`Ik6::solve_limited`] with the limits prepared once for many calls.
    pub fn solve_within(
        &self,
        r: DMat3,
        t: DVec3,
        limits: &LimitArcs,
        out: &mut [[f64; 6]; MAX_SOLUTIONS],
    ) -> usize {
        self.solve_impl(r, t, Some(limits), out)
    }

    #[inline(always)]
    fn solve_impl(
        &self,
        r: DMat3,
        t: DVec3,
        limits: Option<&LimitArcs>,
        out: &mut [[f64; 6]; MAX_SOLUTIONS],
    ) -> usize {
        // May joint `j` at angle `a` be within its limits? (Conservative; the
        // exact test runs on the angles of a finished solution.)
        let ok = |j: usize, a: Sc| limits.is_none_or(|l| l.may_hold(j, a));
        let poe = &self.poe;
        let h = &poe.h;
        let p = &poe.p;
        // R1…R6 = R r_toolᵀ; the wrist centre is the tool origin minus the
        // rotated tool offset.
        let r06 = r * poe.r_tool.transpose();
        let x = self.wrist_from_base(r, t);

        let mut arm = [[Sc::ZERO; 3]; 4];
        let mut na = 0;
        match self.family {
            Family::Parallel23 => {
                // h2ᵀ R1ᵀ (w − p0) = h2ᵀ (p1 + R2(p2 + R3 p3)) = h2ᵀ(p1+p2+p3)
                // because R2, R3 rotate about (anti)parallel axes.
                let q1s = sp4_sc(h[1], x, -h[0], self.d1);
                for &q1 in q1s.as_slice() {
                    if !ok(0, q1) {
                        continue;
                    }
                    let v = rot_sc(h[0], -q1.s, q1.c) * x - p[1];
                    // ‖p2 + R3 p3‖ = ‖v‖
                    let q3s = sp3_sc(p[3], -p[2], h[2], v.length());
                    for &q3 in q3s.as_slice() {
                        if !ok(2, q3) {
                            continue;
                        }
                        let y = p[2] + rot_sc(h[2], q3.s, q3.c) * p[3];
                        let q2 = sp1_angle(y, v, h[1]);
                        if ok(1, q2) && na < arm.len() {
                            arm[na] = [q1, q2, q3];
                            na += 1;
                        }
                    }
                }
            }
            Family::Intersect12 => {
                // p1 = 0: w − p0 = R1 R2 (p2 + R3 p3), so the distance fixes q3.
                let q3s = sp3_sc(p[3], -p[2], h[2], x.length());
                for &q3 in q3s.as_slice() {
                    if !ok(2, q3) {
                        continue;
                    }
                    let y = p[2] + rot_sc(h[2], q3.s, q3.c) * p[3];
                    // R1ᵀ x = R2 y
                    let q12 = sp2_sc(x, y, -h[0], h[1]);
                    for &(q1, q2) in q12.as_slice() {
                        if ok(0, q1) && ok(1, q2) && na < arm.len() {
                            arm[na] = [q1, q2, q3];
                            na += 1;
                        }
                    }
                }
            }
        }

        let mut n = 0;
        for qa in &arm[..na] {
            let r1 = rot_sc(h[0], qa[0].s, qa[0].c);
            let r2 = rot_sc(h[1], qa[1].s, qa[1].c);
            let r3 = rot_sc(h[2], qa[2].s, qa[2].c);
            let r03 = r1 * r2 * r3;
            // Wrist centre actually reached by this arm solution (exactly
            // the FK position chain up to joint 4, with p4 = p5 = 0).
            let w_arm = p[0] + r1 * (p[1] + r2 * (p[2] + r3 * p[3]));
            let rw = r03.transpose() * r06; // = R4 R5 R6
            // R4 R5 h6 = rw h6  ⇔  rot(−h4, q4) rw h6 = rot(h5, q5) h6
            let q45 = sp2_sc(rw * h[5], h[5], -h[3], h[4]);
            for &(q4, q5) in q45.as_slice() {
                if !(ok(3, q4) && ok(4, q5)) {
                    continue;
                }
                let r45 = rot_sc(h[3], q4.s, q4.c) * rot_sc(h[4], q5.s, q5.c);
                let q6 = sp1_angle(self.u6, r45.transpose() * rw * self.u6, h[5]);
                if !ok(5, q6) {
                    continue;
                }
                // Forward kinematics of the candidate, reusing the
                // rotations already built (same products as `Poe::fk`).
                let r06f = r03 * r45 * rot_sc(h[5], q6.s, q6.c);
                let rf = r06f * poe.r_tool;
                let tf = w_arm + r06f * poe.p_tool;
                let ep = (tf - t).length();
                let er = frobenius(rf - r);
                if !(ep <= POSE_TOL && er <= POSE_TOL) {
                    continue;
                }
                let mut q = [qa[0], qa[1], qa[2], q4, q5, q6].map(Sc::angle);
                if let Some(l) = limits {
                    match l.fit(&q) {
                        Some(v) => q = v,
                        None => continue,
                    }
                }
                let dup = out[..n].iter().any(|s| {
                    s.iter()
                        .zip(&q)
                        .all(|(a, b)| wrap_angle(a - b).abs() < DEDUP_TOL)
                });
                if !dup && n < out.len() {
                    out[n] = q;
                    n += 1;
                }
            }
        }
        n
    }

    /// The discriminants of the arm's two subproblems that give two
    /// solutions or none, for the tool pose `(r, t)`: where one crosses
    /// zero, two branches meet, so a sampled joint's parametrisation folds
    /// there (see [`ArmDiscriminants`]).
    pub fn arm_discriminants(&self, r: DMat3, t: DVec3) -> ArmDiscriminants {
        self.arm_discriminants_at(self.wrist_from_base(r, t))
    }

    /// The wrist centre relative to the first axis point, for the tool pose
    /// `(r, t)`: all the arm's subproblems depend on.
    #[inline]
    fn wrist_from_base(&self, r: DMat3, t: DVec3) -> DVec3 {
        let poe = &self.poe;
        t - r * (poe.r_tool.transpose() * poe.p_tool) - poe.p[0]
    }

    /// The joint the first subproblem of [`Ik6::arm_discriminants`] solves:
    /// q3 in [`Family::Intersect12`], q1 in [`Family::Parallel23`].
    pub fn first_joint(&self) -> usize {
        match self.family {
            Family::Parallel23 => 0,
            Family::Intersect12 => 2,
        }
    }

    /// [`Ik6::arm_discriminants`] given the wrist centre relative to the
    /// first axis point.
    #[inline]
    pub(super) fn arm_discriminants_at(&self, x: DVec3) -> ArmDiscriminants {
        match &self.discriminants {
            Some(d) => d.at(x, -self.poe.h[0].dot(x)),
            None => self.arm_discriminants_by_subproblems(x),
        }
    }

    /// [`Ik6::arm_discriminants_at`] from the subproblems themselves: for
    /// [`Family::Parallel23`], and the test oracle of the prepared form.
    fn arm_discriminants_by_subproblems(&self, x: DVec3) -> ArmDiscriminants {
        let (h, p) = (&self.poe.h, &self.poe.p);
        let mut second = [f64::NEG_INFINITY; 2];
        let mut first_angles = [Sc::ZERO; 2];
        let first = match self.family {
            Family::Parallel23 => {
                let (a, b, c) = sp4_terms(h[1], x, -h[0], self.d1);
                let first = a * a + b * b - c * c;
                if first >= 0.0 {
                    let q1s = sp4_sc(h[1], x, -h[0], self.d1);
                    for ((g, f), q1) in second.iter_mut().zip(&mut first_angles).zip(q1s.as_slice())
                    {
                        let v = rot_sc(h[0], -q1.s, q1.c) * x - p[1];
                        *g = sp3_discriminant(p[3], -p[2], h[2], v.length_squared());
                        *f = *q1;
                    }
                }
                first
            }
            Family::Intersect12 => {
                let first = sp3_discriminant(p[3], -p[2], h[2], x.length_squared());
                if first >= 0.0 {
                    let q3s = sp3_sc(p[3], -p[2], h[2], x.length());
                    for ((g, f), q3) in second.iter_mut().zip(&mut first_angles).zip(q3s.as_slice())
                    {
                        let y = p[2] + rot_sc(h[2], q3.s, q3.c) * p[3];
                        *g = sp2_line(x, y, -h[0], h[1]).map_or(f64::NEG_INFINITY, |l| l.g2);
                        *f = *q3;
                    }
                }
                first
            }
        };
        ArmDiscriminants {
            first,
            second,
            first_angles,
        }
    }
}

/// The discriminants of an [`Ik6`] arm at one pose. `first`: of the first
/// subproblem (SP3 for q3 in [`Family::Intersect12`], SP4 for q1 in
/// [`Family::Parallel23`]); `second[e]`: of the second (SP2 for q1, q2; SP3
/// for q3) on the first one's solution `e`, in its order, which is
/// continuous while `first > 0`; −∞ where that solution does not exist. The
/// wrist's SP2 is not watched: with axis 5 perpendicular to 4 and 6 (the
/// Panda's shoulder, reversed) it has two solutions at every pose, meeting
/// only at the wrist singularity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmDiscriminants {
    pub first: f64,
    pub second: [f64; 2],
    /// The first subproblem's solutions (joint [`Ik6::first_joint`]), where
    /// they exist.
    pub first_angles: [Sc; 2],
}

/// Joint limits prepared for [`Ik6::solve_within`]: each interval shorter
/// than a turn as an arc of the circle (its middle's sine and cosine and the
/// cosine of its half width), so a branch is dropped on its joint's sine and
/// cosine before any angle is computed.
#[derive(Clone, Copy, Debug)]
pub struct LimitArcs {
    limits: [(f64, f64); 6],
    mid: [Sc; 6],
    /// `cos(width / 2)` less [`ARC_SLACK`]; −2 (always passes) for a full turn.
    cos_half: [f64; 6],
}

/// Slack of the arc test, so that it never drops an angle the exact test on
/// the finished solution would keep.
const ARC_SLACK: f64 = 1e-9;

impl LimitArcs {
    pub fn new(limits: &[(f64, f64); 6]) -> Self {
        let mut mid = [Sc::ZERO; 6];
        let mut cos_half = [-2.0; 6];
        for (j, &(lo, hi)) in limits.iter().enumerate() {
            let width = hi - lo;
            if width < TAU {
                let (s, c) = (0.5 * (lo + hi)).sin_cos();
                mid[j] = Sc { s, c };
                cos_half[j] = (0.5 * width).cos() - ARC_SLACK;
            }
        }
        Self {
            limits: *limits,
            mid,
            cos_half,
        }
    }

    /// Whether joint `j` at angle `a` may lie within its limits.
    #[inline]
    pub(super) fn may_hold(&self, j: usize, a: Sc) -> bool {
        a.c * self.mid[j].c + a.s * self.mid[j].s >= self.cos_half[j]
    }

    /// The angles moved by 0 or ±2π into the limits, if they all fit.
    #[inline]
    fn fit(&self, q: &[f64; 6]) -> Option<[f64; 6]> {
        let mut out = [0.0; 6];
        for ((o, &x), &lim) in out.iter_mut().zip(q).zip(&self.limits) {
            *o = fit_limits(x, lim)?;
        }
        Some(out)
    }
}

/// Frobenius norm of a 3×3 matrix.
#[inline]
pub fn frobenius(m: DMat3) -> f64 {
    (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt()
}

/// Pose error between two poses: (position distance, rotation Frobenius
/// distance). The 6R solvers accept a solution when both are ≤ [`POSE_TOL`].
pub fn pose_error(a: (DMat3, DVec3), b: (DMat3, DVec3)) -> (f64, f64) {
    ((a.1 - b.1).length(), frobenius(a.0 - b.0))
}

/// Solves a 6R chain with a spherical wrist and family (a) or (b) (see
/// [`classify`]) for the tool pose `(r, t)`.
///
/// Convenience entry point that classifies and normalises `poe` on every call
/// (a few dozen flops); prefer [`Ik6::new`] + [`Ik6::solve`] in a loop over
/// poses of a fixed chain. Returns 0 when the chain is in neither family or
/// the pose is unreachable.
pub fn solve6(poe: &Poe6, r: DMat3, t: DVec3, out: &mut [[f64; 6]; MAX_SOLUTIONS]) -> usize {
    match Ik6::new(poe) {
        Some(ik) => ik.solve(r, t, out),
        None => 0,
    }
}

/// Moves `x` by 0 or ±2π into `[lo, hi]`, if possible.
#[inline]
pub(super) fn fit_limits(x: f64, (lo, hi): (f64, f64)) -> Option<f64> {
    [x, x + TAU, x - TAU]
        .into_iter()
        .find(|v| *v >= lo && *v <= hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::ik::fixtures::*;
    use crate::robot::ik::{Ik7LastLocked, Sols, fold};
    use rand::Rng;
    use std::f64::consts::PI;

    struct Stats {
        found: usize,
        total: usize,
        worst_pose: f64,
        max_sols: usize,
        sum_sols: usize,
    }

    /// Round trip: random q → FK of the *original* chain → IK → the original
    /// q must be among the solutions; every solution's pose error is
    /// measured against the original chain too.
    fn roundtrip(poe: &Poe6, ik: &Ik6, n: usize, seed: u64) -> Stats {
        let mut g = rng(seed);
        let mut st = Stats {
            found: 0,
            total: n,
            worst_pose: 0.0,
            max_sols: 0,
            sum_sols: 0,
        };
        let mut out = [[0.0; 6]; MAX_SOLUTIONS];
        for _ in 0..n {
            let q: [f64; 6] = std::array::from_fn(|_| rand_angle(&mut g));
            let pose = poe.fk(&q);
            let m = ik.solve(pose.0, pose.1, &mut out);
            st.max_sols = st.max_sols.max(m);
            st.sum_sols += m;
            let mut hit = false;
            for s in &out[..m] {
                for &v in s {
                    assert!(v > -PI && v <= PI);
                }
                let (ep, er) = pose_error(poe.fk(s), pose);
                st.worst_pose = st.worst_pose.max(ep).max(er);
                let dq = s
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| wrap_angle(a - b).abs())
                    .fold(0.0, f64::max);
                hit |= dq < 1e-6;
            }
            if hit {
                st.found += 1;
            }
        }
        st
    }

    fn check(name: &str, st: &Stats) {
        eprintln!(
            "{name}: original found {}/{} , worst pose error {:.3e}, max #sol {}, mean #sol {:.2}",
            st.found,
            st.total,
            st.worst_pose,
            st.max_sols,
            st.sum_sols as f64 / st.total as f64
        );
        assert!(
            st.found * 100 >= st.total * 99,
            "{name}: only {}/{}",
            st.found,
            st.total
        );
        assert!(
            st.worst_pose <= POSE_TOL,
            "{name}: pose error {}",
            st.worst_pose
        );
    }

    #[test]
    fn jaco2_classified_and_normalised() {
        let poe = jaco2();
        assert_eq!(classify(&poe.h, &poe.p), Some(Family::Parallel23));
        let ik = Ik6::new(&poe).expect("JACO2 in family");
        assert_eq!(ik.poe.p[4], DVec3::ZERO);
        assert_eq!(ik.poe.p[5], DVec3::ZERO);
        // JACO2's axes 1 and 2 also intersect
        let ikb = Ik6::with_family(&poe, Family::Intersect12).expect("1,2 intersect");
        assert_eq!(ikb.poe.p[1], DVec3::ZERO);
        // normalisation keeps the kinematics
        let mut g = rng(11);
        for _ in 0..100 {
            let q: [f64; 6] = std::array::from_fn(|_| rand_angle(&mut g));
            for k in [&ik, &ikb] {
                let (ep, er) = pose_error(poe.fk(&q), k.poe.fk(&q));
                assert!(ep < 1e-14 && er < 1e-14);
            }
        }
    }

    #[test]
    fn jaco2_roundtrip_family_a() {
        let poe = jaco2();
        let ik = Ik6::with_family(&poe, Family::Parallel23).expect("family a");
        check("JACO2 (a)", &roundtrip(&poe, &ik, 10_000, 100));
    }

    #[test]
    fn jaco2_roundtrip_family_b() {
        let poe = jaco2();
        let ik = Ik6::with_family(&poe, Family::Intersect12).expect("family b");
        check("JACO2 (b)", &roundtrip(&poe, &ik, 10_000, 101));
    }

    #[test]
    fn pr2_locked_roundtrip_family_b() {
        // upper-arm roll folded at 0.7 rad: elbow axis no longer ∥ lift axis,
        // so only family (b) applies.
        let poe = fold(&pr2(), 2, 0.7).expect("fold");
        assert_eq!(classify(&poe.h, &poe.p), Some(Family::Intersect12));
        let ik = Ik6::new(&poe).expect("family b");
        check("PR2 locked (b)", &roundtrip(&poe, &ik, 10_000, 102));
    }

    #[test]
    fn puma_roundtrip_both_families() {
        let poe = puma();
        assert_eq!(classify(&poe.h, &poe.p), Some(Family::Parallel23));
        let ika = Ik6::with_family(&poe, Family::Parallel23).expect("a");
        let ikb = Ik6::with_family(&poe, Family::Intersect12).expect("b");
        check("Puma (a)", &roundtrip(&poe, &ika, 10_000, 103));
        check("Puma (b)", &roundtrip(&poe, &ikb, 10_000, 104));
    }

    #[test]
    fn solve6_entry_point() {
        let poe = jaco2();
        let q = [0.3, -1.2, 2.0, 0.4, -0.8, 1.5];
        let (r, t) = poe.fk(&q);
        let mut out = [[0.0; 6]; MAX_SOLUTIONS];
        let n = solve6(&poe, r, t, &mut out);
        assert!((1..=8).contains(&n), "{n}");
        assert!(
            out[..n]
                .iter()
                .any(|s| s.iter().zip(&q).all(|(a, b)| ang_close(*a, *b, 1e-9)))
        );
        // unreachable pose: nothing
        assert_eq!(solve6(&poe, r, t + DVec3::new(5.0, 0.0, 0.0), &mut out), 0);
    }

    #[test]
    fn arbitrary_poses_only_true_solutions() {
        // Random poses in a box, many unreachable: the least-squares branches
        // of the subproblems are exercised and must never leak out.
        let mut g = rng(15);
        for (name, poe) in [
            ("JACO2", jaco2()),
            ("Puma", puma()),
            ("PR2 locked", fold(&pr2(), 2, 0.7).expect("fold")),
        ] {
            let ik = Ik6::new(&poe).expect("family");
            let (mut none, mut some) = (0, 0);
            let mut out = [[0.0; 6]; MAX_SOLUTIONS];
            for _ in 0..5000 {
                let r = DMat3::from_quat(
                    glam::DQuat::from_scaled_axis(rand_vec(&mut g) * PI).normalize(),
                );
                let t = poe.p[0] + rand_vec(&mut g) * 1.2;
                let m = ik.solve(r, t, &mut out);
                if m == 0 {
                    none += 1
                } else {
                    some += 1
                }
                for s in &out[..m] {
                    let (ep, er) = pose_error(poe.fk(s), (r, t));
                    assert!(ep <= POSE_TOL && er <= POSE_TOL, "{name}: {ep} {er}");
                }
            }
            eprintln!("{name}: arbitrary poses with solutions {some}, without {none}");
            assert!(none > 0 && some > 0);
        }
    }

    #[test]
    fn singular_configurations_still_solve() {
        // Wrist singular (q5 = 0 aligns axes 4 and 6 on the Puma) and a
        // straight elbow: a continuum or a double root; at least one exact
        // solution must come back and all must verify.
        let poe = puma();
        let ik = Ik6::new(&poe).expect("family");
        let mut out = [[0.0; 6]; MAX_SOLUTIONS];
        let elbow_straight = (0.0203f64).atan2(0.4318);
        for q in [
            [0.4, -0.3, 0.9, 0.7, 0.0, -0.2],
            [0.4, -0.3, elbow_straight, 0.7, 0.5, -0.2],
            [0.0; 6],
        ] {
            let pose = poe.fk(&q);
            let m = ik.solve(pose.0, pose.1, &mut out);
            assert!(m >= 1, "no solution for {q:?}");
            for s in &out[..m] {
                let (ep, er) = pose_error(poe.fk(s), pose);
                assert!(ep <= POSE_TOL && er <= POSE_TOL);
            }
        }
    }

    #[test]
    fn classify_rejects_others() {
        let mut g = rng(12);
        // random generic chain
        let h: [DVec3; 6] = std::array::from_fn(|_| rand_unit(&mut g));
        let p: [DVec3; 6] = std::array::from_fn(|_| rand_vec(&mut g));
        assert_eq!(classify(&h, &p), None);
        // UR5-like: 2∥3∥4, no spherical wrist
        let (y, z) = (DVec3::Y, DVec3::Z);
        let h = [z, y, y, y, -z, y];
        let p = [
            DVec3::new(0.0, 0.0, 0.089),
            DVec3::new(0.0, 0.136, 0.0),
            DVec3::new(0.425, -0.12, 0.0),
            DVec3::new(0.392, 0.0, 0.0),
            DVec3::new(0.0, 0.093, 0.0),
            DVec3::new(0.0, 0.0, -0.095),
        ];
        assert_eq!(classify(&h, &p), None);
        // Puma with the wrist centre spoiled by 1 µm
        let mut pu = puma();
        pu.p[4] = DVec3::new(1e-6, 0.0, 0.0);
        assert_eq!(classify(&pu.h, &pu.p), None);
        let mut out = [[0.0; 6]; MAX_SOLUTIONS];
        assert_eq!(solve6(&pu, DMat3::IDENTITY, DVec3::ZERO, &mut out), 0);
        // a wrist offset *along* axis 5 is fine (point slides on its axis)
        let mut pu = puma();
        pu.p[4] = DVec3::new(0.0, 0.05, 0.0);
        pu.p[5] = DVec3::new(0.0, -0.05, 0.0);
        assert_eq!(classify(&pu.h, &pu.p), Some(Family::Parallel23));
    }

    #[test]
    fn limit_arcs_keep_every_angle_that_fits_and_drop_the_far_ones() {
        let mut g = rng(28);
        for _ in 0..20_000 {
            let lo = g.random_range(-7.0..3.0);
            let width = g.random_range(0.0..7.0);
            let lim = [(lo, lo + width); 6];
            let arcs = LimitArcs::new(&lim);
            let x = rand_angle(&mut g);
            let (s, c) = x.sin_cos();
            let a = Sc { s, c };
            let fits = fit_limits(x, lim[0]).is_some();
            if fits {
                assert!(arcs.may_hold(0, a), "{x} in {:?}", lim[0]);
            }
            // Outside by more than 1e-4 rad (mod 2π), with a single ±2π shift
            // able to reach every representative: the arc drops it.
            let outside = (-3..=3).all(|k| {
                let v = x + k as f64 * TAU;
                v < lo - 1e-4 || v > lo + width + 1e-4
            });
            if outside && width < TAU {
                assert!(!arcs.may_hold(0, a), "{x} vs {:?}", lim[0]);
            }
            assert_eq!(arcs.fit(&[x; 6]).is_some(), fits);
        }
    }

    #[test]
    fn arm_discriminants_tell_where_the_subproblems_have_solutions() {
        // The prepared form equals the subproblems' own, and each
        // discriminant's sign says whether its subproblem is exact: for the
        // Panda's reversed chain (Intersect12) and a Puma (Parallel23).
        let panda6 = Ik7LastLocked::new(&panda()).expect("Panda").ik;
        let puma6 = Ik6::new(&puma()).expect("Puma");
        assert_eq!(panda6.family, Family::Intersect12);
        assert_eq!(puma6.family, Family::Parallel23);
        let mut g = rng(31);
        let mut signs = [[0usize; 2]; 2];
        for ik in [&panda6, &puma6] {
            let (h, p) = (&ik.poe.h, &ik.poe.p);
            for _ in 0..20_000 {
                let x = rand_vec(&mut g) * 1.2;
                let d = ik.arm_discriminants_at(x);
                let oracle = ik.arm_discriminants_by_subproblems(x);
                let close = |a: f64, b: f64| {
                    (a == b) || (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
                };
                assert!(close(d.first, oracle.first), "{d:?} {oracle:?}");
                let (first, second): (Sols<Sc, 2>, Vec<bool>) = match ik.family {
                    Family::Intersect12 => {
                        let q3s = sp3_sc(p[3], -p[2], h[2], x.length());
                        let exact = q3s.as_slice().iter().map(|q3| {
                            let y = p[2] + rot_sc(h[2], q3.s, q3.c) * p[3];
                            !sp2_sc(x, y, -h[0], h[1]).ls
                        });
                        (q3s, exact.collect())
                    }
                    Family::Parallel23 => {
                        let q1s = sp4_sc(h[1], x, -h[0], ik.d1);
                        let exact = q1s.as_slice().iter().map(|q1| {
                            let v = rot_sc(h[0], -q1.s, q1.c) * x - p[1];
                            !sp3_sc(p[3], -p[2], h[2], v.length()).ls
                        });
                        (q1s, exact.collect())
                    }
                };
                // Away from zero, where round-off cannot flip the sign.
                if d.first.abs() > 1e-9 {
                    assert_eq!(d.first >= 0.0, !first.ls, "{x} {d:?}");
                    signs[0][(d.first >= 0.0) as usize] += 1;
                }
                if d.first >= 0.0 {
                    for e in 0..first.len() {
                        assert!(close(d.second[e], oracle.second[e]), "{d:?} {oracle:?}");
                        assert!(ang_close(
                            d.first_angles[e].angle(),
                            first.as_slice()[e].angle(),
                            1e-9
                        ));
                        if d.second[e].abs() > 1e-9 {
                            assert_eq!(d.second[e] >= 0.0, second[e], "{x} {d:?}");
                            signs[1][(d.second[e] >= 0.0) as usize] += 1;
                        }
                    }
                }
            }
        }
        // Both signs of both discriminants occur.
        assert!(signs.iter().flatten().all(|&n| n > 100), "{signs:?}");
    }

    #[test]
    fn solve_limited_equals_filtered_solve() {
        // Early pruning must give exactly the in-limit subset of `solve`.
        let mut g = rng(26);
        let panda_rev = Ik7LastLocked::new(&panda()).expect("Panda").ik;
        let (mut kept, mut all) = (0, 0);
        for (poe, ik) in [
            (jaco2(), Ik6::new(&jaco2()).expect("jaco2")),
            (panda_rev.poe, panda_rev),
        ] {
            let (mut a, mut b) = ([[0.0; 6]; MAX_SOLUTIONS], [[0.0; 6]; MAX_SOLUTIONS]);
            for _ in 0..3000 {
                let q: [f64; 6] = std::array::from_fn(|_| rand_angle(&mut g));
                let (r, t) = poe.fk(&q);
                let lim: [(f64, f64); 6] = std::array::from_fn(|_| {
                    let lo = g.random_range(-4.0..1.0);
                    (lo, lo + g.random_range(1.0..5.0))
                });
                let na = ik.solve(r, t, &mut a);
                let nb = ik.solve_limited(r, t, &lim, &mut b);
                let filtered: Vec<[f64; 6]> = a[..na]
                    .iter()
                    .filter_map(|s| {
                        let mut f = [0.0; 6];
                        for j in 0..6 {
                            f[j] = fit_limits(s[j], lim[j])?;
                        }
                        Some(f)
                    })
                    .collect();
                assert_eq!(filtered.len(), nb);
                for f in &filtered {
                    assert!(
                        b[..nb]
                            .iter()
                            .any(|s| s.iter().zip(f).all(|(x, y)| (x - y).abs() < 1e-12))
                    );
                }
                kept += nb;
                all += na;
            }
        }
        eprintln!("solve_limited: kept {kept} of {all} solutions");
        assert!(kept > 0 && kept < all);
    }
}
