//! Descriptive statistics and the rank tests used to compare methods.
//!
//! - [`mann_whitney_u`]: the Wilcoxon rank-sum / Mann–Whitney U test, two-sided, normal
//!   approximation with tie correction and continuity correction. Matches
//!   `scipy.stats.mannwhitneyu(a, b, method="asymptotic", use_continuity=True,
//!   alternative="two-sided")`. This is the test used for the significance marks.
//! - [`ranksums`]: `scipy.stats.ranksums` (no tie or continuity correction), for comparison with
//!   tools that report that variant.
//! - [`mcnemar`]: McNemar's test of paired successes (exact binomial for few discordant
//!   trials), the right test when every method meets the same trial errors.
//! - [`wilson_interval`]: the Wilson score interval of a success rate.
//! - [`spearman`]: Spearman's ρ (Pearson correlation of average ranks) with the two-sided
//!   p-value from Student's t with n − 2 degrees of freedom, as `scipy.stats.spearmanr`.
//!
//! The special functions (erfc, ln Γ, the regularised incomplete beta) are evaluated with
//! series and continued fractions to near machine precision.

use std::f64::consts::PI;

/// Why a statistic could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("{what}: needs at least {needed} values, got {got}")]
    TooFew {
        what: &'static str,
        needed: usize,
        got: usize,
    },
    #[error("{what}: value {index} is {value}, not a finite number")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{what}: the samples have lengths {a} and {b}, they must be paired")]
    LengthMismatch {
        what: &'static str,
        a: usize,
        b: usize,
    },
    #[error("{what}: a sample is constant, the correlation is undefined")]
    Constant { what: &'static str },
}

fn check(what: &'static str, xs: &[f64], needed: usize) -> Result<(), StatsError> {
    if xs.len() < needed {
        return Err(StatsError::TooFew {
            what,
            needed,
            got: xs.len(),
        });
    }
    if let Some(index) = xs.iter().position(|v| !v.is_finite()) {
        return Err(StatsError::NonFinite {
            what,
            index,
            value: xs[index],
        });
    }
    Ok(())
}

/// Arithmetic mean.
pub fn mean(xs: &[f64]) -> Result<f64, StatsError> {
    check("mean", xs, 1)?;
    Ok(xs.iter().sum::<f64>() / xs.len() as f64)
}

/// Sample standard deviation (n − 1 in the denominator, as `numpy.std(ddof=1)`).
pub fn sample_std(xs: &[f64]) -> Result<f64, StatsError> {
    check("sample std", xs, 2)?;
    let m = xs.iter().sum::<f64>() / xs.len() as f64;
    let ss: f64 = xs.iter().map(|v| (v - m) * (v - m)).sum();
    Ok((ss / (xs.len() - 1) as f64).sqrt())
}

/// 1-based ranks with ties given their average rank (`scipy.stats.rankdata`, method "average").
pub fn average_ranks(xs: &[f64]) -> Result<Vec<f64>, StatsError> {
    check("ranks", xs, 0)?;
    Ok(ranks_and_ties(xs).0)
}

/// Average ranks and the tie term Σ (t³ − t) over groups of t equal values.
fn ranks_and_ties(xs: &[f64]) -> (Vec<f64>, f64) {
    let n = xs.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]));
    let mut ranks = vec![0.0; n];
    let mut tie_term = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && xs[order[j]] == xs[order[i]] {
            j += 1;
        }
        // Positions i..j (0-based) share the average of ranks i+1..=j.
        let avg = (i + 1 + j) as f64 / 2.0;
        for &k in &order[i..j] {
            ranks[k] = avg;
        }
        let t = (j - i) as f64;
        tie_term += t * t * t - t;
        i = j;
    }
    (ranks, tie_term)
}

/// McNemar's test of paired binary outcomes (the same trials met by two methods).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct McNemarTest {
    /// Trials the first method passed and the second failed, and the reverse.
    pub first_only: usize,
    pub second_only: usize,
    /// Two-sided p-value, in [0, 1]; 1 when no trial is discordant.
    pub p: f64,
    /// Whether the exact binomial test was used (fewer than 25 discordant trials).
    pub exact: bool,
}

