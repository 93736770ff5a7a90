//! Monte-Carlo robustness (paper, "Evaluation Against Baselines" and "Quantifying
//! Robustness"): Gaussian errors in the person's pose and the robot's base, evaluated on the
//! test world without safety margin.

use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::toc::search::derive_seed;
use crate::toc::{Config, Problem, TocError};

/// Error model. Defaults are the paper's σ values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McParams {
    pub trials: usize,
    pub seed: u64,
    /// Person translation σ along world x and y (m).
    pub person_sigma_x: f64,
    pub person_sigma_y: f64,
    /// Person head yaw σ (degrees); the paper applies 5° in the wheelchair, none in bed.
    pub head_yaw_sigma_deg: f64,
    /// Robot base σ in x and y (m) and yaw (degrees), drawn per configuration.
    pub base_sigma_xy: f64,
    pub base_sigma_yaw_deg: f64,
    /// Safety margin of the test world (the paper: none).
    pub margin: f64,
}

impl Default for McParams {
    fn default() -> Self {
        Self {
            trials: 200,
            seed: 100,
            person_sigma_x: 0.025,
            person_sigma_y: 0.05,
            head_yaw_sigma_deg: 0.0,
            base_sigma_xy: 0.01,
            base_sigma_yaw_deg: 5.0,
            margin: 0.0,
        }
    }
}

impl McParams {
    /// The paper's defaults for a scene: head-yaw error only where the person sits in a
    /// wheelchair.
    pub fn for_scene(problem: &Problem) -> McParams {
        McParams {
            head_yaw_sigma_deg: if problem.scene.posture_kind() == Some("seated") {
                5.0
            } else {
                0.0
            },
            ..McParams::default()
        }
    }

    fn validate(&self) -> Result<(), TocError> {
        let sig = [
            ("person_sigma_x", self.person_sigma_x),
            ("person_sigma_y", self.person_sigma_y),
            ("head_yaw_sigma_deg", self.head_yaw_sigma_deg),
            ("base_sigma_xy", self.base_sigma_xy),
            ("base_sigma_yaw_deg", self.base_sigma_yaw_deg),
            ("margin", self.margin),
        ];
        for (name, v) in sig {
            if !(v.is_finite() && v >= 0.0) {
                return Err(TocError::Invalid(format!(
                    "{name} = {v} must be a finite number >= 0"
                )));
            }
        }
        if self.trials == 0 {
            return Err(TocError::Invalid("trials must be at least 1".into()));
        }
        Ok(())
    }
}

/// Outcome of the trials of one configuration set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McResult {
    /// Every goal reached from at least one configuration, per trial.
    pub successes: Vec<bool>,
    /// Fraction of goals reached, per trial.
    pub accuracy: Vec<f64>,
    pub success_rate: f64,
    /// Standard deviation of the per-trial success (0/1) values.
    pub success_std: f64,
    pub mean_accuracy: f64,
    pub accuracy_std: f64,
}

fn normal(sigma: f64) -> Normal<f64> {
    // σ = 0 is a valid (degenerate) normal; the constructor only rejects negative or NaN σ.
    Normal::new(0.0, sigma).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("σ = 0 is valid"))
}

