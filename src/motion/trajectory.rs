//! Time along a joint path: each straight piece takes as long as its slowest joint needs at
//! its velocity limit times a speed scale; the motion as written to result files.

use serde::{Deserialize, Serialize};

use super::sequence::Leg;

/// One point of a trajectory: arm values (the result's `arm_joints` order) and the time from
/// the start (s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    pub positions: Vec<f64>,
    pub time: f64,
}

/// A configuration's arm motion through its goals, as written to a result's `motions`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigMotion {
    /// Index into the result's `configs`.
    pub config: usize,
    /// The robot's arm values, in the order of `positions`.
    pub joint_names: Vec<String>,
    /// The speed scale applied to the velocity limits.
    pub speed: f64,
    pub points: Vec<TrajectoryPoint>,
    /// Ready → goals → ready, one leg per goal the configuration serves and one back.
    pub legs: Vec<Leg>,
    /// Every leg has a motion.
    pub complete: bool,
    /// Σ|Δq| over the whole motion (rad and m).
    pub travel: f64,
    /// Duration (s).
    pub duration: f64,
}

impl ConfigMotion {
    /// The goals with a motion to them.
    pub fn goals_with_motion(&self) -> Vec<usize> {
        self.legs
            .iter()
            .filter(|l| l.ok)
            .filter_map(|l| l.to_goal)
            .collect()
    }

    /// The leg into goal `g`, if this motion serves it.
    pub fn leg_to(&self, g: usize) -> Option<&Leg> {
        self.legs.iter().find(|l| l.to_goal == Some(g))
    }

    /// Time (s) of waypoint `i`.
    pub fn time_at(&self, i: usize) -> f64 {
        self.points.get(i).map_or(0.0, |p| p.time)
    }

    /// Arm values at time `t` (linear between points; clamped to the ends).
    pub fn positions_at(&self, t: f64) -> Vec<f64> {
        let Some(first) = self.points.first() else {
            return Vec::new();
        };
        if t <= first.time {
            return first.positions.clone();
        }
        for w in self.points.windows(2) {
            if t <= w[1].time {
                let span = w[1].time - w[0].time;
                let s = if span > 0.0 {
                    (t - w[0].time) / span
                } else {
                    1.0
                };
                return w[0]
                    .positions
                    .iter()
                    .zip(&w[1].positions)
                    .map(|(a, b)| a + s * (b - a))
                    .collect();
            }
        }
        self.points
            .last()
            .map_or_else(Vec::new, |p| p.positions.clone())
    }
}

/// Times of the waypoints of `path` (first at 0): a piece lasts max_k |Δq_k| / (v_k · speed).
pub fn waypoint_times(path: &[[f64; 7]], n: usize, velocity: &[f64; 7], speed: f64) -> Vec<f64> {
    let mut t = 0.0;
    let mut out = Vec::with_capacity(path.len());
    out.push(0.0);
    for w in path.windows(2) {
        let dt = (0..n)
            .map(|k| (w[1][k] - w[0][k]).abs() / (velocity[k] * speed))
            .fold(0.0, f64::max);
        t += dt;
        out.push(t);
    }
    out
}
