//! Robust TOC: the configuration set that most often reaches *every* goal under the errors of
//! the real world (the person lying or sitting a little elsewhere, the head turned, the base
//! stopping off its target), rather than the paper's nominal score.
//!
//! The objective is a sample-average estimate over a fixed set of error samples drawn from a
//! stream of its own (common random numbers: every candidate meets the same errors, so the
//! objective is deterministic and CMA-ES behaves):
//!
//! ```text
//! F(x) = P̂(every goal reached) + α·(mean fraction of goals reached) + β·P_M(x, nominal)
//! ```
//!
//! The search starts from TOC's result and from the coarse map's best poses and complementary
//! pairs ([`super::starts`]), refines the best of them by CMA-ES on a few dozen samples, and
//! ranks the finalists on many fresh samples (which removes the optimisation's bias): success
//! probability first, then success under 1.5× wider errors (the set farther from the edge of
//! its success region), then the fraction of goals, then P_M. A second configuration is kept only
//! if it raises the success probability by at least one percentage point.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::cmaes::{self, CmaesParams};
use super::scoring::{Config, Problem, TocError};
use super::search::{self, OptimizeResult, Progress, SearchParams, derive_seed};
use super::starts::{self, StartParams};

/// Base errors are drawn for this many configurations, whatever the set's size, so a trial's
/// person error does not depend on how many configurations are evaluated.
pub const MAX_BASE_ERRORS: usize = 4;

/// The error model: σ of independent Gaussian errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorModel {
    /// The person's shift on the support, along its x and y (m).
    pub person_sigma_x: f64,
    pub person_sigma_y: f64,
    /// The head's yaw (degrees) on top of every free neck-yaw sample.
    pub head_yaw_sigma_deg: f64,
    /// The whole body's yaw on its support (degrees), about the vertical through the pelvis.
    pub body_yaw_sigma_deg: f64,
    /// The robot base's error in its own x and y (m) and yaw (degrees), per configuration.
    pub base_sigma_xy: f64,
    pub base_sigma_yaw_deg: f64,
}

/// The named error models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ErrorModelName {
    /// The paper's text: person 2.5 / 5 cm, head yaw 5° when seated, base 1 cm and 5°.
    #[default]
    Paper,
    /// The authors' evaluation code: person 2.5 / 5 cm, the whole seated body turned 2.5°,
    /// no head yaw, no base error.
    AuthorsCode,
}

impl ErrorModelName {
    pub fn name(&self) -> &'static str {
        match self {
            ErrorModelName::Paper => "paper",
            ErrorModelName::AuthorsCode => "authors-code",
        }
    }
}

impl std::fmt::Display for ErrorModelName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl ErrorModel {
    /// No error at all.
    pub const NONE: ErrorModel = ErrorModel {
        person_sigma_x: 0.0,
        person_sigma_y: 0.0,
        head_yaw_sigma_deg: 0.0,
        body_yaw_sigma_deg: 0.0,
        base_sigma_xy: 0.0,
        base_sigma_yaw_deg: 0.0,
    };

    /// A named model for a person who is seated (wheelchair) or not (bed).
    pub fn named(name: ErrorModelName, seated: bool) -> ErrorModel {
        let person = ErrorModel {
            person_sigma_x: 0.025,
            person_sigma_y: 0.05,
            ..ErrorModel::NONE
        };
        match name {
            ErrorModelName::Paper => ErrorModel {
                head_yaw_sigma_deg: if seated { 5.0 } else { 0.0 },
                base_sigma_xy: 0.01,
                base_sigma_yaw_deg: 5.0,
                ..person
            },
            ErrorModelName::AuthorsCode => ErrorModel {
                body_yaw_sigma_deg: if seated { 2.5 } else { 0.0 },
                ..person
            },
        }
    }

    /// Every σ multiplied by `k`.
    pub fn scaled(&self, k: f64) -> ErrorModel {
        ErrorModel {
            person_sigma_x: k * self.person_sigma_x,
            person_sigma_y: k * self.person_sigma_y,
            head_yaw_sigma_deg: k * self.head_yaw_sigma_deg,
            body_yaw_sigma_deg: k * self.body_yaw_sigma_deg,
            base_sigma_xy: k * self.base_sigma_xy,
            base_sigma_yaw_deg: k * self.base_sigma_yaw_deg,
        }
    }

