//! 7R arms by locking one joint: any joint folded into a 6R chain, and arms with a spherical
//! shoulder (Franka Panda) with the last joint locked, prepared once for many poses.

use super::chain::{Poe6, Poe7, UrdfJoint, line_closest, reverse};
use super::six::{Ik6, LimitArcs, MAX_SOLUTIONS, POSE_TOL, pose_error};
use super::subproblems::{GEOM_TOL, rot, rot_sc, wrap_angle};
use glam::{DMat3, DVec3};
use std::f64::consts::{PI, TAU};

/// Locks joint `locked` (0-based) of a 7R chain at angle `q` and returns the
/// equivalent 6R chain: the axes and offsets after the locked joint are
/// rotated by `rot(h_locked, q)`, and the offsets on either side of it merge.
/// `None` when `locked > 6`.
pub fn fold(poe7: &Poe7, locked: usize, q: f64) -> Option<Poe6> {
    if locked >= 7 {
        return None;
    }
    let rl = rot(poe7.h[locked], q);
    // offsets p[0..7] plus the tool offset as p[7]
    let mut p8 = [DVec3::ZERO; 8];
    p8[..7].copy_from_slice(&poe7.p);
    p8[7] = poe7.p_tool;
    let mut h = [DVec3::ZERO; 6];
    let mut p7 = [DVec3::ZERO; 7];
    for i in 0..7 {
        if i < locked {
            h[i] = poe7.h[i];
        } else if i > locked {
            h[i - 1] = rl * poe7.h[i];
        }
    }
    for i in 0..8 {
        match i.cmp(&locked) {
            std::cmp::Ordering::Less => p7[i] = p8[i],
            std::cmp::Ordering::Equal => p7[i] = p8[i] + rl * p8[i + 1],
            std::cmp::Ordering::Greater => {
                if i > locked + 1 {
                    p7[i - 1] = rl * p8[i];
                }
            }
        }
    }
    let mut p = [DVec3::ZERO; 6];
    p.copy_from_slice(&p7[..6]);
    Some(Poe6 {
        h,
        p,
        p_tool: p7[6],
        r_tool: rl * poe7.r_tool,
    })
}

/// Solves a 7R chain with joint `locked` (0-based) held at `q_locked`.
///
/// Folds the locked joint into a 6R chain ([`fold`]) and, if that chain is
/// in a closed-form family, solves it with the 6R solver; the locked value is
/// inserted back at its index. The caller sweeps `q_locked` over a grid to
/// explore the self-motion. Returns 0 when the folded chain is not in a
/// family, `locked > 6`, or the pose is unreachable for this `q_locked`.
pub fn solve7_sampled(
    poe7: &Poe7,
    locked: usize,
    q_locked: f64,
    r: DMat3,
    t: DVec3,
    out: &mut [[f64; 7]; MAX_SOLUTIONS],
) -> usize {
    let Some(poe6) = fold(poe7, locked, q_locked) else {
        return 0;
    };
    let Some(ik) = Ik6::new(&poe6) else {
        return 0;
    };
    let mut s6 = [[0.0; 6]; MAX_SOLUTIONS];
    let n = ik.solve(r, t, &mut s6);
    let ql = wrap_angle(q_locked);
    for (o, s) in out.iter_mut().zip(&s6[..n]) {
        let mut k = 0;
        for (j, oj) in o.iter_mut().enumerate() {
            if j == locked {
                *oj = ql;
            } else {
                *oj = s[k];
                k += 1;
            }
        }
    }
    n
}

/// Range of `a cos q + b sin q` for `q` in `[lo, hi]` (any real interval;
/// the function is 2π-periodic, so shifting a joint by ±2π into its limits
/// is accounted for).
fn trig_range(a: f64, b: f64, lo: f64, hi: f64) -> (f64, f64) {
    let rho = a.hypot(b);
    let width = hi - lo;
    if width.is_nan() || width >= TAU {
        return (-rho, rho);
    }
    let f = |q: f64| a * q.cos() + b * q.sin();
    let (fl, fh) = (f(lo), f(hi));
    let (mut mn, mut mx) = (fl.min(fh), fl.max(fh));
    let phi = b.atan2(a); // maximum at phi, minimum at phi + π
    let contains = |x: f64| (x - lo).rem_euclid(TAU) <= hi - lo;
    if contains(phi) {
        mx = rho;
    }
    if contains(phi + PI) {
        mn = -rho;
    }
    (mn, mx)
}

