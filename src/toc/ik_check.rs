//! The IK round trip of a robot: seeded random arm vectors within the limits, their tool
//! poses by forward kinematics, solved back. It is both the per-robot test and `bench ik
//! --robot`: how often the original comes back, the worst pose error of any returned
//! solution, whether every solution is within the limits, and the speed.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::geometry::Pose;
use crate::robot::{ArmSolver, pose_distance, wrap_angle};
use crate::world::Engine;

/// Solves a pose with the sampled joint at a given value.
type SolveAt<'a> = dyn Fn(f64, &mut Vec<[f64; 7]>) + 'a;

/// Solves a pose at a torso value into a buffer; returns the count.
type SolveSet<'a> = dyn Fn(&Pose, f64, &mut Vec<[f64; 7]>) -> usize + 'a;

/// One configuration's round trip.
struct Case {
    solved: bool,
    found: bool,
    within_step: bool,
    worst_position: f64,
    worst_rotation: f64,
    inside: bool,
}

/// Largest difference of any arm value between two solutions.
type Distance<'a> = dyn Fn(&[f64; 7], &[f64; 7]) -> f64 + 'a;

/// What a round trip measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RoundTrip {
    pub poses: usize,
    /// Poses with at least one solution.
    pub solved: usize,
    /// Poses whose original arm vector is among the solutions (within `match_tol`); for
    /// sampled solvers, among the solutions at the original's own sample.
    pub original_found: usize,
    /// Sampled solvers: poses whose original, carried by its self-motion (the pose held, the
    /// sampled joint moved by at most one step), lands on a returned solution. What "the
    /// original back within the sampling step" means; for exact solvers it equals
    /// `original_found`.
    pub original_within_step: usize,
    pub match_tol: f64,
    /// Worst position (m) and rotation (rad) error of any returned solution.
    pub worst_position: f64,
    pub worst_rotation: f64,
    /// Every returned solution within the joint limits.
    pub all_within_limits: bool,
    pub mean_solutions: f64,
    /// Poses per second on one thread (solve only; the better of two runs).
    pub poses_per_second: f64,
    /// The same for the sets scoring uses ([`Engine::solve`]: a sampled 7R arm's grid
    /// samples without the folds [`Engine::solve_complete`] adds).
    pub scoring_mean_solutions: f64,
    pub scoring_poses_per_second: f64,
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
    // One thread, complete sets (what is checked) and the sets scoring uses.
    let timed = |solve: &SolveSet<'_>| {
        let mut buf = Vec::with_capacity(64);
        let start = Instant::now();
        let total: usize = targets.iter().map(|(p, t)| solve(p, *t, &mut buf)).sum();
        let rate = n as f64 / start.elapsed().as_secs_f64().max(1e-9);
        (rate, total as f64 / n.max(1) as f64)
    };
    // Interleaved, best of two: this machine's speed wanders by tens of per cent.
    let complete = |p: &Pose, t, b: &mut _| engine.solve_complete(p, t, step, b);
    let scoring = |p: &Pose, t, b: &mut _| engine.solve(p, t, step, b);
    let (c1, s1, c2, s2) = (
        timed(&complete),
        timed(&scoring),
        timed(&complete),
        timed(&scoring),
    );
    let best = |a: (f64, f64), b: (f64, f64)| (a.0.max(b.0), a.1);
    let (poses_per_second, mean_solutions) = best(c1, c2);
    let (scoring_poses_per_second, scoring_mean_solutions) = best(s1, s2);
    let tol = match_tolerance(engine);
    // Largest difference of any arm value (angles wrapped).
    let distance = |a: &[f64; 7], b: &[f64; 7]| {
        (0..dof)
            .map(|k| {
                let d = a[k] - b[k];
                if continuous[k] || !engine.spec.arm.values[k].prismatic {
                    wrap_angle(d).abs()
                } else {
                    d.abs()
                }
            })
            .fold(0.0, f64::max)
    };
    let same = |a: &[f64; 7], b: &[f64; 7]| distance(a, b) <= tol;
    let per_case: Vec<Case> = cases
        .par_iter()
        .zip(&targets)
        .map(|((q, t), (target, _))| {
            let mut sols = Vec::new();
            engine.solve_complete(target, *t, step, &mut sols);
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
            // when its own sample is solved (the step decides only which samples are tried),
            // and, within the step, when its self-motion reaches a returned solution.
            let sampled: Option<(usize, Box<SolveAt<'_>>)> = match &engine.spec.solver {
                ArmSolver::Pr2 { ik, .. } => Some((
                    0,
                    Box::new(move |v, out| {
                        ik.solve_with_free(target, *t, v, out);
                    }),
                )),
                ArmSolver::Sampled7(ik) => Some((
                    6,
                    Box::new(move |v, out| {
                        ik.solve_at(target, *t, v, out);
                    }),
                )),
                ArmSolver::Sampled7Any(ik) => Some((
                    ik.locked,
                    Box::new(move |v, out| {
                        ik.solve_at(target, *t, v, out);
                    }),
                )),
                _ => None,
            };
            let (found, within_step) = match &sampled {
                Some((j, at)) => {
                    let mut own = Vec::new();
                    at(q[*j], &mut own);
                    let found = own.iter().any(|s| same(s, q));
                    let within = found
                        && carried_onto_a_solution(q, *j, step, &sols, at.as_ref(), &distance, tol);
                    (found, within)
                }
                None => {
                    let found = sols.iter().any(|s| same(s, q));
                    (found, found)
                }
            };
            Case {
                solved: !sols.is_empty(),
                found,
                within_step,
                worst_position: wp,
                worst_rotation: wr,
                inside,
            }
        })
        .collect();
    RoundTrip {
        poses: n,
        solved: per_case.iter().filter(|c| c.solved).count(),
        original_found: per_case.iter().filter(|c| c.found).count(),
        original_within_step: per_case.iter().filter(|c| c.within_step).count(),
        match_tol: tol,
        worst_position: per_case
            .iter()
            .map(|c| c.worst_position)
            .fold(0.0, f64::max),
        worst_rotation: per_case
            .iter()
            .map(|c| c.worst_rotation)
            .fold(0.0, f64::max),
        all_within_limits: per_case.iter().all(|c| c.inside),
        mean_solutions,
        poses_per_second,
        scoring_mean_solutions,
        scoring_poses_per_second,
    }
}

