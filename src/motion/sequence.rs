//! A configuration's motion through its goals: from the ready pose to the first goal, from
//! goal to goal in the task's order, and back to ready.
//!
//! The IK solution used at each goal is chosen over the whole sequence: the solution sets form
//! layers of a graph (ready, goal 1, ..., goal m, ready), an edge joins every solution of one
//! layer to every solution of the next, and the path of least total joint motion Σ|Δq| is
//! found by dynamic programming over the layers. The search is lazy: a solution is checked
//! (its state and its approach) and an edge is checked (a straight joint-space edge, see
//! [`super::edge`]) only when it lies on the current best path; a blocked straight edge is
//! handed to the planner ([`super::plan`](mod@super::plan)) with the solutions of the layer
//! before that the best path could come through as its start set and every solution of the
//! next layer as its goal set, and the path is searched again with what was learnt. A goal no solution of which can be
//! reached is left out of the sequence with the reason, and the motion goes on to the next.
//!
//! Into each goal the last `approach` metres (5 cm by default) are a straight Cartesian line
//! along the tool's x axis, tracked by damped least squares in 5 mm steps and checked as one
//! polyline ([`ArmSpace::first_blocked_along`]); leaving a goal retraces it.

// The layered graph's maps are keyed by small integers and looked up in the DP's inner loop:
// a fast hash, not a DoS-resistant one.
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::time::Instant;

use glam::DVec3;

use super::edge::{ArmSpace, joint_travel, nearest_turn};
use super::plan::{PlannerParams, Unreached, plan_remembering};
use crate::geometry::Pose;

/// Cartesian step (m) of the straight approach.
pub const APPROACH_STEP: f64 = 0.005;

/// Planner runs into one goal before the goal is given up. A run starts from every solution
/// of the goal before that the best path could come through (up to [`MAX_PLANNER_STARTS`]),
/// so a second run happens only from solutions that were not reachable at the first.
pub const MAX_PLANNER_RUNS_PER_LEG: usize = 3;

/// Solutions of the goal before that one planner run starts from at once.
pub const MAX_PLANNER_STARTS: usize = 16;

/// One goal of the sequence.
#[derive(Debug, Clone)]
pub struct Stop {
    /// The task's goal index.
    pub goal: usize,
    /// The goal pose in the solver's frame.
    pub pose: Pose,
    /// Which of the spaces (the person's head poses) the goal is in.
    pub world: usize,
    /// Every IK solution of the goal (checked lazily).
    pub solutions: Vec<[f64; 7]>,
    /// For a stroke: the chain that follows it (see [`super::stroke`]), whose first state is
    /// the stop's only solution; the arm comes in to its start, follows it and leaves from
    /// its end. Empty for a goal.
    pub follow: Vec<[f64; 7]>,
}

/// Settings of a sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequenceParams {
    pub approach: f64,
    pub planner: PlannerParams,
    pub seed: u64,
}

/// One leg of a sequence, into a goal or back to ready.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Leg {
    /// The goal left (`None`: the ready pose).
    pub from_goal: Option<usize>,
    /// The goal reached (`None`: back to ready).
    pub to_goal: Option<usize>,
    /// A motion exists.
    pub ok: bool,
    /// The planner was needed (the straight edge was blocked).
    #[serde(default)]
    pub planned: bool,
    /// Indices of the leg's first and last waypoints in the path.
    pub start: usize,
    pub end: usize,
    /// Joint travel Σ|Δq| (rad and m), approach and retreat included.
    pub travel: f64,
    /// Why there is no motion, in words.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// A sequence's result: one joint path through every goal that has a motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    pub path: Vec<[f64; 7]>,
    pub legs: Vec<Leg>,
    /// The goal states as used (index into `path` per reached goal).
    pub goal_states: Vec<(usize, usize)>,
    /// Time spent per leg (s), for the benchmark.
    pub leg_seconds: Vec<f64>,
    /// Legs whose straight edge was blocked and the planner was run.
    pub planner_runs: usize,
}