/// Relative slack of the reachability test: candidates are rejected only
/// when the squared shoulder–wrist distance misses the elbow's range by more
/// than this times `1 + d²_max`. A miss of δ in d² is a position error of
/// about δ / 2d, so any rejected sample would have failed [`POSE_TOL`] by
/// orders of magnitude; near-tangent solutions survive.
const REACH_SLACK: f64 = 1e-8;

/// Constant geometry of the shoulder–wrist distance test (see
/// [`Ik7LastLocked`]).
#[derive(Clone, Copy, Debug)]
struct Reach {
    /// Shoulder point (axes 1, 2, 3 meet), base frame; fixed by joints 1–3.
    shoulder: DVec3,
    /// Wrist point (axes 5, 6 meet) relative to the axis-7 point, in the
    /// axes of frame 6 (equal to the base axes at `q = 0`).
    wrist_f: DVec3,
    /// `d²(q4) = e0 + ec cos q4 + es sin q4`: squared shoulder–wrist distance
    /// as a function of the elbow angle, the only joint that changes it.
    e0: f64,
    ec: f64,
    es: f64,
}

/// Per-pose constants of [`Ik7LastLocked`], computed once per target pose and
/// shared by all q7 samples.
#[derive(Clone, Copy, Debug)]
pub(super) struct PoseCtx {
    /// `R · r_toolᵀ`: frame-6 rotation is `rp · rot(h7, q7)ᵀ`.
    rp: DMat3,
    /// Origin of frame 6 (the point on axis 7); independent of q7 because
    /// that point lies on axis 7.
    t6: DVec3,
    /// `d²(q7) = f0 + fc cos q7 + fs sin q7`: squared shoulder–wrist distance
    /// demanded by the target at this q7.
    pub(super) f0: f64,
    pub(super) fc: f64,
    pub(super) fs: f64,
    /// The reversed chain's wrist centre relative to its first axis point
    /// ([`Ik6::arm_discriminants`]) as `x0 + cos q7 · xc + sin q7 · xs`.
    pub(super) x0: DVec3,
    pub(super) xc: DVec3,
    pub(super) xs: DVec3,
}

/// Closed-form IK of a 7R arm with the last joint locked, prepared once.
///
/// Structure required (checked by [`Ik7LastLocked::new`]): axes 1, 2, 3
/// meet at one point (spherical shoulder), and joints 6…1 read backwards
/// form a chain [`Ik6`] can solve — for the Franka Panda, axes 6 and 5
/// intersect ([`Family::Intersect12`] of the reversed chain). Axis 7 may be
/// offset arbitrarily.
///
/// Frame 6 is the frame after joint 6's motion with its origin at the
/// point on axis 7 and, at `q = 0`, the base's axes. For a target `(R, t)`
/// and a locked `q7`, it is `T6 = (R r_toolᵀ rot(h7, q7)ᵀ, t − R r_toolᵀ
/// p_tool)`. The reversed 6R chain (base = frame 6, tool = base of the arm)
/// is solved for `T6⁻¹`, and its angles `[q6, q5, q4, q3, q2, q1]` are
/// reversed back (see [`reverse`]).
///
/// Per q7 sample this costs one `sin_cos`, one scalar reachability test
/// (the shoulder–wrist distance depends only on q4; SP3 would fail anyway
/// outside its range), one 3×3 product and [`Ik6::solve`]; classification,
/// reversal and normalisation are done once in the constructor.
///
/// [`Family::Intersect12`]: super::Family::Intersect12
#[derive(Clone, Copy, Debug)]
pub struct Ik7LastLocked {
    /// The prepared solver of the reversed chain of joints 1…6.
    pub ik: Ik6,
    /// The arm as given; used for the final 7R verification.
    pub poe7: Poe7,
    /// Whether every solution is re-checked by the full 7R forward
    /// kinematics against [`POSE_TOL`] (default `true`). [`Ik6::solve`]
    /// already verifies the reversed 6R pose to the same tolerance, so
    /// turning this off trades a redundant check (in a different frame) for
    /// speed.
    pub verify_7r: bool,
    h7: DVec3,
    r_tool_t: DMat3,
    p_tool: DVec3,
    reach: Option<Reach>,
}

