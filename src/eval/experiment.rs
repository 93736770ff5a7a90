//! The paper's evaluation for the user's own scenes: every method chooses its configurations,
//! then Monte-Carlo trials with common random numbers measure how often each set still reaches
//! every goal, with the paper's Wilcoxon rank-sum p-values against TOC, McNemar's paired
//! p-values (every method meets the same trials) and Wilson intervals.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::baselines::{Method, run_method};
use super::capmap::CapMap;
use super::monte_carlo::{McParams, McResult, monte_carlo};
use super::stats::{Z95, mann_whitney_u, mcnemar, wilson_interval};
use crate::toc::robust::{RobustParams, optimize_robust_among};
use crate::toc::search::{OptimizeResult, Progress, SearchParams};
use crate::toc::{Config, Problem, TocError};

/// One row of the results table: a scene, a task and a method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalRow {
    pub scene: String,
    pub task: String,
    pub method: Method,
    /// Number of configurations the method chose.
    pub configs: usize,
    /// The method's own objective at its choice.
    pub objective: f64,
    /// TOC's P_R and P_M of the choice, on the planning world (with margin).
    pub reachability: f64,
    pub manipulability: f64,
    pub success_rate: f64,
    pub success_std: f64,
    pub mean_accuracy: f64,
    pub trials: usize,
    /// Wilcoxon rank-sum p-value of this method's trial successes against TOC's (None for TOC).
    pub p_value: Option<f64>,
    /// McNemar's paired p-value against TOC on the same trials (None for TOC).
    #[serde(default)]
    pub p_paired: Option<f64>,
    /// McNemar's paired p-value against robust TOC, and the trials this method passed minus
    /// those robust TOC passed (None for robust TOC or when it was not evaluated).
    #[serde(default)]
    pub vs_robust: Option<(f64, i64)>,
    /// Wilson 95 % interval of the success rate.
    #[serde(default)]
    pub ci: (f64, f64),
    pub seconds: f64,
    pub result: OptimizeResult,
    #[serde(skip)]
    pub mc: Option<McResult>,
}

impl EvalRow {
    /// The row as CSV (see [`CSV_HEADER`]).
    pub fn csv(&self) -> String {
        let p = |v: Option<f64>| v.map_or(String::new(), |p| format!("{p:.3e}"));
        format!(
            "{},{},{},{},{:.6},{:.4},{:.4},{},{},{},{:.4},{:.4}",
            csv_field(&self.scene),
            csv_field(&self.task),
            self.method,
            self.configs,
            self.objective,
            self.success_rate,
            self.success_std,
            self.trials,
            p(self.p_value),
            p(self.p_paired),
            self.ci.0,
            self.ci.1
        )
    }

    /// The per-trial outcomes as CSV lines (see [`TRIALS_HEADER`]).
    pub fn trials_csv(&self) -> Vec<String> {
        let Some(mc) = &self.mc else {
            return Vec::new();
        };
        mc.successes
            .iter()
            .enumerate()
            .map(|(t, ok)| {
                format!(
                    "{},{},{},{t},{},{}",
                    csv_field(&self.scene),
                    csv_field(&self.task),
                    self.method,
                    u8::from(*ok),
                    mc.goals_reached.get(t).copied().unwrap_or(0)
                )
            })
            .collect()
    }
}

/// results.csv: the paper's columns, then the paired p-value against TOC and the Wilson 95 %
/// interval of the success rate.
pub const CSV_HEADER: &str = "scene,task,method,configs,objective,success_rate,success_std,trials,p_value,p_paired,ci_low,ci_high";

/// trials.csv: one line per method and Monte-Carlo trial.
pub const TRIALS_HEADER: &str = "scene,task,method,trial,success,goals_reached";

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The configurations of a result, in the problem's coordinates.
pub fn result_configs(problem: &Problem, r: &OptimizeResult) -> Vec<Config> {
    r.configs.iter().map(|c| c.to_config(problem)).collect()
}