#[derive(Debug, Clone)]
enum NodeState {
    Unknown,
    /// Approach states from its start (5 cm back) to the goal state, and their travel. For
    /// a stroke: the approach to its start, the stroke and the retreat from its end.
    Ok(Vec<[f64; 7]>, f64),
    Bad(String),
}

struct Layer {
    /// `None`: the ready pose.
    stop: Option<usize>,
    nodes: Vec<[f64; 7]>,
    state: Vec<NodeState>,
}

#[derive(Debug, Clone)]
enum EdgeState {
    Straight(f64),
    Planned(Vec<[f64; 7]>, f64),
    Blocked,
}

/// Plans the motion ready → stops (in order) → ready. `spaces` holds the arm in each world;
/// `ready` must be in the limits.
pub fn sequence(
    spaces: &[ArmSpace],
    ready: &[f64; 7],
    stops: &[Stop],
    params: &SequenceParams,
) -> Sequence {
    let space0 = &spaces[0];
    let n = space0.dof();
    let continuous = *space0.engine.continuous();
    let mut layers = vec![Layer {
        stop: None,
        nodes: vec![*ready],
        state: vec![NodeState::Ok(vec![*ready], 0.0)],
    }];
    for (i, s) in stops.iter().enumerate() {
        layers.push(Layer {
            stop: Some(i),
            nodes: s.solutions.clone(),
            state: vec![NodeState::Unknown; s.solutions.len()],
        });
    }
    layers.push(Layer {
        stop: None,
        nodes: vec![*ready],
        state: vec![NodeState::Ok(vec![*ready], 0.0)],
    });
    let mut active: Vec<usize> = (0..layers.len()).collect();
    let mut edges: HashMap<(usize, usize, usize, usize), EdgeState> = HashMap::default();
    // (layer, solution, next layer) the planner has run from.
    let mut planned_from: HashSet<(usize, usize, usize)> = HashSet::default();
    // Planner runs into each layer.
    let mut runs_into: HashMap<usize, usize> = HashMap::default();
    let mut failures: HashMap<usize, String> = HashMap::default();
    // Per layer, the first straight edge into it found blocked (from, to, world): its reason.
    let mut blocked_into: HashMap<usize, ([f64; 7], [f64; 7], usize)> = HashMap::default();
    let mut leg_time: HashMap<usize, f64> = HashMap::default();
    // Per world, the regions the planner's failed runs could not leave.
    let mut unreached: HashMap<usize, Unreached> = HashMap::default();
    let world_of = |layers: &[Layer], li: usize| layers[li].stop.map(|s| stops[s].world);
    let is_stroke =
        |layers: &[Layer], li: usize| layers[li].stop.is_some_and(|s| !stops[s].follow.is_empty());

    let pre = |layers: &[Layer], li: usize, v: usize| -> [f64; 7] {
        match &layers[li].state[v] {
            NodeState::Ok(a, _) => a[0],
            _ => layers[li].nodes[v],
        }
    };
    // Where the arm leaves a node from: back where it came in, or a stroke's retreat.
    let post = |layers: &[Layer], li: usize, v: usize| -> [f64; 7] {
        match &layers[li].state[v] {
            NodeState::Ok(a, _) if is_stroke(layers, li) => a[a.len() - 1],
            NodeState::Ok(a, _) => a[0],
            _ => layers[li].nodes[v],
        }
    };
    let node_cost = |layers: &[Layer], li: usize, v: usize| -> f64 {
        match &layers[li].state[v] {
            NodeState::Ok(_, t) if is_stroke(layers, li) => *t,
            NodeState::Ok(_, t) => 2.0 * t,
            NodeState::Bad(_) => f64::INFINITY,
            NodeState::Unknown => 0.0,
        }
    };

    loop {
        // Best path over the active layers with what is known.
        let mut dist: Vec<Vec<f64>> = active
            .iter()
            .map(|&li| vec![f64::INFINITY; layers[li].nodes.len()])
            .collect();
        let mut back: Vec<Vec<usize>> = active
            .iter()
            .map(|&li| vec![usize::MAX; layers[li].nodes.len()])
            .collect();
        dist[0][0] = 0.0;
        let mut dead = None;
        for ai in 1..active.len() {
            let (lu, lv) = (active[ai - 1], active[ai]);
            for v in 0..layers[lv].nodes.len() {
                let nc = node_cost(&layers, lv, v);
                if !nc.is_finite() {
                    continue;
                }
                let pv = pre(&layers, lv, v);
                let mut best = (f64::INFINITY, usize::MAX);
                for (u, &du) in dist[ai - 1].iter().enumerate() {
                    if !du.is_finite() {
                        continue;
                    }
                    let c = match edges.get(&(lu, u, lv, v)) {
                        Some(EdgeState::Straight(c)) | Some(EdgeState::Planned(_, c)) => *c,
                        Some(EdgeState::Blocked) => continue,
                        None => {
                            let pu = post(&layers, lu, u);
                            joint_travel(&pu, &nearest_turn(&pu, &pv, &continuous, n), n)
                        }
                    };
                    if du + c < best.0 {
                        best = (du + c, u);
                    }
                }
                dist[ai][v] = best.0 + nc;
                back[ai][v] = best.1;
            }
            if dist[ai].iter().all(|d| !d.is_finite()) {
                dead = Some(ai);
                break;
            }
        }
        if let Some(ai) = dead {
            let li = active[ai];
            // A solution whose own pose collides says little when others are free: prefer
            // what stopped a free one (its approach).
            let bad = |s: &NodeState| match s {
                NodeState::Bad(r) => Some(r.clone()),
                _ => None,
            };
            let node_reason = layers[li]
                .state
                .iter()
                .filter_map(bad)
                .find(|r| !r.starts_with("the goal pose itself"))
                .or_else(|| layers[li].state.iter().find_map(bad));
            let any_ok = layers[li]
                .state
                .iter()
                .any(|s| matches!(s, NodeState::Ok(..)));
            let edge_reason = blocked_into.get(&li).map(|(a, b, w)| {
                let space = &spaces[*w];
                let start = if active[ai - 1] == 0 {
                    "the ready pose"
                } else {
                    "the previous goal's retreat"
                };
                if let Some((link, what)) = space.state_hit(a) {
                    return format!(
                        "{start} itself: the {link} touches {}",
                        robot_or_world(&what)
                    );
                }
                match space.edge_hit_near_end(a, b) {
                    Some(h) if h.what == "a joint limit" => {
                        "the way there leaves the joint limits".to_string()
                    }
                    Some(h) => format!(
                        "the {} would pass through {} (and the planner found no way around)",
                        h.link,
                        robot_or_world(&h.what)
                    ),
                    None => "the planner found no way around".to_string(),
                }
            });
            let why = if any_ok {
                edge_reason.or(node_reason)
            } else {
                node_reason.or(edge_reason)
            };
            failures.entry(li).or_insert_with(|| {
                why.unwrap_or_else(|| "no collision-free motion reaches it".into())
            });
            active.remove(ai);
            continue;
        }
        // Walk the best path back and check what is unknown on it.
        let mut chosen = vec![0usize; active.len()];
        let mut v = (0..dist[active.len() - 1].len())
            .min_by(|&a, &b| dist[active.len() - 1][a].total_cmp(&dist[active.len() - 1][b]))
            .unwrap_or(0);
        for ai in (0..active.len()).rev() {
            chosen[ai] = v;
            if ai > 0 {
                v = back[ai][v];
            }
        }
        let mut changed = false;
        for ai in 1..active.len() {
            let (lu, lv) = (active[ai - 1], active[ai]);
            let (u, v) = (chosen[ai - 1], chosen[ai]);
            let t0 = Instant::now();
            if matches!(layers[lv].state[v], NodeState::Unknown) {
                check_solution(&mut layers[lv], v, stops, spaces, params);
                if !matches!(layers[lv].state[v], NodeState::Ok(..)) {
                    changed = true;
                }
            }
            if !changed && !edges.contains_key(&(lu, u, lv, v)) {
                let w = world_of(&layers, lv)
                    .or_else(|| world_of(&layers, lu))
                    .unwrap_or(0);
                let space = &spaces[w];
                let from = post(&layers, lu, u);
                let to = nearest_turn(&from, &pre(&layers, lv, v), &continuous, n);
                if space.state_free(&from) && space.edge_free(&from, &to) {
                    edges.insert(
                        (lu, u, lv, v),
                        EdgeState::Straight(joint_travel(&from, &to, n)),
                    );
                } else {
                    changed = true;
                    blocked_into.entry(lv).or_insert((from, to, w));
                    let runs = runs_into.get(&lv).copied().unwrap_or(0);
                    if planned_from.contains(&(lu, u, lv)) || runs >= MAX_PLANNER_RUNS_PER_LEG {
                        // Straight edges from other solutions into the goal are still tried.
                        edges.insert((lu, u, lv, v), EdgeState::Blocked);
                    } else {
                        *runs_into.entry(lv).or_default() += 1;
                        // One run from this solution and every other of its layer the best
                        // path could come through (nearest first), to every solution of the
                        // next layer that checks out.
                        let mut from_nodes: Vec<usize> = (0..layers[lu].nodes.len())
                            .filter(|&o| {
                                o != u
                                    && dist[ai - 1][o].is_finite()
                                    && !planned_from.contains(&(lu, o, lv))
                            })
                            .collect();
                        from_nodes.sort_by(|&a, &b| {
                            dist[ai - 1][a].total_cmp(&dist[ai - 1][b]).then(a.cmp(&b))
                        });
                        from_nodes.truncate(MAX_PLANNER_STARTS - 1);
                        from_nodes.insert(0, u);
                        let mut sources = Vec::new();
                        for &o in &from_nodes {
                            check_solution(&mut layers[lu], o, stops, spaces, params);
                            if o == u || matches!(layers[lu].state[o], NodeState::Ok(..)) {
                                planned_from.insert((lu, o, lv));
                                sources.push((o, post(&layers, lu, o)));
                            }
                        }
                        let mut targets = Vec::new();
                        for t in 0..layers[lv].nodes.len() {
                            check_solution(&mut layers[lv], t, stops, spaces, params);
                            if let NodeState::Ok(a, _) = &layers[lv].state[t]
                                && (t == v
                                    || !matches!(
                                        edges.get(&(lu, u, lv, t)),
                                        Some(EdgeState::Blocked)
                                    ))
                            {
                                targets.push((t, a[0]));
                            }
                        }
                        let starts: Vec<[f64; 7]> = sources.iter().map(|s| s.1).collect();
                        let goals: Vec<[f64; 7]> = targets.iter().map(|t| t.1).collect();
                        let seed = crate::util::mix_seed(params.seed, (lu * 100_003 + u) as u64);
                        match plan_remembering(
                            space,
                            &starts,
                            &goals,
                            &params.planner,
                            seed,
                            unreached.entry(w).or_default(),
                        ) {
                            Some(p) => {
                                let (o, t) = (sources[p.start].0, targets[p.goal].0);
                                let travel = path_travel(&p.path, n);
                                edges.insert((lu, o, lv, t), EdgeState::Planned(p.path, travel));
                                // The planner's straight try covered the nearest target; the
                                // others from its start are judged by its answer.
                                for (other, _) in &targets {
                                    edges
                                        .entry((lu, o, lv, *other))
                                        .or_insert(EdgeState::Blocked);
                                }
                                edges.entry((lu, u, lv, v)).or_insert(EdgeState::Blocked);
                            }
                            None => {
                                for (o, _) in &sources {
                                    for (other, _) in &targets {
                                        edges.insert((lu, *o, lv, *other), EdgeState::Blocked);
                                    }
                                }
                                edges.insert((lu, u, lv, v), EdgeState::Blocked);
                            }
                        }
                    }
                }
            }
            *leg_time.entry(lv).or_default() += t0.elapsed().as_secs_f64();
            if changed {
                break;
            }
        }
        if changed {
            continue;
        }
        return assemble(
            &layers,
            &active,
            &chosen,
            &edges,
            &failures,
            &leg_time,
            stops,
            &continuous,
            n,
            runs_into.values().sum(),
        );
    }
}

