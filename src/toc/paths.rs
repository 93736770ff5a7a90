//! Path-aware TOC: the arm motion of each configuration of a set through the goals it serves
//! ([`crate::motion`]), and a search whose goals count as reached only when a motion to them
//! exists.
//!
//! Each goal is served by the configuration of the set that reaches it with the best JLWKI
//! (TOC's F); a goal whose motion fails there is tried in the set's other configurations that
//! reach it. The goals of a configuration are visited in the task's `order`. A goal keeps TOC's
//! F (the best collision-free solution's JLWKI) when a motion reaches it, and is unreached
//! (W = 0, F = 0) otherwise.

use std::sync::atomic::AtomicBool;

use super::scoring::{Config, ConfigScore, Problem, TocError};
use super::search::{OptimizeResult, Progress, SearchParams};
use crate::motion::{
    ArmSpace, ConfigMotion, MotionParams, SequenceParams, Stop, TrajectoryPoint, sequence,
    waypoint_times,
};
use crate::util::mix_seed;

/// A configuration's motion with the time its planning took.
#[derive(Debug, Clone)]
pub struct PlannedConfig {
    pub motion: ConfigMotion,
    /// Wall time per leg (s).
    pub leg_seconds: Vec<f64>,
    /// Legs on which the planner ran (a straight edge was blocked).
    pub planner_runs: usize,
}

/// Plans configuration `c`'s motion through `goals` (task goal indices, visited in the task's
/// order). `index` names the configuration in the motion and seeds its planner.
pub fn plan_config(
    problem: &Problem,
    c: &Config,
    goals: &[usize],
    params: &MotionParams,
    index: usize,
) -> Result<PlannedConfig, TocError> {
    params.validate().map_err(TocError::Invalid)?;
    let engine = &*problem.engine;
    let base = engine.root_pose(c.x, c.y, c.yaw, c.torso);
    let to_solver = engine.ik_frame_pose(c.x, c.y, c.yaw, c.torso).inverse();
    let torso = engine.torso_joint_value(c.torso);
    let score = problem.score_config(c);
    let ordered: Vec<usize> = problem
        .task
        .order
        .iter()
        .copied()
        .filter(|g| goals.contains(g))
        .collect();
    let n = engine.arm_dof();
    let names = engine.spec.arm_value_names();
    problem.with_worlds(&c.dofs, |worlds| {
        if worlds.is_empty() {
            return Err(TocError::World(
                "the configuration's DoF values give no world".into(),
            ));
        }
        let spaces: Vec<ArmSpace> = worlds
            .iter()
            .map(|(w, _)| ArmSpace::new(engine, w, base, torso, params.resolution))
            .collect();
        let mut stops = Vec::new();
        let mut buf = Vec::new();
        for &g in &ordered {
            if let Some(si) = problem.task.goals[g].stroke {
                // A stroke: the chain that follows it, in the world it is followed in.
                let (follow, world) = match problem.stroke_follow(c, si) {
                    Some((f, w)) if f.complete() => (f.path, w.min(worlds.len() - 1)),
                    _ => (Vec::new(), 0),
                };
                stops.push(Stop {
                    goal: g,
                    pose: follow
                        .first()
                        .map_or(crate::geometry::Pose::IDENTITY, |q| engine.fk(q, torso)),
                    world,
                    solutions: follow.first().copied().into_iter().collect(),
                    follow,
                });
                continue;
            }
            // The world (head pose) TOC reached the goal in; the first one otherwise.
            let world = score.solutions[g]
                .map_or(0, |(_, b)| b)
                .min(worlds.len() - 1);
            // The sample of the goal's freedom TOC reached it with (the nominal pose for a
            // goal without freedom).
            let turn = score.solutions[g].map_or(0, |_| score.turns[g]);
            let pose = to_solver.mul_pose(&problem.turned_goal(g, &worlds[world].1[g], turn));
            engine.solve(&pose, torso, problem.params.ik_step, &mut buf);
            stops.push(Stop {
                goal: g,
                pose,
                world,
                solutions: buf.clone(),
                follow: Vec::new(),
            });
        }
        let seq = sequence(
            &spaces,
            &engine.ready(),
            &stops,
            &SequenceParams {
                approach: params.approach,
                planner: params.planner,
                seed: mix_seed(params.seed, index as u64),
            },
        );
        let times = waypoint_times(&seq.path, n, &engine.velocity_limits(), params.speed);
        let points = seq
            .path
            .iter()
            .zip(&times)
            .map(|(q, t)| TrajectoryPoint {
                positions: q[..n].to_vec(),
                time: *t,
            })
            .collect();
        let travel = seq.legs.iter().map(|l| l.travel).sum();
        Ok(PlannedConfig {
            motion: ConfigMotion {
                config: index,
                joint_names: names.clone(),
                speed: params.speed,
                points,
                complete: seq.legs.iter().all(|l| l.ok),
                travel,
                duration: times.last().copied().unwrap_or(0.0),
                legs: seq.legs,
            },
            leg_seconds: seq.leg_seconds,
            planner_runs: seq.planner_runs,
        })
    })
}

