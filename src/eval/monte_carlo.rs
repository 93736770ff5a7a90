//! Monte-Carlo robustness (paper, "Evaluation Against Baselines" and "Quantifying
//! Robustness"): Gaussian errors in the person's pose and the robot's base, evaluated on the
//! test world without safety margin.

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::toc::robust::{ErrorModel, ErrorModelName, ErrorSample, set_outcome};
use crate::toc::{Config, Problem, TocError};

/// Trials and error model. Defaults are the paper's σ values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McParams {
    pub trials: usize,
    pub seed: u64,
    /// The errors the trials draw (written inline: `person_sigma_x`, ... as before).
    #[serde(flatten)]
    pub errors: ErrorModel,
    /// Safety margin of the test world (the paper: none).
    pub margin: f64,
    /// `--require-paths`: a trial counts a goal only if the arm's motion to it exists in that
    /// trial's world (re-planned with the person moved and the bases off by their errors).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paths: Option<crate::motion::MotionParams>,
}

impl Default for McParams {
    fn default() -> Self {
        Self::with_errors(200, 100, &ErrorModel::named(ErrorModelName::Paper, false))
    }
}

impl McParams {
    /// Trials under an error model, on the test world without margin.
    pub fn with_errors(trials: usize, seed: u64, e: &ErrorModel) -> McParams {
        McParams {
            trials,
            seed,
            errors: *e,
            margin: 0.0,
            paths: None,
        }
    }

    /// The paper's defaults for a scene: head-yaw error only where the person sits in a
    /// wheelchair.
    pub fn for_scene(problem: &Problem) -> McParams {
        Self::with_errors(
            200,
            100,
            &ErrorModel::for_problem(ErrorModelName::Paper, problem),
        )
    }

    /// The error model these trials draw from.
    pub fn errors(&self) -> ErrorModel {
        self.errors
    }

    fn validate(&self) -> Result<(), TocError> {
        self.errors().validate()?;
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(TocError::Invalid(format!(
                "margin = {} must be a finite number >= 0",
                self.margin
            )));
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
    /// Number of goals reached, per trial.
    #[serde(default)]
    pub goals_reached: Vec<usize>,
    pub success_rate: f64,
    /// Standard deviation of the per-trial success (0/1) values.
    pub success_std: f64,
    pub mean_accuracy: f64,
    pub accuracy_std: f64,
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
    let errors = p.errors();
    let n_goals = problem.goal_count();
    let outcomes: Result<Vec<(bool, usize)>, TocError> = (0..p.trials)
        .into_par_iter()
        .map(|t| {
            let sample = ErrorSample::draw(&errors, p.seed, t as u64);
            let world = sample.world(problem, p.margin)?;
            if let Some(motion) = &p.paths {
                return path_outcome(&world, &sample, configs, motion);
            }
            let mut reached = vec![false; n_goals];
            Ok(set_outcome(&world, &sample, configs, &mut reached))
        })
        .collect();
    let outcomes = outcomes?;
    let successes: Vec<bool> = outcomes.iter().map(|o| o.0).collect();
    let goals_reached: Vec<usize> = outcomes.iter().map(|o| o.1).collect();
    let accuracy: Vec<f64> = outcomes
        .iter()
        .map(|o| o.1 as f64 / n_goals.max(1) as f64)
        .collect();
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
        goals_reached,
    })
}

/// A trial's outcome with motions required: the goals some configuration (moved by its base
/// error) has a collision-free motion to, in the trial's world.
fn path_outcome(
    world: &Problem,
    sample: &ErrorSample,
    configs: &[Config],
    motion: &crate::motion::MotionParams,
) -> Result<(bool, usize), TocError> {
    let moved: Vec<Config> = configs
        .iter()
        .enumerate()
        .map(|(i, c)| sample.moved(c, i))
        .collect();
    let planned = crate::toc::paths::plan_set(world, &moved, motion)?;
    let n = world.goal_count();
    let reached = (0..n)
        .filter(|g| {
            planned
                .iter()
                .any(|p| p.motion.goals_with_motion().contains(g))
        })
        .count();
    Ok((reached == n, reached))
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
