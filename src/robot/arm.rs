//! The arm of any robot profile: the values the IK solves per goal (URDF joints, groups of
//! joints moved together, the base's own travel and turn), their forward kinematics and
//! Jacobian, and a seeded multi-start numerical IK that returns every distinct solution it
//! finds within the joint limits.
//!
//! An arm vector is `[f64; 7]`: value `k` of the profile's `arm` list, unused slots 0. The
//! frame is the robot's root link (the frame the configuration places), at torso value `t`.
//! Everything here is allocation-free once the caller's output buffer has capacity.

// Index loops read more clearly than zipped iterators in this small linear algebra.
#![allow(clippy::needless_range_loop)]

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::ik::numeric::{cholesky_solve, pose_error};
use super::model::{JointKind, RobotModel};
use super::profile::{ArmJoint, MAX_ARM_VALUES, RobotProfile};
use super::{RobotError, wrap_angle};
use crate::geometry::Pose;

/// An arm vector: one value per entry of the profile's `arm`, unused slots 0.
pub type ArmQ = [f64; MAX_ARM_VALUES];
const _: () = assert!(MAX_ARM_VALUES == 7);

/// Most motion steps (URDF joints plus the base's travel and turn) on one arm chain.
const MAX_STEPS: usize = 16;

/// Where a step's value comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// `share` × arm value `slot`.
    Slot(usize, f64),
    /// The configuration's torso value.
    Torso,
    /// A constant (parked joints on the chain).
    Fixed(f64),
}

/// One motion on the chain: the constant transform before it, then a rotation about or a
/// translation along `axis`.
#[derive(Debug, Clone, Copy)]
struct Step {
    pre: Pose,
    axis: DVec3,
    prismatic: bool,
    source: Source,
}

impl Step {
    #[inline]
    fn motion(&self, v: f64) -> Pose {
        super::axis_motion(self.axis, self.prismatic, v)
    }

    #[inline]
    fn value(&self, q: &ArmQ, torso: f64) -> f64 {
        match self.source {
            Source::Slot(k, share) => q[k] * share,
            Source::Torso => torso,
            Source::Fixed(v) => v,
        }
    }
}

/// What one arm value is.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmValue {
    /// The URDF joint's name, the group's name, or `base_travel` / `base_turn`.
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    /// Revolute without limits (wrapped into (−π, π]).
    pub continuous: bool,
    pub prismatic: bool,
    /// The URDF joints it drives, with the share of the value each gets (empty for the
    /// base's travel and turn).
    pub joints: Vec<(String, f64)>,
}

/// Settings of the numerical IK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainIkParams {
    /// Seeded starts per solve; every distinct converged one is a solution.
    pub restarts: usize,
    pub max_iters: usize,
    /// Give a start up when its error has not halved in this many iterations.
    pub patience: usize,
    pub damping: f64,
    /// Largest change of one value per iteration (rad or m).
    pub max_step: f64,
    pub seed: u64,
}

impl Default for ChainIkParams {
    fn default() -> Self {
        ChainIkParams {
            restarts: 10,
            max_iters: 80,
            patience: 10,
            damping: 1e-3,
            max_step: 0.35,
            seed: 11,
        }
    }
}

/// Converged solutions are checked against the target to this (m, rad).
pub const NUMERIC_TOLERANCE: f64 = 1e-9;
/// Two solutions closer than this in every value are one.
const DUPLICATE_TOL: f64 = 1e-5;

/// The arm of a profile (module docs).
#[derive(Debug, Clone)]
pub struct ArmChain {
    steps: [Step; MAX_STEPS],
    n_steps: usize,
    /// Last movable step → tool frame.
    tail: Pose,
    pub values: Vec<ArmValue>,
    n: usize,
    limits: [(f64, f64); MAX_ARM_VALUES],
    continuous: [bool; MAX_ARM_VALUES],
    /// The first arm value's axis point at torso 0 (root frame) and a bound on the distance
    /// from it to the tool, for a quick "out of reach" answer and the search's heuristic.
    shoulder: DVec3,
    reach: f64,
    /// Planar travel the base's own motion adds to the reach (m).
    base_slack: f64,
    /// Number of leading values that move the base (travel, turn).
    base_values: usize,
    torso_step: Option<usize>,
    torso_limits: (f64, f64),
    starts: Vec<ArmQ>,
    pub params: ChainIkParams,
}

fn unsupported(model: &RobotModel, message: String) -> RobotError {
    RobotError::Unsupported {
        robot: model.name.clone(),
        message,
    }
}

