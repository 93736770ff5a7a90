//! Following a stroke: the arm keeps the tool on a path of closely spaced poses, without
//! reconfiguring on the way.
//!
//! Every waypoint's IK solutions form a layer. A solution links to one of the next layer when
//! no arm value jumps more than [`MAX_JOINT_STEP`] (continuous joints the short way round) and
//! the straight joint-space edge between them is free ([`ArmSpace::edge_free`], the motion
//! checks' guarantee). Of the chains through every layer, the one of least joint motion Σ|Δq|
//! is taken, found by dynamic programming over the layers. The search is lazy, as the goal
//! sequence's is: only the states and edges on the current best chain are checked, a blocked
//! one is struck out and the chain searched again (a blocked state checks its whole layer, so
//! the search ends after at most one round per layer and per blocked edge).
//!
//! Between two waypoints the tool moves along the straight joint edge, not exactly along the
//! Cartesian line: with waypoints 1 cm and 5° apart the deviation is millimetres.

use glam::DVec3;

use super::edge::{ArmSpace, joint_travel};
use crate::geometry::Pose;

/// Largest change (rad, or m for a prismatic value) of any arm value between the solutions at
/// two neighbouring waypoints: about ten times what a 1 cm step of a continuous branch needs
/// (so the chain stays on one branch of the IK), far below a wrist flip (π).
pub const MAX_JOINT_STEP: f64 = 0.3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Check {
    Unknown,
    Free,
    Blocked,
}

/// Reused buffers of [`follow`]: after warm-up, following a stroke does not allocate (but for
/// the edge checks' own work list).
#[derive(Default)]
pub struct StrokeScratch {
    layers: Vec<Vec<[f64; 7]>>,
    states: Vec<Vec<Check>>,
    cost: Vec<Vec<f64>>,
    parent: Vec<Vec<u32>>,
    /// Checked edges: (layer of the far end, index there, index in the layer before, free).
    edges: Vec<(u32, u32, u32, bool)>,
    /// The chain found: one state per waypoint (continuous values unwrapped along it).
    pub path: Vec<[f64; 7]>,
    chain: Vec<u32>,
}

/// Why a stroke is not followed to its end.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeLoss {
    /// The first waypoint no chain reaches (0-based).
    pub waypoint: usize,
    /// In words.
    pub why: String,
    /// The robot link and what it touches, when something is in the way.
    pub blocked_by: Option<(String, String)>,
}

/// How far a stroke is followed.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeFollow {
    /// Waypoints in the stroke.
    pub waypoints: usize,
    /// Waypoints followed from the start (= `waypoints` when followed to the end).
    pub followed: usize,
    /// The chain's states, one per followed waypoint.
    pub path: Vec<[f64; 7]>,
    pub lost: Option<StrokeLoss>,
}

impl StrokeFollow {
    /// The fraction of the stroke's steps followed (1 when followed to its end).
    pub fn fraction(&self) -> f64 {
        if self.waypoints <= 1 {
            return if self.followed >= self.waypoints {
                1.0
            } else {
                0.0
            };
        }
        self.followed.saturating_sub(1) as f64 / (self.waypoints - 1) as f64
    }

    pub fn complete(&self) -> bool {
        self.followed == self.waypoints
    }
}

/// Largest |Δ| of any arm value from `a` to `b` (continuous values the short way round) and
/// `b` shifted by whole turns to lie next to `a`.
#[inline]
fn step_to(a: &[f64; 7], b: &[f64; 7], continuous: &[bool; 7], n: usize) -> (f64, [f64; 7]) {
    let mut out = *b;
    let mut big = 0.0f64;
    for k in 0..n {
        let mut d = b[k] - a[k];
        if continuous[k] {
            d -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
            out[k] = a[k] + d;
        }
        big = big.max(d.abs());
    }
    (big, out)
}