    /// The named model for a problem's scene (seated when the person is in a wheelchair).
    pub fn for_problem(name: ErrorModelName, problem: &Problem) -> ErrorModel {
        ErrorModel::named(name, problem.scene.posture_kind() == Some("seated"))
    }

    pub fn validate(&self) -> Result<(), TocError> {
        let sig = [
            ("person_sigma_x", self.person_sigma_x),
            ("person_sigma_y", self.person_sigma_y),
            ("head_yaw_sigma_deg", self.head_yaw_sigma_deg),
            ("body_yaw_sigma_deg", self.body_yaw_sigma_deg),
            ("base_sigma_xy", self.base_sigma_xy),
            ("base_sigma_yaw_deg", self.base_sigma_yaw_deg),
        ];
        for (name, v) in sig {
            if !(v.is_finite() && v >= 0.0) {
                return Err(TocError::Invalid(format!(
                    "{name} = {v} must be a finite number >= 0"
                )));
            }
        }
        Ok(())
    }
}

/// One draw of every error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorSample {
    /// The person's shift on the support (m).
    pub person: DVec2,
    /// Head yaw (rad) added to every free neck-yaw sample.
    pub head_yaw: f64,
    /// Whole-body yaw (rad).
    pub body_yaw: f64,
    /// Base error of configuration i (its own x, y in m, yaw in rad).
    pub base: [[f64; 3]; MAX_BASE_ERRORS],
}

fn normal(sigma: f64) -> Normal<f64> {
    // σ = 0 is a valid (degenerate) normal; the constructor only rejects negative or NaN σ.
    Normal::new(0.0, sigma).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("σ = 0 is valid"))
}

impl ErrorSample {
    /// Draw `index` of the stream `seed`: each draw has its own generator, so draws do not
    /// depend on each other, on the thread count or on how many are used.
    pub fn draw(model: &ErrorModel, seed: u64, index: u64) -> ErrorSample {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, index));
        let dx = normal(model.person_sigma_x).sample(&mut rng);
        let dy = normal(model.person_sigma_y).sample(&mut rng);
        let head = normal(model.head_yaw_sigma_deg.to_radians()).sample(&mut rng);
        let mut base = [[0.0; 3]; MAX_BASE_ERRORS];
        for e in base.iter_mut() {
            e[0] = normal(model.base_sigma_xy).sample(&mut rng);
            e[1] = normal(model.base_sigma_xy).sample(&mut rng);
            e[2] = normal(model.base_sigma_yaw_deg.to_radians()).sample(&mut rng);
        }
        let body = normal(model.body_yaw_sigma_deg.to_radians()).sample(&mut rng);
        ErrorSample {
            person: DVec2::new(dx, dy),
            head_yaw: head,
            body_yaw: body,
            base,
        }
    }

    /// Configuration `i` of a set as the base really stops: its error in the robot's own
    /// frame, so the same draw means the same thing however the room is drawn.
    pub fn moved(&self, c: &Config, i: usize) -> Config {
        let e = self.base[i % MAX_BASE_ERRORS];
        let (s, co) = c.yaw.sin_cos();
        Config {
            x: c.x + co * e[0] - s * e[1],
            y: c.y + s * e[0] + co * e[1],
            yaw: c.yaw + e[2],
            ..c.clone()
        }
    }

    /// The problem as this sample's person places it (test world with `margin`).
    pub fn world(&self, problem: &Problem, margin: f64) -> Result<Problem, TocError> {
        problem.variant_turned(
            problem.person_offset + self.person,
            margin,
            self.head_yaw,
            self.body_yaw,
        )
    }
}

/// Goals reached by a set under one sample: (every goal, number of goals).
pub fn set_outcome(
    world: &Problem,
    sample: &ErrorSample,
    configs: &[Config],
    reached: &mut [bool],
) -> (bool, usize) {
    reached.iter_mut().for_each(|r| *r = false);
    for (i, c) in configs.iter().enumerate() {
        world.reach_more_goals(&sample.moved(c, i), false, reached);
        if reached.iter().all(|r| *r) {
            break;
        }
    }
    let n = reached.iter().filter(|r| **r).count();
    (n == reached.len(), n)
}