impl ArmChain {
    /// Reads the profile's arm from the model: `root` → `tip_link`, its tool offset, the
    /// torso joint (`torso`, the configuration's value) and the parked joints.
    pub fn new(
        model: &RobotModel,
        profile: &RobotProfile,
        root: &str,
        torso: Option<&str>,
        tool: Pose,
    ) -> Result<ArmChain, RobotError> {
        let chain = model.chain(root, &profile.tip_link)?;
        let on_path = |name: &str| {
            chain
                .path()
                .iter()
                .position(|&j| model.joints[j].name == name)
        };
        // Which step each URDF joint on the path is.
        let mut sources: Vec<(usize, Source)> = Vec::new();
        let mut values: Vec<ArmValue> = Vec::new();
        let mut base_values = 0;
        let mut base_slack = 0.0;
        for (slot, a) in profile.arm.iter().enumerate() {
            let joint_value = |name: &str| -> Result<(usize, &super::Joint), RobotError> {
                let pos = on_path(name).ok_or_else(|| {
                    let why = if model.joint_index(name).is_some() {
                        format!("is not on the chain {root} → {}", profile.tip_link)
                    } else {
                        "does not exist".to_string()
                    };
                    unsupported(model, format!("arm joint '{name}' {why}"))
                })?;
                let joint = &model.joints[chain.path()[pos]];
                if !joint.kind.is_movable() {
                    return Err(unsupported(model, format!("arm joint '{name}' is fixed")));
                }
                Ok((pos, joint))
            };
            match a {
                ArmJoint::BaseTravel(r) => {
                    base_values += 1;
                    base_slack += r[0].abs().max(r[1].abs());
                    values.push(ArmValue {
                        name: "base_travel".into(),
                        lower: r[0],
                        upper: r[1],
                        continuous: false,
                        prismatic: true,
                        joints: vec![],
                    });
                }
                ArmJoint::BaseTurn(r) => {
                    base_values += 1;
                    values.push(ArmValue {
                        name: "base_turn".into(),
                        lower: r[0].to_radians(),
                        upper: r[1].to_radians(),
                        continuous: false,
                        prismatic: false,
                        joints: vec![],
                    });
                }
                ArmJoint::Joint(name) => {
                    let (pos, joint) = joint_value(name)?;
                    let (lo, hi) = joint.range();
                    sources.push((pos, Source::Slot(slot, 1.0)));
                    values.push(ArmValue {
                        name: name.clone(),
                        lower: lo,
                        upper: hi,
                        continuous: joint.kind == JointKind::Continuous,
                        prismatic: joint.kind == JointKind::Prismatic,
                        joints: vec![(name.clone(), 1.0)],
                    });
                }
                ArmJoint::Group(group, names) => {
                    let share = 1.0 / names.len() as f64;
                    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
                    let mut prismatic = None;
                    for name in names {
                        let (pos, joint) = joint_value(name)?;
                        let p = joint.kind == JointKind::Prismatic;
                        if *prismatic.get_or_insert(p) != p || joint.kind == JointKind::Continuous {
                            return Err(unsupported(
                                model,
                                format!(
                                    "group '{group}': its joints must all be prismatic or all revolute with limits"
                                ),
                            ));
                        }
                        let (l, h) = joint.range();
                        lo = lo.max(l / share);
                        hi = hi.min(h / share);
                        sources.push((pos, Source::Slot(slot, share)));
                    }
                    if lo > hi {
                        return Err(unsupported(
                            model,
                            format!("group '{group}': its joints' limits do not overlap"),
                        ));
                    }
                    values.push(ArmValue {
                        name: group.clone(),
                        lower: lo,
                        upper: hi,
                        continuous: false,
                        prismatic: prismatic.unwrap_or(false),
                        joints: names.iter().map(|n| (n.clone(), share)).collect(),
                    });
                }
            }
        }
        let mut torso_limits = (0.0, 0.0);
        if let Some(t) = torso {
            let pos = on_path(t).ok_or_else(|| {
                unsupported(
                    model,
                    format!(
                        "torso joint '{t}' is not on the chain {root} → {}",
                        profile.tip_link
                    ),
                )
            })?;
            let joint = &model.joints[chain.path()[pos]];
            if joint.kind != JointKind::Prismatic {
                return Err(unsupported(
                    model,
                    format!("torso joint '{t}' must be prismatic"),
                ));
            }
            if sources.iter().any(|(p, _)| *p == pos) {
                return Err(unsupported(
                    model,
                    format!("torso joint '{t}' is also an arm joint"),
                ));
            }
            torso_limits = joint.range();
            sources.push((pos, Source::Torso));
        }
        for (i, (p, _)) in sources.iter().enumerate() {
            if sources[..i].iter().any(|(q, _)| q == p) {
                let name = &model.joints[chain.path()[*p]].name;
                return Err(unsupported(
                    model,
                    format!("joint '{name}' is listed twice"),
                ));
            }
        }
        // The steps: base travel and turn at the root, then the path with fixed transforms
        // folded into the next movable joint and parked joints into constants.
        let mut steps = Vec::new();
        for v in &values[..base_values] {
            steps.push(Step {
                pre: Pose::IDENTITY,
                axis: if v.prismatic { DVec3::X } else { DVec3::Z },
                prismatic: v.prismatic,
                source: Source::Slot(steps.len(), 1.0),
            });
        }
        let mut pre = Pose::IDENTITY;
        for (pos, &j) in chain.path().iter().enumerate() {
            let joint = &model.joints[j];
            pre = pre.mul_pose(&joint.origin);
            if !joint.kind.is_movable() {
                continue;
            }
            let source = match sources.iter().find(|(p, _)| *p == pos) {
                Some((_, s)) => *s,
                None => {
                    let parked = profile
                        .parked
                        .iter()
                        .find(|(n, _)| *n == joint.name)
                        .map_or(0.0, |(_, v)| *v);
                    let (lo, hi) = joint.range();
                    Source::Fixed(parked.clamp(lo, hi))
                }
            };
            steps.push(Step {
                pre,
                axis: joint.axis,
                prismatic: joint.kind == JointKind::Prismatic,
                source,
            });
            pre = Pose::IDENTITY;
        }
        if steps.len() > MAX_STEPS {
            return Err(unsupported(
                model,
                format!(
                    "the chain has {} movable joints; at most {MAX_STEPS} are supported",
                    steps.len()
                ),
            ));
        }
        let n_steps = steps.len();
        let torso_step = steps.iter().position(|s| s.source == Source::Torso);
        let mut arr = [Step {
            pre: Pose::IDENTITY,
            axis: DVec3::Z,
            prismatic: false,
            source: Source::Fixed(0.0),
        }; MAX_STEPS];
        arr[..n_steps].copy_from_slice(&steps);
        let n = values.len();
        let mut limits = [(0.0, 0.0); MAX_ARM_VALUES];
        let mut continuous = [false; MAX_ARM_VALUES];
        for (k, v) in values.iter().enumerate() {
            limits[k] = if v.continuous {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (v.lower, v.upper)
            };
            continuous[k] = v.continuous;
        }
        let mut arm = ArmChain {
            steps: arr,
            n_steps,
            tail: pre.mul_pose(&tool),
            values,
            n,
            limits,
            continuous,
            shoulder: DVec3::ZERO,
            reach: f64::INFINITY,
            base_slack,
            base_values,
            torso_step,
            torso_limits,
            starts: Vec::new(),
            params: ChainIkParams::default(),
        };
        arm.measure_reach();
        arm.reseed(ChainIkParams::default());
        Ok(arm)
    }

