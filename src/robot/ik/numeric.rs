//! Numerical IK for any chain: damped least squares with seeded random restarts.
//!
//! Used as a cross-check of the analytic PR2 solver and for robots without one.

// Index loops read more clearly than zipped iterators in this small linear algebra.
#![allow(clippy::needless_range_loop)]

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::Pose;
use crate::robot::model::{Chain, RobotModel};
use crate::robot::{pose_distance, wrap_angle};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumericIkParams {
    /// Number of starts per solve (random, uniform within the limits).
    pub restarts: usize,
    /// Iterations per start.
    pub max_iters: usize,
    /// Convergence: position (m) and rotation (rad) error.
    pub tol_pos: f64,
    pub tol_rot: f64,
    /// Damping λ of (J Jᵀ + λ² I).
    pub damping: f64,
    /// Largest change of one joint in one iteration (rad or m).
    pub max_step: f64,
    /// Seed of the start sequence; every solve call replays the same sequence.
    pub seed: u64,
    /// Stop a start early when the error has not halved within this many iterations.
    pub patience: usize,
}

impl Default for NumericIkParams {
    fn default() -> Self {
        NumericIkParams {
            restarts: 16,
            max_iters: 150,
            tol_pos: 1e-11,
            tol_rot: 1e-11,
            damping: 1e-3,
            max_step: 0.3,
            seed: 7,
            patience: 40,
        }
    }
}

/// Two solutions closer than this (max over joints) are one.
const DUPLICATE_TOL: f64 = 1e-5;

/// Damped least squares IK of a chain's tip pose in the chain base frame.
pub struct NumericIk<'a> {
    model: &'a RobotModel,
    chain: Chain,
    ranges: Vec<(f64, f64)>,
    continuous: Vec<bool>,
    pub params: NumericIkParams,
}

impl<'a> NumericIk<'a> {
    pub fn new(model: &'a RobotModel, chain: Chain) -> NumericIk<'a> {
        let ranges = chain.ranges(model);
        let continuous = chain
            .joints
            .iter()
            .map(|&j| model.joints[j].limits.is_none())
            .collect();
        NumericIk {
            model,
            chain,
            ranges,
            continuous,
            params: NumericIkParams::default(),
        }
    }

    pub fn with_params(mut self, params: NumericIkParams) -> Self {
        self.params = params;
        self
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Every distinct solution found from `params.restarts` seeded starts.
    ///
    /// `fixed[k] = Some(v)` locks chain joint `k` at `v` (e.g. the torso); `fixed` may be
    /// empty (nothing locked). Returned vectors have one value per chain joint, locked ones
    /// included, continuous joints wrapped to (-π, π].
    pub fn solve(&self, target: &Pose, fixed: &[Option<f64>]) -> Vec<Vec<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.params.seed);
        let n = self.chain.dof();
        let mut out: Vec<Vec<f64>> = Vec::new();
        let mut q = vec![0.0; n];
        let mut jac = vec![[0.0; 6]; n];
        for _ in 0..self.params.restarts {
            self.random_start(&mut rng, fixed, &mut q);
            if self.descend(target, fixed, &mut q, &mut jac)
                && !out.iter().any(|o| self.near(o, &q))
            {
                out.push(q.clone());
            }
        }
        out
    }