/// The robust objective's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustParams {
    pub errors: ErrorModel,
    /// Seed of the robust objective's own error stream (never the evaluation's).
    pub seed: u64,
    /// Error samples during the search, and fresh ones to rank the finalists.
    pub search_samples: usize,
    pub final_samples: usize,
    /// Safety margin (m) of the sampled worlds: the errors are sampled explicitly, so only a
    /// small residual margin is kept.
    pub margin: f64,
    /// Weights of the fraction of goals reached and of P_M in the search objective.
    pub alpha: f64,
    pub beta: f64,
    /// CMA-ES refinement: population and generations per run, runs per cardinality.
    pub population: usize,
    pub max_iter: usize,
    pub runs: usize,
    /// A larger set must raise the success probability by this much to be chosen.
    pub min_gain: f64,
}

/// Finalists within this much success of the best of their cardinality are ranked again on
/// [`RERANK_SAMPLES`] more samples (at most [`RERANK_MAX`] of them per cardinality).
const RERANK_BAND: f64 = 0.01;
const RERANK_SAMPLES: usize = 1000;
const RERANK_MAX: usize = 4;
/// An incumbent (TOC's or another method's answer) this close in success to the chosen set is
/// kept instead: about four of the 1,400 samples.
const INCUMBENT_TOL: f64 = 0.003;

/// How much wider the errors of the tie-break are.
pub const WIDE_ERRORS: f64 = 1.5;

/// Weight of the success under wider errors in the search objective: enough to order sets that
/// succeed in every search sample, too little to trade away nominal success.
const WIDE_WEIGHT: f64 = 0.15;

/// Offset that keeps the robust objective's stream apart from the evaluation's trial seeds.
pub const ROBUST_STREAM: u64 = 0x726F_6275_7374_0000;

impl RobustParams {
    pub fn new(errors: ErrorModel) -> RobustParams {
        RobustParams {
            errors,
            seed: 1,
            search_samples: 48,
            final_samples: 400,
            margin: 0.01,
            alpha: 0.1,
            beta: 0.01,
            population: 16,
            max_iter: 40,
            runs: 2,
            min_gain: 0.01,
        }
    }

    fn validate(&self) -> Result<(), TocError> {
        self.errors.validate()?;
        if self.search_samples == 0 || self.final_samples == 0 {
            return Err(TocError::Invalid(
                "robust objective: sample counts must be at least 1".into(),
            ));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(TocError::Invalid(format!(
                "robust objective: margin {} must be >= 0",
                self.margin
            )));
        }
        if self.population < 2 {
            return Err(TocError::Invalid(
                "robust objective: population must be at least 2".into(),
            ));
        }
        Ok(())
    }
}

/// A set's robust score.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobustScore {
    /// Share of the samples in which every goal is reached.
    pub success: f64,
    /// The same under errors 1.5× as large (finalists only; 0 during the search): between
    /// sets that succeed equally often, the one farther from the edge of its success region.
    #[serde(default)]
    pub wide_success: f64,
    /// Mean share of goals reached.
    pub fraction: f64,
    /// The paper's P_M of the set on the planning world.
    pub manipulability: f64,
    pub samples: usize,
}

impl RobustScore {
    fn objective(&self, p: &RobustParams) -> f64 {
        self.success + p.alpha * self.fraction + p.beta * self.manipulability
    }

    /// Success first, then success under wider errors, then the fraction of goals, then P_M.
    fn better_than(&self, o: &RobustScore) -> bool {
        (
            self.success,
            self.wide_success,
            self.fraction,
            self.manipulability,
        ) > (o.success, o.wide_success, o.fraction, o.manipulability)
    }
}

/// A fixed set of sampled worlds that scores configuration sets.
pub struct RobustScorer<'a> {
    problem: &'a Problem,
    worlds: Vec<(Problem, ErrorSample)>,
}