    /// Sets the IK settings and draws the seeded starts.
    pub fn reseed(&mut self, params: ChainIkParams) {
        self.params = params;
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        self.starts = (0..params.restarts)
            .map(|i| {
                let mut q = [0.0; MAX_ARM_VALUES];
                for k in 0..self.n {
                    let (lo, hi) = self.limits[k];
                    q[k] = if i == 0 {
                        0.5 * (lo + hi)
                    } else if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    };
                }
                q
            })
            .collect();
    }

    /// The shoulder point and a bound on the reach from it, from sampled configurations
    /// (the largest distance seen, with 10 % to spare) at the lowest and highest torso.
    fn measure_reach(&mut self) {
        let first = (0..self.n_steps)
            .find(|&s| matches!(self.steps[s].source, Source::Slot(k, _) if k >= self.base_values))
            .unwrap_or(0);
        let mut t = Pose::IDENTITY;
        let zero = [0.0; MAX_ARM_VALUES];
        for s in &self.steps[..first] {
            t = t
                .mul_pose(&s.pre)
                .mul_pose(&s.motion(s.value(&zero, self.torso_limits.0)));
        }
        self.shoulder = t.mul_pose(&self.steps[first].pre).translation;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut far: f64 = 0.0;
        for i in 0..2000 {
            let mut q = [0.0; MAX_ARM_VALUES];
            for k in self.base_values..self.n {
                let (lo, hi) = self.limits[k];
                q[k] = if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                };
            }
            let torso = if i % 2 == 0 {
                self.torso_limits.0
            } else {
                self.torso_limits.1
            };
            let lift = torso - self.torso_limits.0;
            let d = (self.fk(&q, torso).translation - self.shoulder).length() - lift.abs();
            far = far.max(d);
        }
        self.reach = 1.1 * far + 0.05;
    }

    /// Number of arm values.
    pub fn dof(&self) -> usize {
        self.n
    }

    pub fn limits(&self) -> [(f64, f64); MAX_ARM_VALUES] {
        self.limits
    }

    pub fn is_continuous(&self) -> [bool; MAX_ARM_VALUES] {
        self.continuous
    }

    pub fn torso_limits(&self) -> (f64, f64) {
        self.torso_limits
    }

    /// Values that move the base (travel, turn), first in the arm vector.
    pub fn base_values(&self) -> usize {
        self.base_values
    }

    /// How far (m) the base's own travel may carry the arm.
    pub fn base_slack(&self) -> f64 {
        self.base_slack
    }

    /// The base's own motion in an arm vector: root → moved root.
    pub fn base_motion(&self, q: &ArmQ) -> Pose {
        let mut t = Pose::IDENTITY;
        for s in &self.steps[..self.base_values] {
            t = t.mul_pose(&s.motion(
                q[match s.source {
                    Source::Slot(k, _) => k,
                    _ => 0,
                }],
            ));
        }
        t
    }

    /// The shoulder (first arm joint) in the root frame at this torso value, and the reach
    /// from it (the base's own travel not included).
    pub fn shoulder(&self, torso: f64) -> (DVec3, f64) {
        let lift = match self.torso_step {
            Some(s) => {
                self.steps[s].pre.rotation * self.steps[s].axis * (torso - self.torso_limits.0)
            }
            None => DVec3::ZERO,
        };
        (self.shoulder + lift, self.reach)
    }

    /// Tool pose in the root frame.
    pub fn fk(&self, q: &ArmQ, torso: f64) -> Pose {
        let mut t = Pose::IDENTITY;
        for s in &self.steps[..self.n_steps] {
            t = t.mul_pose(&s.pre).mul_pose(&s.motion(s.value(q, torso)));
        }
        t.mul_pose(&self.tail)
    }

    /// Tool pose and the 6×7 geometric Jacobian in the root frame, one column per arm value
    /// (rows vx, vy, vz, wx, wy, wz; unused columns 0).
    pub fn fk_jacobian(&self, q: &ArmQ, torso: f64) -> (Pose, [[f64; MAX_ARM_VALUES]; 6]) {
        let mut axes = [(DVec3::ZERO, DVec3::ZERO, false, 0usize, 0.0); MAX_STEPS];
        let mut m = 0;
        let mut t = Pose::IDENTITY;
        for s in &self.steps[..self.n_steps] {
            t = t.mul_pose(&s.pre);
            if let Source::Slot(k, share) = s.source {
                axes[m] = (t.translation, t.rotation * s.axis, s.prismatic, k, share);
                m += 1;
            }
            t = t.mul_pose(&s.motion(s.value(q, torso)));
        }
        let tool = t.mul_pose(&self.tail);
        let mut j = [[0.0; MAX_ARM_VALUES]; 6];
        for &(p, z, prismatic, k, share) in &axes[..m] {
            let (v, w) = if prismatic {
                (z, DVec3::ZERO)
            } else {
                (z.cross(tool.translation - p), z)
            };
            let col = [v.x, v.y, v.z, w.x, w.y, w.z];
            for r in 0..6 {
                j[r][k] += share * col[r];
            }
        }
        (tool, j)
    }

    /// The Jacobian alone (see [`ArmChain::fk_jacobian`]).
    pub fn jacobian(&self, q: &ArmQ, torso: f64) -> [[f64; MAX_ARM_VALUES]; 6] {
        self.fk_jacobian(q, torso).1
    }

    /// Is `q` within the limits (continuous values anywhere)?
    pub fn within_limits(&self, q: &ArmQ) -> bool {
        (0..self.n).all(|k| {
            self.continuous[k]
                || (q[k] >= self.limits[k].0 - 1e-12 && q[k] <= self.limits[k].1 + 1e-12)
        })
    }

    /// Every distinct solution the seeded starts converge to, for the tool pose `target`
    /// (root frame) at torso value `torso`: each within the limits and within
    /// [`NUMERIC_TOLERANCE`] of the target. `out` is cleared; no allocation once it has
    /// capacity. Returns the number of solutions.
    pub fn solve(&self, target: &Pose, torso: f64, out: &mut Vec<ArmQ>) -> usize {
        out.clear();
        if !(target.translation.is_finite() && target.rotation.is_finite() && torso.is_finite()) {
            return 0;
        }
        let (shoulder, reach) = self.shoulder(torso);
        if (target.translation - shoulder).length() > reach + self.base_slack {
            return 0;
        }
        for start in &self.starts {
            let mut q = *start;
            if self.descend(target, torso, &mut q) && !out.iter().any(|o| self.same(o, &q)) {
                out.push(q);
            }
        }
        out.len()
    }

    fn same(&self, a: &ArmQ, b: &ArmQ) -> bool {
        (0..self.n).all(|k| {
            let d = if self.continuous[k] {
                wrap_angle(a[k] - b[k])
            } else {
                a[k] - b[k]
            };
            d.abs() < DUPLICATE_TOL
        })
    }

    /// Damped least squares from `q` (in place); true when it converged within the limits.
    fn descend(&self, target: &Pose, torso: f64, q: &mut ArmQ) -> bool {
        let p = &self.params;
        let mut best = f64::INFINITY;
        let mut best_iter = 0;
        for iter in 0..p.max_iters {
            let (cur, jac) = self.fk_jacobian(q, torso);
            let (ep, er) = pose_error(&cur, target);
            let e = ep.length() + er.length();
            if e < 1e-12 {
                break;
            }
            if e < 0.5 * best {
                best = e;
                best_iter = iter;
            } else if iter - best_iter > p.patience {
                return false;
            }
            // dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e.
            let mut a = [[0.0; 6]; 6];
            for r in 0..6 {
                for c in r..6 {
                    let mut s = 0.0;
                    for k in 0..self.n {
                        s += jac[r][k] * jac[c][k];
                    }
                    a[r][c] = s;
                    a[c][r] = s;
                }
                a[r][r] += p.damping * p.damping;
            }
            let rhs = [ep.x, ep.y, ep.z, er.x, er.y, er.z];
            let Some(y) = cholesky_solve(&a, &rhs) else {
                return false;
            };
            let mut dq = [0.0; MAX_ARM_VALUES];
            let mut largest: f64 = 0.0;
            for k in 0..self.n {
                dq[k] = (0..6).map(|r| jac[r][k] * y[r]).sum();
                largest = largest.max(dq[k].abs());
            }
            let scale = if largest > p.max_step {
                p.max_step / largest
            } else {
                1.0
            };
            for k in 0..self.n {
                let v = q[k] + scale * dq[k];
                q[k] = if self.continuous[k] {
                    v
                } else {
                    v.clamp(self.limits[k].0, self.limits[k].1)
                };
            }
        }
        for k in 0..self.n {
            if self.continuous[k] {
                q[k] = wrap_angle(q[k]);
            }
        }
        let (dp, dr) = super::pose_distance(&self.fk(q, torso), target);
        dp <= NUMERIC_TOLERANCE && dr <= NUMERIC_TOLERANCE && self.within_limits(q)
    }

    /// Walks the chain with every arm value and the torso at 0: `visit` sees each step with
    /// the frame its axis is in (root frame) and stops the walk by returning false. The tool
    /// pose there, or None when stopped.
    fn walk_at_zero(&self, mut visit: impl FnMut(&Step, &Pose) -> bool) -> Option<Pose> {
        let zero = [0.0; MAX_ARM_VALUES];
        let mut t = Pose::IDENTITY;
        for s in &self.steps[..self.n_steps] {
            t = t.mul_pose(&s.pre);
            if !visit(s, &t) {
                return None;
            }
            t = t.mul_pose(&s.motion(s.value(&zero, 0.0)));
        }
        Some(t.mul_pose(&self.tail))
    }

    /// The chain in product-of-exponentials form (axes and offsets at zero, root frame, torso
    /// 0) and the torso's direction, for a chain of `N` single revolute values with no base
    /// motion and a torso (if any) below the arm; None otherwise.
    fn zero_poe<const N: usize>(&self) -> Option<(super::geo_ik::Poe<N>, DVec3)> {
        if self.n != N || self.base_values != 0 {
            return None;
        }
        let mut h = [DVec3::ZERO; N];
        let mut o = [DVec3::ZERO; N];
        let mut m = 0;
        let mut torso_dir = DVec3::ZERO;
        let tool = self.walk_at_zero(|s, t| {
            match s.source {
                Source::Slot(k, share) => {
                    if s.prismatic || share != 1.0 || k != m || m >= N {
                        return false;
                    }
                    h[m] = t.rotation * s.axis;
                    o[m] = t.translation;
                    m += 1;
                }
                Source::Torso => {
                    if m > 0 || !s.prismatic {
                        return false;
                    }
                    torso_dir = t.rotation * s.axis;
                }
                Source::Fixed(_) => {}
            }
            true
        })?;
        if m != N {
            return None;
        }
        let mut p = [DVec3::ZERO; N];
        p[0] = o[0];
        for i in 1..N {
            p[i] = o[i] - o[i - 1];
        }
        let poe = super::geo_ik::Poe {
            h,
            p,
            p_tool: tool.translation - o[N - 1],
            r_tool: glam::DMat3::from_quat(tool.rotation),
        };
        Some((poe, torso_dir))
    }

    /// A closed-form solver for this arm when it is six revolute joints with a spherical wrist
    /// and two parallel or intersecting shoulder axes (module [`super::geo_ik`]); None
    /// otherwise (no base motion, no groups, a torso only below the arm).
    pub fn closed_form(&self) -> Option<ClosedForm6> {
        let (poe, torso_dir) = self.zero_poe::<6>()?;
        let ik = super::geo_ik::Ik6::new(&poe)?;
        Some(ClosedForm6 {
            ik,
            torso_dir,
            limits: self.limits,
            continuous: self.continuous,
        })
    }

    /// A solver for a 7R arm whose first three axes meet (a spherical shoulder) and whose
    /// joints 1–6 reversed are a closed-form family (the Panda): the last joint sampled, the
    /// other six in closed form for each sample. None when the structure does not apply.
    pub fn sampled_7r(&self) -> Option<Sampled7> {
        let (poe, torso_dir) = self.zero_poe::<7>()?;
        let mut ik = super::geo_ik::Ik7LastLocked::new(&poe)?;
        // The reversed 6R solve already checks each solution's pose by its forward kinematics
        // (the same pose, from the other end); a second check by the 7R chain costs a quarter
        // of the solve. The round-trip tests check every solution by the 7R chain.
        ik.verify_7r = false;
        Some(Sampled7 {
            ik,
            torso_dir,
            limits: self.limits,
        })
    }

    /// A solver for a 7R arm in which locking one joint leaves a closed-form 6R chain (PR2,
    /// Fetch, TIAGo-like arms: lock the upper-arm roll): that joint sampled over its limits,
    /// the six others in closed form per sample. The first joint that works is locked.
    pub fn sampled_7r_any(&self) -> Option<Sampled7Any> {
        let (poe, torso_dir) = self.zero_poe::<7>()?;
        let locked = (0..7).find(|&k| {
            super::geo_ik::fold(&poe, k, 0.3)
                .and_then(|c| super::geo_ik::Ik6::new(&c))
                .is_some()
        })?;
        Some(Sampled7Any {
            poe,
            locked,
            torso_dir,
            limits: self.limits,
            continuous: self.continuous,
        })
    }

    /// A closed-form solver when the arm is three prismatic values (any directions, linearly
    /// independent; a base's own travel counts) followed by three revolute ones whose axes
    /// are pairwise not parallel (Stretch: travel, lift, telescoping arm, then its wrist):
    /// the wrist alone sets the orientation (subproblems 2 and 1), then the three
    /// translations are one 3×3 linear solve. None otherwise.
    pub fn cartesian_wrist(&self) -> Option<CartesianWrist> {
        if self.n != 6 {
            return None;
        }
        if !(0..3).all(|k| self.values[k].prismatic)
            || !(3..6).all(|k| !self.values[k].prismatic && self.values[k].joints.len() <= 1)
            || self.base_values > 1
        {
            return None;
        }
        let mut dirs = [DVec3::ZERO; 3];
        let mut h = [DVec3::ZERO; 3];
        let mut o = [DVec3::ZERO; 3];
        let mut torso_dir = DVec3::ZERO;
        let mut revolute_seen = 0;
        let tool = self.walk_at_zero(|s, t| {
            match s.source {
                Source::Slot(k, share) if k < 3 => {
                    if revolute_seen > 0 || !s.prismatic {
                        return false;
                    }
                    dirs[k] += share * (t.rotation * s.axis);
                }
                Source::Slot(k, share) => {
                    if s.prismatic || share != 1.0 || k != 3 + revolute_seen {
                        return false;
                    }
                    h[revolute_seen] = t.rotation * s.axis;
                    o[revolute_seen] = t.translation;
                    revolute_seen += 1;
                }
                Source::Torso => {
                    if revolute_seen > 0 || !s.prismatic {
                        return false;
                    }
                    torso_dir = t.rotation * s.axis;
                }
                // A parked joint is a constant transform (at its value): the directions and
                // axes after it stay constant too.
                Source::Fixed(_) => {}
            }
            true
        })?;
        let a = glam::DMat3::from_cols(dirs[0], dirs[1], dirs[2]);
        let parallel = |x: DVec3, y: DVec3| x.cross(y).length() < 1e-6;
        if revolute_seen != 3
            || a.determinant().abs() < 1e-9
            || parallel(h[0], h[1])
            || parallel(h[1], h[2])
        {
            return None;
        }
        Some(CartesianWrist {
            a_inv: a.inverse(),
            h,
            o,
            torso_dir,
            tool_t: tool.translation,
            tool_r_t: glam::DMat3::from_quat(tool.rotation).transpose(),
            limits: self.limits,
            continuous: self.continuous,
        })
    }

    /// The full URDF joint vector for this arm vector and torso (other joints from `base_q`).
    pub fn apply(
        &self,
        model: &RobotModel,
        q: &ArmQ,
        torso: Option<(&str, f64)>,
        base_q: &mut [f64],
    ) {
        for (k, v) in self.values.iter().enumerate() {
            for (name, share) in &v.joints {
                if let Some(i) = model.q_index(name) {
                    base_q[i] = q[k] * share;
                }
            }
        }
        if let Some((name, t)) = torso
            && let Some(i) = model.q_index(name)
        {
            base_q[i] = t;
        }
    }
}