/// McNemar's test, two-sided: exact binomial on the discordant pairs when there are fewer
/// than 25 of them, otherwise χ² with continuity correction (statsmodels' `mcnemar` with
/// `exact=True` / `exact=False, correction=True`).
pub fn mcnemar(a: &[bool], b: &[bool]) -> Result<McNemarTest, StatsError> {
    if a.len() != b.len() {
        return Err(StatsError::LengthMismatch {
            what: "McNemar test",
            a: a.len(),
            b: b.len(),
        });
    }
    let first_only = a.iter().zip(b).filter(|(x, y)| **x && !**y).count();
    let second_only = a.iter().zip(b).filter(|(x, y)| !**x && **y).count();
    let n = first_only + second_only;
    if n == 0 {
        return Ok(McNemarTest {
            first_only,
            second_only,
            p: 1.0,
            exact: true,
        });
    }
    let exact = n < 25;
    let p = if exact {
        // 2 · P(X ≤ min) for X ~ Binomial(n, ½).
        let k = first_only.min(second_only);
        let nf = n as f64;
        let tail: f64 = (0..=k)
            .map(|i| {
                let i = i as f64;
                (ln_gamma(nf + 1.0)
                    - ln_gamma(i + 1.0)
                    - ln_gamma(nf - i + 1.0)
                    - nf * std::f64::consts::LN_2)
                    .exp()
            })
            .sum();
        (2.0 * tail).min(1.0)
    } else {
        let d = (first_only as f64 - second_only as f64).abs() - 1.0;
        let chi2 = d.max(0.0).powi(2) / n as f64;
        // χ² with one degree of freedom: P(χ² > x) = erfc(√(x/2)).
        erfc((chi2 / 2.0).sqrt()).min(1.0)
    };
    Ok(McNemarTest {
        first_only,
        second_only,
        p,
        exact,
    })
}

/// Wilson score interval of a proportion (`successes` of `n`), at 95 % by default
/// (`z` = 1.959964); (0, 1) when n = 0.
pub fn wilson_interval(successes: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let nf = n as f64;
    let p = successes as f64 / nf;
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let centre = (p + z2 / (2.0 * nf)) / denom;
    let half = z / denom * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// z for a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Result of a two-sample rank test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankSumTest {
    /// Mann–Whitney U of the first sample (`R₁ − n₁(n₁+1)/2`); for [`ranksums`] the rank sum R₁.
    pub statistic: f64,
    /// Signed standard normal score (positive when the first sample tends to be larger).
    pub z: f64,
    /// Two-sided p-value, in [0, 1].
    pub p: f64,
}

/// Wilcoxon rank-sum (Mann–Whitney U) test, two-sided, normal approximation with tie and
/// continuity corrections; matches `scipy.stats.mannwhitneyu(method="asymptotic")`.
/// Identical samples (zero variance after the tie correction) give z = 0, p = 1.
pub fn mann_whitney_u(a: &[f64], b: &[f64]) -> Result<RankSumTest, StatsError> {
    check("rank-sum test (first sample)", a, 1)?;
    check("rank-sum test (second sample)", b, 1)?;
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let n = n1 + n2;
    let all: Vec<f64> = a.iter().chain(b).copied().collect();
    let (ranks, tie_term) = ranks_and_ties(&all);
    let r1: f64 = ranks[..a.len()].iter().sum();
    let u1 = r1 - n1 * (n1 + 1.0) / 2.0;
    let mu = n1 * n2 / 2.0;
    let var = n1 * n2 / 12.0 * ((n + 1.0) - tie_term / (n * (n - 1.0)));
    let dev = ((u1 - mu).abs() - 0.5).max(0.0);
    let (z, p) = if var > 0.0 {
        let z = dev / var.sqrt();
        (z.copysign(u1 - mu), (2.0 * normal_sf(z)).min(1.0))
    } else {
        (0.0, 1.0)
    };
    Ok(RankSumTest {
        statistic: u1,
        z,
        p,
    })
}

/// `scipy.stats.ranksums`: rank-sum z without tie or continuity correction, two-sided.
pub fn ranksums(a: &[f64], b: &[f64]) -> Result<RankSumTest, StatsError> {
    check("ranksums (first sample)", a, 1)?;
    check("ranksums (second sample)", b, 1)?;
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let all: Vec<f64> = a.iter().chain(b).copied().collect();
    let (ranks, _) = ranks_and_ties(&all);
    let r1: f64 = ranks[..a.len()].iter().sum();
    let expected = n1 * (n1 + n2 + 1.0) / 2.0;
    let z = (r1 - expected) / (n1 * n2 * (n1 + n2 + 1.0) / 12.0).sqrt();
    Ok(RankSumTest {
        statistic: r1,
        z,
        p: (2.0 * normal_sf(z.abs())).min(1.0),
    })
}

