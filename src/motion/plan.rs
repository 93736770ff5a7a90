//! RRT-Connect in joint space between two sets: a straight edge from the first start to the
//! nearest goal first, then two trees, one grown from every start at once and one from every
//! goal at once, each extension checked as an edge ([`super::edge`]); then shortcutting. One
//! run with every start costs one sample budget where a run per start would cost one each,
//! and a goal that no start reaches (walled in) is given up after that one budget.
//!
//! A run that fails leaves its goal tree behind ([`Unreached`]): a region of free states that
//! the starts did not reach within a whole budget. A later run from the same starts whose goal
//! tree grows into such a region (a free edge of at most two extensions joins them) gives up
//! there, so goals in one walled-in pocket (the arm's places on one limb, say) cost one budget
//! between them instead of one each.
//!
//! Distances are the edges' point-travel bound (metres any point of the robot may move), so a
//! step means the same on the shoulder as on the wrist. Seeded: the same seed gives the same
//! path, whatever else runs in parallel.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::edge::{ArmSpace, nearest_turn};

/// Planner settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlannerParams {
    /// Samples drawn before the planner gives up.
    pub max_samples: usize,
    /// Longest extension (m of point travel).
    pub extend: f64,
    /// Random shortcut attempts on a found path.
    pub shortcuts: usize,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            max_samples: 3000,
            extend: 0.15,
            shortcuts: 24,
        }
    }
}

/// A path from one start of the set to one goal of the set.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// Start, ..., goal (continuous values turned the short way from the first start; the
    /// path may begin at its start shifted by whole turns).
    pub path: Vec<[f64; 7]>,
    /// Index of the start it leaves from.
    pub start: usize,
    /// Index of the goal reached.
    pub goal: usize,
    /// Whether the straight edge sufficed.
    pub straight: bool,
    /// Samples drawn.
    pub samples: usize,
}

/// How near (in extensions) a goal tree's node must come to a region no start reached for a
/// free edge between them to be tried: a node of the same pocket is rarely within one
/// extension of the region's few hundred nodes.
const JOIN_REACH: f64 = 2.0;

/// Goal trees of failed runs in one arm space, each with the starts it was grown against.
#[derive(Debug, Default)]
pub struct Unreached {
    regions: Vec<UnreachedRegion>,
}

#[derive(Debug)]
struct UnreachedRegion {
    /// The starts of the run, turned as the run turned them (from the first).
    starts: Vec<[f64; 7]>,
    nodes: Vec<[f64; 7]>,
}

impl Unreached {
    /// Regions no start of `starts` reached (every one of `starts` was a start of their run,
    /// the first the same state).
    fn against<'u>(&'u self, starts: &[[f64; 7]]) -> Vec<&'u [[f64; 7]]> {
        self.regions
            .iter()
            .filter(|r| {
                r.starts.first() == starts.first() && starts.iter().all(|s| r.starts.contains(s))
            })
            .map(|r| &r.nodes[..])
            .collect()
    }

    /// Number of regions remembered.
    pub fn len(&self) -> usize {
        self.regions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }
}

/// Does the state join one of the regions: its nearest node in a region within `reach`
/// (point travel), and the edge to it free?
fn joins(space: &ArmSpace, q: &[f64; 7], regions: &[&[[f64; 7]]], reach: f64) -> bool {
    regions.iter().any(|nodes| {
        let (i, d) = nearest(space, nodes, q);
        d <= reach && space.edge_free(q, &nodes[i])
    })
}

/// The node nearest to `q` in point travel (the first on ties) and its distance;
/// `(0, ∞)` for no nodes.
fn nearest(space: &ArmSpace, nodes: &[[f64; 7]], q: &[f64; 7]) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (i, n) in nodes.iter().enumerate() {
        let d = space.point_travel(n, q);
        if d < best.1 {
            best = (i, d);
        }
    }
    best
}

struct Tree {
    nodes: Vec<[f64; 7]>,
    parent: Vec<usize>,
    /// The root a node's branch starts from (a start or a goal of the set).
    root: Vec<usize>,
}

impl Tree {
    fn nearest(&self, space: &ArmSpace, q: &[f64; 7]) -> usize {
        nearest(space, &self.nodes, q).0
    }

    fn push(&mut self, q: [f64; 7], parent: usize) -> usize {
        self.nodes.push(q);
        self.parent.push(parent);
        self.root.push(self.root[parent]);
        self.nodes.len() - 1
    }

    /// Node, parent, ..., root.
    fn branch(&self, mut i: usize) -> Vec<[f64; 7]> {
        let mut out = vec![self.nodes[i]];
        while self.parent[i] != i {
            i = self.parent[i];
            out.push(self.nodes[i]);
        }
        out
    }
}

