//! Where the search starts, taken from the problem itself rather than from the world's axes.
//!
//! A coarse map scores single configurations on a grid of base poses around the goals. The
//! grid is laid in the frame of the object the person is on (the bed, the wheelchair), centred
//! on the goals, and its yaws are taken relative to that object, so a room drawn at another
//! angle or place gets the same grid relative to the person. The best few *diverse* poses
//! start single-configuration runs; the most *complementary* pairs (largest union of goals
//! reached) start two-configuration runs.

use rayon::prelude::*;

use super::scoring::{Config, ConfigScore, Problem, TocError};

/// How the coarse map is sampled and how many starts it gives. The torso is sampled at both
/// ends of its range and the middle: many goals are reached only at full height.
#[derive(Debug, Clone, PartialEq)]
pub struct StartParams {
    /// Grid step (m) of base positions.
    pub resolution: f64,
    /// Yaw step (degrees).
    pub yaw_step_deg: f64,
    /// Torso heights sampled, as fractions of the torso range.
    pub torso_fractions: Vec<f64>,
    /// Single-configuration starts wanted.
    pub singles: usize,
    /// Starts wanted per cardinality above one.
    pub sets: usize,
    /// Two poses closer than this (m) and turned less than `min_turn_deg` count as one.
    pub min_separation: f64,
    pub min_turn_deg: f64,
    /// Candidates (best single scores, diverse) that pairs are formed from.
    pub pair_pool: usize,
}

impl Default for StartParams {
    fn default() -> Self {
        Self {
            resolution: 0.10,
            yaw_step_deg: 45.0,
            torso_fractions: vec![0.0, 0.5, 1.0],
            singles: 6,
            sets: 3,
            min_separation: 0.3,
            min_turn_deg: 60.0,
            pair_pool: 48,
        }
    }
}

/// One scored pose of the coarse map.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub config: Config,
    /// The objective of this single configuration (what the search maximises).
    pub score: f64,
}

/// The starts found: single configurations and sets per cardinality (index 0 = two).
#[derive(Debug, Clone, PartialEq)]
pub struct Starts {
    pub singles: Vec<Config>,
    pub sets: Vec<Vec<Vec<Config>>>,
    /// Poses scored by the coarse map.
    pub evaluated: usize,
}

/// The planar frame of the person's support (position of the goals' centroid, yaw of the
/// support object), in which the grid is laid.
fn grid_frame(problem: &Problem, goals: &[crate::geometry::Pose]) -> (f64, f64, f64) {
    let n = goals.len().max(1) as f64;
    let cx = goals.iter().map(|g| g.translation.x).sum::<f64>() / n;
    let cy = goals.iter().map(|g| g.translation.y).sum::<f64>() / n;
    let yaw = problem
        .scene
        .support()
        .map_or(0.0, |o| o.pose.yaw_deg.to_radians());
    (cx, cy, yaw)
}

/// The poses of the coarse map: grid positions within arm's reach of some goal and inside the
/// base region, every sampled yaw and torso height, at each DoF sample.
pub fn coarse_poses(problem: &Problem, p: &StartParams) -> Result<Vec<Config>, TocError> {
    let near = coarse_poses_within(problem, p, true)?;
    if !near.is_empty() {
        return Ok(near);
    }
    // No base pose of the region is within arm's reach: the whole region, so that the search
    // still runs (on its pull-toward-the-goals heuristic) and can say what it found.
    coarse_poses_within(problem, p, false)
}

