//! The methods compared: TOC, robust TOC, and the paper's three baselines, searched with the
//! same CMA-ES settings, seeds, bounds, starts and zero-score heuristic as TOC, each choosing a
//! single configuration:
//! - `ik`: maximise the fraction of goals with a collision-free IK solution;
//! - `capmap`: maximise the mean capability-map score of the goals, ignoring the environment;
//! - `capmap-collision`: the same, with a goal scoring 0 when it has no collision-free solution.

use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use super::capmap::CapMap;
use crate::toc::robust::{ErrorModel, ErrorModelName, RobustParams, optimize_robust};
use crate::toc::search::{OptimizeResult, Progress, SearchParams, optimize, optimize_with};
use crate::toc::{Config, Problem, TocError};

#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    Toc,
    /// Robust TOC: the set most likely to reach every goal under the error model.
    RobustToc,
    /// Path-aware TOC: a goal counts only if the arm's motion to it exists.
    TocPaths,
    Ik,
    Capmap,
    CapmapCollision,
}

impl Method {
    pub const ALL: [Method; 6] = [
        Method::Toc,
        Method::RobustToc,
        Method::TocPaths,
        Method::Ik,
        Method::Capmap,
        Method::CapmapCollision,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            Method::Toc => "toc",
            Method::RobustToc => "robust-toc",
            Method::TocPaths => "toc-paths",
            Method::Ik => "ik",
            Method::Capmap => "capmap",
            Method::CapmapCollision => "capmap-collision",
        }
    }

    pub fn needs_capmap(&self) -> bool {
        matches!(self, Method::Capmap | Method::CapmapCollision)
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Mean capability score of the goals from one configuration, maximised over the free
/// parameter samples; with `collision`, goals without a collision-free IK solution score 0.
/// Both variants share TOC's heuristics, so a base that collides scores below zero.
pub fn capmap_score(problem: &Problem, map: &CapMap, c: &Config, collision: bool) -> f64 {
    let engine = &problem.engine;
    let to_torso = engine.torso_pose(c.x, c.y, c.yaw, c.torso).inverse();
    let reached = collision.then(|| problem.score_config(c));
    match &reached {
        Some(s) if s.body_collides => return s.heuristic,
        None if problem.body_collides(c) => return problem.heuristic_for(c, true),
        _ => {}
    }
    let mut best = vec![0.0f64; problem.goal_count()];
    for &b in &problem.neck_yaws {
        let Ok(goals) = problem.goal_poses(&c.dofs, b) else {
            continue;
        };
        for (k, g) in goals.iter().enumerate() {
            let v = map.score_at(to_torso.transform_point(g.translation));
            best[k] = best[k].max(v);
        }
    }
    if let Some(s) = &reached {
        for (v, r) in best.iter_mut().zip(&s.reached) {
            if !r {
                *v = 0.0;
            }
        }
    }
    let mean = best.iter().sum::<f64>() / best.len().max(1) as f64;
    if mean > 0.0 {
        mean
    } else {
        match &reached {
            Some(s) => s.heuristic,
            None => problem.heuristic_for(c, false),
        }
    }
}

/// The IK baseline's objective: P_R alone, with TOC's heuristic below zero.
pub fn ik_score(problem: &Problem, c: &Config) -> f64 {
    let s = problem.score_config(c);
    let pr = s.reached.iter().filter(|r| **r).count() as f64 / s.reached.len().max(1) as f64;
    if pr > 0.0 { pr } else { s.heuristic }
}

/// Runs one method. Baselines search a single configuration (their best start); robust TOC
/// uses the paper's error model for the scene (see [`crate::toc::robust`] for others).
pub fn run_method(
    problem: &Problem,
    method: Method,
    capmap: Option<&CapMap>,
    params: &SearchParams,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<OptimizeResult, TocError> {
    let single = SearchParams {
        max_configs: 1,
        ..params.clone()
    };
    let first = |v: &[f64]| problem.decode(v).into_iter().next();
    match method {
        Method::Toc => optimize(problem, params, cancel, progress),
        Method::RobustToc => {
            let errors = ErrorModel::for_problem(ErrorModelName::Paper, problem);
            let rp = RobustParams::new(errors);
            optimize_robust(problem, params, &rp, None, cancel, progress).map(|r| r.0)
        }
        Method::TocPaths => {
            let motion = crate::motion::MotionParams {
                seed: params.seed,
                ..Default::default()
            };
            crate::toc::paths::optimize_paths(problem, params, &motion, cancel, progress)
                .map(|r| r.0)
        }
        Method::Ik => optimize_with(
            problem,
            &single,
            &|v| first(v).map_or(-1.0, |c| ik_score(problem, &c)),
            cancel,
            progress,
        ),
        Method::Capmap | Method::CapmapCollision => {
            let map = capmap
                .ok_or_else(|| TocError::Invalid(format!("{method} needs a capability map")))?;
            let collision = method == Method::CapmapCollision;
            optimize_with(
                problem,
                &single,
                &|v| first(v).map_or(-1.0, |c| capmap_score(problem, map, &c, collision)),
                cancel,
                progress,
            )
        }
    }
}
