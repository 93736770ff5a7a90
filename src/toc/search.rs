//! The TOC search (paper, "Optimization"): CMA-ES over one configuration and over two
//! configurations jointly, then the best set. The starts come from a coarse map of the problem
//! ([`super::starts`]): the best diverse single poses and the most complementary pairs, so the
//! answer does not depend on how the room is drawn.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::cmaes::{self, CmaesParams};
use super::scoring::{Config, Problem, SetScore, TocError};
use super::starts::{self, StartParams};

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
    /// For a task with goal freedom: per goal, the sample of it the arm solution reaches
    /// (tilt, azimuth and roll of the tool from the nominal pose; `None` when unreached).
    /// Empty, and absent from the JSON, for a task of full 6-DoF goals.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub turns: Vec<Option<crate::task::ToolTurn>>,
    /// For a task with strokes: how far this configuration follows each (absent otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub strokes: Vec<StrokeProgress>,
}

/// How far a configuration follows one stroke.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StrokeProgress {
    /// The stroke's goal index.
    pub goal: usize,
    /// Waypoints of the placed stroke, and those followed from its start.
    pub waypoints: usize,
    pub followed: usize,
}

impl StrokeProgress {
    /// The steps followed, scaled to a placing of the same stroke in `steps` steps (a
    /// picture's placing may round to one more or fewer): rounded up.
    pub fn steps_followed_of(&self, steps: usize) -> usize {
        let of = self.waypoints.saturating_sub(1).max(1);
        (self.followed.saturating_sub(1) * steps).div_ceil(of)
    }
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
    /// The robot's profile name and the names of its arm values (the `arm` vectors' order).
    #[serde(default = "default_robot")]
    pub robot: String,
    #[serde(default)]
    pub arm_joints: Vec<String>,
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
    /// Each configuration's arm motion through the goals it serves (path-aware runs, or
    /// `optimize --motions`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motions: Vec<crate::motion::ConfigMotion>,
    /// Every search run's final set (nominal objective, search vector): the candidates
    /// path-aware TOC checks.
    #[serde(skip)]
    pub candidates: Vec<(f64, Vec<f64>)>,
    /// The coarse map TOC's own objective scored for the starts (default start grid), for
    /// robust TOC to reuse; `None` for other objectives and warm runs.
    #[serde(skip)]
    pub coarse_map: Option<std::sync::Arc<Vec<starts::Candidate>>>,
}

fn default_robot() -> String {
    "pr2".to_string()
}

/// How much a set with more configurations must score above a smaller one to be chosen: far
/// below what a goal is worth (1/n) and below the search's own resolution of P_M, so only ties
/// are decided, in favour of fewer configurations (the paper's design criterion).
pub const CARDINALITY_TIE: f64 = 1e-3;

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

/// Mixes a seed with a stage index (see [`crate::util::mix_seed`]).
pub fn derive_seed(seed: u64, index: u64) -> u64 {
    crate::util::mix_seed(seed, index)
}

/// The single-configuration starts of the TOC search (see [`super::starts`]): the best diverse
/// poses of a coarse map scored by TOC's own objective.
pub fn initial_configs(problem: &Problem) -> Result<Vec<Config>, TocError> {
    let toc = |c: &Config| {
        problem
            .score_set(std::slice::from_ref(&problem.score_config(c)))
            .objective
    };
    Ok(starts::global_starts(problem, &StartParams::default(), 1, &toc)?.singles)
}

/// Initial CMA-ES step sizes per coordinate: the same in both planar directions (a room drawn
/// at another angle is searched alike), a fraction of the range for the rest.
fn initial_stds(problem: &Problem) -> Vec<f64> {
    let b = problem.config_bounds();
    (0..problem.config_dim())
        .map(|i| {
            let range = b.upper[i] - b.lower[i];
            let std = match i {
                0 | 1 => 0.15f64.min(range / 2.0),
                2 => 0.35,
                _ => range / 4.0,
            };
            std.max(1e-6)
        })
        .collect()
}

/// Turns a search vector into a reported set: the configurations TOC's set score uses.
pub fn describe(
    problem: &Problem,
    v: &[f64],
    objective: f64,
    evaluations: u64,
    terminations: Vec<String>,
) -> SetResult {
    describe_set(problem, v, objective, evaluations, terminations, false)
}