impl<'a> RobustScorer<'a> {
    /// Samples `first..first + count` of the stream.
    pub fn new(
        problem: &'a Problem,
        p: &RobustParams,
        first: u64,
        count: usize,
    ) -> Result<RobustScorer<'a>, TocError> {
        let seed = ROBUST_STREAM ^ p.seed;
        let worlds: Result<Vec<_>, TocError> = (0..count as u64)
            .into_par_iter()
            .map(|k| {
                let s = ErrorSample::draw(&p.errors, seed, first + k);
                Ok((s.world(problem, p.margin)?, s))
            })
            .collect();
        Ok(RobustScorer {
            problem,
            worlds: worlds?,
        })
    }

    fn tally(&self, configs: &[Config], parallel: bool) -> (usize, usize) {
        let n = self.problem.goal_count();
        let one = |(w, s): &(Problem, ErrorSample)| {
            let mut reached = vec![false; n];
            let (all, k) = set_outcome(w, s, configs, &mut reached);
            (usize::from(all), k)
        };
        let add = |a: (usize, usize), b: (usize, usize)| (a.0 + b.0, a.1 + b.1);
        if parallel {
            self.worlds.par_iter().map(one).reduce(|| (0, 0), add)
        } else {
            self.worlds.iter().map(one).fold((0, 0), add)
        }
    }

    /// Scores a set (sequentially when `parallel` is false: the search evaluates candidates
    /// in parallel already).
    pub fn score(&self, configs: &[Config], parallel: bool) -> RobustScore {
        if configs.is_empty() {
            return RobustScore {
                success: 0.0,
                wide_success: 0.0,
                fraction: 0.0,
                manipulability: 0.0,
                samples: self.worlds.len(),
            };
        }
        let (wins, goals) = self.tally(configs, parallel);
        let k = self.worlds.len().max(1) as f64;
        let n = self.problem.goal_count().max(1) as f64;
        let scores: Vec<_> = configs
            .iter()
            .map(|c| self.problem.score_config(c))
            .collect();
        RobustScore {
            success: wins as f64 / k,
            wide_success: 0.0,
            fraction: goals as f64 / (k * n),
            manipulability: self.problem.score_set(&scores).manipulability,
            samples: self.worlds.len(),
        }
    }
}

/// What `optimize --objective robust` adds to a result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustSummary {
    pub errors: ErrorModel,
    /// The chosen set's score on the final samples.
    pub score: RobustScore,
    /// The best set of each cardinality on the final samples.
    pub by_cardinality: Vec<(usize, RobustScore)>,
    /// TOC's own set on the same final samples.
    pub toc: RobustScore,
    pub candidates: usize,
}

/// The same bases (within a micrometre and a microradian), in order.
fn same_set(a: &[Config], b: &[Config]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(a, b)| {
            (a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6 && (a.yaw - b.yaw).abs() < 1e-6
        })
}

fn dedup_sets(sets: &mut Vec<Vec<Config>>) {
    let mut out: Vec<Vec<Config>> = Vec::new();
    for s in sets.drain(..) {
        if !out.iter().any(|o| same_set(o, &s)) {
            out.push(s);
        }
    }
    *sets = out;
}