    /// The first solution found (same seeded starts as [`NumericIk::solve`]), or `None`.
    pub fn solve_first(&self, target: &Pose, fixed: &[Option<f64>]) -> Option<Vec<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.params.seed);
        let n = self.chain.dof();
        let mut q = vec![0.0; n];
        let mut jac = vec![[0.0; 6]; n];
        for _ in 0..self.params.restarts {
            self.random_start(&mut rng, fixed, &mut q);
            if self.descend(target, fixed, &mut q, &mut jac) {
                return Some(q);
            }
        }
        None
    }

    fn random_start(&self, rng: &mut ChaCha8Rng, fixed: &[Option<f64>], q: &mut [f64]) {
        for (k, v) in q.iter_mut().enumerate() {
            *v = match fixed.get(k).copied().flatten() {
                Some(x) => x,
                None => {
                    let (lo, hi) = self.ranges[k];
                    if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    }
                }
            };
        }
    }

    /// One damped-least-squares descent from `q` (modified in place); true on convergence.
    pub fn descend(
        &self,
        target: &Pose,
        fixed: &[Option<f64>],
        q: &mut [f64],
        jac: &mut [[f64; 6]],
    ) -> bool {
        let n = self.chain.dof();
        let p = &self.params;
        let mut best = f64::INFINITY;
        let mut best_iter = 0;
        let mut dq = vec![0.0; n];
        for iter in 0..p.max_iters {
            let cur = self.chain.fk(self.model, q);
            let (ep, er) = pose_error(&cur, target);
            let (dp, dr) = (ep.length(), er.length());
            if dp < p.tol_pos && dr < p.tol_rot {
                for k in 0..n {
                    if self.continuous[k] {
                        q[k] = wrap_angle(q[k]);
                    }
                }
                let (dp, dr) = pose_distance(&self.chain.fk(self.model, q), target);
                return dp < 1e-9 && dr < 1e-9;
            }
            let e = dp + dr;
            if e < 0.5 * best {
                best = e;
                best_iter = iter;
            } else if iter - best_iter > p.patience {
                return false;
            }
            self.chain.jacobian(self.model, q, jac);
            for k in 0..n {
                if fixed.get(k).copied().flatten().is_some() {
                    jac[k] = [0.0; 6];
                }
            }
            // A = J Jᵀ + λ² I (6×6), solve A y = e, dq = Jᵀ y.
            let mut a = [[0.0; 6]; 6];
            for col in jac.iter().take(n) {
                for r in 0..6 {
                    for c in 0..6 {
                        a[r][c] += col[r] * col[c];
                    }
                }
            }
            for (r, row) in a.iter_mut().enumerate() {
                row[r] += p.damping * p.damping;
            }
            let rhs = [ep.x, ep.y, ep.z, er.x, er.y, er.z];
            let Some(y) = cholesky_solve(&a, &rhs) else {
                return false;
            };
            let mut largest: f64 = 0.0;
            for k in 0..n {
                dq[k] = (0..6).map(|r| jac[k][r] * y[r]).sum();
                largest = largest.max(dq[k].abs());
            }
            let scale = if largest > p.max_step {
                p.max_step / largest
            } else {
                1.0
            };
            for k in 0..n {
                let (lo, hi) = self.ranges[k];
                let v = q[k] + scale * dq[k];
                q[k] = if self.continuous[k] {
                    v
                } else {
                    v.clamp(lo, hi)
                };
            }
        }
        false
    }

    fn near(&self, a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).enumerate().all(|(k, (x, y))| {
            let d = if self.continuous[k] {
                wrap_angle(x - y)
            } else {
                x - y
            };
            d.abs() < DUPLICATE_TOL
        })
    }
}

/// Position error and rotation error (axis·angle, base frame) that take `cur` to `target`.
pub(in crate::robot) fn pose_error(cur: &Pose, target: &Pose) -> (DVec3, DVec3) {
    let ep = target.translation - cur.translation;
    let mut d = target.rotation * cur.rotation.conjugate();
    if d.w < 0.0 {
        d = -d;
    }
    let v = DVec3::new(d.x, d.y, d.z);
    let s = v.length();
    let er = if s < 1e-300 {
        v * 2.0
    } else {
        v * (2.0 * s.atan2(d.w) / s)
    };
    (ep, er)
}

/// Solves the symmetric positive definite 6×6 system `a x = b`.
pub(in crate::robot) fn cholesky_solve(a: &[[f64; 6]; 6], b: &[f64; 6]) -> Option<[f64; 6]> {
    let mut l = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; 6];
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        let mut s = y[i];
        for k in i + 1..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    Some(x)
}