/// [`describe`], keeping every configuration when `keep_all` (robust TOC's sets: a second
/// configuration may add nothing nominally and still catch the goals the first misses under
/// error).
pub fn describe_set(
    problem: &Problem,
    v: &[f64],
    objective: f64,
    evaluations: u64,
    terminations: Vec<String>,
    keep_all: bool,
) -> SetResult {
    let configs = problem.decode(v);
    let scores: Vec<_> = configs.iter().map(|c| problem.score_config(c)).collect();
    let set: SetScore = problem.score_set(&scores);
    let used: Vec<usize> = if keep_all {
        (0..configs.len()).collect()
    } else {
        set.used.clone()
    };
    let results = used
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
        turns: if problem.task.has_freedom() {
            (0..s.reached.len())
                .map(|k| {
                    s.reached[k]
                        .then(|| problem.goal_turns(k).nth(s.turns[k]))
                        .flatten()
                })
                .collect()
        } else {
            Vec::new()
        },
        strokes: problem
            .task
            .goals
            .iter()
            .enumerate()
            .filter_map(|(k, g)| {
                let si = g.stroke?;
                let (f, _) = problem.stroke_follow(c, si)?;
                Some(StrokeProgress {
                    goal: k,
                    waypoints: f.waypoints,
                    followed: f.followed,
                })
            })
            .collect(),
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
    optimize_inner(
        problem,
        params,
        &|v| problem.objective(v),
        true,
        cancel,
        progress,
    )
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
    optimize_inner(problem, params, objective_fn, false, cancel, progress)
}

/// [`optimize_with`]; `keep_map` keeps the scored coarse map in the result (TOC's objective).
fn optimize_inner(
    problem: &Problem,
    params: &SearchParams,
    objective_fn: &(dyn Fn(&[f64]) -> f64 + Sync),
    keep_map: bool,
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
    let first_config = |c: &Config| objective_fn(&problem.encode(std::slice::from_ref(c)));
    let sp = StartParams::default();
    let map = starts::coarse_map(problem, &sp, &first_config)?;
    let found = starts::starts_from_map(problem, &map, &sp, params.max_configs)?;
    // Stages: one single-configuration run per start, then one joint run per start set of
    // each larger cardinality.
    let mut stages: Vec<(usize, Vec<Config>)> =
        found.singles.iter().map(|c| (1, vec![c.clone()])).collect();
    for sets in &found.sets {
        for set in sets {
            stages.push((set.len(), set.clone()));
        }
    }
    let mut result = run_stages(
        problem,
        params,
        objective_fn,
        stages,
        1.0,
        false,
        found.evaluated as u64,
        start,
        cancel,
        progress,
    )?;
    if keep_map {
        result.coarse_map = Some(std::sync::Arc::new(map));
    }
    Ok(result)
}

