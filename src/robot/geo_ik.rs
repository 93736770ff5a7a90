//! Closed-form inverse kinematics by subproblem decomposition.
//!
//! This follows the geometric approach of IK-Geo (Elias & Wen, 2022): a
//! serial chain of revolute joints is written in product-of-exponentials
//! (POE) form, and for kinematic families with enough intersecting or
//! parallel axes the inverse kinematics reduces to a short sequence of
//! canonical geometric subproblems, each solvable in closed form with a
//! handful of dot/cross products and one or two `atan2` calls.
//!
//! Everything on the solving path is allocation-free: solutions are returned
//! in small fixed arrays with a count, so the solvers can be called from a
//! sampling loop (e.g. a 7R arm with one joint swept over a grid) at a rate of
//! hundreds of thousands of poses per second.
//!
//! # Conventions
//!
//! A chain of `N` revolute joints in its zero configuration is described by
//! unit axes `h[i]` and offsets, all expressed in the base frame (see
//! [`Poe`]). Angles are radians, lengths are whatever unit the offsets use
//! (metres in the tests). `rot(k, θ)` is the right-handed rotation about the
//! unit vector `k` by `θ`.
//!
//! # Supported 6R families
//!
//! [`solve6`] handles chains with a spherical wrist (axes 4, 5, 6 meet at one
//! point) and either
//! * [`Family::Parallel23`]: axes 2 and 3 parallel (JACO2 6-DoF spherical
//!   wrist, Puma, many industrial arms), or
//! * [`Family::Intersect12`]: axes 1 and 2 intersect (PR2-like shoulder with
//!   the upper-arm roll locked, Puma).
//!
//! Anything else makes [`classify`] return `None`, so that the caller can fall
//! back to a numerical solver.
//!
//! 7R arms are handled by locking one joint ([`fold`]) and solving the
//! resulting 6R chain ([`solve7_sampled`]); the caller samples the locked
//! angle over a grid. Arms whose spherical group is at the *shoulder*
//! (Franka Panda: axes 1–3 meet, 5 and 6 intersect, 7 offset) are solved
//! with the last joint locked by reading joints 6…1 backwards ([`reverse`],
//! [`Ik7LastLocked`]), prepared once and swept over q7 with
//! [`Ik7LastLocked::solve_sampled`], which can add the folds of the q7
//! parametrisation that lie between two samples, found from the arm's
//! subproblem discriminants ([`Ik6::arm_discriminants`]).
//!
//! # Subproblems
//!
//! * [`sp1`]: `rot(k,θ) p1 = p2`, one angle (least squares if unreachable),
//! * [`sp2`]: `rot(k1,θ1) p1 = rot(k2,θ2) p2`, up to 2 pairs,
//! * [`sp3`]: `‖rot(k,θ) p1 − p2‖ = d`, up to 2 angles,
//! * [`sp4`]: `hᵀ rot(k,θ) p = d`, up to 2 angles,
//! * [`sp5`]: `p0 + rot(k1,θ1) p1 = rot(k2,θ2)(p2 + rot(k3,θ3) p3)`, up to 4
//!   triples via a quartic (not used by the 6R families here, provided for
//!   other decompositions).

use glam::{DMat2, DMat3, DVec2, DVec3};
use std::f64::consts::{PI, TAU};

/// Tolerance for geometric classification: axes are parallel when
/// `|h_a × h_b|` is below it, and intersect when the common perpendicular is
/// shorter than it (in the length unit of the chain).
pub const GEOM_TOL: f64 = 1e-9;

/// Maximum pose error for a candidate to be returned by the 6R solvers:
/// position error (length unit) and rotation error (Frobenius norm of the
/// difference of rotation matrices) must both be at most this.
pub const POSE_TOL: f64 = 1e-9;

/// Relative tolerance used only to raise the least-squares flag of a
/// subproblem; it does not change the returned angles.
const LS_TOL: f64 = 1e-9;

/// Two candidate solutions closer than this (per joint, after wrapping) are
/// treated as one; duplicates appear when a subproblem sits exactly on the
/// boundary between two and zero solutions.
const DEDUP_TOL: f64 = 1e-8;

/// Maximum number of solutions the 6R solvers can return.
pub const MAX_SOLUTIONS: usize = 16;

/// Wraps an angle into `(−π, π]`.
///
/// Solvers return wrapped angles so that solutions are unique
/// representatives and can be compared joint by joint.
#[inline]
pub fn wrap_angle(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(TAU) - PI;
    if y <= -PI { y + TAU } else { y }
}

/// Rotation matrix about a unit axis (Rodrigues). A thin wrapper so the
/// convention `rot(k, θ)` of the module doc reads the same in code.
#[inline]
pub fn rot(k: DVec3, theta: f64) -> DMat3 {
    DMat3::from_axis_angle(k, theta)
}

/// A small fixed-capacity list of subproblem solutions.
///
/// Subproblems have at most two solutions (four for SP5); a fixed array with
/// a count keeps them allocation-free. `ls` is set when the equation had no
/// exact solution and the returned values are least-squares minimisers.
#[derive(Clone, Copy, Debug)]
pub struct Sols<T: Copy, const M: usize> {
    vals: [T; M],
    n: usize,
    /// True when the solutions are least-squares rather than exact.
    pub ls: bool,
}

impl<T: Copy + Default, const M: usize> Sols<T, M> {
    fn new() -> Self {
        Self {
            vals: [T::default(); M],
            n: 0,
            ls: false,
        }
    }

    #[inline]
    fn push(&mut self, v: T) {
        if self.n < M {
            self.vals[self.n] = v;
            self.n += 1;
        }
    }

    /// The valid solutions.
    #[inline]
    pub fn as_slice(&self) -> &[T] {
        &self.vals[..self.n]
    }

    /// Number of solutions.
    #[inline]
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when there are no solutions (only for degenerate inputs, such as
    /// parallel axes in SP2).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

// ---------------------------------------------------------------------------
// Subproblems
// ---------------------------------------------------------------------------

/// An angle kept as its sine and cosine: the subproblems produce these
/// without trigonometric calls, the rotations are built from them
/// ([`rot_sc`]) and the joint limits tested on them ([`LimitArcs`]), so the
/// 6R hot path calls `atan2` only for the solutions it returns.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sc {
    pub s: f64,
    pub c: f64,
}

impl Sc {
    /// The zero angle.
    pub const ZERO: Sc = Sc { s: 0.0, c: 1.0 };