/// Spearman's rank correlation and its two-sided p-value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spearman {
    pub rho: f64,
    pub p: f64,
}

/// Spearman's ρ of paired samples (at least 3 pairs, neither sample constant), with the
/// p-value of `scipy.stats.spearmanr` (t = ρ√((n−2)/(1−ρ²)), Student's t, n − 2 dof).
pub fn spearman(x: &[f64], y: &[f64]) -> Result<Spearman, StatsError> {
    if x.len() != y.len() {
        return Err(StatsError::LengthMismatch {
            what: "spearman",
            a: x.len(),
            b: y.len(),
        });
    }
    check("spearman (x)", x, 3)?;
    check("spearman (y)", y, 3)?;
    let rx = ranks_and_ties(x).0;
    let ry = ranks_and_ties(y).0;
    let n = x.len() as f64;
    let mx = rx.iter().sum::<f64>() / n;
    let my = ry.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 || syy == 0.0 {
        return Err(StatsError::Constant { what: "spearman" });
    }
    let rho = (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0);
    let dof = n - 2.0;
    let p = if rho.abs() == 1.0 {
        0.0
    } else {
        let t = rho * (dof / ((1.0 + rho) * (1.0 - rho))).sqrt();
        (2.0 * student_t_sf(t.abs(), dof)).min(1.0)
    };
    Ok(Spearman { rho, p })
}

/// Complementary error function; relative error below 5e-15 over the real line (checked
/// against mpmath on a 0.05 grid over [−3, 12]).
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 0.5 {
        return 1.0 - erf_series(x);
    }
    if x > 27.3 {
        return 0.0;
    }
    // Laplace's continued fraction erfc(x) = e^{-x²}/√π · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + …)))).
    exp_neg_sq(x, 1.0) / (PI.sqrt() * laplace_fraction(x, 0.5))
}

/// x + s/(x + 2s/(x + 3s/(x + …))) by the modified Lentz method (converges for x ≳ 1).
fn laplace_fraction(x: f64, s: f64) -> f64 {
    let tiny = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut d = 0.0;
    for n in 1..2000 {
        let a = n as f64 * s;
        d = x + a * d;
        if d.abs() < tiny {
            d = tiny;
        }
        d = 1.0 / d;
        c = x + a / c;
        if c.abs() < tiny {
            c = tiny;
        }
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    f
}

/// e^{-k·x²} for k = 1 or ½ without the rounding error of x²: x is split into a 26-bit head
/// (whose square, and half of it, are exact) and a small tail.
fn exp_neg_sq(x: f64, k: f64) -> f64 {
    let c = 134_217_729.0 * x;
    let hi = c - (c - x);
    let lo = x - hi;
    (-(k * (hi * hi))).exp() * (-(k * (2.0 * hi * lo + lo * lo))).exp()
}

/// Error function.
pub fn erf(x: f64) -> f64 {
    if x.abs() < 1.0 {
        erf_series(x)
    } else {
        1.0 - erfc(x)
    }
}

/// erf(x) = 2x e^{-x²}/√π · Σ (2x²)ⁿ / (1·3·…·(2n+1)): all terms positive, no cancellation.
fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    for n in 1..200 {
        term *= 2.0 * x2 / (2 * n + 1) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    2.0 * x * (-x2).exp() / PI.sqrt() * sum
}

/// Standard normal CDF Φ(z).
pub fn normal_cdf(z: f64) -> f64 {
    normal_sf(-z)
}

/// Standard normal survival function 1 − Φ(z); relative error below 5e-15 down to the
/// underflow at z ≈ 38.5.
pub fn normal_sf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    if z < 0.7 {
        return 0.5 * erfc(z / std::f64::consts::SQRT_2);
    }
    if z > 38.5 {
        return 0.0;
    }
    // Mills ratio (1 − Φ)/φ = 1/(z + 1/(z + 2/(z + 3/(z + …)))), evaluated in z itself so the
    // rounding of z/√2 is not amplified in the tail.
    exp_neg_sq(z, 0.5) / ((2.0 * PI).sqrt() * laplace_fraction(z, 1.0))
}