/// Runs the trials. Trial `t` draws from its own stream seeded by (seed, t), so every method
/// evaluated with the same seed meets the same errors (common random numbers).
pub fn monte_carlo(
    problem: &Problem,
    configs: &[Config],
    p: &McParams,
) -> Result<McResult, TocError> {
    p.validate()?;
    if configs.is_empty() {
        return Err(TocError::Invalid("no configurations to evaluate".into()));
    }
    let outcomes: Result<Vec<(bool, f64)>, TocError> = (0..p.trials)
        .into_par_iter()
        .map(|t| {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(p.seed, t as u64));
            let dx = normal(p.person_sigma_x).sample(&mut rng);
            let dy = normal(p.person_sigma_y).sample(&mut rng);
            let dyaw = normal(p.head_yaw_sigma_deg.to_radians()).sample(&mut rng);
            // Base errors for up to 4 configurations are always drawn, so the person's error
            // in trial t does not depend on the set's size.
            let mut base_err = [[0.0; 3]; 4];
            for e in base_err.iter_mut() {
                e[0] = normal(p.base_sigma_xy).sample(&mut rng);
                e[1] = normal(p.base_sigma_xy).sample(&mut rng);
                e[2] = normal(p.base_sigma_yaw_deg.to_radians()).sample(&mut rng);
            }
            let world =
                problem.variant(problem.person_offset + DVec2::new(dx, dy), p.margin, dyaw)?;
            let mut reached = vec![false; problem.goal_count()];
            for (ci, c) in configs.iter().enumerate() {
                let e = base_err[ci % 4];
                let moved = Config {
                    x: c.x + e[0],
                    y: c.y + e[1],
                    yaw: c.yaw + e[2],
                    ..c.clone()
                };
                let s = world.score_config(&moved);
                for (r, w) in reached.iter_mut().zip(&s.reached) {
                    *r |= *w;
                }
            }
            let n = reached.iter().filter(|r| **r).count();
            Ok((n == reached.len(), n as f64 / reached.len() as f64))
        })
        .collect();
    let outcomes = outcomes?;
    let successes: Vec<bool> = outcomes.iter().map(|o| o.0).collect();
    let accuracy: Vec<f64> = outcomes.iter().map(|o| o.1).collect();
    let s01: Vec<f64> = successes
        .iter()
        .map(|&s| if s { 1.0 } else { 0.0 })
        .collect();
    Ok(McResult {
        success_rate: mean(&s01),
        success_std: std_dev(&s01),
        mean_accuracy: mean(&accuracy),
        accuracy_std: std_dev(&accuracy),
        successes,
        accuracy,
    })
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Population standard deviation (the spread of the trials themselves).
fn std_dev(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt()
}

/// Robustness maps (paper Figs. 10–12): percentage of goals reached for person offsets on a
/// grid, for each configuration and for the set combined.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustnessMap {
    pub dx: [f64; 2],
    pub dy: [f64; 2],
    pub step: f64,
    pub nx: usize,
    pub ny: usize,
    /// One grid per configuration, then the combined grid; row-major, x fastest, in 0..=100.
    pub per_config: Vec<Vec<f64>>,
    pub combined: Vec<f64>,
    /// Share of offsets in the grid at which every goal is reached by the set.
    pub success_area: f64,
}

pub fn robustness_map(
    problem: &Problem,
    configs: &[Config],
    half_x: f64,
    half_y: f64,
    step: f64,
    margin: f64,
) -> Result<RobustnessMap, TocError> {
    if !(step.is_finite() && step > 0.0 && half_x >= 0.0 && half_y >= 0.0) {
        return Err(TocError::Invalid(format!(
            "bad robustness grid: step {step}, half widths {half_x}, {half_y}"
        )));
    }
    let nx = (2.0 * half_x / step).round() as usize + 1;
    let ny = (2.0 * half_y / step).round() as usize + 1;
    let n_goals = problem.goal_count();
    let cells: Result<Vec<(Vec<f64>, f64)>, TocError> = (0..nx * ny)
        .into_par_iter()
        .map(|idx| {
            let (i, j) = (idx % nx, idx / nx);
            let off = DVec2::new(-half_x + i as f64 * step, -half_y + j as f64 * step);
            let world = problem.variant(problem.person_offset + off, margin, 0.0)?;
            let mut any = vec![false; n_goals];
            let mut per = Vec::with_capacity(configs.len());
            for c in configs {
                let s = world.score_config(c);
                let k = s.reached.iter().filter(|r| **r).count();
                per.push(100.0 * k as f64 / n_goals as f64);
                for (a, r) in any.iter_mut().zip(&s.reached) {
                    *a |= *r;
                }
            }
            let k = any.iter().filter(|r| **r).count();
            Ok((per, 100.0 * k as f64 / n_goals as f64))
        })
        .collect();
    let cells = cells?;
    let per_config = (0..configs.len())
        .map(|ci| cells.iter().map(|c| c.0[ci]).collect())
        .collect();
    let combined: Vec<f64> = cells.iter().map(|c| c.1).collect();
    let success_area =
        combined.iter().filter(|v| **v >= 100.0 - 1e-9).count() as f64 / combined.len() as f64;
    Ok(RobustnessMap {
        dx: [-half_x, half_x],
        dy: [-half_y, half_y],
        step,
        nx,
        ny,
        per_config,
        combined,
        success_area,
    })
}