/// The closed-form solver of a 6R arm (see [`ArmChain::closed_form`]).
#[derive(Debug, Clone)]
pub struct ClosedForm6 {
    ik: super::geo_ik::Ik6,
    /// The torso's direction (root frame): the whole arm moves along it with the torso.
    torso_dir: DVec3,
    limits: [(f64, f64); MAX_ARM_VALUES],
    continuous: [bool; MAX_ARM_VALUES],
}

impl ClosedForm6 {
    /// Every solution for the tool pose `target` (root frame) at torso value `torso`, each
    /// angle moved by whole turns into its joint's limits (solutions that cannot be are
    /// dropped). `out` is cleared; no allocation once it has capacity.
    pub fn solve(&self, target: &Pose, torso: f64, out: &mut Vec<ArmQ>) -> usize {
        out.clear();
        if !(target.translation.is_finite() && target.rotation.is_finite() && torso.is_finite()) {
            return 0;
        }
        let r = glam::DMat3::from_quat(target.rotation);
        let mut sols = [[0.0; 6]; super::geo_ik::MAX_SOLUTIONS];
        let n = self
            .ik
            .solve(r, target.translation - self.torso_dir * torso, &mut sols);
        'next: for s in &sols[..n] {
            let mut q = [0.0; MAX_ARM_VALUES];
            for k in 0..6 {
                q[k] = s[k];
                if self.continuous[k] {
                    continue;
                }
                let (lo, hi) = self.limits[k];
                let tau = std::f64::consts::TAU;
                match [s[k], s[k] + tau, s[k] - tau]
                    .into_iter()
                    .find(|v| *v >= lo - 1e-12 && *v <= hi + 1e-12)
                {
                    Some(v) => q[k] = v.clamp(lo, hi),
                    None => continue 'next,
                }
            }
            out.push(q);
        }
        out.len()
    }
}

