//! One task of a room surveyed: TOC's set, its Monte-Carlo success with a 95 % interval, and
//! what blocks each goal it misses (the clinician's one-line view of a task). Used by the
//! `survey` command and the app's survey window.

use std::sync::atomic::AtomicBool;

use super::monte_carlo::{McParams, monte_carlo};
use super::stats::{Z95, wilson_interval};
use crate::toc::{OptimizeResult, Problem, SearchParams, optimize};

/// One task's row of the survey.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyRow {
    pub task: String,
    pub configs: usize,
    pub reachability: f64,
    pub manipulability: f64,
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate.
    pub ci: (f64, f64),
    /// One line per goal not reached: which goal, and what is in the way.
    pub why: Vec<String>,
    pub result: OptimizeResult,
}

/// Surveys `problem`'s task; `source` names the scene in messages.
pub fn survey_task(
    problem: &Problem,
    search: &SearchParams,
    mc: &McParams,
    source: &str,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&crate::toc::Progress),
) -> Result<SurveyRow, String> {
    let r = optimize(problem, search, cancel, progress).map_err(|e| e.to_string())?;
    let configs: Vec<_> = r.configs.iter().map(|c| c.to_config(problem)).collect();
    let (rate, ci) = if configs.is_empty() {
        (0.0, (0.0, 0.0))
    } else {
        let m = monte_carlo(problem, &configs, mc).map_err(|e| e.to_string())?;
        let wins = m.successes.iter().filter(|s| **s).count();
        (
            m.success_rate,
            wilson_interval(wins, m.successes.len(), Z95),
        )
    };
    let why: Vec<String> = super::reasons::unreached_report(problem, &r, source)
        .map(|(_, text)| {
            text.lines()
                .filter(|l| l.trim_start().starts_with("goal "))
                .map(|l| l.trim().to_string())
                .collect()
        })
        .unwrap_or_default();
    Ok(SurveyRow {
        task: problem.task.name.clone(),
        configs: r.configs.len(),
        reachability: r.reachability,
        manipulability: r.manipulability,
        success_rate: rate,
        ci,
        why,
        result: r,
    })
}
