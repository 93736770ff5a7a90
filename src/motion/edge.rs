//! States and straight joint-space edges of an arm placed in a world, checked with a stated
//! guarantee.
//!
//! # The guarantee
//! Along a straight edge `q(s) = a + s·(b − a)`, `s ∈ [0, 1]`, a point of the robot's
//! collision shapes travels at most `D = Σ_k L_k·|b_k − a_k|`, where `L_k` is the lever of arm
//! value `k` ([`crate::world::Engine::motion_levers`]: the farthest any shape can be from a
//! revolute joint's axis, 1 for a prismatic joint or the base's travel). The edge is checked at
//! `n = ⌈D / δ⌉` evenly spaced states (`δ` the resolution, 1 cm by default), so between two
//! consecutive checked states **no point of the robot moves more than δ**. Every checked state
//! uses the world's margins (3 cm around the environment and the limbs, the head's own), so an
//! obstacle whose inflated thickness exceeds δ cannot lie between two checked states unseen
//! by the shape that crosses it.
//!
//! States are visited coarse to fine (the far end, then the midpoint, then the quarters, ...)
//! so a blocked edge is usually found after a few checks.
//!
//! # Swept bounds
//! Most of an arm is far from everything most of the time, so when the base stays put (every
//! arm but one that drives its base per goal) the edge is bisected instead, shape by shape.
//! Each shape has levers of its own (the joints after its link do not move it, and the
//! joints before it reach it from nearer than the tool tip), so over a piece of edge its
//! points move at most `D_p = Σ_k L_{s,k}·|Δq_k|` for that piece. A shape that, at the piece's
//! middle state and grown by `D_p / 2` (a box, cylinder, sphere or capsule grown as itself, a
//! mesh hull as its box), touches nothing is clear over the **whole** piece (every point of it
//! stays within `D_p / 2` of where it is at the middle) and is not checked again inside it.
//! The shapes not cleared are tested exactly at the middle state and the two halves are taken
//! in turn, each shape until its own `D_p` is at most δ. A shape near an obstacle is so
//! checked at states no more than δ of its own point travel apart, as above; a shape away
//! from everything is proven clear along the continuous edge, which the dense states alone do
//! not do.

use crate::geometry::Pose;
use crate::world::{CollisionWorld, Engine};

/// Default largest point motion (m) between two checked states.
pub const DEFAULT_RESOLUTION: f64 = 0.01;

/// An arm at a fixed base and torso in one world: what the planner moves in.
pub struct ArmSpace<'a> {
    pub engine: &'a Engine,
    pub world: &'a CollisionWorld,
    /// The robot's root pose in the world.
    pub base: Pose,
    /// The torso joint's value.
    pub torso: f64,
    levers: [f64; 7],
    resolution: f64,
    n: usize,
}

/// Where a straight edge is blocked: the fraction along it, and the robot link and what it
/// touches, in words ("joint limit" when a value leaves its range).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeHit {
    pub at: f64,
    pub link: String,
    pub what: String,
}

impl<'a> ArmSpace<'a> {
    /// `resolution` (m) must be positive; see the module docs.
    pub fn new(
        engine: &'a Engine,
        world: &'a CollisionWorld,
        base: Pose,
        torso: f64,
        resolution: f64,
    ) -> Self {
        Self {
            engine,
            world,
            base,
            torso,
            levers: engine.motion_levers(),
            resolution: resolution.max(1e-4),
            n: engine.arm_dof(),
        }
    }