/// Runs robust TOC. `toc` is TOC's result on the same problem if already computed (it is
/// computed otherwise). The result's `configs` are the robust choice; `robust` says how it
/// scored.
pub fn optimize_robust(
    problem: &Problem,
    search_params: &SearchParams,
    p: &RobustParams,
    toc: Option<&OptimizeResult>,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(OptimizeResult, RobustSummary), TocError> {
    optimize_robust_among(problem, search_params, p, toc, &[], cancel, progress)
}

/// [`optimize_robust`] with other methods' answers (`others`, e.g. the baselines' sets) in its
/// candidate pool and among its finalists: robust TOC then never ranks below them on its own
/// samples.
pub fn optimize_robust_among(
    problem: &Problem,
    search_params: &SearchParams,
    p: &RobustParams,
    toc: Option<&OptimizeResult>,
    others: &[Vec<Config>],
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(OptimizeResult, RobustSummary), TocError> {
    p.validate()?;
    let start = Instant::now();
    let computed;
    // TOC's time counts toward the robust search's when it was run elsewhere.
    let earlier = toc.map_or(0.0, |t| t.seconds);
    let toc = match toc {
        Some(t) => t,
        None => {
            computed = search::optimize(problem, search_params, cancel, progress)?;
            &computed
        }
    };
    let max_n = search_params.max_configs.clamp(1, MAX_BASE_ERRORS);
    // The pool: TOC's best set of each cardinality, the coarse map's best diverse single
    // poses and its most complementary sets.
    let mut pool: Vec<Vec<Config>> = toc
        .by_cardinality
        .iter()
        .filter(|s| s.cardinality <= max_n)
        .map(|s| s.configs.iter().map(|c| c.to_config(problem)).collect())
        .collect();
    let toc_set: Vec<Config> = toc.configs.iter().map(|c| c.to_config(problem)).collect();
    let sp = StartParams {
        singles: 12,
        sets: 6,
        ..StartParams::default()
    };
    let toc_single = |c: &Config| {
        problem
            .score_set(std::slice::from_ref(&problem.score_config(c)))
            .objective
    };
    // TOC's own coarse map when it is at hand (the same grid, scored by the same single
    // objective): only the selection of starts is made again, for more of them.
    let found = match &toc.coarse_map {
        Some(map) => starts::starts_from_map(problem, map, &sp, max_n)?,
        None => starts::global_starts(problem, &sp, max_n, &toc_single)?,
    };
    pool.extend(found.singles.iter().map(|c| vec![c.clone()]));
    for sets in &found.sets {
        pool.extend(sets.iter().cloned());
    }
    // Answers not chosen on this search's samples: TOC's and the other methods'.
    let mut incumbents: Vec<Vec<Config>> = vec![toc_set.clone()];
    incumbents.extend(
        others
            .iter()
            .filter(|s| !s.is_empty() && s.len() <= max_n)
            .map(|s| s.iter().map(|c| problem.clamp_config(c)).collect()),
    );
    pool.extend(incumbents.iter().skip(1).cloned());
    pool.retain(|s| !s.is_empty());
    dedup_sets(&mut pool);
    let search = SearchObjective::new(problem, p)?;
    let scored: Vec<(f64, Vec<Config>)> = pool
        .par_iter()
        .map(|s| (search.value(s), s.clone()))
        .collect();
    let mut finalists: Vec<Vec<Config>> = pool.clone();
    let total_runs = p.runs * max_n;
    let mut run = 0;
    let mut best_single_success = 0.0f64;
    for n in 1..=max_n {
        // A larger set must gain a point of success: nothing to gain when a single
        // configuration already succeeds in every search sample.
        if n > 1 && best_single_success >= 1.0 {
            break;
        }
        let mut of_n: Vec<&(f64, Vec<Config>)> =
            scored.iter().filter(|(_, s)| s.len() == n).collect();
        of_n.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (_, set) in of_n.into_iter().take(p.runs) {
            if cancel.load(Ordering::Relaxed) {
                break;
            }
            let stage = format!("robust, {n} configuration(s), run {}/{total_runs}", run + 1);
            let mut report = |generation: usize, best: f64| {
                progress(&Progress {
                    stage: stage.clone(),
                    stage_index: run,
                    stages: total_runs,
                    generation,
                    evaluations: 0,
                    best_objective: best,
                })
            };
            let seed = derive_seed(p.seed, run as u64);
            let refined = refine(problem, &search, p, set, seed, 6, &mut report, cancel)?;
            if n == 1 {
                for r in &refined {
                    best_single_success =
                        best_single_success.max(search.nominal.score(r, false).success);
                }
            }
            finalists.extend(refined);
            run += 1;
        }
    }
    dedup_sets(&mut finalists);
    // Rank on fresh samples, and on fresh wider ones for ties.
    let fin = RobustScorer::new(problem, p, p.search_samples as u64, p.final_samples)?;
    let wide_params = RobustParams {
        errors: p.errors.scaled(WIDE_ERRORS),
        ..p.clone()
    };
    let wide_first = (p.search_samples + p.final_samples) as u64;
    let wide = RobustScorer::new(problem, &wide_params, wide_first, p.final_samples / 2 + 1)?;
    let final_score = |s: &[Config]| RobustScore {
        wide_success: wide.score(s, true).success,
        ..fin.score(s, true)
    };
    let mut ranked: Vec<(RobustScore, Vec<Config>)> = finalists
        .into_par_iter()
        .map(|s| {
            let sc = final_score(&s);
            (sc, s)
        })
        .collect();
    // The close finalists again on many more samples (the same for each, so the comparison
    // is paired): sets a tenth of a point apart are told apart.
    let more_first = wide_first + (p.final_samples / 2 + 1) as u64;
    let mut close: Vec<usize> = Vec::new();
    for n in 1..=max_n {
        let best = ranked
            .iter()
            .filter(|(_, s)| s.len() == n)
            .map(|(sc, _)| sc.success)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut of_n: Vec<usize> = (0..ranked.len())
            .filter(|&i| ranked[i].1.len() == n && ranked[i].0.success >= best - RERANK_BAND)
            .collect();
        of_n.sort_by(|&a, &b| {
            if ranked[a].0.better_than(&ranked[b].0) {
                std::cmp::Ordering::Less
            } else if ranked[b].0.better_than(&ranked[a].0) {
                std::cmp::Ordering::Greater
            } else {
                a.cmp(&b)
            }
        });
        let (top, rest) = of_n.split_at(of_n.len().min(RERANK_MAX));
        close.extend(top);
        // The incumbents in the band are always ranked again: they may be kept below.
        close.extend(
            rest.iter()
                .filter(|&&i| incumbents.iter().any(|s| same_set(s, &ranked[i].1))),
        );
    }
    if close.len() > 1 {
        let more = RobustScorer::new(problem, p, more_first, RERANK_SAMPLES)?;
        for &i in &close {
            let (sc, set) = &ranked[i];
            let m = more.score(set, true);
            let (k0, k1) = (sc.samples as f64, m.samples as f64);
            let merged = RobustScore {
                success: (sc.success * k0 + m.success * k1) / (k0 + k1),
                fraction: (sc.fraction * k0 + m.fraction * k1) / (k0 + k1),
                samples: sc.samples + m.samples,
                ..*sc
            };
            ranked[i].0 = merged;
        }
    }
    let (by_n, chosen) = choose(&ranked, &incumbents, max_n, p.min_gain)
        .ok_or_else(|| TocError::Invalid("robust search: no candidate set".into()))?;
    let toc_score = final_score(&toc_set);
    let v = problem.encode(&chosen.2);
    let described = search::describe_set(problem, &v, chosen.1.objective(p), 0, vec![], true);
    let mut by_cardinality = Vec::new();
    for (_, sc, s) in &by_n {
        let v = problem.encode(s);
        by_cardinality.push(search::describe_set(
            problem,
            &v,
            sc.objective(p),
            0,
            vec![],
            true,
        ));
    }
    let result = OptimizeResult {
        task: problem.task.name.clone(),
        scene: problem.scene.name.clone(),
        robot: problem.engine.robot_name().to_string(),
        arm_joints: problem.engine.spec.arm_value_names(),
        seed: search_params.seed,
        person_offset: [problem.person_offset.x, problem.person_offset.y],
        configs: described.configs,
        objective: chosen.1.objective(p),
        reachability: described.reachability,
        manipulability: described.manipulability,
        evaluations: toc.evaluations,
        seconds: start.elapsed().as_secs_f64() + earlier,
        by_cardinality,
        motions: Vec::new(),
        candidates: Vec::new(),
        coarse_map: None,
    };
    let summary = RobustSummary {
        errors: p.errors,
        score: chosen.1,
        by_cardinality: by_n.iter().map(|(n, s, _)| (*n, *s)).collect(),
        toc: toc_score,
        candidates: ranked.len(),
    };
    Ok((result, summary))
}

/// The best set of each cardinality, and the choice: the fewest configurations unless more
/// raise the success by `min_gain`; then the winner's curse: the best of many finalists on
/// the same samples is flattered by them, an incumbent (TOC's or another method's answer) was
/// not chosen on them, so the best incumbent within [`INCUMBENT_TOL`] of the choice (and with no
/// more configurations) is kept instead. `None` without candidates.
#[allow(clippy::type_complexity)]
fn choose(
    ranked: &[(RobustScore, Vec<Config>)],
    incumbents: &[Vec<Config>],
    max_n: usize,
    min_gain: f64,
) -> Option<(
    Vec<(usize, RobustScore, Vec<Config>)>,
    (usize, RobustScore, Vec<Config>),
)> {
    fn best_of<'a>(
        it: impl Iterator<Item = &'a (RobustScore, Vec<Config>)>,
    ) -> Option<&'a (RobustScore, Vec<Config>)> {
        it.fold(None, |acc, x| match acc {
            Some(a) if !x.0.better_than(&a.0) => Some(a),
            _ => Some(x),
        })
    }
    let mut by_n: Vec<(usize, RobustScore, Vec<Config>)> = Vec::new();
    for n in 1..=max_n {
        if let Some((sc, s)) = best_of(ranked.iter().filter(|(_, s)| s.len() == n)) {
            by_n.push((n, *sc, s.clone()));
        }
    }
    let mut chosen = by_n.first().cloned()?;
    for c in &by_n[1..] {
        if c.1.success >= chosen.1.success + min_gain {
            chosen = c.clone();
        }
    }
    let best_incumbent = best_of(ranked.iter().filter(|(sc, s)| {
        s.len() <= chosen.2.len()
            && sc.success >= chosen.1.success - INCUMBENT_TOL
            && incumbents.iter().any(|i| same_set(i, s))
    }));
    if let Some((sc, s)) = best_incumbent {
        chosen = (s.len(), *sc, s.clone());
    }
    Some((by_n, chosen))
}