/// A contact's other side in words: world items come named ("the bed", "the person's chin");
/// a bare link name is the robot's own.
fn robot_or_world(what: &str) -> String {
    if what.starts_with("the ") || what.starts_with("a ") {
        what.to_string()
    } else {
        format!("the robot's own {what}")
    }
}

/// Checks solution `t` of a goal's layer, once.
fn check_solution(
    layer: &mut Layer,
    t: usize,
    stops: &[Stop],
    spaces: &[ArmSpace],
    params: &SequenceParams,
) {
    if let (NodeState::Unknown, Some(i)) = (&layer.state[t], layer.stop) {
        let s = &stops[i];
        layer.state[t] = check_node(&spaces[s.world], s, &layer.nodes[t], params);
    }
}

/// Checks a goal solution: its state and the straight approach into it.
fn check_node(space: &ArmSpace, stop: &Stop, q: &[f64; 7], params: &SequenceParams) -> NodeState {
    if let Some((link, what)) = space.state_hit(q) {
        return NodeState::Bad(format!(
            "the goal pose itself: the {link} touches {}",
            robot_or_world(&what)
        ));
    }
    let mut visit = if params.approach <= 0.0 {
        vec![*q]
    } else {
        match approach_path(space, &stop.pose, q, params.approach) {
            Ok(path) => path,
            Err(e) => return NodeState::Bad(e),
        }
    };
    if let Some(end) = stop.follow.last() {
        // The stroke (checked again at this space's resolution, as one polyline), then the
        // retreat from its end along the tool axis.
        if let Some((_, hit)) = space.path_block(&stop.follow) {
            return NodeState::Bad(format!(
                "along the stroke the {} would touch {}",
                hit.link,
                robot_or_world(&hit.what)
            ));
        }
        visit.extend_from_slice(&stop.follow[1..]);
        let approach = visit.len() - stop.follow.len();
        // As long as the approach, so the stroke's start can be found in the visit; where
        // the straight retreat is blocked (the end of a wipe next to the body), the arm
        // leaves from the stroke's end itself, staying put for the retreat's states.
        let end_pose = space.engine.fk(end, space.torso);
        let back = if params.approach > 0.0 {
            approach_path(space, &end_pose, end, params.approach).ok()
        } else {
            None
        };
        match back {
            Some(mut back) if back.len() == approach + 1 => {
                back.reverse();
                visit.extend(back.into_iter().skip(1));
            }
            _ => visit.extend(std::iter::repeat_n(*end, approach)),
        }
    }
    let t = path_travel(&visit, space.dof());
    NodeState::Ok(visit, t)
}