enum Grow {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

/// One step from the tree's nearest node toward `q` (at most `extend` of point travel).
fn extend(space: &ArmSpace, tree: &mut Tree, q: &[f64; 7], extend: f64) -> Grow {
    let near = tree.nearest(space, q);
    let from = tree.nodes[near];
    let d = space.point_travel(&from, q);
    let (target, reached) = if d <= extend {
        (*q, true)
    } else {
        let s = extend / d;
        let mut t = from;
        for k in 0..space.dof() {
            t[k] = from[k] + s * (q[k] - from[k]);
        }
        (t, false)
    };
    if !space.edge_free(&from, &target) {
        return Grow::Trapped;
    }
    let i = tree.push(target, near);
    if reached {
        Grow::Reached(i)
    } else {
        Grow::Advanced(i)
    }
}

/// Plans from any of `starts` (in order of preference) to any of `goals` (states already
/// checked free). `None`: no path within the sample budget.
pub fn plan(
    space: &ArmSpace,
    starts: &[[f64; 7]],
    goals: &[[f64; 7]],
    params: &PlannerParams,
    seed: u64,
) -> Option<Planned> {
    plan_remembering(
        space,
        starts,
        goals,
        params,
        seed,
        &mut Unreached::default(),
    )
}

/// [`plan`] that gives up where the goal tree grows into a region an earlier run from the
/// same starts in the same space did not reach (see the module docs), and remembers its own
/// goal tree when it fails. `unreached` must belong to this `space`.
pub fn plan_remembering(
    space: &ArmSpace,
    starts: &[[f64; 7]],
    goals: &[[f64; 7]],
    params: &PlannerParams,
    seed: u64,
    unreached: &mut Unreached,
) -> Option<Planned> {
    let n = space.dof();
    let continuous = *space.engine.continuous();
    let first = *starts.first()?;
    // Every state turned the short way from the first start: one frame for both trees.
    let starts: Vec<(usize, [f64; 7])> = starts
        .iter()
        .enumerate()
        .map(|(i, s)| (i, nearest_turn(&first, s, &continuous, n)))
        .filter(|(_, s)| space.state_free(s))
        .collect();
    if goals.is_empty() || starts.is_empty() {
        return None;
    }
    let start = starts[0].1;
    let goals: Vec<[f64; 7]> = goals
        .iter()
        .map(|g| nearest_turn(&first, g, &continuous, n))
        .collect();
    // The straight edge from the first start to the nearest goal.
    let mut order: Vec<usize> = (0..goals.len()).collect();
    order.sort_by(|&a, &b| {
        space
            .point_travel(&start, &goals[a])
            .total_cmp(&space.point_travel(&start, &goals[b]))
            .then(a.cmp(&b))
    });
    if space.edge_free(&start, &goals[order[0]]) {
        return Some(Planned {
            path: vec![start, goals[order[0]]],
            start: starts[0].0,
            goal: order[0],
            straight: true,
            samples: 0,
        });
    }
    let turned_starts: Vec<[f64; 7]> = starts.iter().map(|s| s.1).collect();
    let dead = unreached.against(&turned_starts);
    let joins_dead =
        |q: &[f64; 7]| !dead.is_empty() && joins(space, q, &dead, JOIN_REACH * params.extend);
    // A goal already in a region no start reached is given up at once.
    if goals.iter().any(joins_dead) {
        return None;
    }
    let limits = *space.engine.limits();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut a = Tree {
        nodes: turned_starts.clone(),
        parent: (0..starts.len()).collect(),
        root: starts.iter().map(|s| s.0).collect(),
    };
    let mut b = Tree {
        nodes: goals.clone(),
        parent: (0..goals.len()).collect(),
        root: (0..goals.len()).collect(),
    };
    let mut a_is_start = true;
    'samples: for sample in 1..=params.max_samples {
        let mut q = [0.0; 7];
        for k in 0..n {
            let (lo, hi) = if continuous[k] {
                (
                    start[k] - std::f64::consts::PI,
                    start[k] + std::f64::consts::PI,
                )
            } else {
                limits[k]
            };
            q[k] = if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            };
        }
        if let Grow::Reached(i) | Grow::Advanced(i) = extend(space, &mut a, &q, params.extend) {
            let target = a.nodes[i];
            if !a_is_start && joins_dead(&target) {
                break 'samples;
            }
            // Connect: grow the other tree toward the new node until it gets there or stops.
            loop {
                match extend(space, &mut b, &target, params.extend) {
                    Grow::Reached(j) => {
                        let (s, g) = if a_is_start { (&a, &b) } else { (&b, &a) };
                        let (si, gi) = if a_is_start { (i, j) } else { (j, i) };
                        let mut path = s.branch(si);
                        path.reverse();
                        let to_goal = g.branch(gi);
                        path.extend(to_goal.into_iter().skip(1));
                        let goal = g.root[gi];
                        let from = s.root[si];
                        let mut path = shortcut(space, path, params.shortcuts, &mut rng);
                        // The goal's exact state ends the path.
                        if let Some(last) = path.last_mut() {
                            *last = goals[goal];
                        }
                        return Some(Planned {
                            path,
                            start: from,
                            goal,
                            straight: false,
                            samples: sample,
                        });
                    }
                    Grow::Advanced(j) => {
                        if a_is_start && joins_dead(&b.nodes[j]) {
                            break 'samples;
                        }
                    }
                    Grow::Trapped => break,
                }
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    let goal_tree = if a_is_start { b } else { a };
    unreached.regions.push(UnreachedRegion {
        starts: turned_starts,
        nodes: goal_tree.nodes,
    });
    None
}

/// Shortens a free path: random pairs joined by a straight edge when it is free, then a
/// greedy pass from the start to the farthest state in sight.
pub fn shortcut(
    space: &ArmSpace,
    mut path: Vec<[f64; 7]>,
    rounds: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<[f64; 7]> {
    for _ in 0..rounds {
        if path.len() < 3 {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        if space.edge_free(&path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
    let mut out = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut j = path.len() - 1;
        while j > i + 1 && !space.edge_free(&path[i], &path[j]) {
            j -= 1;
        }
        out.push(path[j]);
        i = j;
    }
    out
}
