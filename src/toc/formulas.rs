//! The paper's scoring formulas, free of any robot or world: the joint-limit weight t_i,
//! joint-limit-weighted kinematic isotropy (JLWKI) and the cardinality weight β; and one
//! extension the paper does not have, the clearance factor of clearance-aware dexterity.
//!
//! # Clearance factor (not in the paper)
//!
//! The paper's dexterity "does not account for environmental constraints". With
//! `--clearance D0` each goal's JLWKI is multiplied by
//!
//! ```text
//! c(d) = 1 − (1 − d/D0)²   for 0 ≤ d < D0,    c(d) = 1 for d ≥ D0,    c(d) = 0 for d ≤ 0,
//! ```
//!
//! where d is the arm's closest distance (m) to the environment or the person, beyond their
//! safety margins (one closest-distance query per arm collision shape). c is continuous,
//! increasing in d, has zero slope at D0 (a goal just beyond D0 and one just inside score
//! alike) and falls fastest near contact. TC-manipulability becomes the mean of c·F, and the
//! objective α·P_R + β(n)·P_M is otherwise unchanged; without the flag c ≡ 1 is never computed.

/// Parameters of the joint-limit weighting and of the objective (paper, "Configuration Scoring"
/// and "Optimization"). Defaults are the paper's values.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FormulaParams {
    /// η: the weight at a joint limit (0.5 halves the isotropy there).
    pub eta: f64,
    /// ζ: the shape of the penalty (1/20: penalty starts beyond ~75 % of the range).
    pub zeta: f64,
    /// a: the order of the task space (6 for position and orientation).
    pub order: f64,
    /// α: weight of TC-reachability.
    pub alpha: f64,
    /// β for one configuration (0.1); each extra configuration multiplies it by `beta_decay`.
    pub beta0: f64,
    pub beta_decay: f64,
}

impl Default for FormulaParams {
    fn default() -> Self {
        Self {
            eta: 0.5,
            zeta: 1.0 / 20.0,
            order: 6.0,
            alpha: 1.0,
            beta0: 0.1,
            beta_decay: 0.95,
        }
    }
}

impl FormulaParams {
    /// The clearance factor c(d) for a closest distance `d` and the distance `d0` beyond which
    /// clearance no longer matters (see the module docs): 1 − (1 − d/d0)² below d0, 1 beyond.
    pub fn clearance_factor(&self, d: f64, d0: f64) -> f64 {
        if d >= d0 {
            1.0
        } else if d <= 0.0 {
            0.0
        } else {
            let r = 1.0 - d / d0;
            1.0 - r * r
        }
    }

    /// β(n) = β0 · decay^(n−1) for a set of `n` configurations.
    pub fn beta(&self, n: usize) -> f64 {
        self.beta0 * self.beta_decay.powi(n.saturating_sub(1) as i32)
    }

    /// t_i = 1 − η^κ with κ = (q_r − |q_r − q + q⁻|)/(ζ q_r) + 1 and q_r = (q⁺ − q⁻)/2.
    /// Gives η⁰·… = 1 − η at a limit and ≈ 1 at the centre of the range.
    pub fn joint_limit_weight(&self, q: f64, lower: f64, upper: f64) -> f64 {
        let qr = 0.5 * (upper - lower);
        if qr <= 0.0 {
            return 1.0 - self.eta;
        }
        let kappa = (qr - (qr - q + lower).abs()) / (self.zeta * qr) + 1.0;
        // Inside the limits κ ≥ 1. Past a limit (a value read from a file, not an IK
        // solution) the weight is 0, not negative or -inf: η^κ would grow without bound.
        1.0 - self.eta.powf(kappa.max(0.0))
    }

    /// JLWKI = det(J T Jᵀ)^(1/a) / (tr(J T Jᵀ)/a) for a 6×N Jacobian `j` (rows vx vy vz wx wy wz)
    /// and joint weights `t`. Zero at a singularity.
    pub fn jlwki<const N: usize>(&self, j: &[[f64; N]; 6], t: &[f64; N]) -> f64 {
        // A = J T Jᵀ, symmetric 6×6.
        let mut a = [[0.0f64; 6]; 6];
        for r in 0..6 {
            for c in r..6 {
                let mut s = 0.0;
                for k in 0..N {
                    s += j[r][k] * t[k] * j[c][k];
                }
                a[r][c] = s;
                a[c][r] = s;
            }
        }
        let trace: f64 = (0..6).map(|i| a[i][i]).sum();
        if trace <= 0.0 || !trace.is_finite() {
            return 0.0;
        }
        match cholesky_det(&a) {
            Some(det) if det > 0.0 => det.powf(1.0 / self.order) / (trace / self.order),
            _ => 0.0,
        }
    }
}