impl Ik7LastLocked {
    /// Classifies and prepares `poe7`; `None` if axes 1–3 do not meet at one
    /// point, or joints 6…1 reversed are in no [`Ik6`] family, within
    /// [`GEOM_TOL`].
    pub fn new(poe7: &Poe7) -> Option<Self> {
        let l7 = poe7.h[6].length();
        if !(l7.is_finite() && l7 > 0.5) {
            return None;
        }
        let h7 = poe7.h[6] / l7;
        let mut h = [DVec3::ZERO; 6];
        let mut p = [DVec3::ZERO; 6];
        h.copy_from_slice(&poe7.h[..6]);
        p.copy_from_slice(&poe7.p[..6]);
        // Joints 1…6 with frame 6 as tool: origin on axis 7, base axes.
        let arm6 = Poe6 {
            h,
            p,
            p_tool: poe7.p[6],
            r_tool: DMat3::IDENTITY,
        };
        let ik = Ik6::new(&reverse(&arm6))?;
        let reach = Self::reach(&ik.poe, poe7);
        Some(Self {
            ik,
            poe7: *poe7,
            verify_7r: true,
            h7,
            r_tool_t: poe7.r_tool.transpose(),
            p_tool: poe7.p_tool,
            reach,
        })
    }

    /// Builds the arm from URDF joints (see [`Poe::from_urdf_with_tool`])
    /// and prepares it.
    ///
    /// [`Poe::from_urdf_with_tool`]: super::Poe::from_urdf_with_tool
    pub fn from_urdf(joints: &[UrdfJoint; 7], tool_r: DMat3, tool_t: DVec3) -> Option<Self> {
        Self::new(&Poe7::from_urdf_with_tool(joints, tool_r, tool_t))
    }

    /// Shoulder–wrist distance data, when axes 5 and 6 meet (otherwise the
    /// test is skipped and every sample goes to the full solve).
    fn reach(rev: &Poe6, poe7: &Poe7) -> Option<Reach> {
        let mut hn = poe7.h;
        for v in &mut hn {
            *v = v.normalize_or_zero();
        }
        let (a, _) = poe7.points();
        // The reversed chain is normalised: its spherical wrist point is the
        // arm's shoulder, found from axes 1 and 2.
        let (shoulder, d12) = line_closest(a[0], hn[0], a[1], hn[1])?;
        let (wrist, d56) = line_closest(a[4], hn[4], a[5], hn[5])?;
        if d12 >= GEOM_TOL || d56 >= GEOM_TOL || !rev.p[0].is_finite() {
            return None;
        }
        // |S − (A4 + rot(h4,q4)(W − A4))|² = e0 + ec cos q4 + es sin q4
        let (h4, a4) = (hn[3], a[3]);
        let (s, w) = (shoulder - a4, wrist - a4);
        let (sa, wa) = (h4.dot(s), h4.dot(w));
        Some(Reach {
            shoulder,
            wrist_f: wrist - a[6],
            e0: s.length_squared() + w.length_squared() - 2.0 * sa * wa,
            ec: -2.0 * (s.dot(w) - sa * wa),
            es: -2.0 * s.dot(h4.cross(w)),
        })
    }

