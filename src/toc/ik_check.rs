//! The IK round trip of a robot: seeded random arm vectors within the limits, their tool
//! poses by forward kinematics, solved back. It is both the per-robot test and `bench ik
//! --robot`: how often the original comes back, the worst pose error of any returned
//! solution, whether every solution is within the limits, and the speed.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::scoring::Engine;
use crate::robot::{ArmSolver, pose_distance, wrap_angle};

/// What a round trip measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RoundTrip {
    pub poses: usize,
    /// Poses with at least one solution.
    pub solved: usize,
    /// Poses whose original arm vector is among the solutions (within `match_tol`); for
    /// sampled solvers, among the solutions at the original's own sample.
    pub original_found: usize,
    pub match_tol: f64,
    /// Worst position (m) and rotation (rad) error of any returned solution.
    pub worst_position: f64,
    pub worst_rotation: f64,
    /// Every returned solution within the joint limits.
    pub all_within_limits: bool,
    pub mean_solutions: f64,
    /// Poses per second on one thread (solve only).
    pub poses_per_second: f64,
}

/// How close a solution must be to the original to count as it: 1e-6 for the exact solvers
/// (the PR2's with its sampled pan at the original's value), 1e-4 for the numerical one.
pub fn match_tolerance(engine: &Engine) -> f64 {
    match engine.spec.solver {
        ArmSolver::Pr2 { .. }
        | ArmSolver::ClosedForm(_)
        | ArmSolver::Sampled7(_)
        | ArmSolver::CartesianWrist(_)
        | ArmSolver::Sampled7Any(_) => 1e-6,
        ArmSolver::Numerical => 1e-4,
    }
}

/// The round trip over `n` seeded configurations (torso uniform in its range), solved on one
/// thread for the speed figure, checked in parallel.
pub fn round_trip(engine: &Engine, n: usize, seed: u64, step: f64) -> RoundTrip {
    let dof = engine.arm_dof();
    let limits = engine.spec.arm.limits();
    let continuous = engine.spec.arm.is_continuous();
    let (tlo, thi) = engine.spec.arm.torso_limits();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cases: Vec<([f64; 7], f64)> = (0..n)
        .map(|_| {
            let mut q = [0.0; 7];
            for k in 0..dof {
                let (lo, hi) = limits[k];
                q[k] = if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                };
            }
            let t = if thi > tlo {
                rng.random_range(tlo..=thi)
            } else {
                tlo
            };
            (q, t)
        })
        .collect();
    // The solver's frame: the PR2's base_link, else the root.
    let to_ik = engine.ik_offset().inverse();
    let targets: Vec<_> = cases
        .iter()
        .map(|(q, t)| {
            let root = engine.spec.arm.fk(q, *t);
            (to_ik.mul_pose(&root), *t)
        })
        .collect();
    let mut buf = Vec::with_capacity(64);
    let start = Instant::now();
    let mut total = 0usize;
    for (target, t) in &targets {
        total += engine.solve(target, *t, step, &mut buf);
    }
    let seconds = start.elapsed().as_secs_f64().max(1e-9);
    let tol = match_tolerance(engine);
    let same = |a: &[f64; 7], b: &[f64; 7]| {
        (0..dof).all(|k| {
            let d = a[k] - b[k];
            let d = if continuous[k] || !engine.spec.arm.values[k].prismatic {
                wrap_angle(d)
            } else {
                d
            };
            d.abs() <= tol
        })
    };
    let per_case: Vec<(bool, bool, f64, f64, bool)> = cases
        .par_iter()
        .zip(&targets)
        .map(|((q, t), (target, _))| {
            let mut sols = Vec::new();
            engine.solve(target, *t, step, &mut sols);
            let mut wp: f64 = 0.0;
            let mut wr: f64 = 0.0;
            let mut inside = true;
            for s in &sols {
                let (dp, dr) = pose_distance(&engine.fk(s, *t), target);
                wp = wp.max(dp);
                wr = wr.max(dr);
                inside &= engine.spec.arm.within_limits(s);
            }
            // Sampled solvers (the PR2's pan, a 7R arm's last joint): the original comes back
            // when its own sample is solved (the step decides only which samples are tried).
            let found = match &engine.spec.solver {
                ArmSolver::Pr2 { ik, .. } => {
                    let mut at = Vec::new();
                    ik.solve_with_free(target, *t, q[0], &mut at);
                    at.iter().any(|s| same(s, q))
                }
                ArmSolver::Sampled7(ik) => {
                    let mut at = Vec::new();
                    ik.solve_at(target, *t, q[6], &mut at);
                    at.iter().any(|s| same(s, q))
                }
                ArmSolver::Sampled7Any(ik) => {
                    let mut at = Vec::new();
                    ik.solve_at(target, *t, q[ik.locked], &mut at);
                    at.iter().any(|s| same(s, q))
                }
                _ => sols.iter().any(|s| same(s, q)),
            };
            (!sols.is_empty(), found, wp, wr, inside)
        })
        .collect();
    RoundTrip {
        poses: n,
        solved: per_case.iter().filter(|c| c.0).count(),
        original_found: per_case.iter().filter(|c| c.1).count(),
        match_tol: tol,
        worst_position: per_case.iter().map(|c| c.2).fold(0.0, f64::max),
        worst_rotation: per_case.iter().map(|c| c.3).fold(0.0, f64::max),
        all_within_limits: per_case.iter().all(|c| c.4),
        mean_solutions: total as f64 / n.max(1) as f64,
        poses_per_second: n as f64 / seconds,
    }
}