    /// The angle, in `(−π, π]`.
    #[inline]
    pub fn angle(self) -> f64 {
        let a = self.s.atan2(self.c);
        if a <= -PI { a + TAU } else { a }
    }

    /// `(y, x)` scaled to the unit circle; the zero angle for the origin
    /// (as `atan2(0, 0) = 0`). A plain square root, not `hypot`: the inputs
    /// are products of lengths, far from overflow, and `hypot` cost a sixth
    /// of the Panda's solve.
    #[inline]
    fn of(y: f64, x: f64) -> Sc {
        let r = (x * x + y * y).sqrt();
        if r > 0.0 {
            let inv = 1.0 / r;
            Sc {
                s: y * inv,
                c: x * inv,
            }
        } else {
            Sc::ZERO
        }
    }
}

/// Subproblem 1: find `θ` with `rot(k, θ) p1 = p2`.
///
/// Always returns one angle: the exact solution when it exists, otherwise the
/// least-squares minimiser of `‖rot(k, θ) p1 − p2‖` (the angle between the
/// projections of `p1` and `p2` on the plane normal to `k`). The flag is true
/// in the least-squares case. `k` must be a unit vector.
#[inline]
pub fn sp1(p1: DVec3, p2: DVec3, k: DVec3) -> (f64, bool) {
    let (a, ls) = sp1_sc(p1, p2, k);
    (a.angle(), ls)
}

/// [`sp1`] as sine and cosine.
#[inline]
pub fn sp1_sc(p1: DVec3, p2: DVec3, k: DVec3) -> (Sc, bool) {
    let kp1 = k.dot(p1);
    let kp2 = k.dot(p2);
    let n1 = (p1.length_squared() - kp1 * kp1).max(0.0).sqrt();
    let n2 = (p2.length_squared() - kp2 * kp2).max(0.0).sqrt();
    let tol = LS_TOL * (1.0 + n1.max(n2).max(kp1.abs()).max(kp2.abs()));
    let ls = (n1 - n2).abs() > tol || (kp1 - kp2).abs() > tol;
    (sp1_angle(p1, p2, k), ls)
}

/// The angle of [`sp1_sc`] without the least-squares flag, for the hot
/// paths that verify the finished solution instead (two square roots fewer).
#[inline(always)]
fn sp1_angle(p1: DVec3, p2: DVec3, k: DVec3) -> Sc {
    // cos-part: projections' dot product; sin-part: (k × p1) · p2.
    let x = p1.dot(p2) - k.dot(p1) * k.dot(p2);
    let y = k.dot(p1.cross(p2));
    Sc::of(y, x)
}

/// Subproblem 4: find `θ` with `hᵀ rot(k, θ) p = d`.
///
/// `rot(k, θ) p = k(kᵀp) + cos θ (p − k kᵀp) + sin θ (k × p)`, so the
/// equation is `A cos θ + B sin θ = C`, i.e. `cos(θ − φ) = C / ρ`. Up to two
/// solutions; when `|C| > ρ` the single least-squares angle (the extremum of
/// the left side closest to `d`) is returned with `ls` set. `k` must be unit;
/// `h` need not be (SP3 uses a non-unit `h`). When the left side does not
/// depend on `θ` (`ρ = 0`) one arbitrary angle, 0, is returned.
#[inline]
pub fn sp4(h: DVec3, p: DVec3, k: DVec3, d: f64) -> Sols<f64, 2> {
    angles(sp4_sc(h, p, k, d))
}

/// [`sp4`] as sines and cosines: `φ ± acos(C/ρ)` by the angle-sum formulas.
#[inline]
pub fn sp4_sc(h: DVec3, p: DVec3, k: DVec3, d: f64) -> Sols<Sc, 2> {
    let mut s = Sols::new();
    let (a, b, c) = sp4_terms(h, p, k, d);
    let rho2 = a * a + b * b;
    let scale2 = h.length_squared() * p.length_squared();
    if rho2 <= 1e-24 * scale2 || rho2 == 0.0 {
        s.ls = c.abs() > LS_TOL * (1.0 + scale2.sqrt());
        s.push(Sc::ZERO);
        return s;
    }
    let inv_rho = 1.0 / rho2.sqrt();
    let phi = Sc {
        s: b * inv_rho,
        c: a * inv_rho,
    };
    let disc = rho2 - c * c;
    if disc < 0.0 {
        s.ls = true;
        s.push(if c >= 0.0 {
            phi
        } else {
            Sc {
                s: -phi.s,
                c: -phi.c,
            }
        });
    } else {
        let sd = disc.sqrt();
        let [plus, minus] = phi_plus_minus(phi, c * inv_rho, sd * inv_rho);
        s.push(plus);
        if sd != 0.0 {
            s.push(minus);
        }
    }
    s
}

/// `φ + δ` and `φ − δ` for `cos δ = ch`, `sin δ = sh`, by the angle-sum
/// formulas: SP4's two solutions.
#[inline]
fn phi_plus_minus(phi: Sc, ch: f64, sh: f64) -> [Sc; 2] {
    [
        Sc {
            s: phi.s * ch + phi.c * sh,
            c: phi.c * ch - phi.s * sh,
        },
        Sc {
            s: phi.s * ch - phi.c * sh,
            c: phi.c * ch + phi.s * sh,
        },
    ]
}

/// The angles of sine–cosine solutions, keeping the least-squares flag.
#[inline]
fn angles(v: Sols<Sc, 2>) -> Sols<f64, 2> {
    let mut out = Sols::new();
    out.ls = v.ls;
    for a in v.as_slice() {
        out.push(a.angle());
    }
    out
}

/// SP4's equation as `a cos θ + b sin θ = c`; it has two solutions where
/// `a² + b² − c² > 0` and none where it is negative.
#[inline]
fn sp4_terms(h: DVec3, p: DVec3, k: DVec3, d: f64) -> (f64, f64, f64) {
    let kp = k.dot(p);
    let hk = h.dot(k);
    (h.dot(p) - hk * kp, h.dot(k.cross(p)), d - hk * kp)
}

/// The discriminant `a² + b² − c²` of [`sp3_sc`]`(p1, p2, k, d)` given `d²`:
/// the two solutions meet where it crosses zero.
#[inline]
fn sp3_discriminant(p1: DVec3, p2: DVec3, k: DVec3, d2: f64) -> f64 {
    let dd = 0.5 * (p1.length_squared() + p2.length_squared() - d2);
    let (a, b, c) = sp4_terms(p2, p1, k, dd);
    a * a + b * b - c * c
}

/// Subproblem 3: find `θ` with `‖rot(k, θ) p1 − p2‖ = d`.
///
/// Squaring gives `p2ᵀ rot(k, θ) p1 = (‖p1‖² + ‖p2‖² − d²)/2`, which is
/// subproblem 4 with `h = p2`. Up to two solutions; when unreachable, the
/// least-squares angle (distance closest to `d`) is returned with `ls` set.
#[inline]
pub fn sp3(p1: DVec3, p2: DVec3, k: DVec3, d: f64) -> Sols<f64, 2> {
    angles(sp3_sc(p1, p2, k, d))
}

/// [`sp3`] as sines and cosines.
#[inline]
pub fn sp3_sc(p1: DVec3, p2: DVec3, k: DVec3, d: f64) -> Sols<Sc, 2> {
    let dd = 0.5 * (p1.length_squared() + p2.length_squared() - d * d);
    sp4_sc(p2, p1, k, dd)
}

/// Subproblem 2: find `(θ1, θ2)` with `rot(k1, θ1) p1 = rot(k2, θ2) p2`.
///
/// The common image `x` satisfies `k1ᵀx = k1ᵀp1`, `k2ᵀx = k2ᵀp2` and
/// `‖x‖ = ‖p1‖`: two planes and a sphere, so `x = α k1 + β k2 ± γ (k1 × k2)`.
/// Up to two solutions; each angle then follows from subproblem 1. When the
/// planes' line misses the sphere (or `‖p1‖ ≠ ‖p2‖`), the least-squares
/// solution uses the point of the line closest to the sphere and the radius
/// `sqrt((‖p1‖² + ‖p2‖²)/2)`, and `ls` is set. Parallel axes (a continuum or
/// no solution) return an empty list. `k1`, `k2` must be unit.
#[inline]
pub fn sp2(p1: DVec3, p2: DVec3, k1: DVec3, k2: DVec3) -> Sols<(f64, f64), 2> {
    let v = sp2_sc(p1, p2, k1, k2);
    let mut out = Sols::new();
    out.ls = v.ls;
    for (a, b) in v.as_slice() {
        out.push((a.angle(), b.angle()));
    }
    out
}

/// [`sp2`] as sines and cosines.
#[inline]
pub fn sp2_sc(p1: DVec3, p2: DVec3, k1: DVec3, k2: DVec3) -> Sols<(Sc, Sc), 2> {
    let mut s = Sols::new();
    let Some(line) = sp2_line(p1, p2, k1, k2) else {
        s.ls = true;
        return s;
    };
    let (x0, kx, g2) = (line.x0, line.kx, line.g2);
    s.ls = line.ls;
    let mut add = |x: DVec3| s.push((sp1_angle(p1, x, k1), sp1_angle(p2, x, k2)));
    if g2 < 0.0 {
        add(x0);
        s.ls = true;
    } else {
        let g = g2.sqrt();
        add(x0 + g * kx);
        if g > 0.0 {
            add(x0 - g * kx);
        }
    }
    s
}

/// SP2's common image `x = x0 ± √g2 · kx` (see [`sp2_sc`]); `g2 < 0` where
/// the planes' line misses the sphere, so the two solutions meet where `g2`
/// crosses zero. `ls` when `‖p1‖ ≠ ‖p2‖`. `None` for parallel axes.
struct Sp2Line {
    x0: DVec3,
    kx: DVec3,
    g2: f64,
    ls: bool,
}

#[inline]
fn sp2_line(p1: DVec3, p2: DVec3, k1: DVec3, k2: DVec3) -> Option<Sp2Line> {
    let c = k1.dot(k2);
    let kx = k1.cross(k2);
    let s2 = kx.length_squared();
    if s2 < GEOM_TOL * GEOM_TOL {
        return None;
    }
    let a1 = k1.dot(p1);
    let a2 = k2.dot(p2);
    let inv_s2 = 1.0 / s2;
    let alpha = (a1 - c * a2) * inv_s2;
    let beta = (a2 - c * a1) * inv_s2;
    let x0 = alpha * k1 + beta * k2;
    let l1 = p1.length_squared();
    let l2 = p2.length_squared();
    let r2 = 0.5 * (l1 + l2);
    Some(Sp2Line {
        x0,
        kx,
        g2: (r2 - x0.length_squared()) * inv_s2,
        ls: (l1 - l2).abs() > LS_TOL * (1.0 + r2),
    })
}

/// Largest real root of the monic cubic `m³ + a2 m² + a1 m + a0`.
fn cubic_max_root(a2: f64, a1: f64, a0: f64) -> f64 {
    let p = a1 - a2 * a2 / 3.0;
    let q = 2.0 * a2 * a2 * a2 / 27.0 - a2 * a1 / 3.0 + a0;
    let disc = 0.25 * q * q + p * p * p / 27.0;
    let z = if disc > 0.0 {
        let sd = disc.sqrt();
        (-0.5 * q + sd).cbrt() + (-0.5 * q - sd).cbrt()
    } else if p < 0.0 {
        let r = (-p / 3.0).sqrt();
        let arg = (-0.5 * q / (r * r * r)).clamp(-1.0, 1.0);
        2.0 * r * (arg.acos() / 3.0).cos()
    } else {
        0.0
    };
    let mut m = z - a2 / 3.0;
    // Newton polish: the closed forms lose digits near multiple roots.
    for _ in 0..2 {
        let f = ((m + a2) * m + a1) * m + a0;
        let df = (3.0 * m + 2.0 * a2) * m + a1;
        if df.abs() > 1e-300 {
            m -= f / df;
        }
    }
    m
}

/// Real roots of `y² + b y + c`; a slightly negative discriminant (round-off
/// at a double root) is treated as zero so tangent solutions are not lost.
fn quadratic_roots(b: f64, c: f64, out: &mut Sols<f64, 4>) {
    let disc = b * b - 4.0 * c;
    let scale = b * b + c.abs() + 1e-300;
    if disc >= 0.0 {
        let sd = disc.sqrt();
        // numerically stable pair
        let qq = -0.5 * (b + b.signum() * sd);
        if qq != 0.0 {
            out.push(qq);
            out.push(c / qq);
        } else {
            out.push(0.0);
            out.push(0.0);
        }
    } else if disc > -1e-10 * scale {
        out.push(-0.5 * b);
    }
}

/// Real roots of the monic quartic `t⁴ + a t³ + b t² + c t + d` (Ferrari
/// with the resolvent cubic), before polishing.
fn quartic_roots(a: f64, b: f64, c: f64, d: f64) -> Sols<f64, 4> {
    let mut ys = Sols::new();
    // depressed: y⁴ + p y² + q y + r, t = y − a/4
    let a2 = a * a;
    let p = b - 3.0 * a2 / 8.0;
    let q = c - a * b / 2.0 + a2 * a / 8.0;
    let r = d - a * c / 4.0 + a2 * b / 16.0 - 3.0 * a2 * a2 / 256.0;
    let m = cubic_max_root(p, 0.25 * p * p - r, -q * q / 8.0);
    if m <= 1e-14 * (1.0 + p.abs()) {
        // biquadratic: y² = z with z² + p z + r = 0
        let mut zs = Sols::new();
        quadratic_roots(p, r, &mut zs);
        for &z in zs.as_slice() {
            if z >= 0.0 {
                ys.push(z.sqrt());
                ys.push(-z.sqrt());
            } else if z > -1e-12 * (1.0 + p.abs()) {
                ys.push(0.0);
            }
        }
    } else {
        let sm = (2.0 * m).sqrt();
        let k = q / (2.0 * sm);
        quadratic_roots(-sm, 0.5 * p + m + k, &mut ys);
        quadratic_roots(sm, 0.5 * p + m - k, &mut ys);
    }
    let mut ts = Sols::new();
    for &y in ys.as_slice() {
        ts.push(y - a / 4.0);
    }
    ts
}

/// Roots in `(−π, π]` of `α0 + α1 cos θ + β1 sin θ + α2 cos 2θ + β2 sin 2θ`.
///
/// Solved as a quartic in `t = tan(ψ/2)` with `θ = φ0 + ψ`; the offset `φ0`
/// is chosen so that `θ = φ0 + π` (t = ∞, a vanishing leading coefficient)
/// is far from a root. Roots are polished by Newton on the trigonometric
/// form and kept only if the residual is small.
fn trig2_roots(c: [f64; 5]) -> Sols<f64, 4> {
    let g = |th: f64| {
        c[0] + c[1] * th.cos() + c[2] * th.sin() + c[3] * (2.0 * th).cos() + c[4] * (2.0 * th).sin()
    };
    let dg = |th: f64| {
        -c[1] * th.sin() + c[2] * th.cos() - 2.0 * c[3] * (2.0 * th).sin()
            + 2.0 * c[4] * (2.0 * th).cos()
    };
    let scale = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut out = Sols::new();
    if scale == 0.0 || !scale.is_finite() {
        return out;
    }
    let mut phi0 = 0.0;
    let mut best = -1.0;
    for i in 0..8 {
        let ph = i as f64 * PI / 8.0;
        let v = g(ph + PI).abs();
        if v > best {
            best = v;
            phi0 = ph;
        }
    }
    // coefficients of g(φ0 + ψ)
    let (s1, c1) = phi0.sin_cos();
    let (s2, c2) = (2.0 * phi0).sin_cos();
    let a0 = c[0];
    let a1 = c[1] * c1 + c[2] * s1;
    let b1 = -c[1] * s1 + c[2] * c1;
    let a2 = c[3] * c2 + c[4] * s2;
    let b2 = -c[3] * s2 + c[4] * c2;
    let e4 = a0 - a1 + a2;
    if e4.abs() <= 1e-14 * scale {
        return out;
    }
    let ts = quartic_roots(
        (2.0 * b1 - 4.0 * b2) / e4,
        (2.0 * a0 - 6.0 * a2) / e4,
        (2.0 * b1 + 4.0 * b2) / e4,
        (a0 + a1 + a2) / e4,
    );
    for &t in ts.as_slice() {
        let mut th = phi0 + 2.0 * t.atan();
        for _ in 0..3 {
            let d = dg(th);
            if d.abs() > 1e-14 * scale {
                th -= g(th) / d;
            }
        }
        let th = wrap_angle(th);
        if g(th).abs() > 1e-8 * scale {
            continue;
        }
        if out
            .as_slice()
            .iter()
            .all(|&o| wrap_angle(o - th).abs() > 1e-9)
        {
            out.push(th);
        }
    }
    out
}

/// Coefficients of `R(θ) p` for the two scalar invariants used by SP5:
/// returns `(M, n)` with `[k2ᵀ(o + R p), |o + R p|²] = M [cos θ, sin θ] + n`.
fn sp5_invariants(o: DVec3, p: DVec3, k: DVec3, k2: DVec3) -> (DMat2, DVec2) {
    let par = k * k.dot(p);
    let perp = p - par;
    let kxp = k.cross(p);
    let m = DMat2::from_cols(
        DVec2::new(k2.dot(perp), 2.0 * o.dot(perp)),
        DVec2::new(k2.dot(kxp), 2.0 * o.dot(kxp)),
    );
    let n = DVec2::new(
        k2.dot(o + par),
        o.length_squared() + p.length_squared() + 2.0 * o.dot(par),
    );
    (m, n)
}

/// Subproblem 5: find `(θ1, θ2, θ3)` with
/// `p0 + rot(k1,θ1) p1 = rot(k2,θ2) (p2 + rot(k3,θ3) p3)`.
///
/// A rotation about `k2` (through the origin) maps `y` to `x` iff they have
/// the same `k2` component and the same norm. Both invariants are affine in
/// `(cos θ1, sin θ1)` for `x = p0 + rot(k1,θ1)p1` and in `(cos θ3, sin θ3)`
/// for `y = p2 + rot(k3,θ3)p3`, giving `M1 u1 + n1 = M3 u3 + n3`. Solving
/// for the better-conditioned unit vector and imposing `‖u‖ = 1` leaves a
/// degree-2 trigonometric polynomial (a quartic), so up to 4 solutions;
/// `θ2` then follows from SP1. Only exact solutions are returned (no
/// least-squares variant); degenerate geometry returns none.
pub fn sp5(
    p0: DVec3,
    p1: DVec3,
    p2: DVec3,
    p3: DVec3,
    k1: DVec3,
    k2: DVec3,
    k3: DVec3,
) -> Sols<(f64, f64, f64), 4> {
    let mut out = Sols::new();
    let (m1, n1) = sp5_invariants(p0, p1, k1, k2);
    let (m3, n3) = sp5_invariants(p2, p3, k3, k2);
    let rel = |m: &DMat2| {
        m.determinant().abs() / (m.x_axis.length_squared() + m.y_axis.length_squared() + 1e-300)
    };
    // Eliminate the unit vector whose matrix is better conditioned.
    let swap = rel(&m1) > rel(&m3);
    let (ma, na, mb, nb) = if swap {
        (m3, n3, m1, n1)
    } else {
        (m1, n1, m3, n3)
    };
    if rel(&mb) < 1e-14 {
        return out;
    }
    let mbi = mb.inverse();
    let a = mbi * ma;
    let b = mbi * (na - nb);
    // |A u + b|² − 1 = uᵀSu + 2(Aᵀb)ᵀu + |b|² − 1
    let sm = a.transpose() * a;
    let atb = a.transpose() * b;
    let (s11, s12, s22) = (sm.x_axis.x, sm.y_axis.x, sm.y_axis.y);
    let coef = [
        0.5 * (s11 + s22) + b.length_squared() - 1.0,
        2.0 * atb.x,
        2.0 * atb.y,
        0.5 * (s11 - s22),
        s12,
    ];
    let scale = 1.0 + p0.length() + p1.length() + p2.length() + p3.length();
    for &ta in trig2_roots(coef).as_slice() {
        let (sa, ca) = ta.sin_cos();
        let w = a * DVec2::new(ca, sa) + b;
        let tb = w.y.atan2(w.x);
        let (t1, t3) = if swap { (tb, ta) } else { (ta, tb) };
        let x = p0 + rot(k1, t1) * p1;
        let y = p2 + rot(k3, t3) * p3;
        let (t2, _) = sp1(y, x, k2);
        if (x - rot(k2, t2) * y).length() <= 1e-9 * scale {
            out.push((wrap_angle(t1), wrap_angle(t2), wrap_angle(t3)));
        }
    }
    out
}

// ---------------------------------------------------------------------------
// POE chains
// ---------------------------------------------------------------------------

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
    fn points(&self) -> ([DVec3; N], DVec3) {
        let mut a = [DVec3::ZERO; N];
        let mut acc = DVec3::ZERO;
        for (ai, pi) in a.iter_mut().zip(&self.p) {
            acc += *pi;
            *ai = acc;
        }
        (a, acc + self.p_tool)
    }