/// The straight approach into `goal` along its tool x axis, from `distance` back: the states
/// from the approach's start to `q_goal`, tracked in [`APPROACH_STEP`]s and checked as one
/// polyline ([`ArmSpace::first_blocked_along`]; `q_goal` itself is taken as checked).
pub fn approach_path(
    space: &ArmSpace,
    goal: &Pose,
    q_goal: &[f64; 7],
    distance: f64,
) -> Result<Vec<[f64; 7]>, String> {
    let axis = goal.rotation * DVec3::X;
    let steps = (distance / APPROACH_STEP).ceil().max(1.0) as usize;
    let mut q = *q_goal;
    let mut states = vec![q];
    let mut out_of_reach = None;
    for i in 1..=steps {
        let back = distance * i as f64 / steps as f64;
        let target = Pose::new(goal.translation - axis * back, goal.rotation);
        match track(space, &q, &target) {
            Some(next) => {
                q = next;
                states.push(q);
            }
            None => {
                out_of_reach = Some(back);
                break;
            }
        }
    }
    // What blocks the part tracked comes first: nearer the goal than where reach ends.
    if let Some((_, hit)) = space.path_block(&states) {
        return Err(if hit.what == "a joint limit" {
            "the straight approach along the tool axis leaves the joint limits".into()
        } else {
            format!(
                "the straight approach along the tool axis: the {} would touch {}",
                hit.link,
                robot_or_world(&hit.what)
            )
        });
    }
    if let Some(back) = out_of_reach {
        return Err(format!(
            "the straight approach along the tool axis leaves the arm's reach or its joint limits {:.0} mm out",
            back * 1000.0
        ));
    }
    states.reverse();
    Ok(states)
}