    /// Per-pose constants: frame-6 origin, and the shoulder–wrist distance
    /// as a trigonometric function of q7 (the wrist point circles axis 7).
    pub(super) fn pose_ctx(&self, r: DMat3, t: DVec3) -> PoseCtx {
        let rp = r * self.r_tool_t;
        let t6 = t - rp * self.p_tool;
        let (mut f0, mut fc, mut fs) = (0.0, 0.0, 0.0);
        if let Some(re) = &self.reach {
            // W(q7) = t6 + rp rot(h7,−q7) w,
            // rot(h,−q) w = h(hᵀw) + cos q · w⊥ − sin q · (h × w)
            let h = self.h7;
            let w = re.wrist_f;
            let hw = h.dot(w);
            let u = t6 - re.shoulder + rp * (h * hw);
            let ec = rp * (w - h * hw);
            let es = -(rp * h.cross(w));
            f0 = u.length_squared() + (w - h * hw).length_squared();
            fc = 2.0 * u.dot(ec);
            fs = 2.0 * u.dot(es);
        }
        // x(q7) = −rot(h7, q7) w0 − p0 with w0 = rpᵀ (t6 + r_toolᵀ p_tool)
        // (the inverse of T6 composed with the reversed chain's tool).
        let rev = &self.ik.poe;
        let w0 = rp.transpose() * (t6 + rev.r_tool.transpose() * rev.p_tool);
        let h = self.h7;
        let along = h * h.dot(w0);
        PoseCtx {
            rp,
            t6,
            f0,
            fc,
            fs,
            x0: -along - rev.p[0],
            xc: along - w0,
            xs: -h.cross(w0),
        }
    }

    /// Squared-distance window `[lo, hi]` the elbow can produce with q4 in
    /// `q4_lim`, widened by [`REACH_SLACK`]; `None` when there is no test.
    pub(super) fn reach_window(&self, q4_lim: (f64, f64)) -> Option<(f64, f64)> {
        let re = self.reach.as_ref()?;
        let (mn, mx) = trig_range(re.ec, re.es, q4_lim.0, q4_lim.1);
        let (lo, hi) = (re.e0 + mn, re.e0 + mx);
        let slack = REACH_SLACK * (1.0 + hi.abs());
        Some((lo - slack, hi + slack))
    }

    /// All solutions with joint 7 held at `q7`, written to `out`; returns
    /// their count. `q1…q6` are wrapped to `(−π, π]`, `q7` is returned as
    /// given. Each solution reproduces `(r, t)` within [`POSE_TOL`] by the
    /// full 7R forward kinematics (unless [`Self::verify_7r`] is off).
    pub fn solve_at(
        &self,
        r: DMat3,
        t: DVec3,
        q7: f64,
        out: &mut [[f64; 7]; MAX_SOLUTIONS],
    ) -> usize {
        self.solve_at_impl(r, t, q7, true, out)
    }

    fn solve_at_impl(
        &self,
        r: DMat3,
        t: DVec3,
        q7: f64,
        check_reach: bool,
        out: &mut [[f64; 7]; MAX_SOLUTIONS],
    ) -> usize {
        let ctx = self.pose_ctx(r, t);
        let (s, c) = q7.sin_cos();
        if check_reach && let Some(win) = self.reach_window((-PI, PI)) {
            let d2 = ctx.f0 + ctx.fc * c + ctx.fs * s;
            if d2 < win.0 || d2 > win.1 {
                return 0;
            }
        }
        let mut n = 0;
        self.sample(&ctx, r, t, (q7, s, c), None, |q| {
            out[n] = q;
            n += 1;
        });
        n
    }

    /// Solves one q7 sample (after the reachability test) and passes each
    /// verified solution to `emit`; at most [`MAX_SOLUTIONS`] calls.
    /// With `rev_limits` (limits of joints 6…1, in that order) only
    /// in-limit solutions are produced, already shifted into the limits.
    #[inline]
    pub(super) fn sample(
        &self,
        ctx: &PoseCtx,
        r: DMat3,
        t: DVec3,
        (q7, s, c): (f64, f64, f64),
        rev_limits: Option<&LimitArcs>,
        mut emit: impl FnMut([f64; 7]),
    ) {
        let (r6t, t_in) = self.reversed_target(ctx, s, c);
        let mut s6 = [[0.0; 6]; MAX_SOLUTIONS];
        let m = match rev_limits {
            None => self.ik.solve(r6t, t_in, &mut s6),
            Some(l) => self.ik.solve_within(r6t, t_in, l, &mut s6),
        };
        for v in &s6[..m] {
            let q = [v[5], v[4], v[3], v[2], v[1], v[0], q7];
            if self.verify_7r {
                let (ep, er) = pose_error(self.poe7.fk(&q), (r, t));
                if !(ep <= POSE_TOL && er <= POSE_TOL) {
                    continue;
                }
            }
            emit(q);
        }
    }

