//! The robot's links against the world and against itself.
//!
//! [`RobotCollision`] splits a PR2-like robot into the left arm (seven joints, moved by the
//! search) and the body (base, torso, head, the parked right arm, fingers: rigid once the
//! parked joint values are fixed). At construction it folds every constant transform into the
//! shapes and places the body's shapes once (in the torso or the base frame), so one arm check
//! is seven joint motions, a world query per arm shape and a short list of self-collision
//! pairs, all on the stack: no allocation.
//!
//! Self-collision is the left arm against the body. Pairs skip links at most two movable joints
//! apart (neighbours overlap by design in the shipped model) and, like an SRDF's "always"
//! entries, pairs found overlapping in every one of a seeded sample of arm configurations. The
//! arm is not checked against itself: the shipped primitives are conservative around the elbow
//! and wrist and would reject poses the real arm reaches. For the same reason
//! [`RobotCollision::with_allowed_pairs`] takes link pairs that may touch.

use glam::DVec3;
use rand::{Rng, SeedableRng};

use super::WorldError;
use super::collision::{Collider, CollisionWorld, Placed};
use crate::geometry::{Pose, Shape};
use crate::robot::{JointKind, PR2_ARM_JOINTS, PR2_RIGHT_ARM_TUCKED, RobotModel};

/// The right arm's parked (tucked) pose, [`PR2_RIGHT_ARM_TUCKED`] by joint name (rad),
/// clamped into the limits.
pub const DEFAULT_PARKED_RIGHT_ARM: [(&str, f64); 7] = [
    ("r_shoulder_pan_joint", PR2_RIGHT_ARM_TUCKED[0]),
    ("r_shoulder_lift_joint", PR2_RIGHT_ARM_TUCKED[1]),
    ("r_upper_arm_roll_joint", PR2_RIGHT_ARM_TUCKED[2]),
    ("r_elbow_flex_joint", PR2_RIGHT_ARM_TUCKED[3]),
    ("r_forearm_roll_joint", PR2_RIGHT_ARM_TUCKED[4]),
    ("r_wrist_flex_joint", PR2_RIGHT_ARM_TUCKED[5]),
    ("r_wrist_roll_joint", PR2_RIGHT_ARM_TUCKED[6]),
];

/// Seed and size of the sample that finds always-overlapping self-collision pairs.
const ALWAYS_SEED: u64 = 0x7_0C5;
const ALWAYS_SAMPLES: usize = 300;

/// One of the seven arm joints: its constant transform from the previous arm segment (or the
/// torso link) and its motion.
#[derive(Debug, Clone, Copy)]
struct ArmJoint {
    pre: Pose,
    axis: DVec3,
    prismatic: bool,
    /// The arm value that drives it, and the share of that value it gets (groups).
    slot: usize,
    share: f64,
}

impl ArmJoint {
    #[inline]
    fn motion(&self, q: f64) -> Pose {
        crate::robot::axis_motion(self.axis, self.prismatic, q)
    }
}

/// A collision shape on the arm, fixed to the frame after arm joint `segment`.
#[derive(Debug, Clone)]
struct ArmShape {
    segment: usize,
    rel: Pose,
    collider: Collider,
    link: usize,
    /// Self-collision partners (indices into `body`) on the torso and on the base, with the
    /// union of their boxes (torso frame, root frame) for a one-test rejection.
    torso_pairs: Vec<usize>,
    torso_box: (DVec3, DVec3),
    base_pairs: Vec<usize>,
    base_box: (DVec3, DVec3),
    /// Per arm value: how far (m) a point of this shape can move per unit of the value
    /// (0 for the joints after its segment): its swept bound.
    levers: [f64; 7],
}

/// An empty box (min > max), grown by [`grow`].
const EMPTY_BOX: (DVec3, DVec3) = (DVec3::INFINITY, DVec3::NEG_INFINITY);

fn grow(b: &mut (DVec3, DVec3), p: &Placed) {
    b.0 = b.0.min(p.min);
    b.1 = b.1.max(p.max);
}

#[inline]
fn box_overlaps(b: &(DVec3, DVec3), p: &Placed) -> bool {
    p.min.cmple(b.1).all() && b.0.cmple(p.max).all()
}

/// A collision shape of the body: fixed to the torso link (`on_torso`) or to the root.
#[derive(Debug, Clone)]
struct BodyShape {
    rel: Pose,
    collider: Collider,
    link: usize,
    on_torso: bool,
}