/// TOC warm-started from a previous set (the layout was edited a little): CMA-ES from that
/// set and from each of its configurations alone, plus the coarse map's best single pose and
/// best start set of each size (the edit may have blocked the old place), all with half the
/// usual initial steps. Much faster than [`optimize`] (a handful of runs instead of a dozen).
pub fn optimize_warm(
    problem: &Problem,
    params: &SearchParams,
    previous: &[Config],
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<OptimizeResult, TocError> {
    if previous.is_empty() {
        return optimize(problem, params, cancel, progress);
    }
    let start = Instant::now();
    let previous: Vec<Config> = previous.iter().map(|c| problem.clamp_config(c)).collect();
    let mut stages: Vec<(usize, Vec<Config>)> = Vec::new();
    if previous.len() <= params.max_configs {
        stages.push((previous.len(), previous.clone()));
    }
    if previous.len() > 1 {
        stages.extend(previous.iter().map(|c| (1, vec![c.clone()])));
    }
    let toc = |c: &Config| problem.objective(&problem.encode(std::slice::from_ref(c)));
    let found = starts::global_starts(problem, &StartParams::default(), params.max_configs, &toc)?;
    stages.extend(found.singles.first().map(|c| (1, vec![c.clone()])));
    for sets in &found.sets {
        stages.extend(sets.first().map(|s| (s.len(), s.clone())));
    }
    // Stable: the previous set's runs come first within each cardinality.
    stages.sort_by_key(|s| s.0);
    run_stages(
        problem,
        params,
        &|v| problem.objective(v),
        stages,
        0.5,
        true,
        found.evaluated as u64,
        start,
        cancel,
        progress,
    )
}

/// CMA-ES from every start set of `stages` ((cardinality, set), in increasing cardinality),
/// the best set of each cardinality, and the best overall (ties to fewer configurations).
#[allow(clippy::too_many_arguments)]
fn run_stages(
    problem: &Problem,
    params: &SearchParams,
    objective_fn: &(dyn Fn(&[f64]) -> f64 + Sync),
    stages: Vec<(usize, Vec<Config>)>,
    step_scale: f64,
    keep_start: bool,
    evaluated: u64,
    start: Instant,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<OptimizeResult, TocError> {
    let stds1: Vec<f64> = initial_stds(problem)
        .into_iter()
        .map(|s| s * step_scale)
        .collect();
    let bounds1 = problem.config_bounds();
    let evaluations = AtomicU64::new(evaluated);
    let mut best_overall = f64::NEG_INFINITY;
    let mut by_cardinality = Vec::new();
    let total_stages = stages.len();
    let runs_of = |n: usize| stages.iter().filter(|s| s.0 == n).count();
    let max_n = stages.iter().map(|s| s.0).max().unwrap_or(1);
    let runs: Vec<usize> = (0..=max_n).map(runs_of).collect();
    // Best run per cardinality: (objective, search vector, evaluations, terminations).
    let mut best_of: BTreeMap<usize, (f64, Vec<f64>, u64, Vec<String>)> = BTreeMap::new();
    let mut run_of = vec![0usize; max_n + 1];
    let mut candidates = Vec::new();
    for (si, (n, start_set)) in stages.into_iter().enumerate() {
        if cancel.load(Ordering::Relaxed) {
            break;
        }
        run_of[n] += 1;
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
        // A start on the region's edge may sit 1 ulp outside it after the turn into the
        // region's axes and back.
        let x0: Vec<f64> = x0
            .iter()
            .zip(lower.iter().zip(&upper))
            .map(|(v, (lo, hi))| v.clamp(*lo, *hi))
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
        let stage = format!(
            "{n} configuration{}, start {}/{}",
            if n == 1 { "" } else { "s" },
            run_of[n],
            runs[n]
        );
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
        let (mut x, mut f) = (r.x, r.f);
        if keep_start {
            // A warm start is a good set already: never return worse.
            let f0 = objective(&x0);
            if f0 < f {
                (x, f) = (x0.clone(), f0);
            }
        }
        let evals = evaluations.load(Ordering::Relaxed) - before;
        let term = format!("{:?} after {} restart(s)", r.termination, r.restarts);
        let entry = best_of
            .entry(n)
            .or_insert_with(|| (f64::NEG_INFINITY, Vec::new(), 0, Vec::new()));
        entry.2 += evals;
        entry.3.push(term);
        candidates.push((-f, x.clone()));
        if -f > entry.0 {
            entry.0 = -f;
            entry.1 = x;
        }
    }
    for (_, (_, x, e, t)) in best_of {
        if !x.is_empty() {
            by_cardinality.push(describe(problem, &x, objective_fn(&x), e, t));
        }
    }
    // by_cardinality is in increasing cardinality: a larger set must win by more than
    // CARDINALITY_TIE, so a tie (the same goals, P_M within noise) goes to fewer configurations.
    let best = by_cardinality
        .iter()
        .fold(None::<&SetResult>, |acc, s| match acc {
            Some(b) if b.objective + CARDINALITY_TIE >= s.objective => Some(b),
            _ => Some(s),
        })
        .cloned()
        .ok_or_else(|| TocError::Invalid("the search was cancelled before any result".into()))?;
    Ok(OptimizeResult {
        task: problem.task.name.clone(),
        scene: problem.scene.name.clone(),
        robot: problem.engine.robot_name().to_string(),
        arm_joints: problem.engine.spec.arm_value_names(),
        seed: params.seed,
        person_offset: [problem.person_offset.x, problem.person_offset.y],
        configs: best.configs.clone(),
        objective: best.objective,
        reachability: best.reachability,
        manipulability: best.manipulability,
        evaluations: evaluations.load(Ordering::Relaxed),
        seconds: start.elapsed().as_secs_f64(),
        by_cardinality,
        motions: Vec::new(),
        candidates,
        coarse_map: None,
    })
}
