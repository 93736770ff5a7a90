//! An exhaustive grid over single configurations: base positions on a fine grid of the base
//! region, yaws, torso heights, and every controllable DoF at its default and at its bounds.
//! It checks that the search finds the global single-configuration optimum (tests and
//! `bench grid`); the search itself never uses it.
//!
//! Every pose gets a cheap upper bound first (goals with any IK solution from a base that does
//! not collide, each worth at most α + β(1), since JLWKI ≤ 1); only poses whose bound passes
//! the threshold are scored in full, so the check costs a fraction of scoring every pose.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::toc::{Config, Problem, TocError};

/// The grid's steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Base position step (m), in the base region's axes.
    pub resolution: f64,
    pub yaw_step_deg: f64,
    /// Torso step (m); both ends of the torso range are always included.
    pub torso_step: f64,
}

impl Default for GridSpec {
    fn default() -> Self {
        Self {
            resolution: 0.05,
            yaw_step_deg: 15.0,
            torso_step: 0.05,
        }
    }
}

/// What the grid found above a threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridBest {
    /// The best fully scored pose and its objective; None when no pose's bound passed.
    pub best: Option<(f64, Config)>,
    /// Poses were scored in full only when their bound exceeded this.
    pub threshold: f64,
    /// Poses on the grid (within arm's reach of a goal), and how many were scored in full.
    pub poses: usize,
    pub scored: usize,
}

/// The values a DoF takes on the grid: its default and its bounds.
fn dof_values(problem: &Problem) -> Vec<Vec<f64>> {
    let mut combos: Vec<Vec<f64>> = vec![Vec::new()];
    for d in &problem.dofs {
        let mut vals = vec![d.default, d.min, d.max];
        vals.sort_by(f64::total_cmp);
        vals.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        combos = combos
            .into_iter()
            .flat_map(|c| {
                vals.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push(*v);
                    c
                })
            })
            .collect();
    }
    combos
}

fn steps(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize;
    let mut v: Vec<f64> = (0..=n).map(|i| lo + i as f64 * step).collect();
    if hi - v[v.len() - 1] > 1e-9 {
        v.push(hi);
    }
    v
}

/// The best single-configuration objective on the grid among poses whose upper bound exceeds
/// `threshold`. `progress(done, total)` is called per finished base position.
pub fn grid_best_above(
    problem: &Problem,
    spec: &GridSpec,
    threshold: f64,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<GridBest, TocError> {
    if !(spec.resolution > 0.0 && spec.yaw_step_deg > 0.0 && spec.torso_step > 0.0) {
        return Err(TocError::Invalid(format!("bad grid steps {spec:?}")));
    }
    let r = &problem.scene.robot;
    let b = problem.config_bounds();
    let us = steps(r.base_x[0], r.base_x[1], spec.resolution);
    let vs = steps(r.base_y[0], r.base_y[1], spec.resolution);
    let torsos = steps(b.lower[3], b.upper[3], spec.torso_step);
    let turn = r.base_region_yaw_deg.to_radians();
    let yaws: Vec<f64> = (0..)
        .map(|k| k as f64 * spec.yaw_step_deg)
        .take_while(|a| *a < 360.0 - 1e-9)
        .map(|a| a.to_radians() + turn)
        .collect();
    let f = &problem.params.formulas;
    let per_goal = (f.alpha + f.beta(1)) / problem.goal_count().max(1) as f64;
    let combos = dof_values(problem);
    let mut cells = Vec::new();
    for (ci, dofs) in combos.iter().enumerate() {
        let goals = problem.goal_poses(dofs, problem.neck_yaws[0])?;
        let reach = problem.base_reach();
        for &u in &us {
            for &v in &vs {
                let (x, y) = r.region_to_world(u, v);
                let near = goals
                    .iter()
                    .any(|g| (g.translation.x - x).hypot(g.translation.y - y) <= reach);
                if near {
                    cells.push((ci, x, y));
                }
            }
        }
    }
    let total = cells.len();
    let done = AtomicUsize::new(0);
    let per_cell: Vec<(Option<(f64, Config)>, usize)> = cells
        .par_iter()
        .map(|&(ci, x, y)| {
            let mut best: Option<(f64, Config)> = None;
            let mut scored = 0;
            if cancel.load(Ordering::Relaxed) {
                return (best, scored);
            }
            let mut reached = vec![false; problem.goal_count()];
            for &torso in &torsos {
                for &yaw in &yaws {
                    let c = Config {
                        x,
                        y,
                        yaw,
                        torso,
                        dofs: combos[ci].clone(),
                    };
                    problem.reached_goals(&c, true, &mut reached);
                    let bound = per_goal * reached.iter().filter(|r| **r).count() as f64;
                    if bound <= threshold {
                        continue;
                    }
                    scored += 1;
                    let s = problem.score_config(&c);
                    let v = problem.score_set(std::slice::from_ref(&s)).objective;
                    if best.as_ref().is_none_or(|(bv, _)| v > *bv) {
                        best = Some((v, c));
                    }
                }
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            (best, scored)
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(TocError::Invalid("cancelled".into()));
    }
    let mut best: Option<(f64, Config)> = None;
    let mut scored = 0;
    for (b, s) in per_cell {
        scored += s;
        if let Some((v, c)) = b
            && best.as_ref().is_none_or(|(bv, _)| v > *bv)
        {
            best = Some((v, c));
        }
    }
    Ok(GridBest {
        best,
        threshold,
        poses: total * torsos.len() * yaws.len(),
        scored,
    })
}