/// Collision checks of a PR2-like robot placed on the floor.
#[derive(Debug, Clone)]
pub struct RobotCollision {
    link_names: Vec<String>,
    /// Root → torso joint frame (origin included), for torso value 0.
    torso_joint: Pose,
    torso_axis: DVec3,
    torso_limits: (f64, f64),
    arm: [ArmJoint; MAX_ARM_JOINTS],
    n_arm: usize,
    arm_shapes: Vec<ArmShape>,
    body: Vec<BodyShape>,
    /// Body shapes placed in their own frame (torso link or root): constant.
    body_placed: Vec<Placed>,
    /// A box from the floor up to the base's top, under the base's outline.
    footprint: Option<(Collider, Pose)>,
    pair_count: usize,
    /// Candidate pairs dropped because they overlapped in every sampled configuration.
    always_overlapping: Vec<(String, String)>,
    /// Per arm value: how far (m) a point of the arm's shapes can move per unit of the value
    /// (see [`RobotCollision::arm_levers`]).
    levers: [f64; 7],
    /// A radius (m) around the root's origin that holds every shape of the robot.
    extent: f64,
}

/// Most URDF joints on the arm a [`RobotCollision`] moves.
pub const MAX_ARM_JOINTS: usize = 12;

/// Which joints of a model are the arm, for [`RobotCollision::for_arm`].
#[derive(Debug, Clone, Default)]
pub struct ArmCollisionSpec {
    /// The arm's URDF joints, base to tip: name, the arm value that drives it, its share.
    pub joints: Vec<(String, usize, f64)>,
    /// Limits of each arm value (for the sample that finds always-overlapping pairs).
    pub value_limits: Vec<(f64, f64)>,
    /// The prismatic joint under the arm set per configuration; `None`: the arm's parent
    /// link is rigid on the root.
    pub torso: Option<String>,
    /// Joint values used where the joint exists, clamped into its limits (defaults).
    pub defaults: Vec<(String, f64)>,
    /// Joint values that must exist and be within limits (the user's parked joints).
    pub parked: Vec<(String, f64)>,
    /// Link pairs that may touch.
    pub allowed: Vec<(String, String)>,
    /// Add a box from the floor to the top of the lowest root shape (a mobile base).
    pub footprint: bool,
}

impl RobotCollision {
    /// Prepares the checks for a model with a PR2 left arm (`l_shoulder_pan_joint` …
    /// `l_wrist_roll_joint`) on a prismatic torso. `parked` overrides joint values of the
    /// body (defaults: the right arm tucked as [`DEFAULT_PARKED_RIGHT_ARM`], other joints 0);
    /// an unknown joint name or a value outside the joint's limits is an error.
    pub fn new(model: &RobotModel, parked: &[(&str, f64)]) -> Result<RobotCollision, WorldError> {
        Self::with_allowed_pairs(model, parked, &[])
    }

    /// Like [`RobotCollision::new`] with a list of (arm link, body link) pairs that may touch,
    /// for models whose primitives overlap where the real links do not (names absent from
    /// the model are ignored).
    pub fn with_allowed_pairs(
        model: &RobotModel,
        parked: &[(&str, f64)],
        allowed: &[(&str, &str)],
    ) -> Result<RobotCollision, WorldError> {
        let joints: Vec<(String, usize, f64)> = PR2_ARM_JOINTS
            .iter()
            .enumerate()
            .map(|(k, n)| (format!("l_{n}"), k, 1.0))
            .collect();
        let value_limits = joints
            .iter()
            .map(|(n, _, _)| {
                model
                    .joint_index(n)
                    .map_or((0.0, 0.0), |j| model.joints[j].range())
            })
            .collect();
        let spec = ArmCollisionSpec {
            joints,
            value_limits,
            // Any prismatic joint under the arm.
            torso: Some(String::new()),
            defaults: DEFAULT_PARKED_RIGHT_ARM
                .iter()
                .map(|(n, v)| (n.to_string(), *v))
                .collect(),
            parked: parked.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            allowed: allowed
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
            footprint: true,
        };
        Self::for_arm(model, &spec)
    }