impl StrokeScratch {
    /// Solves every waypoint's IK set; false (and stops) at the first waypoint without one:
    /// then no chain can run through.
    fn solve_layers(&mut self, space: &ArmSpace, targets: &[Pose], ik_step: f64) -> bool {
        let m = targets.len();
        if self.layers.len() < m {
            self.layers.resize_with(m, Vec::new);
            self.states.resize_with(m, Vec::new);
            self.cost.resize_with(m, Vec::new);
            self.parent.resize_with(m, Vec::new);
        }
        for (i, t) in targets.iter().enumerate() {
            space
                .engine
                .solve(t, space.torso, ik_step, &mut self.layers[i]);
            let len = self.layers[i].len();
            self.states[i].clear();
            self.states[i].resize(len, Check::Unknown);
            if len == 0 {
                // The layers after it are left as they were: no chain reaches them.
                self.edges.clear();
                return false;
            }
        }
        self.edges.clear();
        true
    }

    fn edge_known(&self, i: usize, b: usize, a: usize) -> Option<bool> {
        edge_known(&self.edges, i, b, a)
    }

    /// Dynamic programming over the layers with what is known: the cheapest chain's end in
    /// the last layer, if any chain is left.
    fn best_chain(&mut self, space: &ArmSpace, m: usize) -> Option<usize> {
        let n = space.dof();
        let continuous = *space.engine.continuous();
        self.cost[0].clear();
        for s in &self.states[0] {
            self.cost[0].push(if *s == Check::Blocked {
                f64::INFINITY
            } else {
                0.0
            });
        }
        for i in 1..m {
            let (before, after) = self.cost.split_at_mut(i);
            let prev_cost = &before[i - 1];
            let cost = &mut after[0];
            cost.clear();
            self.parent[i].clear();
            let mut any = false;
            for (b, qb) in self.layers[i].iter().enumerate() {
                let mut best = (f64::INFINITY, u32::MAX);
                if self.states[i][b] != Check::Blocked {
                    for (a, qa) in self.layers[i - 1].iter().enumerate() {
                        let ca = prev_cost[a];
                        if !ca.is_finite() {
                            continue;
                        }
                        let (big, qb) = step_to(qa, qb, &continuous, n);
                        if big > MAX_JOINT_STEP {
                            continue;
                        }
                        let c = ca + joint_travel(qa, &qb, n);
                        if c < best.0 && edge_known(&self.edges, i, b, a) != Some(false) {
                            best = (c, a as u32);
                        }
                    }
                }
                any |= best.0.is_finite();
                cost.push(best.0);
                self.parent[i].push(best.1);
            }
            if !any {
                return None;
            }
        }
        self.cost[m - 1]
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_finite())
            .min_by(|x, y| x.1.total_cmp(y.1))
            .map(|(b, _)| b)
    }

    /// Checks every unchecked state of layer `i`.
    fn check_layer(&mut self, space: &ArmSpace, i: usize) {
        for (b, q) in self.layers[i].iter().enumerate() {
            if self.states[i][b] == Check::Unknown {
                self.states[i][b] = if space.state_free(q) {
                    Check::Free
                } else {
                    Check::Blocked
                };
            }
        }
    }
}

fn edge_known(edges: &[(u32, u32, u32, bool)], i: usize, b: usize, a: usize) -> Option<bool> {
    edges
        .iter()
        .find(|e| e.0 == i as u32 && e.1 == b as u32 && e.2 == a as u32)
        .map(|e| e.3)
}