/// Which configuration serves each goal: the one reaching it with the best F (first on ties).
pub fn assign_goals(scores: &[ConfigScore], goals: usize) -> Vec<Option<usize>> {
    (0..goals)
        .map(|k| {
            let mut best: Option<(usize, f64)> = None;
            for (i, s) in scores.iter().enumerate() {
                if s.reached[k] && best.is_none_or(|(_, f)| s.jlwki[k] > f) {
                    best = Some((i, s.jlwki[k]));
                }
            }
            best.map(|b| b.0)
        })
        .collect()
}

/// Per configuration, the goals it serves (from [`assign_goals`]), in goal order.
pub fn served_goals(owner: &[Option<usize>], configs: usize) -> Vec<Vec<usize>> {
    let mut goals = vec![Vec::new(); configs];
    for (k, o) in owner.iter().enumerate() {
        if let Some(i) = o {
            goals[*i].push(k);
        }
    }
    goals
}

/// The motions of a set of configurations: each through the goals it serves; a goal whose
/// motion fails is tried in the set's other configurations that reach it.
pub fn plan_set(
    problem: &Problem,
    configs: &[Config],
    params: &MotionParams,
) -> Result<Vec<PlannedConfig>, TocError> {
    let scores: Vec<ConfigScore> = configs.iter().map(|c| problem.score_config(c)).collect();
    let owner = assign_goals(&scores, problem.goal_count());
    let mut goals = served_goals(&owner, configs.len());
    let plan_all = |goals: &[Vec<usize>]| -> Result<Vec<PlannedConfig>, TocError> {
        use rayon::prelude::*;
        configs
            .par_iter()
            .enumerate()
            .map(|(i, c)| plan_config(problem, c, &goals[i], params, i))
            .collect()
    };
    let mut planned = plan_all(&goals)?;
    // A goal without a motion in its configuration: another configuration that reaches it.
    let mut moved = false;
    for (k, o) in owner.iter().enumerate() {
        let Some(i) = *o else { continue };
        if planned[i].motion.goals_with_motion().contains(&k) {
            continue;
        }
        if let Some(j) = (0..configs.len()).find(|&j| j != i && scores[j].reached[k]) {
            goals[j].push(k);
            goals[i].retain(|&g| g != k);
            moved = true;
        }
    }
    if moved {
        let retry = plan_all(&goals)?;
        // Keep whichever plan of each configuration reaches more goals.
        for (p, r) in planned.iter_mut().zip(retry) {
            if r.motion.goals_with_motion().len() >= p.motion.goals_with_motion().len() {
                *p = r;
            }
        }
    }
    Ok(planned)
}

/// The configurations' scores with every goal that has no motion marked unreached.
pub fn path_scores(
    problem: &Problem,
    configs: &[Config],
    planned: &[PlannedConfig],
) -> Vec<ConfigScore> {
    configs
        .iter()
        .zip(planned)
        .map(|(c, p)| {
            let mut s = problem.score_config(c);
            let ok = p.motion.goals_with_motion();
            for k in 0..s.reached.len() {
                if !ok.contains(&k) {
                    s.reached[k] = false;
                    s.jlwki[k] = 0.0;
                    s.solutions[k] = None;
                }
            }
            s
        })
        .collect()
}

/// Motions for a result's configurations (in `result.configs` order).
pub fn result_motions(
    problem: &Problem,
    result: &OptimizeResult,
    params: &MotionParams,
) -> Result<Vec<PlannedConfig>, TocError> {
    let configs: Vec<Config> = result
        .configs
        .iter()
        .map(|c| c.to_config(problem))
        .collect();
    plan_set(problem, &configs, params)
}