    /// The reversed chain's target for q7 given as sine and cosine:
    /// `T6 = (rp rot(h7, q7)ᵀ, t6)`, inverted.
    #[inline]
    fn reversed_target(&self, ctx: &PoseCtx, s: f64, c: f64) -> (DMat3, DVec3) {
        let r6t = rot_sc(self.h7, -s, c).transpose() * ctx.rp.transpose();
        (r6t, -(r6t * ctx.t6))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::ik::fixtures::*;
    use crate::robot::ik::{Family, classify, solve7_sampled};
    use rand::Rng;

    #[test]
    fn fold_matches_7r_fk() {
        let poe7 = pr2();
        let mut g = rng(13);
        for locked in 0..7 {
            for _ in 0..100 {
                let q: [f64; 7] = std::array::from_fn(|_| rand_angle(&mut g));
                let p6 = fold(&poe7, locked, q[locked]).expect("fold");
                let q6: Vec<f64> = (0..7).filter(|&j| j != locked).map(|j| q[j]).collect();
                let (ep, er) = pose_error(poe7.fk(&q), p6.fk(&q6));
                assert!(ep < 1e-14 && er < 1e-14, "locked {locked}: {ep} {er}");
            }
        }
        assert!(fold(&poe7, 7, 0.0).is_none());
    }

    #[test]
    fn pr2_solve7_sampled() {
        let poe7 = pr2();
        let mut g = rng(14);
        let n = 10_000;
        let (mut found, mut worst, mut fam_b) = (0, 0.0f64, 0);
        let mut out = [[0.0; 7]; MAX_SOLUTIONS];
        for _ in 0..n {
            let q: [f64; 7] = std::array::from_fn(|_| rand_angle(&mut g));
            let pose = poe7.fk(&q);
            let folded = fold(&poe7, 2, q[2]).expect("fold");
            if classify(&folded.h, &folded.p) == Some(Family::Intersect12) {
                fam_b += 1;
            }
            let m = solve7_sampled(&poe7, 2, q[2], pose.0, pose.1, &mut out);
            let mut hit = false;
            for s in &out[..m] {
                assert_eq!(s[2], wrap_angle(q[2]));
                let (ep, er) = pose_error(poe7.fk(s), pose);
                worst = worst.max(ep).max(er);
                hit |= s.iter().zip(&q).all(|(a, b)| ang_close(*a, *b, 1e-6));
            }
            found += hit as usize;
        }
        eprintln!(
            "PR2 7R locked q3: found {found}/{n}, worst pose error {worst:.3e}, family b {fam_b}"
        );
        assert!(found * 100 >= n * 99);
        assert!(worst <= POSE_TOL);
    }

    #[test]
    fn panda_classified_spoiled_rejected() {
        let ik = Ik7LastLocked::new(&panda()).expect("Panda structure");
        assert_eq!(ik.ik.family, Family::Intersect12);
        assert!(ik.reach.is_some());
        let (tr, tt) = panda_tool();
        assert!(Ik7LastLocked::from_urdf(&panda_joints(), tr, tt).is_some());
        // axis 3 moved 1 µm sideways (later axes stay put): no spherical
        // shoulder, so the reversed chain has no spherical wrist.
        let mut bad = panda();
        bad.p[2].x += 1e-6;
        bad.p[3].x -= 1e-6;
        assert!(Ik7LastLocked::new(&bad).is_none());
        // axis 6 moved 1 µm off axis 5: reversed axes 1, 2 do not meet.
        let mut bad = panda();
        bad.p[5].x += 1e-6;
        bad.p[6].x -= 1e-6;
        assert!(Ik7LastLocked::new(&bad).is_none());
        // sliding a point along its own axis changes nothing
        let mut ok = panda();
        ok.p[2].z += 0.05;
        ok.p[3].z -= 0.05;
        assert!(Ik7LastLocked::new(&ok).is_some());
    }

    #[test]
    fn trig_range_matches_brute_force() {
        let mut g = rng(22);
        for _ in 0..500 {
            let (a, b) = (g.random_range(-2.0..2.0), g.random_range(-2.0..2.0));
            let lo = g.random_range(-7.0..7.0);
            let hi = lo + g.random_range(0.0..7.0);
            let (mn, mx) = trig_range(a, b, lo, hi);
            let (mut bmn, mut bmx) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..=20_000 {
                let q = lo + (hi - lo) * k as f64 / 20_000.0;
                let v = a * q.cos() + b * q.sin();
                bmn = bmn.min(v);
                bmx = bmx.max(v);
            }
            assert!(mn <= bmn + 1e-12 && mx >= bmx - 1e-12);
            assert!(bmn - mn < 1e-6 && mx - bmx < 1e-6, "{a} {b} {lo} {hi}");
        }
    }

    #[test]
    fn panda_solve_at_roundtrip() {
        let poe = panda();
        let ik = Ik7LastLocked::new(&poe).expect("Panda");
        let mut g = rng(23);
        let n = 10_000;
        let (mut found, mut worst_p, mut worst_r, mut sum, mut maxn) = (0, 0.0f64, 0.0f64, 0, 0);
        let mut worst_dq_found = 0.0f64;
        let mut out = [[0.0; 7]; MAX_SOLUTIONS];
        for _ in 0..n {
            let q = rand_in_limits(&mut g, &PANDA_LIMITS);
            let pose = poe.fk(&q);
            let m = ik.solve_at(pose.0, pose.1, q[6], &mut out);
            sum += m;
            maxn = maxn.max(m);
            let mut best = f64::INFINITY;
            for s in &out[..m] {
                assert_eq!(s[6], q[6]);
                for &v in &s[..6] {
                    assert!(v > -PI && v <= PI);
                }
                let (ep, er) = pose_error(poe.fk(s), pose);
                worst_p = worst_p.max(ep);
                worst_r = worst_r.max(er);
                let dq = s
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| wrap_angle(a - b).abs())
                    .fold(0.0, f64::max);
                best = best.min(dq);
            }
            if best < 1e-6 {
                found += 1;
                worst_dq_found = worst_dq_found.max(best);
            }
        }
        eprintln!(
            "Panda solve_at: original found {found}/{n} (worst joint diff {worst_dq_found:.2e}), \
             worst pose error pos {worst_p:.3e} m rot {worst_r:.3e}, mean #sol {:.2}, max {maxn}",
            sum as f64 / n as f64
        );
        assert!(found * 100 >= n * 99, "{found}/{n}");
        assert!(worst_p <= POSE_TOL && worst_r <= POSE_TOL);
    }