/// Evaluates every method on one scene and task. TOC runs first, so every baseline gets its
/// p-value against it (when TOC is among the methods).
pub fn evaluate_pair(
    problem: &Problem,
    methods: &[Method],
    capmap: Option<&CapMap>,
    search: &SearchParams,
    mc: &McParams,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(Method, &Progress),
) -> Result<Vec<EvalRow>, TocError> {
    let mut ordered: Vec<Method> = methods.to_vec();
    ordered.sort();
    ordered.dedup();
    // Robust TOC last: every other method's answer joins its candidate pool, so it never
    // ranks below one of them on its own samples.
    ordered.sort_by_key(|&m| m == Method::RobustToc);
    let mut rows: Vec<EvalRow> = Vec::new();
    for &m in &ordered {
        let t = Instant::now();
        let r = if m == Method::RobustToc {
            // Robust TOC meets the evaluation's error model (its own samples, not the
            // trials) and starts from TOC's result when TOC was evaluated.
            let toc = rows
                .iter()
                .find(|r| r.method == Method::Toc)
                .map(|r| &r.result);
            let others: Vec<Vec<Config>> = rows
                .iter()
                .filter(|r| r.method != Method::Toc)
                .map(|r| result_configs(problem, &r.result))
                .collect();
            let rp = RobustParams::new(mc.errors());
            optimize_robust_among(problem, search, &rp, toc, &others, cancel, &mut |p| {
                progress(m, p)
            })?
            .0
        } else {
            run_method(problem, m, capmap, search, cancel, &mut |p| progress(m, p))?
        };
        let configs = result_configs(problem, &r);
        let trials = monte_carlo(problem, &configs, mc)?;
        rows.push(EvalRow {
            scene: problem.scene.name.clone(),
            task: problem.task.name.clone(),
            method: m,
            configs: configs.len(),
            objective: r.objective,
            reachability: r.reachability,
            manipulability: r.manipulability,
            success_rate: trials.success_rate,
            success_std: trials.success_std,
            mean_accuracy: trials.mean_accuracy,
            trials: mc.trials,
            p_value: None,
            p_paired: None,
            vs_robust: None,
            ci: wilson_interval(
                trials.successes.iter().filter(|s| **s).count(),
                trials.successes.len(),
                Z95,
            ),
            seconds: t.elapsed().as_secs_f64(),
            result: r,
            mc: Some(trials),
        });
    }
    rows.sort_by_key(|r| r.method);
    let toc = rows
        .iter()
        .find(|r| r.method == Method::Toc)
        .and_then(|r| r.mc.as_ref())
        .map(successes_01);
    let toc_runs: Option<Vec<bool>> = rows
        .iter()
        .find(|r| r.method == Method::Toc)
        .and_then(|r| r.mc.as_ref())
        .map(|m| m.successes.clone());
    let robust_runs: Option<Vec<bool>> = rows
        .iter()
        .find(|r| r.method == Method::RobustToc)
        .and_then(|r| r.mc.as_ref())
        .map(|m| m.successes.clone());
    for row in rows.iter_mut() {
        let Some(mc) = &row.mc else { continue };
        if let (Some(toc), Some(toc_runs)) = (&toc, &toc_runs)
            && row.method != Method::Toc
        {
            row.p_value = mann_whitney_u(&successes_01(mc), toc).ok().map(|t| t.p);
            row.p_paired = mcnemar(&mc.successes, toc_runs).ok().map(|t| t.p);
        }
        if let Some(rr) = &robust_runs
            && row.method != Method::RobustToc
            && let Ok(t) = mcnemar(&mc.successes, rr)
        {
            row.vs_robust = Some((t.p, t.first_only as i64 - t.second_only as i64));
        }
    }
    Ok(rows)
}