/// The sampled solver of a 7R arm (see [`ArmChain::sampled_7r`]).
#[derive(Debug, Clone)]
pub struct Sampled7 {
    ik: super::geo_ik::Ik7LastLocked,
    torso_dir: DVec3,
    limits: [(f64, f64); MAX_ARM_VALUES],
}

impl Sampled7 {
    /// Every solution with the last joint sampled at `step` over its limits (both ends
    /// included), the six others in closed form; each within the limits. With `ends`, also
    /// the solutions at the folds of the q7 parametrisation between samples (found from the
    /// arm's discriminants, [`geo_ik::Ik6::arm_discriminants`]), so a branch within the limits
    /// for less than a step, ending at a fold, is not lost. `out` is cleared.
    ///
    /// [`geo_ik::Ik6::arm_discriminants`]: super::geo_ik::Ik6::arm_discriminants
    pub fn solve(
        &self,
        target: &Pose,
        torso: f64,
        step: f64,
        ends: bool,
        out: &mut Vec<ArmQ>,
    ) -> usize {
        out.clear();
        if !(target.translation.is_finite() && target.rotation.is_finite() && torso.is_finite()) {
            return 0;
        }
        let r = glam::DMat3::from_quat(target.rotation);
        let (lo, hi) = self.limits[6];
        self.ik.solve_sampled(
            r,
            target.translation - self.torso_dir * torso,
            lo,
            hi,
            step,
            &self.limits,
            ends,
            &mut |q| out.push(q),
        );
        out.len()
    }