    /// Prepares the checks for the arm `spec` names (see [`ArmCollisionSpec`]).
    pub fn for_arm(
        model: &RobotModel,
        spec: &ArmCollisionSpec,
    ) -> Result<RobotCollision, WorldError> {
        let err = |m: String| WorldError::Robot(format!("robot '{}': {m}", model.name));
        let mut q0 = model.default_q();
        for (name, v) in &spec.defaults {
            if let Some(j) = model.joint_index(name)
                && let Some(k) = model.joints[j].q_index
            {
                let (lo, hi) = model.joints[j].range();
                q0[k] = v.clamp(lo, hi);
            }
        }
        let arm_names: Vec<String> = spec.joints.iter().map(|(n, _, _)| n.clone()).collect();
        let n_arm = arm_names.len();
        if n_arm == 0 || n_arm > MAX_ARM_JOINTS {
            return Err(err(format!(
                "the arm has {n_arm} joints; 1 to {MAX_ARM_JOINTS} are supported"
            )));
        }
        for (name, v) in &spec.parked {
            let j = model
                .joint_index(name)
                .ok_or_else(|| err(format!("parked joint '{name}' does not exist")))?;
            let joint = &model.joints[j];
            let Some(k) = joint.q_index else {
                return Err(err(format!("parked joint '{name}' is fixed")));
            };
            if arm_names.iter().any(|a| a == name) {
                return Err(err(format!(
                    "parked joint '{name}' belongs to the searched arm"
                )));
            }
            let (lo, hi) = joint.range();
            let ok = v.is_finite()
                && (joint.kind == JointKind::Continuous || (*v >= lo - 1e-9 && *v <= hi + 1e-9));
            if !ok {
                return Err(err(format!(
                    "parked joint '{name}' = {v} is outside its limits {lo}…{hi}"
                )));
            }
            q0[k] = *v;
        }
        let allowed: Vec<(&str, &str)> = spec
            .allowed
            .iter()
            .map(|(a, b)| (a.as_str(), b.as_str()))
            .collect();
        let allowed = &allowed[..];

        // The arm joints, in chain order.
        let mut arm_joint_ids = [0usize; MAX_ARM_JOINTS];
        for (k, name) in arm_names.iter().enumerate() {
            let j = model.joint_index(name).ok_or_else(|| {
                if spec.footprint && name.starts_with("l_") {
                    err(format!("no joint '{name}' (a PR2 left arm is required)"))
                } else {
                    err(format!("no arm joint '{name}'"))
                }
            })?;
            if !model.joints[j].kind.is_movable() {
                return Err(err(format!("joint '{name}' is fixed")));
            }
            arm_joint_ids[k] = j;
        }
        let is_descendant = |mut link: usize, ancestor: usize| loop {
            if link == ancestor {
                break true;
            }
            match model.links[link].parent_joint {
                Some(j) => link = model.joints[j].parent,
                None => break false,
            }
        };
        for k in 1..n_arm {
            let parent = model.joints[arm_joint_ids[k]].parent;
            let prev_child = model.joints[arm_joint_ids[k - 1]].child;
            if !is_descendant(parent, prev_child) {
                return Err(err(format!(
                    "joint '{}' does not follow '{}' on one chain",
                    arm_names[k],
                    arm_names[k - 1]
                )));
            }
        }
        let torso_link = model.joints[arm_joint_ids[0]].parent;
        let torso_joint_id = match &spec.torso {
            Some(name) => {
                let id = model.links[torso_link]
                    .parent_joint
                    .filter(|&j| model.joints[j].kind == JointKind::Prismatic)
                    .filter(|&j| name.is_empty() || model.joints[j].name == *name)
                    .ok_or_else(|| {
                        err(format!(
                            "the arm's parent link '{}' must sit on a prismatic torso joint{}",
                            model.links[torso_link].name,
                            if name.is_empty() {
                                String::new()
                            } else {
                                format!(" ('{name}')")
                            }
                        ))
                    })?;
                Some(id)
            }
            None => None,
        };
        if let Some(k) = torso_joint_id.and_then(|t| model.joints[t].q_index) {
            q0[k] = 0.0;
        }
        let mut poses = Vec::new();
        model.link_poses(&q0, &mut poses);
        // With the torso value at 0, the torso link pose is root → torso joint frame.
        let (torso_joint, torso_axis, torso_limits) = match torso_joint_id {
            Some(t) => {
                let torso = &model.joints[t];
                (
                    poses[torso.parent].mul_pose(&torso.origin),
                    torso.axis,
                    torso.range(),
                )
            }
            None => (poses[torso_link], DVec3::Z, (0.0, 0.0)),
        };
        let torso_pose = poses[torso_link];

        let mut arm = [ArmJoint {
            pre: Pose::IDENTITY,
            axis: DVec3::Z,
            prismatic: false,
            slot: 0,
            share: 0.0,
        }; MAX_ARM_JOINTS];
        for k in 0..n_arm {
            let joint = &model.joints[arm_joint_ids[k]];
            let prev = if k == 0 {
                torso_pose
            } else {
                poses[model.joints[arm_joint_ids[k - 1]].child]
            };
            arm[k] = ArmJoint {
                pre: prev
                    .inverse()
                    .mul_pose(&poses[joint.parent])
                    .mul_pose(&joint.origin),
                axis: joint.axis,
                prismatic: joint.kind == JointKind::Prismatic,
                slot: spec.joints[k].1,
                share: spec.joints[k].2,
            };
        }

        let arm_root = model.joints[arm_joint_ids[0]].child;
        let mut arm_shapes = Vec::new();
        let mut body = Vec::new();
        for (l, link) in model.links.iter().enumerate() {
            for shape in &link.collisions {
                if !shape.shape.is_valid() {
                    return Err(err(format!(
                        "link '{}' has an invalid collision shape",
                        link.name
                    )));
                }
                let in_link = poses[l].mul_pose(&shape.pose);
                if is_descendant(l, arm_root) {
                    let segment = (0..n_arm)
                        .rev()
                        .find(|&k| is_descendant(l, model.joints[arm_joint_ids[k]].child))
                        .unwrap_or(0);
                    let seg_pose = poses[model.joints[arm_joint_ids[segment]].child];
                    arm_shapes.push(ArmShape {
                        segment,
                        rel: seg_pose.inverse().mul_pose(&in_link),
                        collider: Collider::new(&shape.shape),
                        link: l,
                        torso_pairs: Vec::new(),
                        torso_box: EMPTY_BOX,
                        base_pairs: Vec::new(),
                        base_box: EMPTY_BOX,
                        levers: [0.0; 7],
                    });
                } else {
                    let on_torso = is_descendant(l, torso_link);
                    body.push(BodyShape {
                        rel: if on_torso {
                            torso_pose.inverse().mul_pose(&in_link)
                        } else {
                            in_link
                        },
                        collider: Collider::new(&shape.shape),
                        link: l,
                        on_torso,
                    });
                }
            }
        }
        if arm_shapes.is_empty() {
            return Err(err("the arm has no collision shapes".to_string()));
        }
        let body_placed: Vec<Placed> = body.iter().map(|b| b.collider.placed(&b.rel)).collect();

        // Footprint: the outline of the root-fixed shapes, from the floor to the top of the
        // lowest of them (the PR2's base box).
        let mut footprint = None;
        let base_placed: Vec<Placed> = body
            .iter()
            .filter(|b| !b.on_torso)
            .map(|b| b.collider.placed(&b.rel))
            .collect();
        if let Some(lowest) = base_placed
            .iter()
            .min_by(|a, b| a.min.z.total_cmp(&b.min.z))
        {
            let top = lowest.max.z;
            let mut lo = DVec3::splat(f64::INFINITY);
            let mut hi = DVec3::splat(f64::NEG_INFINITY);
            for p in &base_placed {
                lo = lo.min(p.min);
                hi = hi.max(p.max);
            }
            if top > 0.0 && spec.footprint {
                let half = DVec3::new((hi.x - lo.x) / 2.0, (hi.y - lo.y) / 2.0, top / 2.0);
                let center = DVec3::new((hi.x + lo.x) / 2.0, (hi.y + lo.y) / 2.0, top / 2.0);
                footprint = Some((
                    Collider::new(&Shape::Cuboid { half_extents: half }),
                    Pose::from_translation(center),
                ));
            }
        }

        let mut rc = RobotCollision {
            link_names: model.links.iter().map(|l| l.name.clone()).collect(),
            torso_joint,
            torso_axis,
            torso_limits,
            arm,
            n_arm,
            arm_shapes,
            body,
            body_placed,
            footprint,
            pair_count: 0,
            always_overlapping: Vec::new(),
            levers: [0.0; 7],
            extent: 0.0,
        };
        let (levers, extent, shape_levers) = rc.lever_bounds(&spec.value_limits);
        (rc.levers, rc.extent) = (levers, extent);
        for (shape, l) in rc.arm_shapes.iter_mut().zip(shape_levers) {
            shape.levers = l;
        }

        // Candidate self-collision pairs: more than two movable joints apart.
        let candidates: Vec<Vec<usize>> = rc
            .arm_shapes
            .iter()
            .map(|a| {
                let an = model.links[a.link].name.as_str();
                (0..rc.body.len())
                    .filter(|&j| {
                        let bn = model.links[rc.body[j].link].name.as_str();
                        let allowed = allowed
                            .iter()
                            .any(|&(x, y)| (x == an && y == bn) || (x == bn && y == an));
                        !allowed && model.movable_joints_between(a.link, rc.body[j].link) > 2
                    })
                    .collect()
            })
            .collect();
        // Drop pairs that overlap in every sampled configuration.
        let limits = &spec.value_limits;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ALWAYS_SEED);
        let mut counts: Vec<Vec<usize>> = candidates.iter().map(|c| vec![0; c.len()]).collect();
        let (tlo, thi) = rc.torso_limits;
        for _ in 0..ALWAYS_SAMPLES {
            let mut q = [0.0; 7];
            for (k, v) in q.iter_mut().enumerate().take(limits.len()) {
                *v = if limits[k].1 > limits[k].0 {
                    rng.random_range(limits[k].0..=limits[k].1)
                } else {
                    limits[k].0
                };
            }
            let t = if thi > tlo {
                rng.random_range(tlo..=thi)
            } else {
                tlo
            };
            let seg = rc.segments(&q);
            let torso_pose = rc.torso_pose(t);
            for (i, cands) in candidates.iter().enumerate() {
                let s = &rc.arm_shapes[i];
                let local = seg[s.segment].mul_pose(&s.rel);
                let in_torso = s.collider.placed(&local);
                let in_root = s.collider.placed(&torso_pose.mul_pose(&local));
                for (c, &j) in cands.iter().enumerate() {
                    let p = if rc.body[j].on_torso {
                        &in_torso
                    } else {
                        &in_root
                    };
                    if p.overlaps(&rc.body_placed[j]) {
                        counts[i][c] += 1;
                    }
                }
            }
        }
        let mut always = Vec::new();
        let mut pair_count = 0;
        for (i, cands) in candidates.iter().enumerate() {
            for (c, &j) in cands.iter().enumerate() {
                if counts[i][c] == ALWAYS_SAMPLES {
                    always.push((
                        rc.link_names[rc.arm_shapes[i].link].clone(),
                        rc.link_names[rc.body[j].link].clone(),
                    ));
                } else if rc.body[j].on_torso {
                    rc.arm_shapes[i].torso_pairs.push(j);
                    grow(&mut rc.arm_shapes[i].torso_box, &rc.body_placed[j]);
                    pair_count += 1;
                } else {
                    rc.arm_shapes[i].base_pairs.push(j);
                    grow(&mut rc.arm_shapes[i].base_box, &rc.body_placed[j]);
                    pair_count += 1;
                }
            }
        }
        rc.pair_count = pair_count;
        rc.always_overlapping = always;
        Ok(rc)
    }

    /// Limits of the torso joint.
    pub fn torso_limits(&self) -> (f64, f64) {
        self.torso_limits
    }

    /// Number of self-collision pairs checked per arm check.
    pub fn self_pair_count(&self) -> usize {
        self.pair_count
    }

    /// Link pairs left out of self-collision because they overlapped in every sample.
    pub fn always_overlapping_pairs(&self) -> &[(String, String)] {
        &self.always_overlapping
    }

    /// Per arm value `k`, a bound `L_k` (m per unit of the value) such that when the arm moves
    /// along a straight line in joint space, no point of its collision shapes travels farther
    /// than `Σ_k L_k·|Δq_k|`. A revolute joint moves a point at distance `r` from its axis
    /// along an arc of length `r·|Δθ|`, and `r` is at most the distance from the joint's
    /// origin, bounded by the chain's link offsets after it (plus the full travel of any
    /// prismatic joint between) and the shape's offset and bounding radius; a prismatic joint
    /// moves every point after it by `|Δd|`. A value that drives several joints (a group) sums
    /// its joints' bounds times their shares. The bound holds for every configuration, so the
    /// arm-motion planner's edge check derives its step from it (base travel and turn are
    /// the engine's: they move the whole robot).
    pub fn arm_levers(&self) -> [f64; 7] {
        self.levers
    }

    /// A radius (m) around the root's origin holding every shape of the robot at any arm and
    /// torso value: the lever of a turn of the whole base.
    pub fn extent(&self) -> f64 {
        self.extent
    }

    /// The arm values' levers (the largest over the arm's shapes), the robot's extent, and
    /// each arm shape's own levers. A point of a shape on segment `s` is, from joint `j ≤ s`'s
    /// origin (on its axis), at most the lengths of the fixed offsets between them (and the
    /// travel of a prismatic joint between) plus its distance from its own frame: so it moves
    /// at most that far per radian of joint `j`, and not at all with the joints after `s`.
    fn lever_bounds(&self, value_limits: &[(f64, f64)]) -> ([f64; 7], f64, Vec<[f64; 7]>) {
        let travel = |a: &ArmJoint| {
            let (lo, hi) = value_limits.get(a.slot).copied().unwrap_or((0.0, 0.0));
            (lo.abs().max(hi.abs()) * a.share.abs()).min(10.0)
        };
        // reach[j]: distance bound from joint j's origin to every shape after it.
        let mut reach = [0.0f64; MAX_ARM_JOINTS];
        let mut shape_levers = vec![[0.0f64; 7]; self.arm_shapes.len()];
        for (shape, levers) in self.arm_shapes.iter().zip(shape_levers.iter_mut()) {
            let last = shape.segment.min(self.n_arm.saturating_sub(1));
            for (j, (r, a)) in reach.iter_mut().zip(&self.arm).enumerate().take(last + 1) {
                let mut d = shape.rel.translation.length() + shape.collider.bounding_radius();
                for a in &self.arm[j + 1..=shape.segment] {
                    d += a.pre.translation.length() + if a.prismatic { travel(a) } else { 0.0 };
                }
                *r = r.max(d);
                if a.slot < 7 {
                    levers[a.slot] += a.share.abs() * if a.prismatic { 1.0 } else { d };
                }
            }
        }
        let mut levers = [0.0f64; 7];
        for (a, r) in self.arm[..self.n_arm].iter().zip(&reach) {
            if a.slot < 7 {
                levers[a.slot] += a.share.abs() * if a.prismatic { 1.0 } else { *r };
            }
        }
        let (tlo, thi) = self.torso_limits;
        let arm_extent = self.torso_joint.translation.length()
            + tlo.abs().max(thi.abs())
            + self.arm[0].pre.translation.length()
            + if self.arm[0].prismatic {
                travel(&self.arm[0])
            } else {
                0.0
            }
            + reach[0];
        let body_extent = self
            .body
            .iter()
            .map(|b| {
                let torso = if b.on_torso {
                    self.torso_joint.translation.length() + tlo.abs().max(thi.abs())
                } else {
                    0.0
                };
                torso + b.rel.translation.length() + b.collider.bounding_radius()
            })
            .fold(0.0, f64::max);
        (levers, arm_extent.max(body_extent), shape_levers)
    }

    /// Torso link in the root (base_footprint) frame.
    #[inline]
    fn torso_pose(&self, torso: f64) -> Pose {
        self.torso_joint
            .mul_pose(&Pose::from_translation(self.torso_axis * torso))
    }

    /// Segment frames of the arm in the torso link frame.
    #[inline]
    fn segments(&self, q: &[f64; 7]) -> [Pose; MAX_ARM_JOINTS] {
        let mut seg = [Pose::IDENTITY; MAX_ARM_JOINTS];
        let mut t = Pose::IDENTITY;
        for (a, s) in self.arm[..self.n_arm].iter().zip(seg.iter_mut()) {
            t = t.mul_pose(&a.pre).mul_pose(&a.motion(q[a.slot] * a.share));
            *s = t;
        }
        seg
    }

    /// Do the base, torso, head or parked right arm touch the world? `base` is the
    /// base_footprint pose in the world (on the floor); `torso` the torso lift (m).
    pub fn body_collides(&self, world: &CollisionWorld, base: &Pose, torso: f64) -> bool {
        self.body_hit(world, base, torso).is_some()
    }

    /// The first body link (name) that touches the world, if any.
    pub fn body_hit(&self, world: &CollisionWorld, base: &Pose, torso: f64) -> Option<&str> {
        self.body_hit_item(world, base, torso).map(|(link, _)| link)
    }

    /// The first body link that touches the world and what it touches, in words ("the wall",
    /// "the person's right shin"), for messages.
    pub fn body_hit_detail(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
    ) -> Option<(String, String)> {
        self.body_hit_item(world, base, torso)
            .map(|(link, item)| (link.to_string(), world.item_label(item)))
    }

    /// (body link name, world item index) of the first contact.
    fn body_hit_item(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
    ) -> Option<(&str, usize)> {
        if let Some((c, rel)) = &self.footprint
            && let Some(item) = world.first_hit(c, &base.mul_pose(rel))
        {
            return Some(("base_footprint", item));
        }
        let torso_world = base.mul_pose(&self.torso_pose(torso));
        self.body.iter().find_map(|b| {
            let frame = if b.on_torso { &torso_world } else { base };
            world
                .first_hit(&b.collider, &frame.mul_pose(&b.rel))
                .map(|item| (self.link_names[b.link].as_str(), item))
        })
    }

    /// Does the left arm at `q_arm` touch the world or the robot's own body (or itself)?
    pub fn arm_collides(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q_arm: &[f64; 7],
    ) -> bool {
        // Neighbouring states (the free-parameter samples of one goal, the states along an
        // edge) mostly collide through the same shape: it is tried first. Only the order of
        // the tests changes, never the answer.
        thread_local! {
            static LAST_HIT: std::cell::Cell<usize> = const { std::cell::Cell::new(usize::MAX) };
        }
        let first = LAST_HIT.with(|h| h.get());
        let mut hit = None;
        let collides = self.arm_check(
            world,
            base,
            torso,
            q_arm,
            0..usize::MAX,
            Some(first),
            |i, _| hit = Some(i),
        );
        if let Some(i) = hit {
            LAST_HIT.with(|h| h.set(i));
        }
        collides
    }

    /// The first arm segment that arm value `slot` moves (the arm's own segments are
    /// numbered from the shoulder), or `None` when it moves none.
    pub fn first_segment_moved_by(&self, slot: usize) -> Option<usize> {
        self.arm[..self.n_arm].iter().position(|a| a.slot == slot)
    }

    /// [`RobotCollision::arm_collides`] for the shapes on the arm segments in `segments` only:
    /// a check split at [`RobotCollision::first_segment_moved_by`] tests what a joint moves
    /// apart from what it does not.
    pub fn arm_part_collides(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q_arm: &[f64; 7],
        segments: std::ops::Range<usize>,
    ) -> bool {
        self.arm_check(world, base, torso, q_arm, segments, None, |_, _| ())
    }

    /// Like [`RobotCollision::arm_collides`], naming the arm link and what it touches: a
    /// scene object or body part in words ("the bed", "the person's chin"), or the name of
    /// the robot's own link ("torso_lift_link"), for messages and tests.
    pub fn arm_hit(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q_arm: &[f64; 7],
    ) -> Option<(String, String)> {
        let mut hit = None;
        self.arm_check(
            world,
            base,
            torso,
            q_arm,
            0..usize::MAX,
            None,
            |i, other| {
                let arm_link = self.link_names[self.arm_shapes[i].link].clone();
                let what = match other {
                    Contact::World(item) => world.item_label(item),
                    Contact::Robot(j) => self.link_names[self.body[j].link].clone(),
                };
                hit = Some((arm_link, what));
            },
        );
        hit
    }

    /// The arm's closest distance (m) to the world at `q_arm`, capped at `cap`: one
    /// closest-distance query per arm collision shape against the world's items (not the
    /// robot's own body). For clearance-aware dexterity.
    pub fn arm_clearance(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q_arm: &[f64; 7],
        cap: f64,
    ) -> f64 {
        let torso_world = base.mul_pose(&self.torso_pose(torso));
        let seg = self.segments(q_arm);
        let mut best = cap;
        for shape in &self.arm_shapes {
            let local = seg[shape.segment].mul_pose(&shape.rel);
            best = best.min(world.distance(&shape.collider, &torso_world.mul_pose(&local), best));
            if best <= 0.0 {
                break;
            }
        }
        best
    }

    /// Number of arm shapes: the bits of an [`RobotCollision::arm_sweep`] mask (sweeps need
    /// at most 64).
    pub fn arm_shape_count(&self) -> usize {
        self.arm_shapes.len()
    }

    /// One state of a swept edge check over a piece of edge around `q` in which arm value
    /// `k` stays within `reach[k]` of its value at `q`. For each arm shape in `mask`, its
    /// points move at most `grow = Σ_k levers_k · reach[k]` (the shape's own levers) over the
    /// piece: a shape with `2·grow ≤ dense` leaves the mask unchecked (the piece's ends,
    /// checked already, are close enough for it); a shape that, at `q` grown by `grow`
    /// ([`Shape::inflated`], a hull as its box), touches nothing (the world, the robot's own
    /// body) is clear over the whole piece and leaves the mask; the others are tested exactly
    /// at `q`. `dense = 0` tests every shape of the mask at `q`.
    /// Returns `None` when a shape touches something at `q`, else the shapes still open.
    #[allow(clippy::too_many_arguments)]
    pub fn arm_sweep(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q: &[f64; 7],
        mask: u64,
        reach: &[f64; 7],
        dense: f64,
    ) -> Option<u64> {
        let torso_pose = self.torso_pose(torso);
        let torso_world = base.mul_pose(&torso_pose);
        let seg = self.segments(q);
        let mut open = 0u64;
        for (i, shape) in self.arm_shapes.iter().enumerate().take(64) {
            if mask & (1 << i) == 0 {
                continue;
            }
            let grow: f64 = (0..7).map(|k| shape.levers[k] * reach[k]).sum();
            if dense > 0.0 && 2.0 * grow <= dense {
                continue;
            }
            let local = seg[shape.segment].mul_pose(&shape.rel);
            // The shape grown by `grow` holds every place its points take over the piece.
            let swept = Collider::new(&shape.collider.shape().inflated(grow.max(0.0)));
            let self_clear = |pairs: &[usize], bx: &(DVec3, DVec3), p: &Placed| {
                pairs.is_empty()
                    || !box_overlaps(bx, p)
                    || !pairs.iter().any(|&j| p.overlaps(&self.body_placed[j]))
            };
            if world
                .first_item(&swept.placed(&torso_world.mul_pose(&local)))
                .is_none()
                && self_clear(&shape.torso_pairs, &shape.torso_box, &swept.placed(&local))
                && self_clear(
                    &shape.base_pairs,
                    &shape.base_box,
                    &swept.placed(&torso_pose.mul_pose(&local)),
                )
            {
                continue;
            }
            if world
                .first_hit(&shape.collider, &torso_world.mul_pose(&local))
                .is_some()
            {
                return None;
            }
            let p_torso = shape.collider.placed(&local);
            let p_base = shape.collider.placed(&torso_pose.mul_pose(&local));
            if !self_clear(&shape.torso_pairs, &shape.torso_box, &p_torso)
                || !self_clear(&shape.base_pairs, &shape.base_box, &p_base)
            {
                return None;
            }
            open |= 1 << i;
        }
        Some(open)
    }

    /// Checks the arm's shapes on `segments` (`first`, if given, before the others),
    /// reporting the first contact.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn arm_check(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q: &[f64; 7],
        segments: std::ops::Range<usize>,
        first: Option<usize>,
        mut report: impl FnMut(usize, Contact),
    ) -> bool {
        let torso_pose = self.torso_pose(torso);
        let torso_world = base.mul_pose(&torso_pose);
        let seg = self.segments(q);
        let contact = |shape: &ArmShape| -> Option<Contact> {
            let local = seg[shape.segment].mul_pose(&shape.rel);
            if let Some(item) = world.first_hit(&shape.collider, &torso_world.mul_pose(&local)) {
                return Some(Contact::World(item));
            }
            let on = |pairs: &[usize], bx: &(DVec3, DVec3), p: &Placed| {
                if pairs.is_empty() || !box_overlaps(bx, p) {
                    return None;
                }
                pairs
                    .iter()
                    .find(|&&j| p.overlaps(&self.body_placed[j]))
                    .map(|&j| Contact::Robot(j))
            };
            if !shape.torso_pairs.is_empty()
                && let Some(c) = on(
                    &shape.torso_pairs,
                    &shape.torso_box,
                    &shape.collider.placed(&local),
                )
            {
                return Some(c);
            }
            if !shape.base_pairs.is_empty() {
                return on(
                    &shape.base_pairs,
                    &shape.base_box,
                    &shape.collider.placed(&torso_pose.mul_pose(&local)),
                );
            }
            None
        };
        let first = first.filter(|&i| {
            i < self.arm_shapes.len() && segments.contains(&self.arm_shapes[i].segment)
        });
        if let Some(i) = first
            && let Some(c) = contact(&self.arm_shapes[i])
        {
            report(i, c);
            return true;
        }
        for (i, shape) in self.arm_shapes.iter().enumerate() {
            if Some(i) == first || !segments.contains(&shape.segment) {
                continue;
            }
            if let Some(c) = contact(shape) {
                report(i, c);
                return true;
            }
        }
        false
    }
}