/// ln Γ(x) for x > 0: Stirling's series at x ≥ 15, shifted down by the recurrence below that.
pub fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    let mut shift = 0.0;
    let mut z = x;
    while z < 15.0 {
        shift += z.ln();
        z += 1.0;
    }
    let inv = 1.0 / z;
    let inv2 = inv * inv;
    // Bernoulli terms B₂ₖ / (2k(2k−1) z^{2k−1}), k = 1..6.
    let series = inv
        * (1.0 / 12.0
            + inv2
                * (-1.0 / 360.0
                    + inv2
                        * (1.0 / 1260.0
                            + inv2
                                * (-1.0 / 1680.0
                                    + inv2 * (1.0 / 1188.0 + inv2 * (-691.0 / 360360.0))))));
    (z - 0.5) * z.ln() - z + 0.5 * (2.0 * PI).ln() + series - shift
}

/// Regularised incomplete beta I_x(a, b) for a, b > 0 and x in [0, 1].
pub fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    let valid = (0.0..=1.0).contains(&x) && a > 0.0 && b > 0.0;
    if !valid {
        return f64::NAN;
    }
    if x == 0.0 || x == 1.0 {
        return x;
    }
    let ln_front = a * x.ln() + b * (1.0 - x).ln() + ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b);
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(x, a, b) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(1.0 - x, b, a) / b
    }
}

/// The continued fraction 1/(1 + d₁/(1 + d₂/(1 + …))) of I_x(a, b) (DLMF 8.17.22), modified Lentz.
fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    let tiny = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    if d.abs() < tiny {
        d = tiny;
    }
    d = 1.0 / d;
    let mut f = d;
    for m in 1..1000 {
        let m = m as f64;
        // Even step d_{2m} = m(b−m)x / ((a+2m−1)(a+2m)).
        let num = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        d = 1.0 + num * d;
        if d.abs() < tiny {
            d = tiny;
        }
        c = 1.0 + num / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        f *= d * c;
        // Odd step d_{2m+1} = −(a+m)(a+b+m)x / ((a+2m)(a+2m+1)).
        let num = -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
        d = 1.0 + num * d;
        if d.abs() < tiny {
            d = tiny;
        }
        c = 1.0 + num / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let delta = d * c;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    f
}