/// Whether the self-motion of `q` (the pose held, joint `j` moved by at most `step` either
/// way) passes through one of `sols`: tracks it from `q` in small substeps, each solved at the
/// substep's value by `at` and matched to the nearest solution, through the sampled values of
/// `sols` in order of distance, on each side until the branch ends; "through" means within
/// `tol` by `distance`.
fn carried_onto_a_solution(
    q: &[f64; 7],
    j: usize,
    step: f64,
    sols: &[[f64; 7]],
    at: &SolveAt<'_>,
    distance: &Distance<'_>,
    tol: f64,
) -> bool {
    let mut buf = Vec::new();
    for side in [1.0, -1.0] {
        let mut values: Vec<f64> = sols
            .iter()
            .map(|s| s[j])
            .filter(|v| {
                let d = (v - q[j]) * side;
                d >= 0.0 && d <= step + 1e-12
            })
            .collect();
        values.sort_by(|a, b| ((a - q[j]) * side).total_cmp(&((b - q[j]) * side)));
        values.dedup();
        let mut cur = *q;
        for v in values {
            match carry(&cur, j, v, at, distance, &mut buf) {
                Some(c) => cur = c,
                None => break,
            }
            if sols.iter().any(|s| distance(s, &cur) <= tol) {
                return true;
            }
        }
    }
    false
}

/// Longest substep (rad) of the self-motion tracking in [`carry`].
const TRACK_MAX_SUBSTEP: f64 = 0.004;

/// Shortest substep: where the branch still jumps at this resolution it has turned back (a fold
/// of the sampled joint's parametrisation) or ended.
const TRACK_MIN_SUBSTEP: f64 = 1e-9;

/// Largest change of any joint (rad or m) accepted between two tracked substeps.
const TRACK_MAX_JUMP: f64 = 0.02;

/// The configuration `q` becomes when joint `j` moves to `to` while the pose is held: follows
/// the branch in substeps, halved where the nearest solution jumps and doubled again where it
/// does not; `None` when the branch ends first.
fn carry(
    q: &[f64; 7],
    j: usize,
    to: f64,
    at: &SolveAt<'_>,
    distance: &Distance<'_>,
    sols: &mut Vec<[f64; 7]>,
) -> Option<[f64; 7]> {
    let dir = (to - q[j]).signum();
    let mut cur = *q;
    let mut v = q[j];
    let mut h = TRACK_MAX_SUBSTEP;
    while (to - v) * dir > 0.0 {
        let next_v = if (to - v) * dir <= h { to } else { v + dir * h };
        at(next_v, sols);
        let best = sols
            .iter()
            .map(|s| (distance(s, &cur), *s))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match best {
            Some((d, s)) if d <= TRACK_MAX_JUMP => {
                cur = s;
                v = next_v;
                h = (h * 2.0).min(TRACK_MAX_SUBSTEP);
            }
            _ => {
                h *= 0.5;
                if h < TRACK_MIN_SUBSTEP {
                    return None;
                }
            }
        }
    }
    Some(cur)
}