/// Follows a stroke given as tool poses in the solver's frame (neighbours close together, see
/// `crate::task::Stroke::place`): true when a chain of free, linked solutions runs through
/// every waypoint; it is then in `scratch.path`.
pub fn follow(
    space: &ArmSpace,
    targets: &[Pose],
    ik_step: f64,
    scratch: &mut StrokeScratch,
) -> bool {
    let m = targets.len();
    scratch.path.clear();
    if m == 0 {
        return false;
    }
    if !scratch.solve_layers(space, targets, ik_step) {
        return false;
    }
    let n = space.dof();
    let continuous = *space.engine.continuous();
    loop {
        let Some(end) = scratch.best_chain(space, m) else {
            return false;
        };
        scratch.chain.clear();
        scratch.chain.resize(m, 0);
        let mut b = end;
        for i in (0..m).rev() {
            scratch.chain[i] = b as u32;
            if i > 0 {
                b = scratch.parent[i][b] as usize;
            }
        }
        // Check the chain from its start: its first state, then each edge (which checks the
        // state it ends in).
        let mut ok = true;
        let a0 = scratch.chain[0] as usize;
        if scratch.states[0][a0] == Check::Unknown {
            scratch.check_layer(space, 0);
        }
        if scratch.states[0][a0] == Check::Blocked {
            continue;
        }
        scratch.path.clear();
        scratch.path.push(scratch.layers[0][a0]);
        for i in 1..m {
            let (a, b) = (scratch.chain[i - 1] as usize, scratch.chain[i] as usize);
            let qa = *scratch.path.last().unwrap_or(&scratch.layers[i - 1][a]);
            let (_, qb) = step_to(&qa, &scratch.layers[i][b], &continuous, n);
            match scratch.edge_known(i, b, a) {
                Some(true) => {}
                // Not on a chain best_chain returns; kept for safety.
                Some(false) => {
                    ok = false;
                    break;
                }
                // The edge check starts with the state it ends in (1.0: that state).
                None => match space.first_blocked(&qa, &qb) {
                    None => {
                        scratch.states[i][b] = Check::Free;
                        scratch.edges.push((i as u32, b as u32, a as u32, true));
                    }
                    Some(at) if at >= 1.0 => {
                        scratch.states[i][b] = Check::Blocked;
                        scratch.check_layer(space, i);
                        ok = false;
                        break;
                    }
                    Some(_) => {
                        scratch.states[i][b] = Check::Free;
                        scratch.edges.push((i as u32, b as u32, a as u32, false));
                        ok = false;
                        break;
                    }
                },
            }
            scratch.path.push(qb);
        }
        if ok {
            return true;
        }
    }
}

/// A state reached from the start: its parent in the layer before and its unwrapped values.
type Reached = Option<(u32, [f64; 7])>;