    /// The solutions with the last joint at `q7` (for the round trip at a configuration's own
    /// sample).
    pub fn solve_at(&self, target: &Pose, torso: f64, q7: f64, out: &mut Vec<ArmQ>) -> usize {
        out.clear();
        let r = glam::DMat3::from_quat(target.rotation);
        let mut sols = [[0.0; 7]; super::geo_ik::MAX_SOLUTIONS];
        let n = self.ik.solve_at(
            r,
            target.translation - self.torso_dir * torso,
            q7,
            &mut sols,
        );
        out.extend_from_slice(&sols[..n]);
        out.len()
    }
}

/// The closed-form solver of a Cartesian arm with a 3R wrist (see
/// [`ArmChain::cartesian_wrist`]).
#[derive(Debug, Clone)]
pub struct CartesianWrist {
    /// Inverse of the matrix whose columns are the three translation directions.
    a_inv: glam::DMat3,
    /// The wrist's axes and axis points at zero (root frame).
    h: [DVec3; 3],
    o: [DVec3; 3],
    torso_dir: DVec3,
    /// Tool position and the transpose of its rotation at zero.
    tool_t: DVec3,
    tool_r_t: glam::DMat3,
    limits: [(f64, f64); MAX_ARM_VALUES],
    continuous: [bool; MAX_ARM_VALUES],
}