/// How path-aware TOC chose its answer.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathSearch {
    /// Candidate sets path-checked (best nominal objective first).
    pub candidates_checked: usize,
    /// The nominal TOC answer's objective and its objective with motions required.
    pub nominal_objective: f64,
    pub nominal_path_objective: f64,
    /// Seconds spent planning.
    pub planning_seconds: f64,
}

/// Path-aware TOC: the search runs as TOC's; its distinct candidate sets (each run's result,
/// best nominal objective first) are path-checked lazily — a set's objective with motions
/// required can only fall, so checking stops when the next set's nominal objective is below
/// the best path-aware objective found. The answer carries its motions.
pub fn optimize_paths(
    problem: &Problem,
    params: &SearchParams,
    motion: &MotionParams,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(OptimizeResult, Vec<PlannedConfig>, PathSearch), TocError> {
    motion.validate().map_err(TocError::Invalid)?;
    let nominal = super::search::optimize(problem, params, cancel, progress)?;
    let t0 = std::time::Instant::now();
    let mut candidates = nominal.candidates.clone();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    candidates.dedup_by(|a, b| a.1 == b.1);
    let mut best: Option<(f64, Vec<f64>, Vec<PlannedConfig>)> = None;
    let mut checked = 0;
    let mut nominal_path = f64::NAN;
    for (objective, v) in &candidates {
        if let Some((b, ..)) = &best
            && *objective < *b
        {
            break;
        }
        checked += 1;
        let configs = problem.decode(v);
        let scores: Vec<ConfigScore> = configs.iter().map(|c| problem.score_config(c)).collect();
        let used = problem.score_set(&scores).used;
        let used_configs: Vec<Config> = used.iter().map(|&i| configs[i].clone()).collect();
        let planned = plan_set(problem, &used_configs, motion)?;
        let path_objective = problem
            .score_set(&path_scores(problem, &used_configs, &planned))
            .objective;
        if checked == 1 {
            nominal_path = path_objective;
        }
        if best
            .as_ref()
            .is_none_or(|(b, ..)| path_objective > *b + 1e-12)
        {
            best = Some((path_objective, problem.encode(&used_configs), planned));
        }
    }
    let Some((objective, v, planned)) = best else {
        return Ok((
            nominal.clone(),
            Vec::new(),
            PathSearch {
                candidates_checked: 0,
                nominal_objective: nominal.objective,
                nominal_path_objective: f64::NAN,
                planning_seconds: 0.0,
            },
        ));
    };
    let configs = problem.decode(&v);
    let set = problem.score_set(&path_scores(problem, &configs, &planned));
    // The subset that scores best once motions are required (a configuration whose goals all
    // lost their motions adds nothing).
    let keep: Vec<Config> = set.used.iter().map(|&i| configs[i].clone()).collect();
    let planned: Vec<PlannedConfig> = if keep.len() == configs.len() {
        planned
    } else {
        plan_set(problem, &keep, motion)?
    };
    let v = problem.encode(&keep);
    let set = problem.score_set(&path_scores(problem, &keep, &planned));
    let mut described = super::search::describe_set(
        problem,
        &v,
        objective,
        nominal.evaluations,
        Vec::new(),
        true,
    );
    // Report what the motions reach.
    for (cr, p) in described.configs.iter_mut().zip(&planned) {
        let ok = p.motion.goals_with_motion();
        cr.goals_reached.retain(|g| ok.contains(g));
        for (k, f) in cr.jlwki.iter_mut().enumerate() {
            if !ok.contains(&k) {
                *f = 0.0;
                cr.arm[k] = None;
            }
        }
    }
    let mut result = nominal.clone();
    result.configs = described.configs;
    result.objective = set.objective;
    result.reachability = set.reachability;
    result.manipulability = set.manipulability;
    result.motions = planned.iter().map(|p| p.motion.clone()).collect();
    result.seconds += t0.elapsed().as_secs_f64();
    Ok((
        result,
        planned,
        PathSearch {
            candidates_checked: checked,
            nominal_objective: nominal.objective,
            nominal_path_objective: nominal_path,
            planning_seconds: t0.elapsed().as_secs_f64(),
        },
    ))
}
