//! The sweep of the locked q7 of [`Ik7LastLocked`] over its limits, with the folds of the q7
//! parametrisation, where two branches meet between two samples.

use super::seven::{Ik7LastLocked, PoseCtx};
use super::six::{ArmDiscriminants, LimitArcs, fit_limits};
use glam::{DMat3, DVec3};

impl Ik7LastLocked {
    /// Sweeps q7 over `[lo, hi]` at `step` (both ends included; the last
    /// interval may be shorter) and calls `out` for every solution whose
    /// joints all lie within `limits` after moving each angle by 0 or ±2π
    /// into its interval (the first of `x, x + 2π, x − 2π` that fits).
    /// Returns the number of reported solutions; 0 for an empty range or a
    /// non-positive step.
    ///
    /// With `folds`, the points where two branches meet are added: there
    /// the q7 parametrisation of the self-motion turns back (Panda: q5 ≈
    /// ±π/2), so a branch may lie within the limits for less than a step,
    /// between two samples, ending at the fold. Between two samples where
    /// an arm discriminant ([`Ik6::arm_discriminants`]) changes sign, its
    /// zero is found to [`FOLD_TOL`] and the solutions there, on the side
    /// where they exist, are reported too; so are the solutions where a
    /// discriminant negative at two samples rises above zero between them
    /// (two folds within one step), looked for where the parabola through
    /// three samples' values says so. Branches that enter and leave the
    /// limits within one step stay unseen; a finer step is the remedy.
    ///
    /// The reported angles are the shifted ones; each solution is verified
    /// like in [`Self::solve_at`]. Samples whose shoulder–wrist distance
    /// cannot be produced by any q4 within `limits[3]` are skipped before
    /// the 6R solve, and the 6R solve drops a branch as soon as one of its
    /// joints is out of limits ([`Ik6::solve_limited`]); no allocation.
    ///
    /// [`Ik6::arm_discriminants`]: super::Ik6::arm_discriminants
    /// [`Ik6::solve_limited`]: super::Ik6::solve_limited
    #[allow(clippy::too_many_arguments)]
    pub fn solve_sampled(
        &self,
        r: DMat3,
        t: DVec3,
        lo: f64,
        hi: f64,
        step: f64,
        limits: &[(f64, f64); 7],
        folds: bool,
        out: &mut impl FnMut([f64; 7]),
    ) -> usize {
        if !(step > 0.0 && lo <= hi && lo.is_finite() && hi.is_finite()) {
            return 0;
        }
        let sweep = Sweep {
            ik: self,
            ctx: self.pose_ctx(r, t),
            r,
            t,
            win: self.reach_window(limits[3]),
            rev: LimitArcs::new(&std::array::from_fn(|i| limits[5 - i])),
            limits,
        };
        let mut count = 0;
        let mut emit = |q: [f64; 7]| {
            count += 1;
            out(q);
        };
        // The last two samples' discriminants: each interval is checked for
        // single folds when it is complete, and for pairs with a third
        // sample (the one before, or for the first interval the one after).
        let (mut older, mut last): (Option<Sample>, Option<Sample>) = (None, None);
        for (k, q7) in q7_grid(lo, hi, step).enumerate() {
            let sc = q7.sin_cos();
            sweep.solve_sc(q7, sc, &mut emit);
            if !folds {
                continue;
            }
            let c = (q7, sweep.discriminants_sc(sc));
            if let Some(b) = last {
                sweep.sign_changes(b, c, &mut emit);
                if let Some(a) = older {
                    sweep.fold_pairs(b, c, a, &mut emit);
                    if k == 2 {
                        sweep.fold_pairs(a, b, c, &mut emit);
                    }
                }
            }
            (older, last) = (last, Some(c));
        }
        count
    }
}