/// Damped least squares from `q0` to the tool pose `target` (solver's frame): `None` when it
/// does not converge to 1e-7 (m and rad) or leaves the limits.
pub fn track(space: &ArmSpace, q0: &[f64; 7], target: &Pose) -> Option<[f64; 7]> {
    let engine = space.engine;
    let n = space.dof();
    let mut q = *q0;
    for _ in 0..40 {
        let cur = engine.fk(&q, space.torso);
        let dp = target.translation - cur.translation;
        let mut dr = target.rotation * cur.rotation.inverse();
        if dr.w < 0.0 {
            dr = -dr;
        }
        let (ax, ang) = dr.to_axis_angle();
        let w = if ang.is_finite() {
            ax * ang
        } else {
            DVec3::ZERO
        };
        if dp.length() < 1e-7 && w.length() < 1e-7 {
            return engine.within_limits(&q).then_some(q);
        }
        let e = [dp.x, dp.y, dp.z, w.x, w.y, w.z];
        let j = engine.jacobian(&q, space.torso);
        // (J Jᵀ + λ²I) y = e, dq = Jᵀ y.
        let mut a = [[0.0f64; 6]; 6];
        for r in 0..6 {
            for c in 0..6 {
                a[r][c] = (0..n).map(|k| j[r][k] * j[c][k]).sum::<f64>();
            }
            a[r][r] += 1e-6;
        }
        let y = solve6(a, e)?;
        let mut dq = [0.0f64; 7];
        let mut big = 0.0f64;
        for k in 0..n {
            dq[k] = (0..6).map(|r| j[r][k] * y[r]).sum();
            big = big.max(dq[k].abs());
        }
        let scale = if big > 0.2 { 0.2 / big } else { 1.0 };
        for k in 0..n {
            q[k] += dq[k] * scale;
        }
    }
    None
}