    #[test]
    fn panda_reach_test_loses_nothing() {
        // The shoulder–wrist rejection must only drop samples the full solve
        // would find nothing for: compare with it switched off, at random q7
        // (mostly not the generating one) on reachable and random poses.
        let poe = panda();
        let ik = Ik7LastLocked::new(&poe).expect("Panda");
        let mut g = rng(24);
        let (mut a, mut b) = ([[0.0; 7]; MAX_SOLUTIONS], [[0.0; 7]; MAX_SOLUTIONS]);
        let (mut rejected, mut total) = (0, 0);
        for i in 0..20_000 {
            let (r, t) = if i % 2 == 0 {
                poe.fk(&rand_in_limits(&mut g, &PANDA_LIMITS))
            } else {
                let r = DMat3::from_quat(
                    glam::DQuat::from_scaled_axis(rand_vec(&mut g) * PI).normalize(),
                );
                (r, rand_vec(&mut g))
            };
            let q7 = g.random_range(-PI..PI);
            let na = ik.solve_at_impl(r, t, q7, true, &mut a);
            let nb = ik.solve_at_impl(r, t, q7, false, &mut b);
            assert_eq!(na, nb, "pose {i}");
            total += nb;
            let ctx = ik.pose_ctx(r, t);
            let w = ik.reach_window((-PI, PI)).expect("window");
            let d2 = ctx.f0 + ctx.fc * q7.cos() + ctx.fs * q7.sin();
            rejected += (d2 < w.0 || d2 > w.1) as usize;
        }
        eprintln!("reach test: {rejected}/20000 samples rejected early, {total} solutions");
        assert!(rejected > 1000 && total > 1000);
    }
}