/// The samples `lo, lo + step, …` up to `hi`, plus `hi` itself unless the
/// regular grid already lands on it (within 1e-9 step); empty for a
/// non-positive step or `lo > hi`. Computed as `lo + k·step` rather than by
/// accumulation so the samples do not drift.
fn q7_grid(lo: f64, hi: f64, step: f64) -> impl Iterator<Item = f64> {
    let ok = step > 0.0 && lo <= hi && lo.is_finite() && hi.is_finite();
    let n_int = if ok { ((hi - lo) / step).floor() } else { -1.0 };
    let extra = ok && hi - (lo + n_int * step) > 1e-9 * step;
    let n = (n_int + 1.0) as usize + extra as usize;
    (0..n).map(move |k| {
        if k as f64 > n_int {
            hi
        } else {
            lo + k as f64 * step
        }
    })
}

/// How closely [`Ik7LastLocked::solve_sampled`] locates a fold (rad of q7).
/// The solutions are taken on the side where they exist, so the two that
/// meet there differ by about the square root of this.
pub const FOLD_TOL: f64 = 1e-12;

/// Most evaluations spent locating one fold.
const FOLD_ITERS: usize = 100;

/// Most parabolic steps spent looking for a pair of folds in one interval.
const RISE_ITERS: usize = 4;

/// A sample of q7 and the arm's discriminants there.
type Sample = (f64, ArmDiscriminants);

/// Whether the solutions a discriminant belongs to exist.
fn exists(g: f64) -> bool {
    g >= 0.0
}

