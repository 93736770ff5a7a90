//! One configuration set for several bodies: a facility plans once for its residents. A goal
//! counts as reached only if it is reached for every listed body, its dexterity is the worst
//! of theirs, and the set is scored by the paper's objective on those combined values.

use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use super::scoring::{Config, ConfigScore, Problem, TocError};
use super::search::{OptimizeResult, Progress, SearchParams, optimize_with};
use crate::world::BodyModel;

/// The same problem for each body.
pub struct Bodies {
    pub models: Vec<BodyModel>,
    pub problems: Vec<Problem>,
}

/// How one body fares with a set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyScore {
    pub person: String,
    pub reachability: f64,
    pub manipulability: f64,
    pub goals_reached: Vec<usize>,
}

impl Bodies {
    pub fn new(base: &Problem, models: &[BodyModel]) -> Result<Bodies, TocError> {
        if models.is_empty() {
            return Err(TocError::Invalid("--people needs at least one body".into()));
        }
        let problems = models
            .iter()
            .map(|m| base.with_body(*m))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Bodies {
            models: models.to_vec(),
            problems,
        })
    }

    /// W, F and collisions of a configuration for every body at once: reached only where
    /// reached for all, the worst JLWKI, colliding if it collides for any.
    pub fn score_config(&self, c: &Config) -> ConfigScore {
        let mut all = self.problems[0].score_config(c);
        for p in &self.problems[1..] {
            let s = p.score_config(c);
            for k in 0..all.reached.len() {
                all.reached[k] &= s.reached[k];
                all.jlwki[k] = if all.reached[k] {
                    all.jlwki[k].min(s.jlwki[k])
                } else {
                    0.0
                };
                if !all.reached[k] {
                    all.solutions[k] = None;
                }
            }
            all.body_collides |= s.body_collides;
            all.heuristic = all.heuristic.min(s.heuristic);
        }
        all
    }

    /// The paper's objective on the combined scores.
    pub fn objective(&self, v: &[f64]) -> f64 {
        let p = &self.problems[0];
        let scores: Vec<ConfigScore> = p.decode(v).iter().map(|c| self.score_config(c)).collect();
        p.score_set(&scores).objective
    }

    /// How each body fares with a set.
    pub fn per_body(&self, configs: &[Config]) -> Vec<BodyScore> {
        self.models
            .iter()
            .zip(&self.problems)
            .map(|(m, p)| {
                let scores: Vec<ConfigScore> = configs.iter().map(|c| p.score_config(c)).collect();
                let set = p.score_set(&scores);
                let n = p.goal_count();
                BodyScore {
                    person: m.name(),
                    reachability: set.reachability,
                    manipulability: set.manipulability,
                    goals_reached: (0..n)
                        .filter(|&k| scores.iter().any(|s| s.reached[k]))
                        .collect(),
                }
            })
            .collect()
    }
}

/// TOC for several bodies at once: the same search, starts and settings, on the combined
/// objective.
pub fn optimize_for_bodies(
    bodies: &Bodies,
    params: &SearchParams,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<OptimizeResult, TocError> {
    let objective = |v: &[f64]| bodies.objective(v);
    optimize_with(&bodies.problems[0], params, &objective, cancel, progress)
}

/// Parses "Female5,Male50,Male95" (preset names, case-insensitive).
pub fn parse_people(list: &str) -> Result<Vec<BodyModel>, String> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|n| {
            BodyModel::preset(n).ok_or_else(|| {
                format!(
                    "unknown body '{n}'; the presets are {}",
                    BodyModel::PRESETS
                        .iter()
                        .map(|p| p.0)
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
        })
        .collect()
}