/// What an arm link touched: a world item (index into the [`CollisionWorld`]) or one of the
/// robot's own body shapes.
#[derive(Debug, Clone, Copy)]
enum Contact {
    World(usize),
    Robot(usize),
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;

    /// Each arm shape's own levers bound how far its points move: over seeded random short
    /// edges of every shipped arm, no point within a shape's bounding radius moves farther
    /// than `Σ_k L_{s,k}·|Δq_k|`; the bound is no looser than the arm's overall levers and,
    /// somewhere, within 3× of the true motion.
    #[test]
    fn each_shapes_levers_bound_its_points_motion() {
        for name in ["pr2", "panda_base", "jaco2_wheelchair"] {
            let robot = crate::robot::Robot::load(name, None).unwrap_or_else(|e| {
                panic!("robot '{name}' does not load: {e} (scripts/fetch-robots.sh fetches it)")
            });
            let engine = crate::world::Engine::from_robot(robot).expect("engine");
            let rc = &engine.body;
            let limits = *engine.limits();
            let n = engine.arm_dof();
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let mut tightest = 0.0f64;
            for _ in 0..200 {
                let mut a = [0.0; 7];
                let mut b = [0.0; 7];
                for k in 0..n {
                    let (lo, hi) = limits[k];
                    let (lo, hi) = (lo.max(-3.0), hi.min(3.0));
                    a[k] = rng.random_range(lo..=hi);
                    b[k] = (a[k] + rng.random_range(-0.05..=0.05)).clamp(lo, hi);
                }
                let (sa, sb) = (rc.segments(&a), rc.segments(&b));
                for shape in &rc.arm_shapes {
                    let bound: f64 = (0..n).map(|k| shape.levers[k] * (b[k] - a[k]).abs()).sum();
                    for k in 0..n {
                        assert!(shape.levers[k] <= rc.levers[k] + 1e-12, "{name}: lever {k}");
                    }
                    let r = shape.collider.bounding_radius();
                    let (pa, pb) = (
                        sa[shape.segment].mul_pose(&shape.rel),
                        sb[shape.segment].mul_pose(&shape.rel),
                    );
                    for p in [
                        DVec3::ZERO,
                        DVec3::X * r,
                        DVec3::NEG_X * r,
                        DVec3::Y * r,
                        DVec3::NEG_Y * r,
                        DVec3::Z * r,
                        DVec3::NEG_Z * r,
                    ] {
                        let moved = (pb.transform_point(p) - pa.transform_point(p)).length();
                        assert!(
                            moved <= bound + 1e-9,
                            "{name}: a point of {} moved {moved} m, bound {bound}",
                            rc.link_names[shape.link]
                        );
                        if bound > 1e-6 {
                            tightest = tightest.max(moved / bound);
                        }
                    }
                }
            }
            assert!(
                tightest > 1.0 / 3.0,
                "{name}: bounds far from tight ({tightest})"
            );
        }
    }
}