impl CartesianWrist {
    /// Every solution (at most two) for `target` in the root frame at torso value `torso`,
    /// within the limits (angles moved by whole turns into them). `out` is cleared.
    pub fn solve(&self, target: &Pose, torso: f64, out: &mut Vec<ArmQ>) -> usize {
        use super::geo_ik::{rot, sp1, sp2};
        out.clear();
        if !(target.translation.is_finite() && target.rotation.is_finite() && torso.is_finite()) {
            return 0;
        }
        let [h4, h5, h6] = self.h;
        let r_d = glam::DMat3::from_quat(target.rotation) * self.tool_r_t;
        let pair = sp2(r_d * h6, h6, -h4, h5);
        if pair.ls {
            return 0;
        }
        // A vector normal to h6 for q6.
        let n6 = if h6.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let n6 = (n6 - h6 * h6.dot(n6)).normalize();
        'next: for &(q4, q5) in pair.as_slice() {
            let r45 = rot(h4, q4) * rot(h5, q5);
            let (q6, ls) = sp1(n6, r45.transpose() * r_d * n6, h6);
            if ls {
                continue;
            }
            let r6 = rot(h6, q6);
            let [o4, o5, o6] = self.o;
            let w = o4
                + rot(h4, q4) * ((o5 - o4) + rot(h5, q5) * ((o6 - o5) + r6 * (self.tool_t - o6)));
            let d = self.a_inv * (target.translation - w - self.torso_dir * torso);
            let mut q = [0.0; MAX_ARM_VALUES];
            for (k, v) in d.to_array().into_iter().chain([q4, q5, q6]).enumerate() {
                let (lo, hi) = self.limits[k];
                q[k] = if k < 3 {
                    if v < lo - 1e-12 || v > hi + 1e-12 {
                        continue 'next;
                    }
                    v.clamp(lo, hi)
                } else if self.continuous[k] {
                    super::wrap_angle(v)
                } else {
                    let tau = std::f64::consts::TAU;
                    match [v, v + tau, v - tau]
                        .into_iter()
                        .find(|x| *x >= lo - 1e-12 && *x <= hi + 1e-12)
                    {
                        Some(x) => x.clamp(lo, hi),
                        None => continue 'next,
                    }
                };
            }
            out.push(q);
        }
        out.len()
    }
}

