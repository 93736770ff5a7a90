//! The TOC search (paper, "Optimization"): CMA-ES over one configuration from two starts (one
//! on each side of the person) and over two configurations jointly, then the best set.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::cmaes::{self, CmaesParams};
use super::scoring::{Config, Problem, SetScore, TocError};

/// Search settings; defaults are the paper's (population 40, at most 1000 generations,
/// restarts with doubled population when a run ends without converging).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchParams {
    /// Largest set cardinality searched (1 or 2 in the paper).
    pub max_configs: usize,
    pub seed: u64,
    pub population: usize,
    pub max_iter: usize,
    /// IPOP restarts allowed after a run that hit `max_iter`.
    pub max_restarts: usize,
    /// Stop a run when the objective's spread falls below this (the authors: 1e-3).
    pub tolfun: f64,
    /// Stop a run when every coordinate's step falls below this (the authors: 5e-4).
    pub tolx: f64,
}

impl Default for SearchParams {
    fn default() -> Self {
        Self {
            max_configs: 2,
            seed: 1234,
            population: 40,
            max_iter: 1000,
            max_restarts: 2,
            tolfun: 1e-3,
            tolx: 5e-4,
        }
    }
}

/// One configuration of a result, as written to JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigResult {
    /// Base pose of base_footprint on the floor: x, y (m), yaw (rad, in (−π, π]).
    pub base: [f64; 3],
    pub torso: f64,
    /// Controllable objects' DoF values by name, in the scene's units.
    pub dofs: BTreeMap<String, f64>,
    /// Indices of the goals this configuration reaches collision-free.
    pub goals_reached: Vec<usize>,
    /// Best JLWKI per goal (0 when unreached).
    pub jlwki: Vec<f64>,
    /// The left-arm solution used for each goal, if reached.
    pub arm: Vec<Option<[f64; 7]>>,
}

impl ConfigResult {
    /// Back to a configuration of `problem` (DoF values in the problem's order; a DoF the
    /// result does not name keeps its default).
    pub fn to_config(&self, problem: &Problem) -> Config {
        Config {
            x: self.base[0],
            y: self.base[1],
            yaw: self.base[2],
            torso: self.torso,
            dofs: problem
                .dofs
                .iter()
                .map(|d| self.dofs.get(&d.name).copied().unwrap_or(d.default))
                .collect(),
        }
    }
}

/// The best set found for one cardinality.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetResult {
    pub cardinality: usize,
    pub configs: Vec<ConfigResult>,
    pub objective: f64,
    pub reachability: f64,
    pub manipulability: f64,
    pub evaluations: u64,
    pub terminations: Vec<String>,
}

/// The full result of `optimize`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizeResult {
    pub task: String,
    pub scene: String,
    pub seed: u64,
    pub person_offset: [f64; 2],
    /// The chosen set (its configurations that contribute).
    pub configs: Vec<ConfigResult>,
    pub objective: f64,
    pub reachability: f64,
    pub manipulability: f64,
    pub evaluations: u64,
    pub seconds: f64,
    /// The best result of each cardinality searched.
    pub by_cardinality: Vec<SetResult>,
}

/// Progress of a search, reported once per generation.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// e.g. "1 configuration, start 2/2".
    pub stage: String,
    pub stage_index: usize,
    pub stages: usize,
    pub generation: usize,
    pub evaluations: u64,
    /// Best objective (maximised) found so far in the whole search.
    pub best_objective: f64,
}

fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r -= t;
    }
    r
}