/// Determinant of a symmetric positive semi-definite 6×6 matrix by Cholesky; `None` when it is
/// not positive definite (a singular arm pose).
fn cholesky_det(a: &[[f64; 6]; 6]) -> Option<f64> {
    let mut l = [[0.0f64; 6]; 6];
    let mut det = 1.0;
    for i in 0..6 {
        for j in 0..=i {
            let mut s = a[i][j];
            for (lik, ljk) in l[i].iter().zip(&l[j]).take(j) {
                s -= lik * ljk;
            }
            if i == j {
                if s <= 1e-300 {
                    return None;
                }
                l[i][i] = s.sqrt();
                det *= s;
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(det)
}

#[cfg(test)]
mod tests {
    #[test]
    fn clearance_factor_is_monotone_and_one_beyond_d0() {
        let f = super::FormulaParams::default();
        let d0 = 0.1;
        let mut last = f.clearance_factor(-0.01, d0);
        assert_eq!(last, 0.0);
        assert_eq!(f.clearance_factor(0.0, d0), 0.0);
        for i in 1..=400 {
            let d = i as f64 * 0.0005;
            let c = f.clearance_factor(d, d0);
            assert!(c >= last, "not monotone at d = {d}: {c} < {last}");
            assert!((0.0..=1.0).contains(&c));
            if d >= d0 {
                assert_eq!(c, 1.0, "d = {d}");
            } else {
                assert!(c < 1.0, "d = {d}");
            }
            last = c;
        }
        assert_eq!(f.clearance_factor(0.05, d0), 0.75);
    }

    use super::*;

    #[test]
    fn weight_is_half_at_limits_and_one_at_centre() {
        let p = FormulaParams::default();
        assert!((p.joint_limit_weight(-1.0, -1.0, 3.0) - 0.5).abs() < 1e-12);
        assert!((p.joint_limit_weight(3.0, -1.0, 3.0) - 0.5).abs() < 1e-12);
        let centre = p.joint_limit_weight(1.0, -1.0, 3.0);
        assert!((centre - (1.0 - 0.5f64.powi(21))).abs() < 1e-15);
        // 75 % of the way from the centre to a limit: κ = (2 − 1.5)/(ζ·2) + 1 = 6.
        let q = 1.0 + 0.75 * 2.0;
        assert!((p.joint_limit_weight(q, -1.0, 3.0) - (1.0 - 0.5f64.powf(6.0))).abs() < 1e-12);
        // Symmetric about the centre and monotone toward the limits.
        let mut last = 0.0;
        for i in 0..=20 {
            let q = -1.0 + 2.0 * i as f64 / 20.0;
            let w = p.joint_limit_weight(q, -1.0, 3.0);
            let mirrored = p.joint_limit_weight(2.0 - q, -1.0, 3.0);
            assert!((w - mirrored).abs() < 1e-12);
            assert!(w >= last);
            last = w;
        }
    }

    #[test]
    fn jlwki_of_isotropic_jacobian_is_one() {
        let p = FormulaParams::default();
        let mut j = [[0.0; 6]; 6];
        for (i, row) in j.iter_mut().enumerate() {
            row[i] = 2.5;
        }
        assert!((p.jlwki(&j, &[1.0; 6]) - 1.0).abs() < 1e-12);
        // Uniform weights keep isotropy; a 7th redundant column of zeros changes nothing.
        let mut j7 = [[0.0; 7]; 6];
        for (i, row) in j7.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        assert!((p.jlwki(&j7, &[0.5; 7]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn jlwki_known_anisotropic_value_and_singularity() {
        let p = FormulaParams::default();
        // J = diag(1, 1, 1, 1, 1, 2): A = diag(1,1,1,1,1,4): det^(1/6) = 4^(1/6), tr/6 = 9/6.
        let mut j = [[0.0; 6]; 6];
        for (i, row) in j.iter_mut().enumerate() {
            row[i] = if i == 5 { 2.0 } else { 1.0 };
        }
        let expect = 4f64.powf(1.0 / 6.0) / 1.5;
        assert!((p.jlwki(&j, &[1.0; 6]) - expect).abs() < 1e-12);
        // Halving one joint's weight: A = diag(1,1,1,1,1,2) → 2^(1/6)/(7/6).
        let mut t = [1.0; 6];
        t[5] = 0.5;
        let expect = 2f64.powf(1.0 / 6.0) / (7.0 / 6.0);
        assert!((p.jlwki(&j, &t) - expect).abs() < 1e-12);
        j[2][2] = 0.0;
        assert_eq!(p.jlwki(&j, &[1.0; 6]), 0.0);
    }

    #[test]
    fn beta_follows_cardinality() {
        let p = FormulaParams::default();
        assert!((p.beta(1) - 0.1).abs() < 1e-15);
        assert!((p.beta(2) - 0.095).abs() < 1e-15);
    }
}