/// The search's objective: the robust score on the search samples, plus a little of the
/// success under 1.5× wider errors on samples of their own. Without the second term every set that
/// succeeds in all search samples scores alike and the search stops at the first of them, often
/// near the edge of its success region.
struct SearchObjective<'a> {
    nominal: RobustScorer<'a>,
    wide: RobustScorer<'a>,
    params: RobustParams,
}

impl<'a> SearchObjective<'a> {
    fn new(problem: &'a Problem, p: &RobustParams) -> Result<SearchObjective<'a>, TocError> {
        let wide_params = RobustParams {
            errors: p.errors.scaled(WIDE_ERRORS),
            ..p.clone()
        };
        // Indices far past every other use of the stream.
        let first = 1 << 32;
        Ok(SearchObjective {
            nominal: RobustScorer::new(problem, p, 0, p.search_samples)?,
            wide: RobustScorer::new(problem, &wide_params, first, p.search_samples / 2 + 1)?,
            params: p.clone(),
        })
    }

    fn value(&self, configs: &[Config]) -> f64 {
        self.nominal.score(configs, false).objective(&self.params)
            + WIDE_WEIGHT * self.wide.tally_success(configs)
    }
}

impl RobustScorer<'_> {
    /// Share of the samples in which every goal is reached (sequential, no P_M).
    fn tally_success(&self, configs: &[Config]) -> f64 {
        if configs.is_empty() {
            return 0.0;
        }
        self.tally(configs, false).0 as f64 / self.worlds.len().max(1) as f64
    }
}

