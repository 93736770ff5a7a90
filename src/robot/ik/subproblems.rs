//! The canonical subproblems SP1–SP5 in closed form (see the module doc), the small
//! solution lists they return, and the polynomial root finders behind SP5.

use glam::{DMat2, DMat3, DVec2, DVec3};
use std::f64::consts::{PI, TAU};

/// Tolerance for geometric classification: axes are parallel when
/// `|h_a × h_b|` is below it, and intersect when the common perpendicular is
/// shorter than it (in the length unit of the chain).
pub const GEOM_TOL: f64 = 1e-9;

/// Relative tolerance used only to raise the least-squares flag of a
/// subproblem; it does not change the returned angles.
const LS_TOL: f64 = 1e-9;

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

/// An angle kept as its sine and cosine: the subproblems produce these
/// without trigonometric calls, the rotations are built from them
/// (`rot_sc`) and the joint limits tested on them ([`LimitArcs`]), so the
/// 6R hot path calls `atan2` only for the solutions it returns.
///
/// [`LimitArcs`]: super::LimitArcs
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
pub(super) fn sp1_angle(p1: DVec3, p2: DVec3, k: DVec3) -> Sc {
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
pub(super) fn phi_plus_minus(phi: Sc, ch: f64, sh: f64) -> [Sc; 2] {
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
pub(super) fn sp4_terms(h: DVec3, p: DVec3, k: DVec3, d: f64) -> (f64, f64, f64) {
    let kp = k.dot(p);
    let hk = h.dot(k);
    (h.dot(p) - hk * kp, h.dot(k.cross(p)), d - hk * kp)
}

/// The discriminant `a² + b² − c²` of [`sp3_sc`]`(p1, p2, k, d)` given `d²`:
/// the two solutions meet where it crosses zero.
#[inline]
pub(super) fn sp3_discriminant(p1: DVec3, p2: DVec3, k: DVec3, d2: f64) -> f64 {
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
pub(super) struct Sp2Line {
    x0: DVec3,
    kx: DVec3,
    pub(super) g2: f64,
    ls: bool,
}

#[inline]
pub(super) fn sp2_line(p1: DVec3, p2: DVec3, k1: DVec3, k2: DVec3) -> Option<Sp2Line> {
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

/// Rotation `rot(k, θ)` from a precomputed `(sin θ, cos θ)` (Rodrigues).
///
/// The sampled solver already needs `sin q7, cos q7` for its reachability
/// test, so building the matrix from them saves a second `sin_cos`.
#[inline]
pub(super) fn rot_sc(k: DVec3, s: f64, c: f64) -> DMat3 {
    let v = 1.0 - c;
    let (x, y, z) = (k.x, k.y, k.z);
    DMat3::from_cols(
        DVec3::new(c + v * x * x, v * x * y + s * z, v * x * z - s * y),
        DVec3::new(v * x * y - s * z, c + v * y * y, v * y * z + s * x),
        DVec3::new(v * x * z + s * y, v * y * z - s * x, c + v * z * z),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::ik::fixtures::*;
    use rand::Rng;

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
}