/// Gaussian elimination with partial pivoting on a 6×6 system.
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for c in 0..6 {
        let p = (c..6).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[p][c].abs() < 1e-14 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c];
        for r in c + 1..6 {
            let f = a[r][c] / pivot[c];
            for (x, p) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let s: f64 = (r + 1..6).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// Index of a stroke's start in its visit of `visit_len` states (approach, stroke of
/// `stroke_len` states, retreat as long as the approach).
fn approach_states(visit_len: usize, stroke_len: usize) -> usize {
    // visit = approach (k + 1) + stroke (s − 1) + retreat (k): k = (len − s) / 2.
    (visit_len + 1).saturating_sub(stroke_len) / 2
}

/// Σ|Δq| along a path.
pub fn path_travel(path: &[[f64; 7]], n: usize) -> f64 {
    path.windows(2).map(|w| joint_travel(&w[0], &w[1], n)).sum()
}

/// `path` shifted by whole turns on its continuous values so that it starts at `at`'s turn.
fn shifted(path: &[[f64; 7]], at: &[f64; 7], continuous: &[bool; 7], n: usize) -> Vec<[f64; 7]> {
    let Some(first) = path.first() else {
        return Vec::new();
    };
    let to = nearest_turn(at, first, continuous, n);
    let mut d = [0.0; 7];
    for k in 0..n {
        d[k] = to[k] - first[k];
    }
    path.iter()
        .map(|q| {
            let mut s = *q;
            for k in 0..n {
                s[k] += d[k];
            }
            s
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    layers: &[Layer],
    active: &[usize],
    chosen: &[usize],
    edges: &HashMap<(usize, usize, usize, usize), EdgeState>,
    failures: &HashMap<usize, String>,
    leg_time: &HashMap<usize, f64>,
    stops: &[Stop],
    continuous: &[bool; 7],
    n: usize,
    planner_runs: usize,
) -> Sequence {
    let goal_of = |li: usize| layers[li].stop.map(|s| stops[s].goal);
    let mut path: Vec<[f64; 7]> = vec![layers[0].nodes[0]];
    let mut legs = Vec::new();
    let mut leg_seconds = Vec::new();
    let mut goal_states = Vec::new();
    let mut last_goal: Option<usize> = None;
    let mut ai = 0usize;
    for li in 1..layers.len() {
        let time = leg_time.get(&li).copied().unwrap_or(0.0);
        if let Some(why) = failures.get(&li) {
            legs.push(Leg {
                from_goal: last_goal,
                to_goal: goal_of(li),
                ok: false,
                planned: false,
                start: path.len() - 1,
                end: path.len() - 1,
                travel: 0.0,
                reason: Some(why.clone()),
            });
            leg_seconds.push(time);
            continue;
        }
        ai += 1;
        let (lu, lv) = (active[ai - 1], active[ai]);
        let (u, v) = (chosen[ai - 1], chosen[ai]);
        let start = path.len() - 1;
        let before = path_travel(&path, n);
        // Retreat along the approach of the goal left (a stroke's visit ends with its own).
        let left_stroke = layers[lu].stop.is_some_and(|s| !stops[s].follow.is_empty());
        if let NodeState::Ok(a, _) = &layers[lu].state[u]
            && layers[lu].stop.is_some()
            && !left_stroke
        {
            let cur = *path.last().unwrap_or(&a[0]);
            let mut back = shifted(a, &cur, continuous, n);
            back.reverse();
            path.extend(back.into_iter().skip(1));
        }
        let cur = *path.last().unwrap_or(&layers[0].nodes[0]);
        let mut planned = false;
        match edges.get(&(lu, u, lv, v)) {
            Some(EdgeState::Planned(p, _)) => {
                planned = true;
                path.extend(shifted(p, &cur, continuous, n).into_iter().skip(1));
            }
            _ => {
                let to = match &layers[lv].state[v] {
                    NodeState::Ok(a, _) => a[0],
                    _ => layers[lv].nodes[v],
                };
                path.push(nearest_turn(&cur, &to, continuous, n));
            }
        }
        // States of the visit after the goal state: a stroke and its retreat.
        let mut after = 0;
        if let NodeState::Ok(a, _) = &layers[lv].state[v]
            && let Some(s) = layers[lv].stop
        {
            let cur = *path.last().unwrap_or(&a[0]);
            path.extend(shifted(a, &cur, continuous, n).into_iter().skip(1));
            if !stops[s].follow.is_empty() {
                after = a.len() - 1 - approach_states(a.len(), stops[s].follow.len());
            }
        }
        if let Some(g) = goal_of(lv) {
            goal_states.push((g, path.len() - 1 - after));
        }
        legs.push(Leg {
            from_goal: last_goal,
            to_goal: goal_of(lv),
            ok: true,
            planned,
            start,
            end: path.len() - 1,
            travel: path_travel(&path, n) - before,
            reason: None,
        });
        leg_seconds.push(time);
        if let Some(g) = goal_of(lv) {
            last_goal = Some(g);
        }
    }
    // Drop repeated states (an empty approach, a zero-length edge).
    Sequence {
        path,
        legs,
        goal_states,
        leg_seconds,
        planner_runs,
    }
}