/// The second discriminant on the first one's solution `e`, −∞ where the
/// first one's solutions do not exist.
fn second(e: usize) -> impl Fn(ArmDiscriminants) -> f64 {
    move |d| {
        if exists(d.first) {
            d.second[e]
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// The vertex `(x, y)` of the parabola through three points with distinct
/// abscissae, if it opens downward.
fn parabola_top(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Option<(f64, f64)> {
    // Newton form: y = a.1 + d1 (x − a.0) + d2 (x − a.0)(x − b.0).
    let d1 = (b.1 - a.1) / (b.0 - a.0);
    let d2 = ((c.1 - b.1) / (c.0 - b.0) - d1) / (c.0 - a.0);
    if d2.is_nan() || d2 >= 0.0 {
        return None;
    }
    let x = 0.5 * (a.0 + b.0) - 0.5 * d1 / d2;
    let y = a.1 + d1 * (x - a.0) + d2 * (x - a.0) * (x - b.0);
    (x.is_finite() && y.is_finite()).then_some((x, y))
}

/// One pose's sweep of q7 in [`Ik7LastLocked::solve_sampled`].
struct Sweep<'a> {
    ik: &'a Ik7LastLocked,
    ctx: PoseCtx,
    r: DMat3,
    t: DVec3,
    win: Option<(f64, f64)>,
    rev: LimitArcs,
    limits: &'a [(f64, f64); 7],
}

impl Sweep<'_> {
    /// Reports the in-limit solutions at `q7` (none when the elbow cannot
    /// produce the shoulder–wrist distance), angles shifted into the limits.
    fn solve(&self, q7: f64, emit: &mut impl FnMut([f64; 7])) {
        self.solve_sc(q7, q7.sin_cos(), emit);
    }

    /// [`Self::solve`] with `q7`'s sine and cosine given.
    fn solve_sc(&self, q7: f64, (s, c): (f64, f64), emit: &mut impl FnMut([f64; 7])) {
        let Some(q7_in) = fit_limits(q7, self.limits[6]) else {
            return;
        };
        if self.win.is_some_and(|w| {
            let d2 = self.ctx.f0 + self.ctx.fc * c + self.ctx.fs * s;
            d2 < w.0 || d2 > w.1
        }) {
            return;
        }
        // `sample` returns q1…q6 already moved into the limits.
        self.ik.sample(
            &self.ctx,
            self.r,
            self.t,
            (q7, s, c),
            Some(&self.rev),
            |mut q| {
                q[6] = q7_in;
                emit(q);
            },
        );
    }

    fn discriminants(&self, q7: f64) -> ArmDiscriminants {
        self.discriminants_sc(q7.sin_cos())
    }

    fn discriminants_sc(&self, (s, c): (f64, f64)) -> ArmDiscriminants {
        let ctx = &self.ctx;
        self.ik
            .ik
            .arm_discriminants_at(ctx.x0 + c * ctx.xc + s * ctx.xs)
    }

    /// Reports the solutions at each fold between samples `a` and `b`: where
    /// the first discriminant changes sign, and where the second one does
    /// between the first one's zero (or `a`) and the sample where the first
    /// one's solutions exist.
    fn sign_changes(&self, a: Sample, b: Sample, emit: &mut impl FnMut([f64; 7])) {
        let (da, db) = (a.1, b.1);
        if exists(da.first) != exists(db.first) {
            let q7 = self.fold((a.0, da.first), (b.0, db.first), |d| d.first);
            self.solve(q7, emit);
            let end = if exists(da.first) { a } else { b };
            self.second_sign_changes(end, (q7, self.discriminants(q7)), emit);
        } else if exists(da.first) {
            self.second_sign_changes(a, b, emit);
        }
    }

    /// [`Self::sign_changes`] of the second discriminant, where the first
    /// one's solutions exist at `a` and `b`.
    fn second_sign_changes(&self, a: Sample, b: Sample, emit: &mut impl FnMut([f64; 7])) {
        for e in 0..2 {
            if exists(a.1.second[e]) != exists(b.1.second[e]) && self.within(e, &[a, b]) {
                let q7 = self.fold((a.0, a.1.second[e]), (b.0, b.1.second[e]), second(e));
                self.solve(q7, emit);
            }
        }
    }

    /// Reports the solutions at the top of a discriminant that is negative
    /// at `a` and `b` but may rise above zero between them (two folds within
    /// one step): where the parabola through `a`, `b` and `third` has a
    /// non-negative top between them, successive parabolic steps look for
    /// a non-negative value.
    fn fold_pairs(&self, a: Sample, b: Sample, third: Sample, emit: &mut impl FnMut([f64; 7])) {
        let first = |d: ArmDiscriminants| d.first;
        let mut look = |g: &dyn Fn(ArmDiscriminants) -> f64| {
            let pts = [a, b, third].map(|(q, d)| (q, g(d)));
            if !(pts[0].1 < 0.0 && pts[1].1 < 0.0 && pts[2].1.is_finite()) {
                return;
            }
            if let Some(q7) = self.rise(pts, g) {
                self.solve(q7, emit);
            }
        };
        look(&first);
        if exists(a.1.first) && exists(b.1.first) && exists(third.1.first) {
            for e in 0..2 {
                if self.within(e, &[a, b]) {
                    look(&second(e));
                }
            }
        }
    }

    /// Whether the first subproblem's solution `e` may be within its
    /// joint's limits at one of `samples`: a branch whose elbow (Panda) is
    /// out of range on both sides of a step is not looked at.
    fn within(&self, e: usize, samples: &[Sample]) -> bool {
        let j = self.ik.ik.first_joint();
        samples
            .iter()
            .any(|(_, d)| exists(d.first) && self.rev.may_hold(j, d.first_angles[e]))
    }

    /// A point between the first two of `pts` (both negative) where
    /// `g ≥ 0`, searched by at most [`RISE_ITERS`] parabolic steps from the
    /// parabola through `pts`, while the parabolas predict a non-negative
    /// top within the bracket.
    fn rise(&self, pts: [(f64, f64); 3], g: &dyn Fn(ArmDiscriminants) -> f64) -> Option<f64> {
        // `l` and `h` bracket the search; `m` is the third point of the
        // parabola, outside the bracket at first, then its best point.
        let [mut l, mut h, mut m] = pts;
        for _ in 0..RISE_ITERS {
            let (v, top) = parabola_top(l, m, h)?;
            if !(v > l.0 && v < h.0 && top >= 0.0) {
                return None;
            }
            let gv = g(self.discriminants(v));
            if exists(gv) {
                return Some(v);
            }
            let inside = m.0 > l.0 && m.0 < h.0;
            let below = if inside && m.0 < v { m } else { l };
            let above = if inside && m.0 > v { m } else { h };
            if !(gv > below.1 && gv > above.1) {
                return None;
            }
            (l, m, h) = (below, (v, gv), above);
        }
        None
    }

    /// The zero of `g(discriminants(q7))` between `a` and `b`, whose values
    /// differ in sign (≥ 0 counting as positive), to [`FOLD_TOL`], on its
    /// non-negative side: the Illinois variant of regula falsi, halving the
    /// interval where a value is not finite.
    fn fold(
        &self,
        (mut a, mut ga): (f64, f64),
        (mut b, mut gb): (f64, f64),
        g: impl Fn(ArmDiscriminants) -> f64,
    ) -> f64 {
        let mut kept = 0i8;
        for _ in 0..FOLD_ITERS {
            if (b - a).abs() <= FOLD_TOL {
                break;
            }
            let secant = b - gb * (b - a) / (gb - ga);
            let m = if secant.is_finite() && (secant - a) * (secant - b) < 0.0 {
                secant
            } else {
                0.5 * (a + b)
            };
            let gm = g(self.discriminants(m));
            if exists(gm) == exists(gb) {
                (b, gb) = (m, gm);
                if kept == -1 {
                    ga *= 0.5;
                }
                kept = -1;
            } else {
                (a, ga) = (m, gm);
                if kept == 1 {
                    gb *= 0.5;
                }
                kept = 1;
            }
        }
        if exists(ga) { a } else { b }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::ik::fixtures::*;
    use crate::robot::ik::{MAX_SOLUTIONS, POSE_TOL, Poe7, pose_error, rot, wrap_angle};
    use std::f64::consts::PI;

    /// Damped-free Newton on joints 1…6 with q7 held, using the geometric
    /// Jacobian; an independent numerical reference for the sampled test.
    /// Returns false if it does not converge to 1e-13.
    fn newton6(poe: &Poe7, q: &mut [f64; 7], target: (DMat3, DVec3)) -> bool {
        for _ in 0..40 {
            let (rc, tc) = poe.fk(q);
            let rot_err = glam::DQuat::from_mat3(&(target.0 * rc.transpose())).to_scaled_axis();
            let e = [target.1 - tc, rot_err];
            if e[0].length() + e[1].length() < 1e-13 {
                return true;
            }
            // columns [ω × (t − a); ω] for joints 1…6
            let mut a = [[0.0f64; 7]; 6];
            let (mut r, mut pt) = (DMat3::IDENTITY, poe.p[0]);
            for i in 0..6 {
                let w = r * poe.h[i];
                let v = w.cross(tc - pt);
                for k in 0..3 {
                    a[k][i] = v[k];
                    a[k + 3][i] = w[k];
                }
                r *= rot(poe.h[i], q[i]);
                pt += r * poe.p[i + 1];
            }
            for k in 0..3 {
                a[k][6] = e[0][k];
                a[k + 3][6] = e[1][k];
            }
            for c in 0..6 {
                let piv = (c..6)
                    .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
                    .expect("rows");
                a.swap(piv, c);
                if a[c][c].abs() < 1e-12 {
                    return false;
                }
                let pivot = a[c];
                for row in &mut a[c + 1..] {
                    let f = row[c] / pivot[c];
                    for (x, pv) in row[c..].iter_mut().zip(&pivot[c..]) {
                        *x -= f * pv;
                    }
                }
            }
            let mut dx = [0.0; 6];
            for c in (0..6).rev() {
                let s: f64 = (c + 1..6).map(|k| a[c][k] * dx[k]).sum();
                dx[c] = (a[c][6] - s) / a[c][c];
            }
            for (qi, d) in q.iter_mut().zip(dx) {
                *qi += d;
            }
        }
        false
    }

    /// Follows the self-motion from `q` to joint-7 value `q7` in small steps
    /// with Newton; `None` if the branch ends (a fold of the q7
    /// parametrisation) or a step jumps (ambiguous branch).
    fn continue_to(poe: &Poe7, q: [f64; 7], q7: f64) -> Option<[f64; 7]> {
        let target = poe.fk(&q);
        let n = ((q7 - q[6]).abs() / 0.002).ceil().max(1.0) as usize;
        let mut x = q;
        for k in 1..=n {
            let prev = x;
            x[6] = q[6] + (q7 - q[6]) * k as f64 / n as f64;
            if !newton6(poe, &mut x, target) {
                return None;
            }
            if x.iter().zip(&prev).any(|(a, b)| (a - b).abs() > 0.05) {
                return None;
            }
        }
        Some(x)
    }

    /// Follows the self-motion from `q` to joint-7 value `q7` through the
    /// solver's own solution sets (nearest solution, substeps halved where
    /// it jumps), so it gets right up to a fold, where Newton's steps fail;
    /// `None` when the branch ends first.
    fn track_to(
        ik: &Ik7LastLocked,
        (r, t): (DMat3, DVec3),
        q: [f64; 7],
        q7: f64,
    ) -> Option<[f64; 7]> {
        let dir = (q7 - q[6]).signum();
        let (mut cur, mut h) = (q, 0.004);
        let mut sols = [[0.0; 7]; MAX_SOLUTIONS];
        while (q7 - cur[6]) * dir > 0.0 {
            let next = if (q7 - cur[6]) * dir <= h {
                q7
            } else {
                cur[6] + dir * h
            };
            let n = ik.solve_at(r, t, next, &mut sols);
            let dist = |s: &[f64; 7]| {
                (0..6)
                    .map(|k| wrap_angle(s[k] - cur[k]).abs())
                    .fold(0.0, f64::max)
            };
            match sols[..n].iter().min_by(|a, b| dist(a).total_cmp(&dist(b))) {
                Some(s) if dist(s) <= 0.02 => {
                    cur = *s;
                    h = (2.0 * h).min(0.004);
                }
                _ => {
                    h *= 0.5;
                    if h < 1e-9 {
                        return None;
                    }
                }
            }
        }
        Some(cur)
    }

    #[test]
    fn panda_solve_sampled() {
        // Two criteria, both at the grid sample nearest to the original q7:
        // * literal: some solution within 0.05 rad in q7 and 0.2 rad in every
        //   joint of the original. This cannot hold near the folds of the q7
        //   parametrisation (q5 ≈ ±π/2 puts the shoulder–wrist line in the
        //   plane of axes 5 and 6; q2 ≈ 0 aligns axes 1 and 3): there joints
        //   1…6 are singular, the self-motion turns back in q7 and nearby
        //   samples have no nearby solution (checked by Newton). Its rate is
        //   only asserted against a regression floor.
        // * completeness: whenever the self-motion through the original can
        //   be continued (Newton, small steps) to that sample within limits,
        //   the continued solution must be among the returned ones (1e-5 per
        //   joint: near the folds a 1e-13 pose residual leaves ~1e-6 in the
        //   joints of either solver).
        let poe = panda();
        let ik = Ik7LastLocked::new(&poe).expect("Panda");
        let lim = PANDA_LIMITS;
        let (lo, hi, step) = (lim[6].0, lim[6].1, 0.1);
        let grid: Vec<f64> = q7_grid(lo, hi, step).collect();
        let mut g = rng(25);
        let n = 10_000;
        let (mut near, mut worst_p, mut worst_r, mut total) = (0, 0.0f64, 0.0f64, 0);
        let (mut cont, mut cont_found) = (0, 0);
        let mut sols = Vec::with_capacity(256);
        for _ in 0..n {
            let q = rand_in_limits(&mut g, &lim);
            let pose = poe.fk(&q);
            sols.clear();
            let m = ik.solve_sampled(pose.0, pose.1, lo, hi, step, &lim, false, &mut |s| {
                sols.push(s)
            });
            assert_eq!(m, sols.len());
            total += m;
            let mut hit = false;
            for s in &sols {
                for (v, l) in s.iter().zip(&lim) {
                    assert!(*v >= l.0 && *v <= l.1, "{s:?}");
                }
                let (ep, er) = pose_error(poe.fk(s), pose);
                worst_p = worst_p.max(ep);
                worst_r = worst_r.max(er);
                hit |= (s[6] - q[6]).abs() <= 0.5 * step + 1e-12
                    && s.iter().zip(&q).all(|(a, b)| wrap_angle(a - b).abs() < 0.2);
            }
            near += hit as usize;
            let q7s = grid
                .iter()
                .copied()
                .min_by(|a, b| (a - q[6]).abs().total_cmp(&(b - q[6]).abs()))
                .expect("grid");
            if let Some(c) = continue_to(&poe, q, q7s)
                && c.iter()
                    .zip(&lim)
                    .all(|(v, l)| fit_limits(*v, *l).is_some())
            {
                cont += 1;
                cont_found += sols.iter().any(|s| {
                    s.iter()
                        .zip(&c)
                        .all(|(a, b)| wrap_angle(a - b).abs() < 1e-5)
                }) as usize;
            }
        }
        eprintln!(
            "Panda solve_sampled step {step}: literal criterion {near}/{n}; continuation to the \
             nearest sample exists (in limits) for {cont}, found {cont_found}/{cont}; \
             worst pose error pos {worst_p:.3e} m rot {worst_r:.3e}; mean #sol/pose {:.1}",
            total as f64 / n as f64
        );
        assert!(worst_p <= POSE_TOL && worst_r <= POSE_TOL);
        assert!(cont * 10 >= n * 8, "continuation only {cont}");
        assert!(cont_found * 100 >= cont * 99, "{cont_found}/{cont}");
        assert!(near * 100 >= n * 70, "literal criterion {near}/{n}");
    }

    #[test]
    fn folds_extend_the_grid_sets() {
        // With the folds, every grid solution is still reported (in the same
        // order among themselves), and each added one is a verified, in-limit
        // solution at a q7 strictly between two grid samples. Over seeded
        // poses the folds must add solutions, most of them in pairs that
        // nearly meet, and must find the original's branch where the grid
        // alone has no sample on it.
        let poe = panda();
        let ik = Ik7LastLocked::new(&poe).expect("Panda");
        let lim = PANDA_LIMITS;
        let (lo, hi, step) = (lim[6].0, lim[6].1, 0.1);
        let grid: Vec<f64> = q7_grid(lo, hi, step).collect();
        let mut g = rng(27);
        let (mut added, mut meeting, mut own_branch_only_at_a_fold) = (0, 0, 0);
        for _ in 0..2_000 {
            let q = rand_in_limits(&mut g, &lim);
            let (r, t) = poe.fk(&q);
            let (mut plain, mut full) = (Vec::new(), Vec::new());
            ik.solve_sampled(r, t, lo, hi, step, &lim, false, &mut |s| plain.push(s));
            let n = ik.solve_sampled(r, t, lo, hi, step, &lim, true, &mut |s| full.push(s));
            assert_eq!(n, full.len());
            let on_grid: Vec<_> = full
                .iter()
                .filter(|s| grid.contains(&s[6]))
                .copied()
                .collect();
            assert_eq!(on_grid, plain, "the grid part changed");
            let extra: Vec<_> = full.iter().filter(|s| !grid.contains(&s[6])).collect();
            for s in &extra {
                added += 1;
                assert!(s[6] > lo && s[6] < hi);
                for (v, l) in s.iter().zip(&lim) {
                    assert!(*v >= l.0 && *v <= l.1, "{s:?}");
                }
                let (ep, er) = pose_error(poe.fk(*s), (r, t));
                assert!(ep <= POSE_TOL && er <= POSE_TOL, "{ep} {er}");
                let partner = extra.iter().any(|o| {
                    o[6] == s[6] && o != s && (0..6).all(|k| wrap_angle(o[k] - s[k]).abs() < 1e-4)
                });
                meeting += partner as usize;
            }
            // The original's branch tracked to each added q7 within a step;
            // found there when the grid misses it.
            let on_own_branch = |s: &[f64; 7]| {
                track_to(&ik, (r, t), q, s[6])
                    .is_some_and(|c| c.iter().zip(s).all(|(a, b)| wrap_angle(a - b).abs() < 1e-6))
            };
            let near_grid = plain
                .iter()
                .any(|s| (s[6] - q[6]).abs() <= step && on_own_branch(s));
            if !near_grid
                && extra
                    .iter()
                    .any(|s| (s[6] - q[6]).abs() < step && on_own_branch(s))
            {
                own_branch_only_at_a_fold += 1;
            }
        }
        eprintln!(
            "folds: {added} added, {meeting} beside their partner; the original's branch only at a fold for {own_branch_only_at_a_fold}"
        );
        assert!(added > 1_000);
        assert!(2 * meeting > added, "{meeting} of {added} in meeting pairs");
        assert!(own_branch_only_at_a_fold > 20);
    }

    #[test]
    fn solve_sampled_grid_and_limits() {
        let v: Vec<f64> = q7_grid(-1.0, 1.05, 0.5).collect();
        assert_eq!(v, [-1.0, -0.5, 0.0, 0.5, 1.0, 1.05]);
        let v: Vec<f64> = q7_grid(-1.0, 1.0, 0.5).collect();
        assert_eq!(v, [-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(q7_grid(0.7, 0.7, 0.1).collect::<Vec<_>>(), [0.7]);
        assert_eq!(q7_grid(1.0, 0.0, 0.1).count(), 0);
        assert_eq!(q7_grid(0.0, 1.0, 0.0).count(), 0);
        assert_eq!(q7_grid(0.0, 1.0, f64::NAN).count(), 0);
        let lim = PANDA_LIMITS[6];
        assert_eq!(q7_grid(lim.0, lim.1, 0.1).count(), 59);
        assert_eq!(q7_grid(lim.0, lim.1, 0.25).count(), 25);

        let poe = panda();
        let ik = Ik7LastLocked::new(&poe).expect("Panda");
        let wide = [(-10.0, 10.0); 7];
        let (r, t) = poe.fk(&[0.3, -0.5, 0.4, -2.0, 0.2, 1.8, 0.7]);
        let mut never = |_s: [f64; 7]| panic!("no call expected");
        assert_eq!(
            ik.solve_sampled(r, t, 1.0, 0.0, 0.1, &wide, true, &mut never),
            0
        );
        assert_eq!(
            ik.solve_sampled(r, t, 0.0, 1.0, 0.0, &wide, true, &mut never),
            0
        );
        // Single sample when lo == hi. q6 = 3.5 > π is returned as 3.5 − 2π
        // by the solver and must be shifted back into the Panda's limits.
        let q = [0.3, -0.5, 0.4, -2.0, 0.2, 3.5, 0.7];
        let (r, t) = poe.fk(&q);
        let mut got = Vec::new();
        ik.solve_sampled(r, t, 0.7, 0.7, 0.1, &PANDA_LIMITS, false, &mut |s| {
            got.push(s)
        });
        assert!(
            got.iter()
                .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6))
        );
        // the same pose with q6 limited to (−π, π] loses that solution
        let mut lim2 = PANDA_LIMITS;
        lim2[5] = (-0.0175, PI);
        let mut got2 = Vec::new();
        ik.solve_sampled(r, t, 0.7, 0.7, 0.1, &lim2, false, &mut |s| got2.push(s));
        assert!(got2.len() < got.len());
    }
}