fn coarse_poses_within(
    problem: &Problem,
    p: &StartParams,
    within_reach: bool,
) -> Result<Vec<Config>, TocError> {
    if !(p.resolution.is_finite() && p.resolution > 0.0) {
        return Err(TocError::Invalid(format!(
            "start grid resolution {} must be > 0",
            p.resolution
        )));
    }
    if !(p.yaw_step_deg.is_finite() && p.yaw_step_deg > 0.0) {
        return Err(TocError::Invalid(format!(
            "start grid yaw step {} must be > 0",
            p.yaw_step_deg
        )));
    }
    let defaults: Vec<f64> = problem.dofs.iter().map(|d| d.default).collect();
    let goals = problem.goal_poses(&defaults, problem.neck_yaws[0])?;
    let (cx, cy, frame_yaw) = grid_frame(problem, &goals);
    // A base farther than this from every goal reaches none (PR2: shoulder ~0.2 m from the
    // base centre, arm and tool ~1.0 m).
    let reach = problem.base_reach();
    let spread = goals
        .iter()
        .map(|g| ((g.translation.x - cx).powi(2) + (g.translation.y - cy).powi(2)).sqrt())
        .fold(0.0, f64::max);
    let (rx, ry) = problem.scene.robot.region_bounds();
    let far = [
        (rx[0] - cx).abs(),
        (rx[1] - cx).abs(),
        (ry[0] - cy).abs(),
        (ry[1] - cy).abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
        * std::f64::consts::SQRT_2;
    let extent = if within_reach { spread + reach } else { far };
    let half = (extent / p.resolution).ceil().min(400.0) as i64;
    let b = problem.config_bounds();
    let torsos: Vec<f64> = p
        .torso_fractions
        .iter()
        .map(|f| b.lower[3] + f.clamp(0.0, 1.0) * (b.upper[3] - b.lower[3]))
        .collect();
    // The DoF at their defaults, all at their lower bounds, all at their upper bounds and all
    // in the middle (the bed flat and low, raised, half-way): distinct basins of the search.
    let mut dof_samples: Vec<Vec<f64>> = Vec::new();
    for pick in [
        &(|d: &crate::world::DofSpec| d.default) as &dyn Fn(&crate::world::DofSpec) -> f64,
        &|d| d.min,
        &|d| d.max,
        &|d| 0.5 * (d.min + d.max),
    ] {
        let v: Vec<f64> = problem.dofs.iter().map(pick).collect();
        let seen = dof_samples
            .iter()
            .any(|o| o.iter().zip(&v).all(|(a, b)| (a - b).abs() < 1e-9));
        if !seen {
            dof_samples.push(v);
        }
    }
    let yaws = ((360.0 / p.yaw_step_deg).round() as usize).max(1);
    let (s, c) = frame_yaw.sin_cos();
    let robot = &problem.scene.robot;
    let mut points = Vec::new();
    for j in -half..=half {
        for i in -half..=half {
            let (u, v) = (i as f64 * p.resolution, j as f64 * p.resolution);
            let (x, y) = (cx + c * u - s * v, cy + s * u + c * v);
            if robot.region_contains(x, y) {
                points.push((x, y));
            }
        }
    }
    if points.is_empty() {
        // A region narrower than the grid (a mount beside a wheelchair's arm rest): a grid
        // of its own axes, the middle of a side shorter than a step.
        let along = |r: [f64; 2]| -> Vec<f64> {
            let n = ((r[1] - r[0]) / p.resolution).floor() as usize;
            if n == 0 {
                vec![0.5 * (r[0] + r[1])]
            } else {
                (0..=n).map(|k| r[0] + k as f64 * p.resolution).collect()
            }
        };
        for v in along(robot.base_y) {
            for u in along(robot.base_x) {
                points.push(robot.region_to_world(u, v));
            }
        }
    }
    let mut out = Vec::new();
    for (x, y) in points {
        {
            let near = goals.iter().any(|g| {
                ((g.translation.x - x).powi(2) + (g.translation.y - y).powi(2)).sqrt() <= reach
            });
            if within_reach && !near {
                continue;
            }
            for dofs in &dof_samples {
                for &torso in &torsos {
                    for k in 0..yaws {
                        let yaw = frame_yaw + (k as f64 * p.yaw_step_deg).to_radians();
                        out.push(Config {
                            x,
                            y,
                            yaw,
                            torso,
                            dofs: dofs.clone(),
                        });
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Scores the coarse map in parallel (deterministic: results in pose order).
pub fn coarse_map(
    problem: &Problem,
    p: &StartParams,
    objective: &(dyn Fn(&Config) -> f64 + Sync),
) -> Result<Vec<Candidate>, TocError> {
    let poses = coarse_poses(problem, p)?;
    Ok(poses
        .into_par_iter()
        .map(|config| {
            let score = objective(&config);
            Candidate { config, score }
        })
        .collect())
}

fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// Two poses are one start when the base is near, turned alike, the torso within 10 cm and
/// every DoF within a quarter of the larger value (a different head-rest angle is a different
/// basin of the search).
fn close(a: &Config, b: &Config, sep: f64, turn: f64) -> bool {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt() < sep
        && angle_between(a.yaw, b.yaw) < turn
        && (a.torso - b.torso).abs() < 0.1
        && a.dofs
            .iter()
            .zip(&b.dofs)
            .all(|(x, y)| (x - y).abs() < 0.25 * x.abs().max(y.abs()).max(0.05))
}

/// The best candidates, at most `n`, no two of them close (greedy, best first; ties keep map
/// order, so the choice is deterministic).
pub fn diverse_best(cands: &[Candidate], n: usize, sep: f64, turn_deg: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..cands.len()).collect();
    order.sort_by(|&a, &b| cands[b].score.total_cmp(&cands[a].score).then(a.cmp(&b)));
    let turn = turn_deg.to_radians();
    let mut chosen: Vec<usize> = Vec::new();
    for i in order {
        if chosen.len() >= n {
            break;
        }
        if chosen
            .iter()
            .all(|&k| !close(&cands[i].config, &cands[k].config, sep, turn))
        {
            chosen.push(i);
        }
    }
    chosen
}

/// Sets of `size` configurations from `pool` (indices into `scores`) that score best together
/// under TOC's set score, greedily: every pair is tried, then larger sets grow from the best
/// pairs by the member that adds most. At most `n` sets, no two sharing every member's place.
fn complementary_sets(
    problem: &Problem,
    pool: &[Config],
    scores: &[ConfigScore],
    size: usize,
    n: usize,
    sep: f64,
    turn: f64,
) -> Vec<Vec<Config>> {
    if pool.len() < 2 || size < 2 {
        return Vec::new();
    }
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for a in 0..pool.len() {
        for b in a + 1..pool.len() {
            if close(&pool[a], &pool[b], sep, turn) {
                continue;
            }
            let s = problem.score_set(&[scores[a].clone(), scores[b].clone()]);
            // Only pairs that use both configurations are two-configuration starts.
            if s.used.len() == 2 {
                pairs.push((s.objective, a, b));
            }
        }
    }
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut out: Vec<Vec<usize>> = Vec::new();
    for &(_, a, b) in &pairs {
        if out.len() >= n {
            break;
        }
        let mut set = vec![a, b];
        while set.len() < size {
            let mut best: Option<(f64, usize)> = None;
            for c in 0..pool.len() {
                if set.contains(&c) {
                    continue;
                }
                let mut ss: Vec<ConfigScore> = set.iter().map(|&i| scores[i].clone()).collect();
                ss.push(scores[c].clone());
                let v = problem.score_set(&ss).objective;
                if best.is_none_or(|(bv, _)| v > bv) {
                    best = Some((v, c));
                }
            }
            match best {
                Some((_, c)) => set.push(c),
                None => break,
            }
        }
        let same = |o: &Vec<usize>| {
            o.iter().all(|&i| {
                set.iter()
                    .any(|&j| i == j || close(&pool[i], &pool[j], sep, turn))
            })
        };
        if !out.iter().any(same) {
            out.push(set);
        }
    }
    out.into_iter()
        .map(|s| s.into_iter().map(|i| pool[i].clone()).collect())
        .collect()
}

/// The starts for a search of up to `max_configs` configurations, ranked by `objective` (a
/// single configuration's value, maximised); sets are formed by TOC's set score.
pub fn global_starts(
    problem: &Problem,
    p: &StartParams,
    max_configs: usize,
    objective: &(dyn Fn(&Config) -> f64 + Sync),
) -> Result<Starts, TocError> {
    let cands = coarse_map(problem, p, objective)?;
    starts_from_map(problem, &cands, p, max_configs)
}

/// [`global_starts`] from a coarse map already scored (TOC's, reused by robust TOC): the
/// same selection of diverse singles and complementary sets, without scoring the grid again.
pub fn starts_from_map(
    problem: &Problem,
    cands: &[Candidate],
    p: &StartParams,
    max_configs: usize,
) -> Result<Starts, TocError> {
    if cands.is_empty() {
        return Err(TocError::Invalid(
            "the robot's base region holds no pose on the start grid; \
             widen robot.base_x / base_y"
                .into(),
        ));
    }
    let singles: Vec<Config> =
        diverse_best(cands, p.singles.max(1), p.min_separation, p.min_turn_deg)
            .into_iter()
            .map(|i| cands[i].config.clone())
            .collect();
    let mut sets = Vec::new();
    if max_configs >= 2 {
        // A finer diversity for the pool: complementary poses may be near each other in
        // position but turned (one reaching each side of the face).
        let pool: Vec<Config> = diverse_best(
            cands,
            p.pair_pool,
            0.5 * p.min_separation,
            0.5 * p.min_turn_deg,
        )
        .into_iter()
        .filter(|&i| cands[i].score > 0.0)
        .map(|i| cands[i].config.clone())
        .collect();
        let scores: Vec<ConfigScore> = pool.par_iter().map(|c| problem.score_config(c)).collect();
        for size in 2..=max_configs {
            let mut s = complementary_sets(
                problem,
                &pool,
                &scores,
                size,
                p.sets,
                0.5 * p.min_separation,
                (0.5 * p.min_turn_deg).to_radians(),
            );
            if s.is_empty() {
                // Nothing complementary: the best singles side by side, so the joint run
                // still has somewhere to start.
                s.push(
                    (0..size)
                        .map(|i| singles[i % singles.len()].clone())
                        .collect(),
                );
            }
            sets.push(s);
        }
    }
    Ok(Starts {
        singles,
        sets,
        evaluated: cands.len(),
    })
}