/// The sampled solver of a 7R arm with one joint locked (see [`ArmChain::sampled_7r_any`]).
#[derive(Debug, Clone)]
pub struct Sampled7Any {
    poe: super::geo_ik::Poe7,
    /// The sampled joint.
    pub locked: usize,
    torso_dir: DVec3,
    limits: [(f64, f64); MAX_ARM_VALUES],
    continuous: [bool; MAX_ARM_VALUES],
}

impl Sampled7Any {
    /// The solutions with the locked joint at `q` (angles moved into the limits; others
    /// dropped), appended to `out`.
    fn solve_at_into(&self, target: &Pose, torso: f64, q: f64, out: &mut Vec<ArmQ>) {
        let r = glam::DMat3::from_quat(target.rotation);
        let mut sols = [[0.0; 7]; super::geo_ik::MAX_SOLUTIONS];
        let t = target.translation - self.torso_dir * torso;
        let n = super::geo_ik::solve7_sampled(&self.poe, self.locked, q, r, t, &mut sols);
        'next: for s in &sols[..n] {
            let mut v = [0.0; MAX_ARM_VALUES];
            for k in 0..7 {
                let x = if k == self.locked { q } else { s[k] };
                if self.continuous[k] {
                    v[k] = super::wrap_angle(x);
                    continue;
                }
                let (lo, hi) = self.limits[k];
                let tau = std::f64::consts::TAU;
                match [x, x + tau, x - tau]
                    .into_iter()
                    .find(|y| *y >= lo - 1e-12 && *y <= hi + 1e-12)
                {
                    Some(y) => v[k] = y.clamp(lo, hi),
                    None => continue 'next,
                }
            }
            out.push(v);
        }
    }

    /// Every solution with the locked joint sampled at `step` over its limits (both ends
    /// included). `out` is cleared.
    pub fn solve(&self, target: &Pose, torso: f64, step: f64, out: &mut Vec<ArmQ>) -> usize {
        out.clear();
        if !(target.translation.is_finite()
            && target.rotation.is_finite()
            && torso.is_finite()
            && step > 0.0)
        {
            return 0;
        }
        let (lo, hi) = self.limits[self.locked];
        let n = ((hi - lo) / step).floor() as usize;
        for i in 0..=n {
            self.solve_at_into(target, torso, lo + i as f64 * step, out);
        }
        if lo + n as f64 * step < hi - 1e-12 {
            self.solve_at_into(target, torso, hi, out);
        }
        out.len()
    }

    /// The solutions with the locked joint at `q` (the round trip at a pose's own sample).
    pub fn solve_at(&self, target: &Pose, torso: f64, q: f64, out: &mut Vec<ArmQ>) -> usize {
        out.clear();
        self.solve_at_into(target, torso, q, out);
        out.len()
    }
}
