//! Heatmaps over base poses (paper Fig. 3): for every cell of an x–y grid, the best over
//! sampled yaws of (a) the fraction of goals with a collision-free IK solution and (b) the TOC
//! score of that single configuration.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::toc::{Config, Problem};

/// What to sweep. `None` bounds use the scene's base region.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapSpec {
    /// Cell size (m).
    pub resolution: f64,
    /// Yaw sampling step (degrees); the paper uses 45°.
    pub yaw_step_deg: f64,
    pub torso: f64,
    /// Controllable DoF values (scene units), in `problem.dofs` order.
    pub dofs: Vec<f64>,
    pub x: Option<[f64; 2]>,
    pub y: Option<[f64; 2]>,
}

/// A heatmap JSON as read back (by `render --heatmap` and `share --heatmap`): only the grid
/// and its values are needed, `null` = no data (JSON has no NaN); the rest is optional so a
/// hand-made file will do.
#[derive(Debug, Deserialize)]
pub struct HeatmapFile {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<Option<f64>>,
    #[serde(default)]
    pub vmin: Option<f64>,
    #[serde(default)]
    pub vmax: Option<f64>,
    #[serde(default)]
    pub label: Option<String>,
    /// Cells where the robot's base cannot stand at all, if given.
    #[serde(default)]
    pub blocked: Option<Vec<bool>>,
}

/// A computed heatmap. Grids are row-major with x fastest: `values[j * nx + i]` is the cell
/// centred at (x0 + (i + ½)·res, y0 + (j + ½)·res).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heatmap {
    pub scene: String,
    pub task: String,
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub resolution: f64,
    pub yaw_samples_deg: Vec<f64>,
    pub torso: f64,
    pub dofs: BTreeMap<String, f64>,
    /// The TOC score (what `render --heatmap` draws): ≥ 1 means every goal is reached.
    pub values: Vec<f64>,
    pub vmin: f64,
    pub vmax: f64,
    pub label: String,
    /// Fraction of goals with a collision-free IK solution, best over yaw.
    pub reach: Vec<f64>,
    /// Yaw (degrees) of the best TOC score per cell.
    pub best_yaw_deg: Vec<f64>,
    /// The base collides at every sampled yaw.
    pub blocked: Vec<bool>,
}

impl Heatmap {
    /// Centre of cell (i, j).
    pub fn cell_centre(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.x[0] + (i as f64 + 0.5) * self.resolution,
            self.y[0] + (j as f64 + 0.5) * self.resolution,
        )
    }
}

/// One cell's best scores over the yaw samples: (reach fraction, TOC score, best yaw, blocked).
pub fn score_cell(
    problem: &Problem,
    x: f64,
    y: f64,
    yaws: &[f64],
    torso: f64,
    dofs: &[f64],
) -> (f64, f64, f64, bool) {
    let mut best = (0.0, 0.0, yaws.first().copied().unwrap_or(0.0), true);
    let n = problem.goal_count() as f64;
    for &yaw in yaws {
        let c = Config {
            x,
            y,
            yaw,
            torso,
            dofs: dofs.to_vec(),
        };
        let s = problem.score_config(&c);
        let set = problem.score_set(std::slice::from_ref(&s));
        let reach = s.reached.iter().filter(|r| **r).count() as f64 / n;
        // Unreachable poses score 0 on the map (the search's heuristic is not a score).
        let toc = set.objective.max(0.0);
        best.3 &= s.body_collides;
        best.0 = f64::max(best.0, reach);
        if toc > best.1 {
            best.1 = toc;
            best.2 = yaw;
        }
    }
    best
}

/// Computes the heatmap in parallel; `progress(done, total)` is called per finished row.
pub fn base_heatmap(
    problem: &Problem,
    spec: &HeatmapSpec,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Heatmap, String> {
    if !(spec.resolution.is_finite() && spec.resolution > 0.0) {
        return Err(format!("resolution = {} must be > 0", spec.resolution));
    }
    if !(spec.yaw_step_deg.is_finite() && spec.yaw_step_deg > 0.0 && spec.yaw_step_deg <= 360.0) {
        return Err(format!(
            "yaw step = {}° must be in (0, 360]",
            spec.yaw_step_deg
        ));
    }
    if spec.dofs.len() != problem.dofs.len() {
        return Err(format!(
            "expected {} DoF values ({}), got {}",
            problem.dofs.len(),
            problem
                .dofs
                .iter()
                .map(|d| d.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            spec.dofs.len()
        ));
    }
    let r = &problem.scene.robot;
    let (rx, ry) = r.region_bounds();
    let x = spec.x.unwrap_or(rx);
    let y = spec.y.unwrap_or(ry);
    if !(x[1] > x[0] && y[1] > y[0]) {
        return Err(format!("empty region x {x:?}, y {y:?}"));
    }
    let nx = ((x[1] - x[0]) / spec.resolution).round().max(1.0) as usize;
    let ny = ((y[1] - y[0]) / spec.resolution).round().max(1.0) as usize;
    if nx * ny > 4_000_000 {
        return Err(format!(
            "{nx}×{ny} cells is too many; use a coarser resolution"
        ));
    }
    let yaws_deg: Vec<f64> = (0..)
        .map(|k| k as f64 * spec.yaw_step_deg)
        .take_while(|a| *a < 360.0 - 1e-9)
        .collect();
    let yaws: Vec<f64> = yaws_deg.iter().map(|d| d.to_radians()).collect();
    let done = AtomicUsize::new(0);
    let rows: Vec<Vec<(f64, f64, f64, bool)>> = (0..ny)
        .into_par_iter()
        .map(|j| {
            let row = if cancel.load(Ordering::Relaxed) {
                vec![(0.0, 0.0, 0.0, true); nx]
            } else {
                (0..nx)
                    .map(|i| {
                        let cx = x[0] + (i as f64 + 0.5) * spec.resolution;
                        let cy = y[0] + (j as f64 + 0.5) * spec.resolution;
                        score_cell(problem, cx, cy, &yaws, spec.torso, &spec.dofs)
                    })
                    .collect()
            };
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, ny);
            row
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err("cancelled".into());
    }
    let cells: Vec<_> = rows.into_iter().flatten().collect();
    let values: Vec<f64> = cells.iter().map(|c| c.1).collect();
    let vmax = values
        .iter()
        .cloned()
        .fold(1.0 + problem.params.formulas.beta(1), f64::max);
    Ok(Heatmap {
        scene: problem.scene.name.clone(),
        task: problem.task.name.clone(),
        x,
        y,
        nx,
        ny,
        resolution: spec.resolution,
        yaw_samples_deg: yaws_deg,
        torso: spec.torso,
        dofs: problem
            .dofs
            .iter()
            .zip(&spec.dofs)
            .map(|(d, v)| (d.name.clone(), *v))
            .collect(),
        values,
        vmin: 0.0,
        vmax,
        label: "TOC score".into(),
        reach: cells.iter().map(|c| c.0).collect(),
        best_yaw_deg: cells.iter().map(|c| c.2.to_degrees()).collect(),
        blocked: cells.iter().map(|c| c.3).collect(),
    })
}