/// Survival function of Student's t with `dof` degrees of freedom, P(T > t).
pub fn student_t_sf(t: f64, dof: f64) -> f64 {
    if t.is_nan() || dof.is_nan() || dof <= 0.0 {
        return f64::NAN;
    }
    let tail = 0.5 * incomplete_beta(dof / (dof + t * t), dof / 2.0, 0.5);
    if t >= 0.0 { tail } else { 1.0 - tail }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mcnemar_exact_and_chi_square_match_statsmodels() {
        // 3 trials only the first passes, 9 only the second: exact, 2·P(X ≤ 3 | n = 12).
        let mut a = vec![true; 3];
        a.extend(vec![false; 9]);
        a.extend(vec![true; 50]);
        let mut b = vec![false; 3];
        b.extend(vec![true; 9]);
        b.extend(vec![true; 50]);
        let t = mcnemar(&a, &b).unwrap();
        assert_eq!((t.first_only, t.second_only, t.exact), (3, 9, true));
        assert!((t.p - 0.14599609375).abs() < 1e-12, "{}", t.p);
        // 10 against 30 discordant trials: χ² = (|10 − 30| − 1)² / 40, p = 0.0026631.
        let a: Vec<bool> = (0..40).map(|i| i < 10).collect();
        let b: Vec<bool> = (0..40).map(|i| i >= 10).collect();
        let t = mcnemar(&a, &b).unwrap();
        assert!(!t.exact);
        assert!((t.p - 0.002663119259138554).abs() < 1e-9, "{}", t.p);
        // The test is symmetric and identical outcomes give p = 1.
        assert!((mcnemar(&b, &a).unwrap().p - t.p).abs() < 1e-15);
        assert_eq!(mcnemar(&a, &a).unwrap().p, 1.0);
        assert!(mcnemar(&a, &a[1..]).is_err());
    }

    #[test]
    fn wilson_interval_matches_published_values() {
        let (lo, hi) = wilson_interval(180, 200, Z95);
        assert!((lo - 0.8505941875672826).abs() < 1e-12 && (hi - 0.9343295513309041).abs() < 1e-12);
        let (lo, hi) = wilson_interval(0, 10, Z95);
        assert!(lo == 0.0 && (hi - 0.2775327998628892).abs() < 1e-12);
        let (lo, hi) = wilson_interval(10, 10, Z95);
        assert!((lo - 0.7224672001371107).abs() < 1e-12 && hi <= 1.0);
        assert_eq!(wilson_interval(0, 0, Z95), (0.0, 1.0));
    }

    fn close(got: f64, want: f64, rel: f64) {
        let tol = rel * want.abs().max(f64::MIN_POSITIVE);
        assert!(
            (got - want).abs() <= tol,
            "got {got:e}, want {want:e} (rel {rel:e})"
        );
    }

    // Reference values from scipy 1.17.1 / numpy; each block names the call.
    const A: [f64; 8] = [0.81, 0.92, 0.75, 0.88, 0.95, 0.79, 0.85, 0.90];
    const B: [f64; 7] = [0.62, 0.71, 0.80, 0.68, 0.74, 0.66, 0.77];
    const C: [f64; 10] = [1.0, 2.0, 2.0, 3.0, 3.0, 3.0, 4.0, 5.0, 5.0, 6.0];
    const D: [f64; 11] = [2.0, 3.0, 3.0, 4.0, 4.0, 5.0, 5.0, 5.0, 6.0, 7.0, 7.0];

    #[test]
    fn mean_and_sample_std() {
        // numpy.mean(A), numpy.std(A, ddof=1)
        close(mean(&A).unwrap(), 0.85625, 1e-15);
        close(sample_std(&A).unwrap(), 0.06885543862739839, 1e-14);
        assert_eq!(sample_std(&[2.0, 2.0, 2.0]).unwrap(), 0.0);
        assert!(matches!(mean(&[]), Err(StatsError::TooFew { .. })));
        assert!(matches!(sample_std(&[1.0]), Err(StatsError::TooFew { .. })));
        assert!(matches!(
            mean(&[1.0, f64::NAN]),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn average_ranks_with_ties() {
        // scipy.stats.rankdata(C)
        assert_eq!(
            average_ranks(&C).unwrap(),
            vec![1.0, 2.5, 2.5, 5.0, 5.0, 5.0, 7.0, 8.5, 8.5, 10.0]
        );
        assert_eq!(
            average_ranks(&[3.0, 1.0, 2.0]).unwrap(),
            vec![3.0, 1.0, 2.0]
        );
        assert_eq!(average_ranks(&[7.0; 4]).unwrap(), vec![2.5; 4]);
        assert!(average_ranks(&[]).unwrap().is_empty());
    }

    #[test]
    fn mann_whitney_matches_scipy_asymptotic() {
        // scipy.stats.mannwhitneyu(A, B, method='asymptotic') -> U=53.0, p=0.004577922357685606
        let r = mann_whitney_u(&A, &B).unwrap();
        assert_eq!(r.statistic, 53.0);
        close(r.p, 0.004577922357685606, 1e-12);
        assert!(r.z > 0.0);
        // Swapping the samples mirrors U and z, keeps p.
        let s = mann_whitney_u(&B, &A).unwrap();
        assert_eq!(s.statistic, 56.0 - 53.0);
        close(s.p, r.p, 1e-14);
        assert_eq!(s.z, -r.z);
        // With ties: scipy.stats.mannwhitneyu(C, D, method='asymptotic') -> U=32.5, p=0.11526289953520917
        let t = mann_whitney_u(&C, &D).unwrap();
        assert_eq!(t.statistic, 32.5);
        close(t.p, 0.11526289953520917, 1e-12);
        assert!(t.z < 0.0);
        // Success-rate-like data with heavy ties:
        // e = [1.0]*150+[0.9]*30+[0.8]*20; f = [1.0]*120+[0.9]*40+[0.7]*25+[0.0]*15
        // scipy.stats.mannwhitneyu(e, f, method='asymptotic') -> U=23600.0, p=0.0001718826673661678
        let e: Vec<f64> = [vec![1.0; 150], vec![0.9; 30], vec![0.8; 20]].concat();
        let f: Vec<f64> = [vec![1.0; 120], vec![0.9; 40], vec![0.7; 25], vec![0.0; 15]].concat();
        let big = mann_whitney_u(&e, &f).unwrap();
        assert_eq!(big.statistic, 23600.0);
        close(big.p, 0.0001718826673661678, 1e-11);
    }

    #[test]
    fn ranksums_matches_scipy() {
        // scipy.stats.ranksums(A, B) -> z=2.893187811789223, p=0.0038135318825820684
        let r = ranksums(&A, &B).unwrap();
        close(r.z, 2.893187811789223, 1e-14);
        close(r.p, 0.0038135318825820684, 1e-12);
        // scipy.stats.ranksums(C, D) -> z=-1.5844022779939433, p=0.11310220386717557
        let t = ranksums(&C, &D).unwrap();
        close(t.z, -1.5844022779939433, 1e-14);
        close(t.p, 0.11310220386717557, 1e-12);
    }

    #[test]
    fn all_equal_samples_give_p_one() {
        // scipy.stats.mannwhitneyu([0.5]*6, [0.5]*9, method='asymptotic') -> U=27.0, p=1.0
        let r = mann_whitney_u(&[0.5; 6], &[0.5; 9]).unwrap();
        assert_eq!(r.statistic, 27.0);
        assert_eq!((r.z, r.p), (0.0, 1.0));
        // scipy.stats.ranksums([0.5]*6, [0.5]*9) -> z=0.0, p=1.0
        let s = ranksums(&[0.5; 6], &[0.5; 9]).unwrap();
        assert_eq!((s.z, s.p), (0.0, 1.0));
        // One value each, equal and unequal: no NaN.
        let one = mann_whitney_u(&[1.0], &[1.0]).unwrap();
        assert_eq!(one.p, 1.0);
        let two = mann_whitney_u(&[1.0], &[2.0]).unwrap();
        assert!(two.p.is_finite() && two.p <= 1.0);
        assert!(mann_whitney_u(&[], &[1.0]).is_err());
    }

    #[test]
    fn spearman_matches_scipy() {
        // scipy.stats.spearmanr(x, y) -> rho=0.8975903614457831, p=0.002483100689133018
        let x = [1.2, 2.3, 2.3, 4.1, 5.0, 6.6, 7.1, 8.8];
        let y = [2.0, 1.5, 3.3, 3.3, 6.0, 5.5, 9.1, 8.0];
        let s = spearman(&x, &y).unwrap();
        close(s.rho, 0.8975903614457831, 1e-14);
        close(s.p, 0.002483100689133018, 1e-11);
        // scipy.stats.spearmanr(1..10, [2,1,4,3,6,5,8,7,10,9]) -> 0.9393939393939393, 5.4840529985136686e-05
        let a: Vec<f64> = (1..=10).map(f64::from).collect();
        let b = [2.0, 1.0, 4.0, 3.0, 6.0, 5.0, 8.0, 7.0, 10.0, 9.0];
        let s = spearman(&a, &b).unwrap();
        close(s.rho, 0.9393939393939393, 1e-14);
        close(s.p, 5.4840529985136686e-05, 1e-10);
        // scipy.stats.spearmanr([3,1,4,1,5,9,2,6,5,3,5], [2,7,1,8,2,8,1,8,2,8,4]) -> 0.1384567651467695, 0.6847503048108998
        let c = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0, 5.0, 3.0, 5.0];
        let d = [2.0, 7.0, 1.0, 8.0, 2.0, 8.0, 1.0, 8.0, 2.0, 8.0, 4.0];
        let s = spearman(&c, &d).unwrap();
        close(s.rho, 0.1384567651467695, 1e-13);
        close(s.p, 0.6847503048108998, 1e-12);
        // Perfect monotone relation: ρ = ±1, p = 0.
        let s = spearman(&a, &a.iter().map(|v| -v.powi(3)).collect::<Vec<_>>()).unwrap();
        assert_eq!((s.rho, s.p), (-1.0, 0.0));
        assert!(matches!(
            spearman(&a, &[1.0; 10]),
            Err(StatsError::Constant { .. })
        ));
        assert!(matches!(
            spearman(&a, &b[..9]),
            Err(StatsError::LengthMismatch { .. })
        ));
        assert!(matches!(
            spearman(&a[..2], &b[..2]),
            Err(StatsError::TooFew { .. })
        ));
    }

    #[test]
    fn erfc_and_normal_match_scipy() {
        // (z, erfc(z), Φ(z), 1 − Φ(z)) from mpmath at 50 digits (mpmath.erfc, mpmath.ncdf(z),
        // mpmath.ncdf(-z)); scipy.special.erfc / scipy.stats.norm agree to ~1e-14 (their tail
        // at z = 12 is off by 1.5e-14 relative).
        let table = [
            (-8.0, 2.0, 6.220960574271784e-16, 0.9999999999999993),
            (
                -3.0,
                1.9999779095030015,
                0.0013498980316300946,
                0.9986501019683699,
            ),
            (
                -1.96,
                1.9944262754648279,
                0.024997895148220435,
                0.9750021048517795,
            ),
            (
                -0.5,
                1.5204998778130465,
                0.3085375387259869,
                0.6914624612740131,
            ),
            (0.0, 1.0, 0.5, 0.5),
            (
                0.3,
                0.6713732405408726,
                0.6179114221889527,
                0.3820885778110474,
            ),
            (
                1.0,
                0.15729920705028513,
                0.8413447460685429,
                0.15865525393145705,
            ),
            (
                1.5,
                0.033894853524689274,
                0.9331927987311419,
                0.06680720126885807,
            ),
            (
                2.0,
                0.004677734981047266,
                0.9772498680518208,
                0.02275013194817921,
            ),
            (
                2.5,
                0.0004069520174449589,
                0.9937903346742238,
                0.006209665325776135,
            ),
            (
                3.7,
                1.6715105790914599e-07,
                0.9998922002665226,
                0.00010779973347738826,
            ),
            (
                5.0,
                1.537459794428035e-12,
                0.9999997133484281,
                2.866515718791939e-07,
            ),
            (
                8.0,
                1.1224297172982926e-29,
                0.9999999999999993,
                6.220960574271784e-16,
            ),
            (12.0, 1.3562611692059042e-64, 1.0, 1.776482112077679e-33),
            (27.0, 0.0, 1.0, 7.389481006885018e-161),
            (37.0, 0.0, 1.0, 5.725571222524577e-300),
        ];
        for (z, e, cdf, sf) in table {
            if e == 0.0 {
                assert!(erfc(z) < 1e-300);
            } else {
                close(erfc(z), e, 4e-15);
            }
            close(normal_cdf(z), cdf, 4e-15);
            close(normal_sf(z), sf, 4e-15);
        }
        close(erf(0.3), 1.0 - 0.6713732405408726, 1e-14);
        assert_eq!(erf(0.0), 0.0);
        assert!(erfc(f64::NAN).is_nan());
    }

    #[test]
    fn ln_gamma_beta_and_t_match_scipy() {
        // scipy.special.gammaln(x)
        for (x, want) in [
            (0.5, 0.5723649429247),
            (1.5, -0.12078223763524526),
            (2.5, 0.2846828704729192),
            (3.0, std::f64::consts::LN_2),
            (7.5, 7.534364236758734),
            (10.0, 12.801827480081469),
            (15.5, 26.536914491115613),
            (100.0, 359.1342053695754),
            (1234.5, 7550.550901077894),
        ] {
            close(ln_gamma(x), want, 1e-13);
        }
        assert!(ln_gamma(1.0).abs() < 1e-14);
        // scipy.special.betainc(a, b, x)
        for (x, a, b, want) in [
            (0.3, 2.0, 3.0, 0.34829999999999994),
            (0.9, 0.5, 0.5, 0.7951672353008665),
            (0.1, 5.0, 0.5, 2.5705896992293723e-06),
            (0.7, 50.0, 0.5, 2.5571939944368708e-09),
        ] {
            close(incomplete_beta(x, a, b), want, 1e-12);
        }
        // scipy.stats.t.sf(t, df)
        for (t, df, want) in [
            (0.5, 3.0, 0.3257239824240755),
            (2.0, 5.0, 0.050969739414929174),
            (-1.3, 10.0, 0.8886170913965777),
            (4.0, 1.0, 0.07797913037736932),
            (2.5, 30.0, 0.009057824534033344),
            (1.0, 200.0, 0.15925942395487336),
            (10.0, 8.0, 4.2440907638142445e-06),
        ] {
            close(student_t_sf(t, df), want, 1e-12);
        }
    }
}