/// [`follow`], and when the stroke is lost, how far it is followed and why: every state and
/// edge reachable from the start is checked (slower; for explanations).
pub fn follow_detail(
    space: &ArmSpace,
    targets: &[Pose],
    ik_step: f64,
    scratch: &mut StrokeScratch,
) -> StrokeFollow {
    let m = targets.len();
    if follow(space, targets, ik_step, scratch) {
        return StrokeFollow {
            waypoints: m,
            followed: m,
            path: scratch.path.clone(),
            lost: None,
        };
    }
    if m == 0 {
        return StrokeFollow {
            waypoints: 0,
            followed: 0,
            path: Vec::new(),
            lost: None,
        };
    }
    let n = space.dof();
    let continuous = *space.engine.continuous();
    // Forward: the states reachable through free states and edges, with their parents and
    // unwrapped values.
    let mut reach: Vec<Vec<Reached>> = Vec::with_capacity(m);
    scratch.check_layer(space, 0);
    reach.push(
        scratch.layers[0]
            .iter()
            .zip(&scratch.states[0])
            .map(|(q, s)| (*s == Check::Free).then_some((u32::MAX, *q)))
            .collect(),
    );
    let mut lost = None;
    let mut last = 0;
    if reach[0].iter().all(|r| r.is_none()) {
        let blocked_by = scratch.layers[0]
            .iter()
            .find_map(|q| space.state_hit(q))
            .filter(|_| !scratch.layers[0].is_empty());
        lost = Some(StrokeLoss {
            waypoint: 0,
            why: if scratch.layers[0].is_empty() {
                "the stroke's start is out of the arm's reach (no IK solution)".into()
            } else {
                "every arm solution at the stroke's start collides".into()
            },
            blocked_by,
        });
    }
    for i in 1..m {
        if lost.is_some() {
            break;
        }
        let mut row: Vec<Reached> = vec![None; scratch.layers[i].len()];
        // The nearest blocked candidate, for the reason: (travel, link and what).
        let mut nearest_block: Option<(f64, (String, String))> = None;
        let mut any_linked = false;
        for (b, qb_raw) in scratch.layers[i].iter().enumerate() {
            let mut best: Option<(f64, u32, [f64; 7])> = None;
            for (a, r) in reach[i - 1].iter().enumerate() {
                let Some((_, qa)) = r else { continue };
                let (big, qb) = step_to(qa, qb_raw, &continuous, n);
                if big > MAX_JOINT_STEP {
                    continue;
                }
                any_linked = true;
                let t = joint_travel(qa, &qb, n);
                if best.as_ref().is_some_and(|(c, _, _)| *c <= t) {
                    continue;
                }
                if space.edge_free(qa, &qb) {
                    best = Some((t, a as u32, qb));
                } else if nearest_block.as_ref().is_none_or(|(c, _)| t < *c)
                    && let Some(hit) = space.edge_hit(qa, &qb)
                {
                    nearest_block = Some((t, (hit.link, hit.what)));
                }
            }
            row[b] = best.map(|(_, a, q)| (a, q));
        }
        if row.iter().all(|r| r.is_none()) {
            let why = if scratch.layers[i].is_empty() {
                format!(
                    "waypoint {} of {m} is out of the arm's reach (no IK solution)",
                    i + 1
                )
            } else if !any_linked {
                format!(
                    "at waypoint {} of {m} no arm solution is within {MAX_JOINT_STEP} rad per joint of the last one: going on needs a reconfiguration",
                    i + 1
                )
            } else {
                match &nearest_block {
                    Some((_, (link, what))) => {
                        format!("at waypoint {} of {m} the {link} would touch {what}", i + 1)
                    }
                    None => format!("at waypoint {} of {m} the arm is blocked", i + 1),
                }
            };
            lost = Some(StrokeLoss {
                waypoint: i,
                why,
                blocked_by: nearest_block.map(|(_, h)| h),
            });
            break;
        }
        reach.push(row);
        last = i;
    }
    let followed = if reach[0].iter().all(|r| r.is_none()) {
        0
    } else {
        last + 1
    };
    let mut path = Vec::new();
    if followed > 0 {
        // Back from any state of the last reached layer.
        let mut b = reach[last].iter().position(|r| r.is_some());
        for i in (0..=last).rev() {
            let Some(bi) = b else { break };
            let Some((parent, q)) = reach[i][bi] else {
                break;
            };
            path.push(q);
            b = (parent != u32::MAX).then_some(parent as usize);
        }
        path.reverse();
    }
    StrokeFollow {
        waypoints: m,
        followed,
        path,
        lost,
    }
}

/// The tool's largest distance (m) from the straight Cartesian line between waypoints along a
/// followed chain, sampled at the middle of each joint edge: how far the joint-space edges
/// stray from the stroke (for tests and `bench tasks`).
pub fn chain_deviation(space: &ArmSpace, targets: &[Pose], path: &[[f64; 7]]) -> f64 {
    let n = space.dof();
    let mut worst = 0.0f64;
    for (i, w) in path.windows(2).enumerate() {
        let mut mid = w[0];
        for k in 0..n {
            mid[k] = 0.5 * (w[0][k] + w[1][k]);
        }
        let p = space.engine.fk(&mid, space.torso).translation;
        let (a, b) = (targets[i].translation, targets[i + 1].translation);
        worst = worst.max(point_segment(p, a, b));
    }
    worst
}

fn point_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}