/// CMA-ES on the robust objective from one set, with small steps (the start is already good).
/// Returns the best `keep` distinct sets it evaluated, best first: the search samples
/// flatter the best of them, so the fresh samples choose among several.
#[allow(clippy::too_many_arguments)]
fn refine(
    problem: &Problem,
    scorer: &SearchObjective,
    p: &RobustParams,
    start: &[Config],
    seed: u64,
    keep: usize,
    progress: &mut dyn FnMut(usize, f64),
    cancel: &AtomicBool,
) -> Result<Vec<Vec<Config>>, TocError> {
    let b = problem.config_bounds();
    let d = problem.config_dim();
    let x0 = problem.encode(start);
    let stds: Vec<f64> = (0..x0.len())
        .map(|i| match i % d {
            0 | 1 => 0.05,
            2 => 0.1,
            k => ((b.upper[k] - b.lower[k]) / 8.0).max(1e-6),
        })
        .collect();
    let lower: Vec<f64> = b.lower.iter().cycle().take(x0.len()).copied().collect();
    let upper: Vec<f64> = b.upper.iter().cycle().take(x0.len()).copied().collect();
    let mut cp = CmaesParams::new(x0.len())
        .and_then(|c| c.with_population(p.population))
        .and_then(|c| c.with_bounds(&lower, &upper))
        .map_err(|e| TocError::Invalid(format!("robust search settings: {e}")))?;
    cp.max_iter = p.max_iter;
    cp.max_restarts = 0;
    cp.tolfun = 1e-4;
    cp.tolx = 1e-4;
    let seen: std::sync::Mutex<Vec<(f64, Vec<f64>)>> = std::sync::Mutex::new(Vec::new());
    let objective = |v: &[f64]| {
        let f = scorer.value(&problem.decode(v));
        if let Ok(mut s) = seen.lock() {
            s.push((f, v.to_vec()));
        }
        -f
    };
    objective(&x0);
    let mut observer = |q: &cmaes::Progress| progress(q.generation, -q.best_f);
    cmaes::minimize(&cp, &x0, &stds, seed, &objective, cancel, &mut observer)
        .map_err(|e| TocError::Invalid(format!("robust search: {e}")))?;
    let mut seen = seen.into_inner().unwrap_or_default();
    // Best first; equal values in vector order, so the choice does not depend on threads.
    seen.sort_by(|a, b| {
        b.0.total_cmp(&a.0).then_with(|| {
            a.1.iter()
                .zip(&b.1)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
    });
    let mut out: Vec<Vec<f64>> = Vec::new();
    for (_, v) in seen {
        if out.len() >= keep {
            break;
        }
        // Distinct: a base at least 2 cm or 2° away in some configuration.
        let distinct = out.iter().all(|o| {
            o.chunks(d).zip(v.chunks(d)).any(|(a, b)| {
                (a[0] - b[0]).hypot(a[1] - b[1]) > 0.02 || (a[2] - b[2]).abs() > 0.035
            })
        });
        if distinct {
            out.push(v);
        }
    }
    Ok(out.iter().map(|v| problem.decode(v)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(xs: &[f64]) -> Vec<Config> {
        xs.iter()
            .map(|&x| Config {
                x,
                y: 0.0,
                yaw: 0.0,
                torso: 0.1,
                dofs: vec![],
            })
            .collect()
    }

    fn score(success: f64) -> RobustScore {
        RobustScore {
            success,
            wide_success: 0.0,
            fraction: success,
            manipulability: 0.3,
            samples: 1400,
        }
    }

    #[test]
    fn an_incumbent_close_to_the_search_s_best_is_kept_and_a_worse_one_is_not() {
        let search = set(&[1.0]);
        let toc = set(&[2.0]);
        let baseline = set(&[3.0]);
        let ranked = vec![
            (score(0.999), search.clone()),
            (score(0.997), toc.clone()),
            (score(0.998), baseline.clone()),
        ];
        let incumbents = vec![toc.clone(), baseline.clone()];
        // Both incumbents are within 0.3 points: the better of them is kept.
        let (_, chosen) = choose(&ranked, &incumbents, 2, 0.01).unwrap();
        assert!(same_set(&chosen.2, &baseline));
        // Without incumbents the search's own best.
        let (_, chosen) = choose(&ranked, &[], 2, 0.01).unwrap();
        assert!(same_set(&chosen.2, &search));
        // An incumbent half a point below is not kept.
        let ranked = vec![(score(0.999), search.clone()), (score(0.994), toc.clone())];
        let (_, chosen) = choose(&ranked, std::slice::from_ref(&toc), 2, 0.01).unwrap();
        assert!(same_set(&chosen.2, &search));
    }

    #[test]
    fn a_second_configuration_must_gain_a_point_and_an_incumbent_never_adds_one() {
        let one = set(&[1.0]);
        let two = set(&[1.0, 5.0]);
        let ranked = vec![(score(0.95), one.clone()), (score(0.955), two.clone())];
        let (by_n, chosen) = choose(&ranked, &[], 2, 0.01).unwrap();
        assert_eq!(by_n.len(), 2);
        assert!(
            same_set(&chosen.2, &one),
            "half a point does not pay for a second base"
        );
        let ranked = vec![(score(0.95), one.clone()), (score(0.97), two.clone())];
        let (_, chosen) = choose(&ranked, &[], 2, 0.01).unwrap();
        assert!(same_set(&chosen.2, &two));
        // A one-configuration choice does not become a two-configuration incumbent.
        let ranked = vec![(score(0.97), one.clone()), (score(0.969), two.clone())];
        let (_, chosen) = choose(&ranked, std::slice::from_ref(&two), 2, 0.01).unwrap();
        assert!(same_set(&chosen.2, &one));
        assert!(choose(&[], &[], 2, 0.01).is_none());
    }
}