    /// The same arm in another world (another head pose of the person).
    pub fn in_world(&self, world: &'a CollisionWorld) -> ArmSpace<'a> {
        ArmSpace { world, ..*self }
    }

    pub fn dof(&self) -> usize {
        self.n
    }

    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    pub fn levers(&self) -> &[f64; 7] {
        &self.levers
    }

    /// The bound on any point's travel (m) along the straight edge a → b.
    #[inline]
    pub fn point_travel(&self, a: &[f64; 7], b: &[f64; 7]) -> f64 {
        (0..self.n)
            .map(|k| self.levers[k] * (b[k] - a[k]).abs())
            .sum()
    }

    /// Number of checked states along a → b (at least 1: the far end).
    #[inline]
    pub fn steps(&self, a: &[f64; 7], b: &[f64; 7]) -> usize {
        let n = (self.point_travel(a, b) / self.resolution).ceil();
        if n.is_finite() {
            (n as usize).max(1)
        } else {
            usize::MAX
        }
    }

    /// Is the state within the limits and clear of the world and the robot itself?
    #[inline]
    pub fn state_free(&self, q: &[f64; 7]) -> bool {
        self.engine.within_limits(q)
            && !self
                .engine
                .solution_collides(self.world, &self.base, self.torso, q)
    }

    /// What the state touches, if anything: (robot link, what).
    pub fn state_hit(&self, q: &[f64; 7]) -> Option<(String, String)> {
        if !self.engine.within_limits(q) {
            return Some(("arm".into(), "a joint limit".into()));
        }
        self.engine
            .solution_hit(self.world, &self.base, self.torso, q)
    }

    /// Is the straight edge a → b free? `a` itself is taken as checked.
    pub fn edge_free(&self, a: &[f64; 7], b: &[f64; 7]) -> bool {
        self.first_blocked(a, b).is_none()
    }

    /// The first blocked state found along a → b (in the coarse-to-fine order), as its
    /// fraction along the edge.
    pub fn first_blocked(&self, a: &[f64; 7], b: &[f64; 7]) -> Option<f64> {
        let n = self.steps(a, b);
        if n == usize::MAX || !self.state_free(b) {
            return Some(1.0);
        }
        match self.engine.sweep_mask() {
            Some(mask) => self.first_blocked_swept(a, b, mask),
            None => self.first_blocked_states(a, b, n),
        }
    }

    /// Bisection with swept bounds (see the module docs): pieces of the edge, coarse to fine,
    /// each with the shapes not yet cleared over it.
    fn first_blocked_swept(&self, a: &[f64; 7], b: &[f64; 7], mask: u64) -> Option<f64> {
        let mut delta = [0.0f64; 7];
        for k in 0..self.n {
            delta[k] = (b[k] - a[k]).abs();
        }
        let mut pieces = std::collections::VecDeque::with_capacity(32);
        pieces.push_back((0.0f64, 1.0f64, mask));
        while let Some((s0, s1, open)) = pieces.pop_front() {
            let sm = 0.5 * (s0 + s1);
            let q = self.lerp(a, b, sm);
            // Each value stays within half the piece's change of its middle value.
            let half = delta.map(|d| 0.5 * (s1 - s0) * d);
            match self.engine.arm_sweep(
                self.world,
                &self.base,
                self.torso,
                &q,
                open,
                &half,
                self.resolution,
            ) {
                None => return Some(sm),
                Some(0) => {}
                Some(rest) => {
                    pieces.push_back((s0, sm, rest));
                    pieces.push_back((sm, s1, rest));
                }
            }
        }
        None
    }

    /// The state at fraction `s` along a → b.
    #[inline]
    fn lerp(&self, a: &[f64; 7], b: &[f64; 7], s: f64) -> [f64; 7] {
        let mut q = *a;
        for k in 0..self.n {
            q[k] = a[k] + s * (b[k] - a[k]);
        }
        q
    }

    /// Every one of the `n` evenly spaced states, coarse to fine (the far end is checked).
    fn first_blocked_states(&self, a: &[f64; 7], b: &[f64; 7], n: usize) -> Option<f64> {
        // Indices 1..n−1 by their lowest set bit, largest first: n/2, n/4 and 3n/4, ...
        let mut stride = 1usize << (usize::BITS - 1 - n.max(1).leading_zeros());
        while stride >= 1 {
            let mut i = stride;
            while i < n {
                let s = i as f64 / n as f64;
                if !self.state_free(&self.lerp(a, b, s)) {
                    return Some(s);
                }
                i += 2 * stride;
            }
            stride /= 2;
        }
        None
    }

    /// The first blocked place along a polyline of states (each consecutive pair a straight
    /// edge), with the guarantee of [`ArmSpace::first_blocked`]. Its swept bounds are taken
    /// over runs of states: the states are split in halves, and at a run's middle state a
    /// shape that, grown by the larger of the two halves' point travel, touches nothing is
    /// clear over the whole run; so a shape away from everything costs one check for the
    /// whole path, and only the shapes near something are checked state by state (and within
    /// an edge longer than the resolution). `path[0]` is taken as checked; the last state is
    /// checked exactly. Returns the edge's index and the fraction along it.
    pub fn first_blocked_along(&self, path: &[[f64; 7]]) -> Option<(usize, f64)> {
        let m = path.len();
        if m < 2 {
            return None;
        }
        if !self.state_free(&path[m - 1]) {
            return Some((m - 2, 1.0));
        }
        let Some(mask) = self.engine.sweep_mask() else {
            return (0..m - 1)
                .find_map(|i| self.first_blocked(&path[i], &path[i + 1]).map(|s| (i, s)));
        };
        // Per value, the cumulative change along the path.
        let mut cum: Vec<[f64; 7]> = Vec::with_capacity(m);
        cum.push([0.0; 7]);
        for w in path.windows(2) {
            let mut next = cum[cum.len() - 1];
            for k in 0..self.n {
                next[k] += (w[1][k] - w[0][k]).abs();
            }
            cum.push(next);
        }
        if !cum[m - 1].iter().all(|c| c.is_finite()) {
            return Some((0, 1.0));
        }
        // Runs of edges i..j whose end states are checked for the shapes still open.
        let mut runs = std::collections::VecDeque::with_capacity(16);
        runs.push_back((0usize, m - 1, mask));
        while let Some((i, j, open)) = runs.pop_front() {
            if j == i + 1 {
                if let Some(s) = self.first_blocked_swept(&path[i], &path[j], open) {
                    return Some((i, s));
                }
                continue;
            }
            let k = (i + j) / 2;
            // Each value stays within the larger half's change of its value at state k.
            let mut reach = [0.0f64; 7];
            for v in 0..self.n {
                reach[v] = (cum[k][v] - cum[i][v]).max(cum[j][v] - cum[k][v]);
            }
            match self.engine.arm_sweep(
                self.world, &self.base, self.torso, &path[k], open, &reach, 0.0,
            ) {
                None => return Some((k - 1, 1.0)),
                Some(0) => {}
                Some(rest) => {
                    runs.push_back((i, k, rest));
                    runs.push_back((k, j, rest));
                }
            }
        }
        None
    }

    /// [`ArmSpace::first_blocked`] with what blocks it: the robot link and what it touches at
    /// the blocked state found (coarse to fine, so not always the one nearest to `a`). As
    /// fast as [`ArmSpace::edge_free`] when the edge is free: for checks whose failure needs words.
    pub fn edge_block(&self, a: &[f64; 7], b: &[f64; 7]) -> Option<EdgeHit> {
        let at = self.first_blocked(a, b)?;
        Some(self.hit_at(a, b, at))
    }

    /// [`ArmSpace::first_blocked_along`] with what blocks it, as [`ArmSpace::edge_block`]:
    /// the edge's index and the hit.
    pub fn path_block(&self, path: &[[f64; 7]]) -> Option<(usize, EdgeHit)> {
        let (i, at) = self.first_blocked_along(path)?;
        Some((i, self.hit_at(&path[i], &path[i + 1], at)))
    }

    /// What the state at fraction `at` along a → b touches, in words.
    fn hit_at(&self, a: &[f64; 7], b: &[f64; 7], at: f64) -> EdgeHit {
        let q = self.lerp(a, b, at);
        let (link, what) = self
            .state_hit(&q)
            // A piece blocked by its sweep alone is checked exactly at its middle state, which
            // touches: this names the edge when even that cannot be said.
            .unwrap_or_else(|| ("arm".into(), "something along the way".into()));
        EdgeHit { at, link, what }
    }

    /// Where and on what a → b is blocked: the blocked state nearest to `a`, found by
    /// checking every state in order (for messages; slower than [`ArmSpace::edge_free`]).
    pub fn edge_hit(&self, a: &[f64; 7], b: &[f64; 7]) -> Option<EdgeHit> {
        self.edge_hit_ordered(a, b, false)
    }

    /// As [`ArmSpace::edge_hit`], the blocked state nearest to `b`: what stands in the way
    /// close to where the edge goes (a goal), not where it leaves.
    pub fn edge_hit_near_end(&self, a: &[f64; 7], b: &[f64; 7]) -> Option<EdgeHit> {
        self.edge_hit_ordered(a, b, true)
    }

    fn edge_hit_ordered(&self, a: &[f64; 7], b: &[f64; 7], from_end: bool) -> Option<EdgeHit> {
        let n = self.steps(a, b).min(1 << 20);
        for j in 1..=n {
            let i = if from_end { n - j + 1 } else { j };
            let s = i as f64 / n as f64;
            let mut q = *a;
            for k in 0..self.n {
                q[k] = a[k] + s * (b[k] - a[k]);
            }
            if let Some((link, what)) = self.state_hit(&q) {
                return Some(EdgeHit { at: s, link, what });
            }
        }
        None
    }
}

/// The joint travel Σ|Δq| (rad and m) of a straight edge.
#[inline]
pub fn joint_travel(a: &[f64; 7], b: &[f64; 7], n: usize) -> f64 {
    (0..n).map(|k| (b[k] - a[k]).abs()).sum()
}

/// `b` with each continuous value shifted by whole turns to lie within π of `a`'s: the
/// short way round.
#[inline]
pub fn nearest_turn(a: &[f64; 7], b: &[f64; 7], continuous: &[bool; 7], n: usize) -> [f64; 7] {
    let mut out = *b;
    for k in 0..n {
        if continuous[k] {
            let tau = std::f64::consts::TAU;
            out[k] = b[k] - ((b[k] - a[k]) / tau).round() * tau;
        }
    }
    out
}