    /// Inverse of [`Poe::points`]: rebuilds the offsets from absolute points.
    fn set_points(&mut self, a: &[DVec3; N], tool: DVec3) {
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
fn line_closest(a: DVec3, h: DVec3, b: DVec3, g: DVec3) -> Option<(DVec3, f64)> {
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
fn point_line_dist(x: DVec3, a: DVec3, h: DVec3) -> f64 {
    let d = x - a;
    (d - h * h.dot(d)).length()
}

fn parallel(a: DVec3, b: DVec3) -> bool {
    a.cross(b).length() < GEOM_TOL
}

// ---------------------------------------------------------------------------
// 6R solvers
// ---------------------------------------------------------------------------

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
    fn arm_discriminants_at(&self, x: DVec3) -> ArmDiscriminants {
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
    fn may_hold(&self, j: usize, a: Sc) -> bool {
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

// ---------------------------------------------------------------------------
// 7R by locking one joint
// ---------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------
// Chain reversal and 7R with the last joint locked
// ---------------------------------------------------------------------------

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

/// Rotation `rot(k, θ)` from a precomputed `(sin θ, cos θ)` (Rodrigues).
///
/// The sampled solver already needs `sin q7, cos q7` for its reachability
/// test, so building the matrix from them saves a second `sin_cos`.
#[inline]
fn rot_sc(k: DVec3, s: f64, c: f64) -> DMat3 {
    let v = 1.0 - c;
    let (x, y, z) = (k.x, k.y, k.z);
    DMat3::from_cols(
        DVec3::new(c + v * x * x, v * x * y + s * z, v * x * z - s * y),
        DVec3::new(v * x * y - s * z, c + v * y * y, v * y * z + s * x),
        DVec3::new(v * x * z + s * y, v * y * z - s * x, c + v * z * z),
    )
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

/// Moves `x` by 0 or ±2π into `[lo, hi]`, if possible.
#[inline]
fn fit_limits(x: f64, (lo, hi): (f64, f64)) -> Option<f64> {
    [x, x + TAU, x - TAU]
        .into_iter()
        .find(|v| *v >= lo && *v <= hi)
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
struct PoseCtx {
    /// `R · r_toolᵀ`: frame-6 rotation is `rp · rot(h7, q7)ᵀ`.
    rp: DMat3,
    /// Origin of frame 6 (the point on axis 7); independent of q7 because
    /// that point lies on axis 7.
    t6: DVec3,
    /// `d²(q7) = f0 + fc cos q7 + fs sin q7`: squared shoulder–wrist distance
    /// demanded by the target at this q7.
    f0: f64,
    fc: f64,
    fs: f64,
    /// The reversed chain's wrist centre relative to its first axis point
    /// ([`Ik6::arm_discriminants`]) as `x0 + cos q7 · xc + sin q7 · xs`.
    x0: DVec3,
    xc: DVec3,
    xs: DVec3,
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
    fn pose_ctx(&self, r: DMat3, t: DVec3) -> PoseCtx {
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
    fn reach_window(&self, q4_lim: (f64, f64)) -> Option<(f64, f64)> {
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
    fn sample(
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

// ---------------------------------------------------------------------------
// Benchmark
// ---------------------------------------------------------------------------

/// SplitMix64 step, so the benchmark needs no RNG crate.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Throughput of [`solve6`] in poses per second on one thread, over `n`
/// random reachable poses of `poe` (generated by FK from uniform random
/// joint angles before timing starts). Includes the per-call classification
/// of `solve6`; set `prepared` to time [`Ik6::solve`] alone.
pub fn bench_solve6(poe: &Poe6, n: usize, prepared: bool) -> f64 {
    let mut state = 0x5EED_1234_ABCD_0001u64;
    let poses: Vec<(DMat3, DVec3)> = (0..n)
        .map(|_| {
            let mut q = [0.0; 6];
            for qi in &mut q {
                *qi = (2.0 * splitmix(&mut state) - 1.0) * PI;
            }
            poe.fk(&q)
        })
        .collect();
    let ik = Ik6::new(poe);
    let mut out = [[0.0; 6]; MAX_SOLUTIONS];
    let mut total = 0usize;
    let start = std::time::Instant::now();
    for &(r, t) in &poses {
        total += match (&ik, prepared) {
            (Some(ik), true) => ik.solve(r, t, &mut out),
            _ => solve6(poe, r, t, &mut out),
        };
    }
    let el = start.elapsed().as_secs_f64();
    std::hint::black_box(total);
    if el > 0.0 {
        n as f64 / el
    } else {
        f64::INFINITY
    }
}

/// What [`bench_ik7`] times per pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bench7 {
    /// [`Ik7LastLocked::solve_at`] at the q7 that generated the pose (always
    /// reachable, so this is the cost of a sample that has solutions).
    SolveAtOwnQ7,
    /// [`Ik7LastLocked::solve_at`] at one fixed q7 for every pose.
    SolveAtFixed(f64),
    /// [`Ik7LastLocked::solve_sampled`] over the q7 limits at this step.
    Sampled(f64),
}

/// Throughput of the q7-locked 7R solver in poses per second on one thread
/// and the mean number of solutions per pose, over `n` reachable poses (FK
/// of uniform random configurations within `limits`, generated before
/// timing starts).
pub fn bench_ik7(
    ik: &Ik7LastLocked,
    limits: &[(f64, f64); 7],
    n: usize,
    mode: Bench7,
) -> (f64, f64) {
    let mut state = 0x5EED_7777_ABCD_0002u64;
    let poses: Vec<(DMat3, DVec3, f64)> = (0..n)
        .map(|_| {
            let mut q = [0.0; 7];
            for (qi, l) in q.iter_mut().zip(limits) {
                *qi = l.0 + (l.1 - l.0) * splitmix(&mut state);
            }
            let (r, t) = ik.poe7.fk(&q);
            (r, t, q[6])
        })
        .collect();
    let mut out = [[0.0; 7]; MAX_SOLUTIONS];
    let mut total = 0usize;
    let mut acc = 0.0f64;
    let mut sink = |q: [f64; 7]| acc += q[0];
    let start = std::time::Instant::now();
    for &(r, t, q7) in &poses {
        total += match mode {
            Bench7::SolveAtOwnQ7 => ik.solve_at(r, t, q7, &mut out),
            Bench7::SolveAtFixed(q) => ik.solve_at(r, t, q, &mut out),
            Bench7::Sampled(step) => ik.solve_sampled(
                r,
                t,
                limits[6].0,
                limits[6].1,
                step,
                limits,
                false,
                &mut sink,
            ),
        };
    }
    let el = start.elapsed().as_secs_f64();
    std::hint::black_box((total, acc));
    let rate = if el > 0.0 {
        n as f64 / el
    } else {
        f64::INFINITY
    };
    (rate, total as f64 / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    fn rand_vec(g: &mut ChaCha8Rng) -> DVec3 {
        DVec3::new(
            g.random_range(-1.0..1.0),
            g.random_range(-1.0..1.0),
            g.random_range(-1.0..1.0),
        )
    }

    fn rand_unit(g: &mut ChaCha8Rng) -> DVec3 {
        loop {
            let v = rand_vec(g);
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }

    fn rand_angle(g: &mut ChaCha8Rng) -> f64 {
        g.random_range(-PI..PI)
    }

    fn ang_close(a: f64, b: f64, tol: f64) -> bool {
        wrap_angle(a - b).abs() < tol
    }

    // ----- subproblems: known values -----

    #[test]
    fn wrap_range() {
        for x in [-7.0, -PI, -3.0, 0.0, 3.0, PI, 7.0, 100.0] {
            let y = wrap_angle(x);
            assert!(y > -PI && y <= PI, "{x} -> {y}");
            assert!(ang_close(x, y, 1e-12));
        }
        assert_eq!(wrap_angle(-PI), PI);
    }

    #[test]
    fn sp1_known() {
        let (t, ls) = sp1(DVec3::X, DVec3::Y, DVec3::Z);
        assert!((t - PI / 2.0).abs() < 1e-15 && !ls);
        let (t, ls) = sp1(DVec3::X, -DVec3::Y * 2.0, DVec3::Z);
        assert!((t + PI / 2.0).abs() < 1e-15 && ls);
        let (_, ls) = sp1(DVec3::X, DVec3::new(0.0, 1.0, 0.5), DVec3::Z);
        assert!(ls);
    }

    #[test]
    fn sp2_known() {
        let s = sp2(DVec3::Z, DVec3::X, DVec3::X, DVec3::Z);
        assert_eq!(s.len(), 2);
        assert!(!s.ls);
        let has = |a: f64, b: f64| {
            s.as_slice()
                .iter()
                .any(|&(t1, t2)| ang_close(t1, a, 1e-12) && ang_close(t2, b, 1e-12))
        };
        assert!(has(-PI / 2.0, PI / 2.0));
        assert!(has(PI / 2.0, -PI / 2.0));
        // parallel axes: unsupported, empty
        assert!(sp2(DVec3::X, DVec3::Y, DVec3::Z, DVec3::Z).is_empty());
        // unreachable: one least-squares solution
        let s = sp2(DVec3::X, DVec3::Z, DVec3::X, DVec3::Z);
        assert_eq!(s.len(), 1);
        assert!(s.ls);
    }

    #[test]
    fn sp3_known() {
        let s = sp3(DVec3::X, DVec3::X, DVec3::Z, 2f64.sqrt());
        assert_eq!(s.len(), 2);
        assert!(!s.ls);
        let mut v: Vec<f64> = s.as_slice().to_vec();
        v.sort_by(f64::total_cmp);
        assert!((v[0] + PI / 2.0).abs() < 1e-12 && (v[1] - PI / 2.0).abs() < 1e-12);
        // farther than possible: LS picks θ = π (distance 2, closest to 3)
        let s = sp3(DVec3::X, DVec3::X, DVec3::Z, 3.0);
        assert_eq!(s.len(), 1);
        assert!(s.ls && ang_close(s.as_slice()[0], PI, 1e-12));
    }

    #[test]
    fn sp4_known() {
        let s = sp4(DVec3::X, DVec3::X, DVec3::Z, 0.5);
        assert_eq!(s.len(), 2);
        assert!(!s.ls);
        let mut v: Vec<f64> = s.as_slice().to_vec();
        v.sort_by(f64::total_cmp);
        assert!((v[0] + PI / 3.0).abs() < 1e-12 && (v[1] - PI / 3.0).abs() < 1e-12);
        let s = sp4(DVec3::X, DVec3::X, DVec3::Z, 2.0);
        assert_eq!(s.len(), 1);
        assert!(s.ls && s.as_slice()[0].abs() < 1e-15);
    }

    // ----- subproblems: random -----

    #[test]
    fn sp1_random() {
        let mut g = rng(1);
        for _ in 0..2000 {
            let k = rand_unit(&mut g);
            let p1 = rand_vec(&mut g);
            let th = rand_angle(&mut g);
            let p2 = rot(k, th) * p1;
            let (t, ls) = sp1(p1, p2, k);
            assert!(!ls);
            assert!((rot(k, t) * p1 - p2).length() < 1e-12);
            assert!(ang_close(t, th, 1e-9), "{t} vs {th}");
        }
    }

    #[test]
    fn sp2_random() {
        let mut g = rng(2);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let k1 = rand_unit(&mut g);
            let k2 = rand_unit(&mut g);
            let p1 = rand_vec(&mut g);
            let (t1, t2) = (rand_angle(&mut g), rand_angle(&mut g));
            let p2 = rot(k2, -t2) * (rot(k1, t1) * p1);
            let s = sp2(p1, p2, k1, k2);
            assert!(!s.is_empty());
            assert!(!s.ls);
            for &(a, b) in s.as_slice() {
                let e = (rot(k1, a) * p1 - rot(k2, b) * p2).length();
                worst = worst.max(e);
                assert!(e < 1e-12, "residual {e}");
            }
            assert!(
                s.as_slice()
                    .iter()
                    .any(|&(a, b)| ang_close(a, t1, 1e-6) && ang_close(b, t2, 1e-6))
            );
        }
        eprintln!("sp2 worst residual {worst:e}");
    }

    #[test]
    fn sp3_random() {
        let mut g = rng(3);
        for _ in 0..2000 {
            let k = rand_unit(&mut g);
            let p1 = rand_vec(&mut g);
            let p2 = rand_vec(&mut g);
            let th = rand_angle(&mut g);
            let d = (rot(k, th) * p1 - p2).length();
            let s = sp3(p1, p2, k, d);
            assert!(!s.ls);
            for &t in s.as_slice() {
                let e = ((rot(k, t) * p1 - p2).length() - d).abs();
                assert!(e < 1e-12, "residual {e}");
            }
            assert!(s.as_slice().iter().any(|&t| ang_close(t, th, 1e-6)));
        }
    }

    #[test]
    fn sp4_random() {
        let mut g = rng(4);
        for _ in 0..2000 {
            let k = rand_unit(&mut g);
            let h = rand_unit(&mut g);
            let p = rand_vec(&mut g);
            let th = rand_angle(&mut g);
            let d = h.dot(rot(k, th) * p);
            let s = sp4(h, p, k, d);
            assert!(!s.ls);
            for &t in s.as_slice() {
                let e = (h.dot(rot(k, t) * p) - d).abs();
                assert!(e < 1e-12, "residual {e}");
            }
            assert!(s.as_slice().iter().any(|&t| ang_close(t, th, 1e-6)));
        }
    }
    #[test]
    fn sp5_known() {
        let (k1, k2, k3) = (DVec3::Z, DVec3::Y, DVec3::X);
        let p1 = DVec3::new(0.5, 0.1, 0.0);
        let p2 = DVec3::new(0.0, 0.0, 0.4);
        let p3 = DVec3::new(0.0, 0.3, 0.2);
        let (t1, t2, t3) = (0.3, -1.1, 2.0);
        let p0 = rot(k2, t2) * (p2 + rot(k3, t3) * p3) - rot(k1, t1) * p1;
        let s = sp5(p0, p1, p2, p3, k1, k2, k3);
        assert!(!s.is_empty() && s.len() <= 4);
        assert!(s.as_slice().iter().any(|&(a, b, c)| {
            ang_close(a, t1, 1e-9) && ang_close(b, t2, 1e-9) && ang_close(c, t3, 1e-9)
        }));
    }

    #[test]
    fn sp5_random() {
        let mut g = rng(5);
        let (mut worst, mut missed, mut total_sols) = (0.0f64, 0, 0);
        let n = 2000;
        for _ in 0..n {
            let (k1, k2, k3) = (rand_unit(&mut g), rand_unit(&mut g), rand_unit(&mut g));
            let (p1, p2, p3) = (rand_vec(&mut g), rand_vec(&mut g), rand_vec(&mut g));
            let (t1, t2, t3) = (rand_angle(&mut g), rand_angle(&mut g), rand_angle(&mut g));
            let p0 = rot(k2, t2) * (p2 + rot(k3, t3) * p3) - rot(k1, t1) * p1;
            let s = sp5(p0, p1, p2, p3, k1, k2, k3);
            total_sols += s.len();
            for &(a, b, c) in s.as_slice() {
                let e = (p0 + rot(k1, a) * p1 - rot(k2, b) * (p2 + rot(k3, c) * p3)).length();
                worst = worst.max(e);
            }
            let hit = s.as_slice().iter().any(|&(a, b, c)| {
                ang_close(a, t1, 1e-6) && ang_close(b, t2, 1e-6) && ang_close(c, t3, 1e-6)
            });
            missed += (!hit) as usize;
        }
        eprintln!(
            "sp5: worst residual {worst:e}, missed {missed}/{n}, mean #sol {:.2}",
            total_sols as f64 / n as f64
        );
        assert!(worst < 1e-12, "residual {worst}");
        assert_eq!(missed, 0);
    }

    // ----- chains -----

    fn uj(xyz: [f64; 3], rpy: [f64; 3]) -> UrdfJoint {
        UrdfJoint {
            xyz,
            rpy,
            axis: [0.0, 0.0, 1.0],
        }
    }

    /// Kinova JACO2 j2s6s200 (6-DoF, spherical wrist) joint origins from
    /// kinova-ros `j2s6s200.xacro`; every joint axis is its local z and the
    /// end-effector frame is 0.16 m along the last axis.
    fn jaco2_joints() -> [UrdfJoint; 6] {
        [
            uj([0.0, 0.0, 0.15675], [0.0, PI, 0.0]),
            uj([0.0, 0.0016, -0.11875], [-PI / 2.0, 0.0, PI]),
            uj([0.0, -0.410, 0.0], [0.0, PI, 0.0]),
            uj([0.0, 0.2073, -0.0114], [-PI / 2.0, 0.0, PI]),
            uj([0.0, 0.0, -0.10375], [PI / 2.0, 0.0, PI]),
            uj([0.0, 0.10375, 0.0], [-PI / 2.0, 0.0, PI]),
        ]
    }
    const JACO2_TOOL_XYZ: [f64; 3] = [0.0, 0.0, -0.16];
    const JACO2_TOOL_RPY: [f64; 3] = [PI, 0.0, PI / 2.0];

    fn jaco2() -> Poe6 {
        Poe6::from_urdf(&jaco2_joints(), JACO2_TOOL_XYZ, JACO2_TOOL_RPY)
    }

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

    /// PR2-like 7R arm: pan z, lift y, upper-arm roll x at the shoulder,
    /// elbow flex y 0.4 m on, forearm roll x, wrist flex y and wrist roll x
    /// 0.321 m further, tool 0.18 m beyond.
    fn pr2() -> Poe7 {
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
    fn puma() -> Poe6 {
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

    // ----- Franka Panda: reversal and q7-locked 7R -----

    /// Franka Emika Panda joint origins from example-robot-data
    /// `panda_description/urdf/panda.urdf`; every axis is the local z.
    fn panda_joints() -> [UrdfJoint; 7] {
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
    fn panda_tool() -> (DMat3, DVec3) {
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

    const PANDA_LIMITS: [(f64, f64); 7] = [
        (-2.8973, 2.8973),
        (-1.7628, 1.7628),
        (-2.8973, 2.8973),
        (-3.0718, -0.0698),
        (-2.8973, 2.8973),
        (-0.0175, 3.7525),
        (-2.8973, 2.8973),
    ];

    fn panda() -> Poe7 {
        let (tr, tt) = panda_tool();
        Poe7::from_urdf_with_tool(&panda_joints(), tr, tt)
    }

    fn rand_in_limits(g: &mut ChaCha8Rng, lim: &[(f64, f64); 7]) -> [f64; 7] {
        std::array::from_fn(|i| g.random_range(lim[i].0..lim[i].1))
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
    fn sine_cosine_subproblems_are_unit_and_match_the_angles() {
        let mut g = rng(29);
        for _ in 0..2_000 {
            let (p1, p2, k1, k2) = (
                rand_vec(&mut g),
                rand_vec(&mut g),
                rand_unit(&mut g),
                rand_unit(&mut g),
            );
            let d = g.random_range(0.0..3.0);
            let unit = |a: &Sc| (a.s.hypot(a.c) - 1.0).abs() < 1e-12;
            let (a, _) = sp1_sc(p1, p2, k1);
            assert!(unit(&a) && ang_close(a.angle(), sp1(p1, p2, k1).0, 1e-15));
            for (a, b) in sp3_sc(p1, p2, k1, d)
                .as_slice()
                .iter()
                .zip(sp3(p1, p2, k1, d).as_slice())
            {
                let (s, c) = b.sin_cos();
                assert!(unit(a) && (a.s - s).abs() < 1e-12 && (a.c - c).abs() < 1e-12);
            }
            for ((a1, a2), (b1, b2)) in sp2_sc(p1, p2, k1, k2)
                .as_slice()
                .iter()
                .zip(sp2(p1, p2, k1, k2).as_slice())
            {
                assert!(unit(a1) && unit(a2));
                assert!(ang_close(a1.angle(), *b1, 1e-12) && ang_close(a2.angle(), *b2, 1e-12));
                assert!(a1.angle() > -PI && a1.angle() <= PI);
            }
        }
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

    #[test]
    fn bench_runs() {
        let r = bench_solve6(&jaco2(), 2000, false);
        assert!(r > 0.0);
        let ik = Ik7LastLocked::new(&panda()).expect("Panda");
        for mode in [
            Bench7::SolveAtOwnQ7,
            Bench7::SolveAtFixed(0.0),
            Bench7::Sampled(0.25),
        ] {
            let (rate, sols) = bench_ik7(&ik, &PANDA_LIMITS, 200, mode);
            assert!(rate > 0.0 && sols > 0.0, "{mode:?}");
        }
    }
}
