//! CMA-ES (covariance matrix adaptation evolution strategy) with box bounds and IPOP restarts.
//!
//! The update equations follow N. Hansen, "The CMA Evolution Strategy: A Tutorial" (2016):
//! weighted recombination with positive weights on the μ best samples, cumulative step-size
//! adaptation (CSA) with the `h_σ` stall, rank-one plus rank-μ covariance update, and a lazy
//! eigen decomposition. Static strategy constants live in [`CmaesParams`]; the changing state
//! lives in [`Cmaes`] with an `ask`/`tell` loop. [`minimize`] drives it, evaluates each
//! population in parallel (results in index order, so runs are bit-identical for any thread
//! count) and restarts with a doubled population when a run ends without converging.
//!
//! Coordinates: the search runs on `x = mean + σ · s ⊙ y` with `y ~ N(0, C)`, where `s` holds
//! the per-coordinate initial standard deviations (the TOC search uses σ₀ = 1 and per-coordinate
//! stds, like pycma's `CMA_stds`). `C` starts as the identity, so the covariance is adapted in
//! the coordinates scaled by `s`; TolX and `max_std` are measured in the original units.
//!
//! Box bounds: every sample is drawn unbounded ("raw") and the objective is evaluated at its
//! projection onto the box (coordinate-wise clipping), so the objective never sees a point
//! outside the bounds. The strategy itself is told about the raw sample with the fitness of the
//! clipped point plus a quadratic penalty on the raw-to-clipped distance,
//! `w · Σ_j ((raw_j − clipped_j)/s_j)²`, with `w = IQR(f) / (σ² · mean_j C_jj)`: a sample one
//! standard deviation outside the box costs about one inter-quartile range of the generation's
//! fitness, which keeps the mean near the feasible box at every scale without a tuning constant
//! (when the IQR is zero, a tiny relative weight keeps the ranking right). The best point
//! reported is always a clipped (feasible) point with its unpenalised fitness.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};

/// Why a CMA-ES run could not be set up or continued.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CmaesError {
    #[error("CMA-ES dimension must be at least 1")]
    ZeroDimension,
    #[error("CMA-ES population size {0} is too small (at least 2 is needed)")]
    PopulationTooSmall(usize),
    #[error("CMA-ES {what} has length {got}, expected {expected}")]
    LengthMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("CMA-ES {what}[{index}] = {value} is invalid: {reason}")]
    InvalidValue {
        what: &'static str,
        index: usize,
        value: f64,
        reason: &'static str,
    },
    #[error("CMA-ES parameter {name} = {value} is invalid: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("CMA-ES tell() was called without a preceding ask()")]
    TellWithoutAsk,
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Termination {
    /// `max_iter` generations were used up without any convergence criterion firing.
    MaxIter,
    /// The best values of the recent generations and all values of the last one lie within `tolfun`.
    TolFun,
    /// The best values of the recent generations lie within `tolfunhist`.
    TolFunHist,
    /// Every coordinate's standard deviation (and `σ·p_c`) is below `tolx`.
    TolX,
    /// Neither the best nor the median fitness improved over `tol_stagnation` generations.
    Stagnation,
    /// The covariance condition number exceeded `tol_condition` (or became non-finite).
    ConditionCov,
    /// A fitness at or below `ftarget` was found.
    FTarget,
    /// The caller's cancel flag was raised.
    Cancelled,
}

impl Termination {
    /// True for the criteria that mean the run converged (not out of budget, target or cancel).
    pub fn is_converged(self) -> bool {
        matches!(
            self,
            Termination::TolFun
                | Termination::TolFunHist
                | Termination::TolX
                | Termination::Stagnation
                | Termination::ConditionCov
        )
    }
}

/// Static strategy parameters and stopping tolerances.
///
/// The strategy constants (`mu` .. `eigen_interval`) follow from `dim` and `lambda`;
/// [`CmaesParams::new`] and [`CmaesParams::with_population`] set them to the tutorial defaults.
/// Tolerances and bounds may be edited freely; [`CmaesParams::validate`] checks everything.
#[derive(Debug, Clone, PartialEq)]
pub struct CmaesParams {
    /// Search-space dimension n.
    pub dim: usize,
    /// Population size λ (default 4 + ⌊3 ln n⌋).
    pub lambda: usize,
    /// Number of parents μ = ⌊λ/2⌋.
    pub mu: usize,
    /// Recombination weights (μ positive values summing to 1, decreasing).
    pub weights: Vec<f64>,
    /// Variance-effective selection mass 1/Σw².
    pub mueff: f64,
    /// Learning rate of the mean (1 in the tutorial; the TOC authors used 0.25).
    pub c_mean: f64,
    /// Cumulation constant of the step-size path.
    pub c_sigma: f64,
    /// Step-size damping.
    pub d_sigma: f64,
    /// Cumulation constant of the covariance path.
    pub c_c: f64,
    /// Rank-one learning rate.
    pub c1: f64,
    /// Rank-μ learning rate.
    pub c_mu: f64,
    /// E‖N(0, I)‖ ≈ √n (1 − 1/(4n) + 1/(21n²)).
    pub chi_n: f64,
    /// Generations between eigen decompositions (lazy update).
    pub eigen_interval: usize,
    /// Initial step size σ₀ (multiplies the per-coordinate stds).
    pub sigma0: f64,
    /// Maximum number of generations per run.
    pub max_iter: usize,
    /// TolFun (1e-3 in the TOC authors' setup).
    pub tolfun: f64,
    /// TolFunHist.
    pub tolfunhist: f64,
    /// TolX, in the units of x.
    pub tolx: f64,
    /// Window (generations) of the stagnation test; 0 disables it.
    pub tol_stagnation: usize,
    /// Largest allowed condition number of C.
    pub tol_condition: f64,
    /// Optional cap on any coordinate's standard deviation (units of x); σ is reduced to honour it.
    pub max_std: Option<f64>,
    /// Stop as soon as a fitness ≤ ftarget is seen.
    pub ftarget: Option<f64>,
    /// Lower bound per coordinate (−∞ for none).
    pub lower: Vec<f64>,
    /// Upper bound per coordinate (+∞ for none).
    pub upper: Vec<f64>,
    /// IPOP: how many times [`minimize`] may restart with a doubled population after MaxIter.
    pub max_restarts: usize,
}