fn successes_01(m: &McResult) -> Vec<f64> {
    m.successes
        .iter()
        .map(|&s| if s { 1.0 } else { 0.0 })
        .collect()
}

/// Overall mean success rate of each method, and the p-value of all its trials against all of
/// TOC's (the paper's "overall" comparison).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodSummary {
    pub method: Method,
    pub mean_success_rate: f64,
    pub pairs: usize,
    pub p_value: Option<f64>,
}

pub fn summarize(rows: &[EvalRow]) -> Vec<MethodSummary> {
    let mut methods: Vec<Method> = rows.iter().map(|r| r.method).collect();
    methods.sort();
    methods.dedup();
    let all = |m: Method| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.method == m)
            .filter_map(|r| r.mc.as_ref())
            .flat_map(successes_01)
            .collect()
    };
    let toc = all(Method::Toc);
    methods
        .into_iter()
        .map(|m| {
            let mine: Vec<&EvalRow> = rows.iter().filter(|r| r.method == m).collect();
            let mean = mine.iter().map(|r| r.success_rate).sum::<f64>() / mine.len().max(1) as f64;
            let p = if m == Method::Toc || toc.is_empty() {
                None
            } else {
                mann_whitney_u(&all(m), &toc).ok().map(|t| t.p)
            };
            MethodSummary {
                method: m,
                mean_success_rate: mean,
                pairs: mine.len(),
                p_value: p,
            }
        })
        .collect()
}

/// TOC score against Monte-Carlo accuracy (paper Fig. 9) for configurations that reach every
/// goal on the planning world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoreAccuracy {
    /// (TOC score, mean accuracy, accuracy std) per sampled configuration.
    pub points: Vec<(f64, f64, f64)>,
    /// Spearman's ρ of score vs mean accuracy, and its p-value.
    pub rho_mean: Option<f64>,
    pub p_mean: Option<f64>,
    /// Spearman's ρ of score vs accuracy std (the paper: negative).
    pub rho_std: Option<f64>,
    pub samples_tried: usize,
}

/// Samples single configurations near `around` (±0.4 m, ±45°, any torso), keeps those with
/// P_R = 1, and runs `mc` on each.
pub fn score_vs_accuracy(
    problem: &Problem,
    around: &Config,
    wanted: usize,
    max_tries: usize,
    mc: &McParams,
    seed: u64,
) -> Result<ScoreAccuracy, TocError> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let b = problem.config_bounds();
    let mut kept: Vec<(Config, f64)> = Vec::new();
    let mut tries = 0;
    while kept.len() < wanted && tries < max_tries {
        tries += 1;
        let c = problem.clamp_config(&Config {
            x: around.x + rng.random_range(-0.4..0.4),
            y: around.y + rng.random_range(-0.4..0.4),
            yaw: around.yaw + rng.random_range(-0.785..0.785),
            torso: rng.random_range(b.lower[3]..=b.upper[3]),
            dofs: around.dofs.clone(),
        });
        let s = problem.score_config(&c);
        if s.reached.iter().all(|r| *r) {
            let set = problem.score_set(std::slice::from_ref(&s));
            kept.push((c, set.objective));
        }
    }
    let mut points = Vec::with_capacity(kept.len());
    for (c, score) in &kept {
        let r = monte_carlo(problem, std::slice::from_ref(c), mc)?;
        points.push((*score, r.mean_accuracy, r.accuracy_std));
    }
    let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
    let means: Vec<f64> = points.iter().map(|p| p.1).collect();
    let stds: Vec<f64> = points.iter().map(|p| p.2).collect();
    let sm = super::stats::spearman(&xs, &means).ok();
    let ss = super::stats::spearman(&xs, &stds).ok();
    Ok(ScoreAccuracy {
        points,
        rho_mean: sm.map(|s| s.rho),
        p_mean: sm.map(|s| s.p),
        rho_std: ss.map(|s| s.rho),
        samples_tried: tries,
    })
}