/// Mixes a seed with a stage index (splitmix64), so every run has its own stream.
pub fn derive_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The starts: one on each side of the person, left arm toward the person (the paper's two),
/// then one at each end (behind the head, past the feet) where the base region reaches there
/// and the base does not collide, so layouts with space at an end are explored too.
pub fn initial_configs(problem: &Problem) -> Result<Vec<Config>, TocError> {
    use std::f64::consts::{FRAC_PI_2, PI};
    let b = problem.config_bounds();
    let defaults: Vec<f64> = problem.dofs.iter().map(|d| d.default).collect();
    let goals = problem.goal_poses(&defaults, problem.neck_yaws[0])?;
    let n = goals.len().max(1) as f64;
    let cx = goals.iter().map(|g| g.translation.x).sum::<f64>() / n;
    let cy = goals.iter().map(|g| g.translation.y).sum::<f64>() / n;
    let side = 0.25 * (b.upper[1] - b.lower[1]);
    let torso = 0.5 * (b.lower[3] + b.upper[3]);
    let mk = |x: f64, y: f64, yaw: f64| Config {
        x: x.clamp(b.lower[0], b.upper[0]),
        y: y.clamp(b.lower[1], b.upper[1]),
        yaw,
        torso,
        dofs: defaults.clone(),
    };
    // At −y the robot faces +x and its left arm (+y side) faces the person; at +y, yaw = π.
    let mut starts = vec![mk(cx, cy - side, 0.0), mk(cx, cy + side, PI)];
    // At the −x end, facing −y puts the left arm toward +x; at the +x end, facing +y.
    for (x, yaw) in [(cx - side, -FRAC_PI_2), (cx + side, FRAC_PI_2)] {
        let c = mk(x, cy, yaw);
        let inside = (c.x - x).abs() < 0.2;
        if inside && !problem.score_config(&c).body_collides {
            starts.push(c);
        }
    }
    Ok(starts)
}

fn initial_stds(problem: &Problem) -> Vec<f64> {
    let b = problem.config_bounds();
    (0..problem.config_dim())
        .map(|i| {
            let range = b.upper[i] - b.lower[i];
            let std = if i == 1 { range / 16.0 } else { range / 8.0 };
            std.max(1e-6)
        })
        .collect()
}

/// Turns a search vector into a reported set.
pub fn describe(
    problem: &Problem,
    v: &[f64],
    objective: f64,
    evaluations: u64,
    terminations: Vec<String>,
) -> SetResult {
    let configs = problem.decode(v);
    let scores: Vec<_> = configs.iter().map(|c| problem.score_config(c)).collect();
    let set: SetScore = problem.score_set(&scores);
    let results = set
        .used
        .iter()
        .map(|&i| config_result(problem, &configs[i], &scores[i]))
        .collect();
    SetResult {
        cardinality: configs.len(),
        configs: results,
        objective,
        reachability: set.reachability,
        manipulability: set.manipulability,
        evaluations,
        terminations,
    }
}

fn config_result(problem: &Problem, c: &Config, s: &super::scoring::ConfigScore) -> ConfigResult {
    ConfigResult {
        base: [c.x, c.y, wrap_angle(c.yaw)],
        torso: c.torso,
        dofs: problem
            .dofs
            .iter()
            .zip(&c.dofs)
            .map(|(d, v)| (d.name.clone(), *v))
            .collect(),
        goals_reached: (0..s.reached.len()).filter(|&k| s.reached[k]).collect(),
        jlwki: s.jlwki.clone(),
        arm: s.solutions.iter().map(|o| o.map(|(q, _)| q)).collect(),
    }
}

/// Runs TOC: for each cardinality up to `max_configs`, CMA-ES from the two starts, and
/// returns the best set overall with the best of each cardinality. Deterministic for a seed,
/// whatever the thread count. `cancel` stops between generations.
pub fn optimize(
    problem: &Problem,
    params: &SearchParams,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<OptimizeResult, TocError> {
    optimize_with(problem, params, &|v| problem.objective(v), cancel, progress)
}

/// [`optimize`] with another objective (maximised) over the same search space, starts, bounds
/// and settings: the baselines use it. Results are still reported with TOC's P_R and P_M;
/// `objective` is the given objective's value.
pub fn optimize_with(
    problem: &Problem,
    params: &SearchParams,
    objective_fn: &(dyn Fn(&[f64]) -> f64 + Sync),
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<OptimizeResult, TocError> {
    if params.max_configs == 0 {
        return Err(TocError::Invalid("max-configs must be at least 1".into()));
    }
    if params.population < 2 {
        return Err(TocError::Invalid("population must be at least 2".into()));
    }
    let start = Instant::now();
    let inits = initial_configs(problem)?;
    let stds1 = initial_stds(problem);
    let bounds1 = problem.config_bounds();
    let evaluations = AtomicU64::new(0);
    let mut best_overall = f64::NEG_INFINITY;
    let mut by_cardinality = Vec::new();
    // Stages: one single-configuration run per start, then one joint run per larger
    // cardinality from the two sides.
    let mut stages: Vec<(usize, Vec<Config>)> =
        inits.iter().map(|c| (1, vec![c.clone()])).collect();
    let singles = stages.len();
    for n in 2..=params.max_configs {
        let set: Vec<Config> = (0..n).map(|i| inits[i % 2].clone()).collect();
        stages.push((n, set));
    }
    let total_stages = stages.len();
    let mut best_single: Option<(f64, Vec<f64>, u64, Vec<String>)> = None;
    for (si, (n, start_set)) in stages.into_iter().enumerate() {
        if cancel.load(Ordering::Relaxed) {
            break;
        }
        let x0 = problem.encode(&start_set);
        let stds: Vec<f64> = stds1.iter().cycle().take(x0.len()).copied().collect();
        let lower: Vec<f64> = bounds1
            .lower
            .iter()
            .cycle()
            .take(x0.len())
            .copied()
            .collect();
        let upper: Vec<f64> = bounds1
            .upper
            .iter()
            .cycle()
            .take(x0.len())
            .copied()
            .collect();
        let mut cp = CmaesParams::new(x0.len())
            .and_then(|p| p.with_population(params.population))
            .and_then(|p| p.with_bounds(&lower, &upper))
            .map_err(|e| TocError::Invalid(format!("search settings: {e}")))?;
        cp.max_iter = params.max_iter;
        cp.tolfun = params.tolfun;
        cp.tolx = params.tolx;
        cp.max_restarts = params.max_restarts;
        // Every set that reaches all goals scores ≥ 1; the search may stop there only when no
        // manipulability is left to gain, so no target is set.
        let stage = if n == 1 {
            format!("1 configuration, start {}/{singles}", si + 1)
        } else {
            format!("{n} configurations, joint")
        };
        let before = evaluations.load(Ordering::Relaxed);
        let objective = |v: &[f64]| {
            evaluations.fetch_add(1, Ordering::Relaxed);
            -objective_fn(v)
        };
        let mut observer = |p: &cmaes::Progress| {
            best_overall = best_overall.max(-p.best_f);
            progress(&Progress {
                stage: stage.clone(),
                stage_index: si,
                stages: total_stages,
                generation: p.generation,
                evaluations: evaluations.load(Ordering::Relaxed),
                best_objective: best_overall,
            });
        };
        let r = cmaes::minimize(
            &cp,
            &x0,
            &stds,
            derive_seed(params.seed, si as u64),
            &objective,
            cancel,
            &mut observer,
        )
        .map_err(|e| TocError::Invalid(format!("search: {e}")))?;
        let evals = evaluations.load(Ordering::Relaxed) - before;
        let terms: Vec<String> = vec![format!(
            "{:?} after {} restart(s)",
            r.termination, r.restarts
        )];
        if n == 1 {
            let better = best_single.as_ref().is_none_or(|(f, ..)| -r.f > *f);
            let total = best_single.as_ref().map_or(0, |b| b.2) + evals;
            let mut all_terms = best_single.as_ref().map_or(vec![], |b| b.3.clone());
            all_terms.extend(terms);
            if better {
                best_single = Some((-r.f, r.x.clone(), total, all_terms));
            } else if let Some(b) = best_single.as_mut() {
                b.2 = total;
                b.3 = all_terms;
            }
            if si + 1 == singles
                && let Some((_, x, e, t)) = best_single.take()
            {
                by_cardinality.push(describe(problem, &x, objective_fn(&x), e, t));
            }
        } else {
            by_cardinality.push(describe(problem, &r.x, -r.f, evals, terms));
        }
    }
    if let Some((_, x, e, t)) = best_single.take() {
        by_cardinality.push(describe(problem, &x, objective_fn(&x), e, t));
    }
    let best = by_cardinality
        .iter()
        .fold(None::<&SetResult>, |acc, s| match acc {
            Some(b) if b.objective >= s.objective => Some(b),
            _ => Some(s),
        })
        .cloned()
        .ok_or_else(|| TocError::Invalid("the search was cancelled before any result".into()))?;
    Ok(OptimizeResult {
        task: problem.task.name.clone(),
        scene: problem.scene.name.clone(),
        seed: params.seed,
        person_offset: [problem.person_offset.x, problem.person_offset.y],
        configs: best.configs.clone(),
        objective: best.objective,
        reachability: best.reachability,
        manipulability: best.manipulability,
        evaluations: evaluations.load(Ordering::Relaxed),
        seconds: start.elapsed().as_secs_f64(),
        by_cardinality,
    })
}