impl CmaesParams {
    /// Default parameters for dimension `dim`: λ = 4 + ⌊3 ln n⌋, unbounded, tolerances of the
    /// TOC authors' pycma setup (tolfun 1e-3, tolfunhist 1e-12, tolx 5e-4, stagnation 100,
    /// 1000 generations), σ₀ = 1, one IPOP restart.
    pub fn new(dim: usize) -> Result<Self, CmaesError> {
        if dim == 0 {
            return Err(CmaesError::ZeroDimension);
        }
        let lambda = 4 + (3.0 * (dim as f64).ln()).floor() as usize;
        let mut p = CmaesParams {
            dim,
            lambda,
            mu: 0,
            weights: Vec::new(),
            mueff: 0.0,
            c_mean: 1.0,
            c_sigma: 0.0,
            d_sigma: 0.0,
            c_c: 0.0,
            c1: 0.0,
            c_mu: 0.0,
            chi_n: 0.0,
            eigen_interval: 1,
            sigma0: 1.0,
            max_iter: 1000,
            tolfun: 1e-3,
            tolfunhist: 1e-12,
            tolx: 5e-4,
            tol_stagnation: 100,
            tol_condition: 1e14,
            max_std: None,
            ftarget: None,
            lower: vec![f64::NEG_INFINITY; dim],
            upper: vec![f64::INFINITY; dim],
            max_restarts: 1,
        };
        p.set_strategy_constants(lambda)?;
        Ok(p)
    }

    /// The same tolerances and bounds with population size `lambda` and the matching constants.
    pub fn with_population(&self, lambda: usize) -> Result<Self, CmaesError> {
        let mut p = self.clone();
        p.set_strategy_constants(lambda)?;
        Ok(p)
    }

    /// The same parameters with box bounds (each `lower[i] ≤ upper[i]`, no NaN).
    pub fn with_bounds(&self, lower: &[f64], upper: &[f64]) -> Result<Self, CmaesError> {
        let mut p = self.clone();
        p.lower = lower.to_vec();
        p.upper = upper.to_vec();
        p.check_bounds()?;
        Ok(p)
    }

    fn set_strategy_constants(&mut self, lambda: usize) -> Result<(), CmaesError> {
        if lambda < 2 {
            return Err(CmaesError::PopulationTooSmall(lambda));
        }
        let n = self.dim as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mueff + 2.0) / (n + mueff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mueff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mueff / n) / (n + 4.0 + 2.0 * mueff / n);
        let c1 = 2.0 / ((n + 1.3).powi(2) + mueff);
        let c_mu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((n + 2.0).powi(2) + mueff));
        let chi_n = n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
        let eigen_interval = ((1.0 / ((c1 + c_mu) * n * 10.0)).floor() as usize).max(1);
        self.lambda = lambda;
        self.mu = mu;
        self.weights = weights;
        self.mueff = mueff;
        self.c_sigma = c_sigma;
        self.d_sigma = d_sigma;
        self.c_c = c_c;
        self.c1 = c1;
        self.c_mu = c_mu;
        self.chi_n = chi_n;
        self.eigen_interval = eigen_interval;
        Ok(())
    }

    fn check_bounds(&self) -> Result<(), CmaesError> {
        for (what, v) in [("lower", &self.lower), ("upper", &self.upper)] {
            if v.len() != self.dim {
                return Err(CmaesError::LengthMismatch {
                    what,
                    got: v.len(),
                    expected: self.dim,
                });
            }
            if let Some(i) = v.iter().position(|b| b.is_nan()) {
                return Err(CmaesError::InvalidValue {
                    what,
                    index: i,
                    value: v[i],
                    reason: "bound is NaN",
                });
            }
        }
        for i in 0..self.dim {
            if self.lower[i] > self.upper[i] {
                return Err(CmaesError::InvalidValue {
                    what: "lower",
                    index: i,
                    value: self.lower[i],
                    reason: "lower bound is above the upper bound",
                });
            }
        }
        Ok(())
    }

    /// Checks dimensions, constants and tolerances for consistency.
    pub fn validate(&self) -> Result<(), CmaesError> {
        if self.dim == 0 {
            return Err(CmaesError::ZeroDimension);
        }
        if self.lambda < 2 {
            return Err(CmaesError::PopulationTooSmall(self.lambda));
        }
        if self.mu == 0 || self.mu > self.lambda {
            return Err(CmaesError::InvalidParameter {
                name: "mu",
                value: self.mu as f64,
                reason: "must be in 1..=lambda",
            });
        }
        if self.weights.len() != self.mu {
            return Err(CmaesError::LengthMismatch {
                what: "weights",
                got: self.weights.len(),
                expected: self.mu,
            });
        }
        if let Some(i) = self
            .weights
            .iter()
            .position(|w| !(w.is_finite() && *w > 0.0))
        {
            return Err(CmaesError::InvalidValue {
                what: "weights",
                index: i,
                value: self.weights[i],
                reason: "weights must be positive and finite",
            });
        }
        let positive = [
            ("mueff", self.mueff),
            ("c_mean", self.c_mean),
            ("c_sigma", self.c_sigma),
            ("d_sigma", self.d_sigma),
            ("c_c", self.c_c),
            ("chi_n", self.chi_n),
            ("sigma0", self.sigma0),
            ("tol_condition", self.tol_condition),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(CmaesError::InvalidParameter {
                    name,
                    value,
                    reason: "must be positive and finite",
                });
            }
        }
        for (name, value) in [("c_sigma", self.c_sigma), ("c_c", self.c_c)] {
            if value >= 1.0 {
                return Err(CmaesError::InvalidParameter {
                    name,
                    value,
                    reason: "must be below 1",
                });
            }
        }
        if !(self.c1 >= 0.0 && self.c_mu >= 0.0 && self.c1 + self.c_mu <= 1.0) {
            return Err(CmaesError::InvalidParameter {
                name: "c1 + c_mu",
                value: self.c1 + self.c_mu,
                reason: "learning rates must be non-negative and sum to at most 1",
            });
        }
        for (name, value) in [
            ("tolfun", self.tolfun),
            ("tolfunhist", self.tolfunhist),
            ("tolx", self.tolx),
        ] {
            if value.is_nan() || value < 0.0 {
                return Err(CmaesError::InvalidParameter {
                    name,
                    value,
                    reason: "must be non-negative",
                });
            }
        }
        if let Some(m) = self.max_std
            && (m.is_nan() || m <= 0.0)
        {
            return Err(CmaesError::InvalidParameter {
                name: "max_std",
                value: m,
                reason: "must be positive",
            });
        }
        if let Some(t) = self.ftarget
            && t.is_nan()
        {
            return Err(CmaesError::InvalidParameter {
                name: "ftarget",
                value: t,
                reason: "must not be NaN",
            });
        }
        if self.max_iter == 0 {
            return Err(CmaesError::InvalidParameter {
                name: "max_iter",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if self.eigen_interval == 0 {
            return Err(CmaesError::InvalidParameter {
                name: "eigen_interval",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        self.check_bounds()
    }

    /// Generations of best-fitness history used by TolFun and TolFunHist: 10 + ⌈30n/λ⌉.
    pub fn fun_history_len(&self) -> usize {
        10 + (30.0 * self.dim as f64 / self.lambda as f64).ceil() as usize
    }
}

/// The changing state of one CMA-ES run (minimises the fitness).
#[derive(Debug, Clone)]
pub struct Cmaes {
    p: CmaesParams,
    /// Per-coordinate scale s (initial stds).
    scale: Vec<f64>,
    mean: Vec<f64>,
    sigma: f64,
    /// Covariance in scaled coordinates, n×n row-major.
    c: Vec<f64>,
    /// Eigenvectors of C as columns (row-major n×n) and the square roots of its eigenvalues.
    b: Vec<f64>,
    d: Vec<f64>,
    /// C^{-1/2} = B D⁻¹ Bᵀ from the last decomposition.
    inv_sqrt_c: Vec<f64>,
    p_c: Vec<f64>,
    p_sigma: Vec<f64>,
    eigen_generation: usize,
    generation: usize,
    evaluations: usize,
    best_x: Vec<f64>,
    best_f: f64,
    /// Scaled steps y_k of the raw samples (λ × n) and the clipped candidates handed out.
    steps: Vec<Vec<f64>>,
    candidates: Vec<Vec<f64>>,
    penalized: Vec<f64>,
    order: Vec<usize>,
    scratch: Vec<f64>,
    yw: Vec<f64>,
    work: Vec<f64>,
    eig_a: Vec<f64>,
    hist_best: VecDeque<f64>,
    stag_best: VecDeque<f64>,
    stag_median: VecDeque<f64>,
    last_range: f64,
    numeric_failure: bool,
    stagnant: bool,
    asked: bool,
    rng: ChaCha8Rng,
}

impl Cmaes {
    /// A new run from mean `x0` with per-coordinate initial stds `stds` (times `sigma0`).
    /// `x0` must lie inside the bounds.
    pub fn new(
        params: CmaesParams,
        x0: &[f64],
        stds: &[f64],
        seed: u64,
    ) -> Result<Self, CmaesError> {
        params.validate()?;
        let n = params.dim;
        for (what, v) in [("x0", x0), ("stds", stds)] {
            if v.len() != n {
                return Err(CmaesError::LengthMismatch {
                    what,
                    got: v.len(),
                    expected: n,
                });
            }
        }
        for i in 0..n {
            if !x0[i].is_finite() {
                return Err(CmaesError::InvalidValue {
                    what: "x0",
                    index: i,
                    value: x0[i],
                    reason: "must be finite",
                });
            }
            if x0[i] < params.lower[i] || x0[i] > params.upper[i] {
                return Err(CmaesError::InvalidValue {
                    what: "x0",
                    index: i,
                    value: x0[i],
                    reason: "lies outside the bounds",
                });
            }
            if !(stds[i].is_finite() && stds[i] > 0.0) {
                return Err(CmaesError::InvalidValue {
                    what: "stds",
                    index: i,
                    value: stds[i],
                    reason: "must be positive and finite",
                });
            }
        }
        let lambda = params.lambda;
        let mut identity = vec![0.0; n * n];
        for i in 0..n {
            identity[i * n + i] = 1.0;
        }
        let hist_cap = params.fun_history_len();
        let stag_cap = 2 * params.tol_stagnation;
        Ok(Cmaes {
            scale: stds.to_vec(),
            mean: x0.to_vec(),
            sigma: params.sigma0,
            c: identity.clone(),
            b: identity.clone(),
            d: vec![1.0; n],
            inv_sqrt_c: identity,
            p_c: vec![0.0; n],
            p_sigma: vec![0.0; n],
            eigen_generation: 0,
            generation: 0,
            evaluations: 0,
            best_x: x0.to_vec(),
            best_f: f64::INFINITY,
            steps: vec![vec![0.0; n]; lambda],
            candidates: vec![vec![0.0; n]; lambda],
            penalized: vec![0.0; lambda],
            order: (0..lambda).collect(),
            scratch: Vec::with_capacity(lambda.max(stag_cap)),
            yw: vec![0.0; n],
            work: vec![0.0; n],
            eig_a: vec![0.0; n * n],
            hist_best: VecDeque::with_capacity(hist_cap + 1),
            stag_best: VecDeque::with_capacity(stag_cap + 1),
            stag_median: VecDeque::with_capacity(stag_cap + 1),
            last_range: f64::INFINITY,
            numeric_failure: false,
            stagnant: false,
            asked: false,
            rng: ChaCha8Rng::seed_from_u64(seed),
            p: params,
        })
    }

    /// Samples a new population and returns the points to evaluate (all inside the bounds).
    /// Calling it again before `tell` draws a fresh population.
    pub fn ask(&mut self) -> &[Vec<f64>] {
        let n = self.p.dim;
        for k in 0..self.p.lambda {
            for j in 0..n {
                let z: f64 = self.rng.sample(StandardNormal);
                self.work[j] = self.d[j] * z;
            }
            let step = &mut self.steps[k];
            let cand = &mut self.candidates[k];
            for i in 0..n {
                let row = &self.b[i * n..(i + 1) * n];
                let y: f64 = row.iter().zip(&self.work).map(|(b, w)| b * w).sum();
                step[i] = y;
                let raw = self.mean[i] + self.sigma * self.scale[i] * y;
                cand[i] = raw.clamp(self.p.lower[i], self.p.upper[i]);
            }
        }
        self.asked = true;
        &self.candidates
    }

    /// The points handed out by the last `ask`.
    pub fn candidates(&self) -> &[Vec<f64>] {
        &self.candidates
    }

    /// Updates the distribution from the fitness of the last `ask`'s points (in their order).
    /// NaN counts as +∞ (worst).
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), CmaesError> {
        if !self.asked {
            return Err(CmaesError::TellWithoutAsk);
        }
        let lambda = self.p.lambda;
        let n = self.p.dim;
        if fitness.len() != lambda {
            return Err(CmaesError::LengthMismatch {
                what: "fitness",
                got: fitness.len(),
                expected: lambda,
            });
        }
        self.asked = false;
        self.evaluations += lambda;
        self.generation += 1;

        // Best feasible point (the candidates are clipped, so always feasible).
        for (&f, cand) in fitness.iter().zip(&self.candidates) {
            let f = sanitize(f);
            if f < self.best_f {
                self.best_f = f;
                self.best_x.copy_from_slice(cand);
            }
        }

        // Penalised fitness of the raw samples (see the module docs).
        self.scratch.clear();
        self.scratch.extend(
            fitness
                .iter()
                .copied()
                .map(sanitize)
                .filter(|f| f.is_finite()),
        );
        let (iqr, median_abs) = iqr_and_median_abs(&mut self.scratch);
        let mean_diag = (0..n).map(|i| self.c[i * n + i]).sum::<f64>() / n as f64;
        let spread = if iqr > 0.0 {
            iqr
        } else {
            1e-9 * median_abs.max(1.0)
        };
        let weight = spread / (self.sigma * self.sigma * mean_diag);
        for (k, &f) in fitness.iter().enumerate() {
            let (step, cand) = (&self.steps[k], &self.candidates[k]);
            let mut d2 = 0.0;
            for i in 0..n {
                let raw = self.mean[i] + self.sigma * self.scale[i] * step[i];
                let off = (raw - cand[i]) / self.scale[i];
                d2 += off * off;
            }
            let f = sanitize(f);
            self.penalized[k] = if d2 > 0.0 { f + weight * d2 } else { f };
        }
        for (k, o) in self.order.iter_mut().enumerate() {
            *o = k;
        }
        let pen = &self.penalized;
        self.order.sort_by(|&a, &b| pen[a].total_cmp(&pen[b]));

        // Recombination: yw = Σ w_i y_{i:λ}; mean += c_m σ s ⊙ yw.
        self.yw.iter_mut().for_each(|v| *v = 0.0);
        for (w, &k) in self.p.weights.iter().zip(&self.order) {
            for i in 0..n {
                self.yw[i] += w * self.steps[k][i];
            }
        }
        for i in 0..n {
            self.mean[i] += self.p.c_mean * self.sigma * self.scale[i] * self.yw[i];
        }

        // Step-size path: p_σ ← (1−c_σ) p_σ + √(c_σ(2−c_σ)μ_eff) C^{-1/2} yw.
        let cs = self.p.c_sigma;
        let cs_fac = (cs * (2.0 - cs) * self.p.mueff).sqrt();
        for i in 0..n {
            let row = &self.inv_sqrt_c[i * n..(i + 1) * n];
            let v: f64 = row.iter().zip(&self.yw).map(|(a, y)| a * y).sum();
            self.p_sigma[i] = (1.0 - cs) * self.p_sigma[i] + cs_fac * v;
        }
        let ps_norm = self.p_sigma.iter().map(|v| v * v).sum::<f64>().sqrt();
        let g = self.generation as f64;
        let hsig_lhs = ps_norm / (1.0 - (1.0 - cs).powf(2.0 * g)).sqrt();
        let hsig = hsig_lhs < (1.4 + 2.0 / (n as f64 + 1.0)) * self.p.chi_n;

        // Covariance path and update.
        let cc = self.p.c_c;
        let cc_fac = if hsig {
            (cc * (2.0 - cc) * self.p.mueff).sqrt()
        } else {
            0.0
        };
        for i in 0..n {
            self.p_c[i] = (1.0 - cc) * self.p_c[i] + cc_fac * self.yw[i];
        }
        let c1 = self.p.c1;
        let cmu = self.p.c_mu;
        let delta_h = if hsig { 0.0 } else { cc * (2.0 - cc) };
        let keep = 1.0 - c1 - cmu + c1 * delta_h;
        for i in 0..n {
            for j in 0..=i {
                let mut rank_mu = 0.0;
                for (w, &k) in self.p.weights.iter().zip(&self.order) {
                    rank_mu += w * self.steps[k][i] * self.steps[k][j];
                }
                let v = keep * self.c[i * n + j] + c1 * self.p_c[i] * self.p_c[j] + cmu * rank_mu;
                self.c[i * n + j] = v;
                self.c[j * n + i] = v;
            }
        }

        // Step size (CSA), the exponent capped at 1 as in purecma.
        let expo = ((cs / self.p.d_sigma) * (ps_norm / self.p.chi_n - 1.0)).min(1.0);
        self.sigma *= expo.exp();
        if let Some(max_std) = self.p.max_std {
            let widest = self.max_coordinate_std();
            if widest > max_std {
                self.sigma *= max_std / widest;
            }
        }

        if self.generation - self.eigen_generation >= self.p.eigen_interval {
            self.update_eigen();
        }
        if !self.sigma.is_finite() || self.sigma <= 0.0 || self.c.iter().any(|v| !v.is_finite()) {
            self.numeric_failure = true;
        }

        // Histories for TolFun, TolFunHist and stagnation.
        let gen_best = self.penalized[self.order[0]];
        let gen_worst = self.penalized[self.order[lambda - 1]];
        self.last_range = gen_worst - gen_best;
        let cap = self.p.fun_history_len();
        self.hist_best.push_back(gen_best);
        if self.hist_best.len() > cap {
            self.hist_best.pop_front();
        }
        if self.p.tol_stagnation > 0 {
            let median = self.penalized[self.order[lambda / 2]];
            self.stag_best.push_back(gen_best);
            self.stag_median.push_back(median);
            let cap = 2 * self.p.tol_stagnation;
            if self.stag_best.len() > cap {
                self.stag_best.pop_front();
                self.stag_median.pop_front();
            }
        }
        self.stagnant = self.compute_stagnation();
        Ok(())
    }

    /// Recomputes B, D and C^{-1/2} from the current C.
    fn update_eigen(&mut self) {
        let n = self.p.dim;
        self.eig_a.copy_from_slice(&self.c);
        symmetric_eigen(&mut self.eig_a, n, &mut self.work, &mut self.b);
        for i in 0..n {
            // Tiny negative eigenvalues are round-off; keep D real and positive.
            self.d[i] = self.work[i].max(f64::MIN_POSITIVE).sqrt();
        }
        for i in 0..n {
            for j in 0..n {
                let mut v = 0.0;
                for k in 0..n {
                    v += self.b[i * n + k] * self.b[j * n + k] / self.d[k];
                }
                self.inv_sqrt_c[i * n + j] = v;
            }
        }
        self.eigen_generation = self.generation;
    }

    /// The criterion that fires now, if any (None before the first `tell`).
    pub fn stop(&self) -> Option<Termination> {
        if self.generation == 0 {
            return None;
        }
        let p = &self.p;
        if let Some(t) = p.ftarget
            && self.best_f <= t
        {
            return Some(Termination::FTarget);
        }
        if self.numeric_failure {
            return Some(Termination::ConditionCov);
        }
        let full = self.hist_best.len() >= p.fun_history_len();
        if full {
            let (lo, hi) = min_max(self.hist_best.iter().copied());
            let range = hi - lo;
            if range.max(self.last_range) < p.tolfun {
                return Some(Termination::TolFun);
            }
            if range < p.tolfunhist {
                return Some(Termination::TolFunHist);
            }
        }
        let tolx_hit = (0..p.dim).all(|i| {
            let sd = self.c[i * p.dim + i].sqrt().max(self.p_c[i].abs());
            self.sigma * self.scale[i] * sd < p.tolx
        });
        if tolx_hit {
            return Some(Termination::TolX);
        }
        if self.stagnant {
            return Some(Termination::Stagnation);
        }
        let (dmin, dmax) = min_max(self.d.iter().copied());
        let cond = (dmax / dmin).powi(2);
        if cond.is_nan() || cond > p.tol_condition {
            return Some(Termination::ConditionCov);
        }
        if self.generation >= p.max_iter {
            return Some(Termination::MaxIter);
        }
        None
    }

    /// Median of the best (and of the median) fitness over the last `l` generations is not
    /// better than over the `l` generations before them. Uses the scratch buffer (no allocation).
    fn compute_stagnation(&mut self) -> bool {
        let l = self.p.tol_stagnation;
        if l == 0 || self.stag_best.len() < 2 * l {
            return false;
        }
        let scratch = &mut self.scratch;
        let mut not_better = |h: &VecDeque<f64>| {
            scratch.clear();
            scratch.extend(h.iter().take(l).copied());
            let old = median_sorted(scratch);
            scratch.clear();
            scratch.extend(h.iter().skip(l).copied());
            let recent = median_sorted(scratch);
            recent >= old
        };
        not_better(&self.stag_best) && not_better(&self.stag_median)
    }

    fn max_coordinate_std(&self) -> f64 {
        let n = self.p.dim;
        (0..n)
            .map(|i| self.sigma * self.scale[i] * self.c[i * n + i].sqrt())
            .fold(0.0, f64::max)
    }

    pub fn params(&self) -> &CmaesParams {
        &self.p
    }
    /// The distribution mean; it may sit slightly outside the box when the optimum is on a bound.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
    pub fn generation(&self) -> usize {
        self.generation
    }
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }
    /// Best feasible point seen and its (unpenalised) fitness; +∞ before the first `tell`.
    pub fn best(&self) -> (&[f64], f64) {
        (&self.best_x, self.best_f)
    }
    /// Current standard deviation of every coordinate, in the units of x.
    pub fn coordinate_stds(&self) -> Vec<f64> {
        let n = self.p.dim;
        (0..n)
            .map(|i| self.sigma * self.scale[i] * self.c[i * n + i].sqrt())
            .collect()
    }
    /// Condition number of C at the last eigen decomposition.
    pub fn condition(&self) -> f64 {
        let (dmin, dmax) = min_max(self.d.iter().copied());
        (dmax / dmin).powi(2)
    }
}

fn sanitize(f: f64) -> f64 {
    if f.is_nan() { f64::INFINITY } else { f }
}

fn min_max(it: impl Iterator<Item = f64>) -> (f64, f64) {
    it.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// Median of `v` (sorted in place).
fn median_sorted(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len();
    if m == 0 {
        f64::NAN
    } else if m % 2 == 1 {
        v[m / 2]
    } else {
        0.5 * (v[m / 2 - 1] + v[m / 2])
    }
}

/// Inter-quartile range (linear interpolation) and |median| of finite values; sorts `v`.
fn iqr_and_median_abs(v: &mut [f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let pos = p * (v.len() - 1) as f64;
        let lo = pos.floor() as usize;
        let hi = pos.ceil() as usize;
        v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
    };
    (q(0.75) - q(0.25), q(0.5).abs())
}

/// Eigen decomposition of a symmetric n×n matrix (row-major) by cyclic Jacobi rotations.
///
/// `a` is destroyed (left nearly diagonal); `values` receives the eigenvalues and `vectors`
/// (row-major n×n) the matching unit eigenvectors as columns. Accurate to round-off for the
/// small dense matrices CMA-ES needs (n ≲ 20).
pub fn symmetric_eigen(a: &mut [f64], n: usize, values: &mut [f64], vectors: &mut [f64]) {
    vectors.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..n {
        vectors[i * n + i] = 1.0;
    }
    let norm2: f64 = a.iter().map(|v| v * v).sum();
    for _sweep in 0..64 {
        let mut off = 0.0;
        for p in 0..n {
            for q in p + 1..n {
                off += a[p * n + q] * a[p * n + q];
            }
        }
        if off <= 1e-34 * norm2 || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = if theta.abs() > 1e150 {
                    0.5 / theta
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let akp = a[k * n + p];
                    let akq = a[k * n + q];
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let apk = a[p * n + k];
                    let aqk = a[q * n + k];
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let vkp = vectors[k * n + p];
                    let vkq = vectors[k * n + q];
                    vectors[k * n + p] = c * vkp - s * vkq;
                    vectors[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    for i in 0..n {
        values[i] = a[i * n + i];
    }
}

/// Per-generation report handed to the observer of [`minimize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Generation within the current run (1-based after the first tell).
    pub generation: usize,
    /// Objective evaluations so far, over all runs.
    pub evaluations: usize,
    /// Best fitness so far, over all runs.
    pub best_f: f64,
    /// Current step size.
    pub sigma: f64,
    /// Restart index (0 = first run).
    pub restart: usize,
}

/// Outcome of [`minimize`]: the best feasible point over all runs.
#[derive(Debug, Clone, PartialEq)]
pub struct CmaesResult {
    pub x: Vec<f64>,
    pub f: f64,
    /// Objective evaluations over all runs.
    pub evaluations: usize,
    /// Generations over all runs.
    pub generations: usize,
    /// Why the last run stopped.
    pub termination: Termination,
    /// Restarts performed (0 = only the first run).
    pub restarts: usize,
}

/// Seed of restart `restart`: the base seed itself for the first run, then a SplitMix64 mix.
pub fn restart_seed(seed: u64, restart: usize) -> u64 {
    if restart == 0 {
        return seed;
    }
    let mut z = seed ^ (restart as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Minimises `objective` from `x0` with per-coordinate initial stds `stds`.
///
/// Each population is evaluated in parallel with rayon and collected in index order, so the
/// result is bit-identical for any thread count. A run that ends by MaxIter is restarted
/// (IPOP) from the same `x0`/`stds` with twice the population and a seed derived from `seed`
/// and the restart index, up to `params.max_restarts` times. The cancel flag is checked before
/// every generation; the observer is called after every generation.
pub fn minimize(
    params: &CmaesParams,
    x0: &[f64],
    stds: &[f64],
    seed: u64,
    objective: &(dyn Fn(&[f64]) -> f64 + Sync),
    cancel: &AtomicBool,
    observer: &mut dyn FnMut(&Progress),
) -> Result<CmaesResult, CmaesError> {
    params.validate()?;
    let mut best_x = x0.to_vec();
    let mut best_f = f64::INFINITY;
    let mut evaluations = 0;
    let mut generations = 0;
    let mut fitness: Vec<f64> = Vec::with_capacity(params.lambda);
    let mut restart = 0;
    loop {
        let lambda = params.lambda.saturating_mul(1 << restart.min(40));
        let run_params = if restart == 0 {
            params.clone()
        } else {
            params.with_population(lambda)?
        };
        let mut es = Cmaes::new(run_params, x0, stds, restart_seed(seed, restart))?;
        let termination = loop {
            if cancel.load(Ordering::Relaxed) {
                break Termination::Cancelled;
            }
            let candidates = es.ask();
            candidates
                .par_iter()
                .map(|x| objective(x))
                .collect_into_vec(&mut fitness);
            es.tell(&fitness)?;
            evaluations += fitness.len();
            generations += 1;
            let (x, f) = es.best();
            if f < best_f {
                best_f = f;
                best_x.copy_from_slice(x);
            }
            observer(&Progress {
                generation: es.generation(),
                evaluations,
                best_f,
                sigma: es.sigma(),
                restart,
            });
            if let Some(t) = es.stop() {
                break t;
            }
        };
        if termination == Termination::MaxIter && restart < params.max_restarts {
            restart += 1;
            continue;
        }
        return Ok(CmaesResult {
            x: best_x,
            f: best_f,
            evaluations,
            generations,
            termination,
            restarts: restart,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    fn rastrigin(x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
                .sum::<f64>()
    }

    fn run(
        params: &CmaesParams,
        x0: &[f64],
        stds: &[f64],
        seed: u64,
        f: &(dyn Fn(&[f64]) -> f64 + Sync),
    ) -> CmaesResult {
        let cancel = AtomicBool::new(false);
        minimize(params, x0, stds, seed, f, &cancel, &mut |_| {}).expect("valid setup")
    }

    fn tight(dim: usize) -> CmaesParams {
        let mut p = CmaesParams::new(dim).unwrap();
        p.tolfun = 1e-14;
        p.tolfunhist = 0.0;
        p.tolx = 1e-10;
        p.tol_stagnation = 0;
        p.max_iter = 5000;
        p
    }

    #[test]
    fn default_constants_match_the_tutorial() {
        let p = CmaesParams::new(10).unwrap();
        assert_eq!(p.lambda, 10);
        assert_eq!(p.mu, 5);
        assert!((p.weights.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(p.weights.windows(2).all(|w| w[0] > w[1]));
        // Hand-computed for λ = 10: w'_i = ln 5.5 − ln i.
        let raw: Vec<f64> = (1..=5).map(|i| 5.5f64.ln() - (i as f64).ln()).collect();
        let s: f64 = raw.iter().sum();
        let mueff = s * s / raw.iter().map(|w| w * w).sum::<f64>();
        assert!((p.mueff - mueff).abs() < 1e-12);
        assert!((p.mueff - 3.1672992).abs() < 1e-6);
        assert!((p.c_sigma - (mueff + 2.0) / (mueff + 15.0)).abs() < 1e-15);
        assert!((p.chi_n - 10f64.sqrt() * (1.0 - 0.025 + 1.0 / 2100.0)).abs() < 1e-15);
        assert_eq!(CmaesParams::new(1).unwrap().lambda, 4);
        assert_eq!(CmaesParams::new(5).unwrap().lambda, 8);
        assert_eq!(p.with_population(40).unwrap().mu, 20);
        p.validate().unwrap();
    }

    #[test]
    fn bad_setup_is_an_error() {
        assert_eq!(CmaesParams::new(0), Err(CmaesError::ZeroDimension));
        let p = CmaesParams::new(2).unwrap();
        assert!(matches!(
            p.with_population(1),
            Err(CmaesError::PopulationTooSmall(1))
        ));
        assert!(p.with_bounds(&[0.0, 1.0], &[1.0, 0.0]).is_err());
        assert!(p.with_bounds(&[0.0], &[1.0]).is_err());
        let b = p.with_bounds(&[0.0, 0.0], &[1.0, 1.0]).unwrap();
        assert!(matches!(
            Cmaes::new(b.clone(), &[2.0, 0.5], &[0.1, 0.1], 1),
            Err(CmaesError::InvalidValue {
                what: "x0",
                index: 0,
                ..
            })
        ));
        assert!(matches!(
            Cmaes::new(b.clone(), &[0.5, 0.5], &[0.1, 0.0], 1),
            Err(CmaesError::InvalidValue {
                what: "stds",
                index: 1,
                ..
            })
        ));
        let mut es = Cmaes::new(b, &[0.5, 0.5], &[0.1, 0.1], 1).unwrap();
        assert_eq!(es.tell(&[0.0; 6]), Err(CmaesError::TellWithoutAsk));
        es.ask();
        assert!(matches!(
            es.tell(&[0.0; 3]),
            Err(CmaesError::LengthMismatch { .. })
        ));
    }

    #[test]
    fn jacobi_eigen_reconstructs_random_symmetric_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [1usize, 2, 3, 5, 9, 16] {
            let mut m = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..=i {
                    let v: f64 = rng.random_range(-2.0..2.0);
                    m[i * n + j] = v;
                    m[j * n + i] = v;
                }
            }
            let mut a = m.clone();
            let mut vals = vec![0.0; n];
            let mut vecs = vec![0.0; n * n];
            symmetric_eigen(&mut a, n, &mut vals, &mut vecs);
            for i in 0..n {
                for j in 0..n {
                    // V Λ Vᵀ = M and Vᵀ V = I.
                    let rec: f64 = (0..n)
                        .map(|k| vecs[i * n + k] * vals[k] * vecs[j * n + k])
                        .sum();
                    assert!((rec - m[i * n + j]).abs() < 1e-12, "n={n} ({i},{j})");
                    let dot: f64 = (0..n).map(|k| vecs[k * n + i] * vecs[k * n + j]).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((dot - want).abs() < 1e-12);
                }
            }
        }
        // A known case: [[2,1],[1,2]] has eigenvalues 1 and 3.
        let mut a = vec![2.0, 1.0, 1.0, 2.0];
        let mut vals = [0.0; 2];
        let mut vecs = [0.0; 4];
        symmetric_eigen(&mut a, 2, &mut vals, &mut vecs);
        vals.sort_by(f64::total_cmp);
        assert!((vals[0] - 1.0).abs() < 1e-15 && (vals[1] - 3.0).abs() < 1e-15);
    }

    #[test]
    fn bounded_sphere_converges_to_the_origin() {
        let p = tight(6).with_bounds(&[-5.0; 6], &[5.0; 6]).unwrap();
        let r = run(
            &p,
            &[3.0, -2.0, 4.0, 1.0, -4.0, 2.5],
            &[2.0; 6],
            11,
            &sphere,
        );
        assert!(r.f < 1e-12, "f = {}", r.f);
        assert!(r.x.iter().all(|v| v.abs() < 1e-6), "{:?}", r.x);
        assert!(r.termination.is_converged(), "{:?}", r.termination);
        assert_eq!(r.restarts, 0);
    }

    #[test]
    fn rosenbrock_4d_reaches_the_ones() {
        let p = tight(4).with_bounds(&[-2.0; 4], &[2.0; 4]).unwrap();
        let r = run(&p, &[0.0; 4], &[0.5; 4], 3, &rosenbrock);
        assert!(r.f < 1e-10, "f = {} at {:?}", r.f, r.x);
        assert!(r.x.iter().all(|v| (v - 1.0).abs() < 1e-4), "{:?}", r.x);
    }

    #[test]
    fn rastrigin_with_a_large_population_finds_the_global_optimum() {
        // λ = 200 and stds 2 succeed in 58 of 60 seeds (n = 2..4), purecma unbounded: 60/60.
        for n in 2..=4 {
            let p = tight(n)
                .with_population(200)
                .unwrap()
                .with_bounds(&vec![-5.12; n], &vec![5.12; n])
                .unwrap();
            let r = run(&p, &vec![2.5; n], &vec![2.0; n], 1, &rastrigin);
            assert!(r.f < 1e-3, "n={n}: f = {} at {:?}", r.f, r.x);
            assert!(r.x.iter().all(|v| v.abs() < 1e-2), "n={n}: {:?}", r.x);
        }
    }

    #[test]
    fn optimum_on_a_bound_is_found_exactly() {
        let p = tight(3).with_bounds(&[-1.0; 3], &[1.0; 3]).unwrap();
        let f = |x: &[f64]| x.iter().map(|v| (v + 3.0).powi(2)).sum::<f64>();
        let r = run(&p, &[0.5, 0.0, -0.5], &[0.5; 3], 5, &f);
        assert!(r.x.iter().all(|v| *v == -1.0), "{:?}", r.x);
        assert_eq!(r.f, 12.0);
    }

    #[test]
    fn mixed_bounds_optimum_partly_on_the_box() {
        // Optimum at (-1, 0.3): one coordinate at its bound, one interior.
        let p = tight(2).with_bounds(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
        let f = |x: &[f64]| (x[0] + 2.0).powi(2) + 10.0 * (x[1] - 0.3).powi(2);
        let r = run(&p, &[0.0, 0.0], &[0.3, 0.3], 9, &f);
        assert_eq!(r.x[0], -1.0);
        assert!((r.x[1] - 0.3).abs() < 1e-6, "{:?}", r.x);
    }

    #[test]
    fn never_evaluates_outside_the_bounds() {
        let lo = [-1.0, 0.0, -0.1];
        let hi = [1.0, 0.3, 0.1];
        let p = CmaesParams::new(3).unwrap().with_bounds(&lo, &hi).unwrap();
        let count = AtomicUsize::new(0);
        let f = |x: &[f64]| {
            for i in 0..3 {
                assert!(x[i] >= lo[i] && x[i] <= hi[i], "x = {x:?} outside the box");
            }
            count.fetch_add(1, Ordering::Relaxed);
            // Pulls hard toward a corner far outside, so many raw samples leave the box.
            sphere(&[x[0] - 10.0, x[1] + 10.0, x[2] - 10.0])
        };
        // Very wide initial stds force many samples outside.
        let r = run(&p, &[0.0, 0.15, 0.0], &[5.0, 5.0, 5.0], 1, &f);
        assert_eq!(count.load(Ordering::Relaxed), r.evaluations);
        assert_eq!(r.x, vec![1.0, 0.0, 0.1]);
    }

    #[test]
    fn same_seed_is_bit_identical_and_other_seeds_differ() {
        let p = CmaesParams::new(4)
            .unwrap()
            .with_bounds(&[-2.0; 4], &[2.0; 4])
            .unwrap();
        let a = run(&p, &[0.0; 4], &[0.5; 4], 42, &rosenbrock);
        let b = run(&p, &[0.0; 4], &[0.5; 4], 42, &rosenbrock);
        assert_eq!(a, b);
        assert_eq!(
            a.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        let c = run(&p, &[0.0; 4], &[0.5; 4], 43, &rosenbrock);
        assert_ne!(a.x, c.x);
    }

    #[test]
    fn thread_count_does_not_change_the_result() {
        let p = CmaesParams::new(3)
            .unwrap()
            .with_population(24)
            .unwrap()
            .with_bounds(&[-5.12; 3], &[5.12; 3])
            .unwrap();
        let go = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| run(&p, &[1.0; 3], &[1.5; 3], 77, &rastrigin))
        };
        let one = go(1);
        let two = go(2);
        assert_eq!(one, two);
        assert!(one.evaluations > 0);
    }

    #[test]
    fn cancel_stops_early() {
        let p = tight(4);
        let cancel = AtomicBool::new(false);
        let mut seen = Vec::new();
        let r = minimize(
            &p,
            &[1.0; 4],
            &[1.0; 4],
            1,
            &rosenbrock,
            &cancel,
            &mut |pr| {
                seen.push(pr.generation);
                if pr.generation == 5 {
                    cancel.store(true, Ordering::Relaxed);
                }
            },
        )
        .unwrap();
        assert_eq!(r.termination, Termination::Cancelled);
        assert_eq!(r.generations, 5);
        assert_eq!(seen, vec![1, 2, 3, 4, 5]);
        assert_eq!(r.evaluations, 5 * p.lambda);
        assert!(r.f.is_finite());
    }

    #[test]
    fn max_iter_triggers_ipop_restarts_with_doubled_population() {
        let mut p = tight(4);
        p.max_iter = 10;
        p.max_restarts = 2;
        let cancel = AtomicBool::new(false);
        let mut per_restart = [0usize; 3];
        let r = minimize(
            &p,
            &[0.0; 4],
            &[0.5; 4],
            8,
            &rosenbrock,
            &cancel,
            &mut |pr| {
                per_restart[pr.restart] += 1;
            },
        )
        .unwrap();
        assert_eq!(r.termination, Termination::MaxIter);
        assert_eq!(r.restarts, 2);
        assert_eq!(per_restart, [10, 10, 10]);
        let lambda = p.lambda;
        assert_eq!(r.evaluations, 10 * (lambda + 2 * lambda + 4 * lambda));
        assert_eq!(r.generations, 30);
    }

    #[test]
    fn converged_runs_do_not_restart_and_ftarget_stops() {
        let mut p = CmaesParams::new(3).unwrap();
        p.max_restarts = 3;
        let r = run(&p, &[1.0; 3], &[1.0; 3], 4, &sphere);
        assert_eq!(r.restarts, 0);
        assert!(r.termination.is_converged(), "{:?}", r.termination);
        p.ftarget = Some(0.5);
        let r = run(&p, &[1.0; 3], &[1.0; 3], 4, &sphere);
        assert_eq!(r.termination, Termination::FTarget);
        assert!(r.f <= 0.5);
    }

    #[test]
    fn flat_objective_stops_by_tolfun_and_nan_is_worst() {
        let p = CmaesParams::new(2).unwrap();
        let r = run(&p, &[0.0; 2], &[1.0; 2], 1, &|_: &[f64]| 3.0);
        assert_eq!(r.termination, Termination::TolFun);
        assert_eq!(r.generations, p.fun_history_len());
        // NaN outside the unit disc: the search still converges inside it.
        let f = |x: &[f64]| {
            if sphere(x) > 1.0 {
                f64::NAN
            } else {
                sphere(&[x[0] - 0.5, x[1]])
            }
        };
        let r = run(&tight(2), &[0.0; 2], &[0.3; 2], 1, &f);
        assert!(
            (r.x[0] - 0.5).abs() < 1e-5 && r.x[1].abs() < 1e-5,
            "{:?}",
            r.x
        );
    }

    #[test]
    fn stagnation_fires_on_a_noisy_plateau() {
        let mut p = CmaesParams::new(2).unwrap();
        p.tolfun = 0.0;
        p.tolfunhist = 0.0;
        p.tolx = 0.0;
        p.tol_stagnation = 20;
        // Deterministic pseudo-noise in [0, 1) that never improves on average.
        let f = |x: &[f64]| {
            let h = (x[0] * 12.9898 + x[1] * 78.233).sin() * 43758.5453;
            h - h.floor()
        };
        let r = run(&p, &[0.0; 2], &[1.0; 2], 2, &f);
        assert_eq!(r.termination, Termination::Stagnation);
        assert!(r.generations >= 40);
    }

    #[test]
    fn tolx_and_condition_criteria_fire() {
        let mut p = CmaesParams::new(3).unwrap();
        p.tolfun = 0.0;
        p.tolfunhist = 0.0;
        p.tol_stagnation = 0;
        p.tolx = 1e-6;
        let r = run(&p, &[1.0; 3], &[1.0; 3], 6, &sphere);
        assert_eq!(r.termination, Termination::TolX);
        assert!(r.x.iter().all(|v| v.abs() < 1e-5), "{:?}", r.x);
        // An ellipsoid with axis ratio 1e3 (condition 1e6) against a limit of 1e4.
        p.tolx = 0.0;
        p.tol_condition = 1e4;
        let ellipsoid = |x: &[f64]| x[0] * x[0] + 1e3 * x[1] * x[1] + 1e6 * x[2] * x[2];
        let r = run(&p, &[1.0; 3], &[1.0; 3], 6, &ellipsoid);
        assert_eq!(r.termination, Termination::ConditionCov);
    }

    #[test]
    fn authors_setup_with_slow_mean_still_converges() {
        // Population 40 and a mean learning rate of 0.25, as in the TOC authors' pycma options.
        let mut p = tight(6).with_population(40).unwrap();
        p.c_mean = 0.25;
        let r = run(&p, &[2.0; 6], &[1.0; 6], 1234, &sphere);
        assert!(r.f < 1e-12, "f = {} ({:?})", r.f, r.termination);
    }

    #[test]
    fn max_std_caps_the_step_size() {
        let mut p = CmaesParams::new(2).unwrap();
        p.max_std = Some(0.05);
        let mut es = Cmaes::new(p, &[0.0; 2], &[1.0, 0.5], 3).unwrap();
        // A linear slope makes σ grow without the cap.
        for _ in 0..30 {
            let fit: Vec<f64> = es.ask().iter().map(|x| x[0] + x[1]).collect();
            es.tell(&fit).unwrap();
            assert!(es.coordinate_stds().iter().all(|s| *s <= 0.05 + 1e-12));
        }
    }
}
