//! The robot engine: a robot profile made ready for queries in a world — its model, its arm
//! chain and the IK solver picked for it, its collision bodies — with the frames that place it
//! (root, the solver's frame, the torso). TOC's scoring, the arm-motion planner and the
//! exporters all use it; it knows nothing of tasks or scores.

use std::sync::Arc;

use glam::DVec3;

use super::robot_collision::ArmCollisionSpec;
use super::{CollisionWorld, RobotCollision, Scene};
use crate::geometry::Pose;
use crate::robot::{ArmSolver, Robot, RobotModel};

/// The velocity limit (rad/s or m/s) of an arm value whose URDF joints give none.
pub const DEFAULT_VELOCITY: f64 = 0.5;

/// Errors while making a robot ready.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("robot: {0}")]
    Robot(#[from] crate::robot::RobotError),
    #[error("world: {0}")]
    World(String),
    #[error("{0}")]
    Invalid(String),
}

/// The robot-side machinery shared by every problem: model, profile, IK solver, collision
/// bodies.
pub struct Engine {
    pub robot: Arc<RobotModel>,
    /// The profile, the arm chain and the solver picked for it.
    pub spec: Arc<Robot>,
    pub body: RobotCollision,
    /// Root (the placed frame) → the frame the solver works in (PR2: base_link).
    ik_offset: Pose,
    /// The solver's frame → the torso joint's frame at value 0 (its origin).
    torso_offset: Pose,
    /// Planar distance limit used by the heuristic: shoulder axis to the farthest tool.
    reach: f64,
    limits: [(f64, f64); 7],
    continuous: [bool; 7],
    n_values: usize,
    /// The profile's ready pose as an arm vector.
    ready: [f64; 7],
}

impl Engine {
    /// A URDF with a PR2-like left arm (the shipped PR2's profile on another model).
    pub fn new(robot: RobotModel) -> Result<Engine, EngineError> {
        Engine::from_robot(Robot::pr2_like(robot)?)
    }

    pub fn pr2() -> Result<Engine, EngineError> {
        Engine::from_robot(Robot::pr2()?)
    }

    /// The robot a scene asks for: its `robot.profile` (a shipped name or a path relative to
    /// the scene file), its `robot.urdf` (a PR2-like arm), or the shipped PR2.
    pub fn for_scene(
        scene: &Scene,
        scene_path: Option<&std::path::Path>,
    ) -> Result<Engine, EngineError> {
        let dir = scene_path.and_then(std::path::Path::parent);
        let r = &scene.robot;
        match (&r.profile, &r.urdf) {
            (Some(p), _) => Engine::from_robot(Robot::load(p, dir)?),
            (None, Some(u)) => {
                let path = dir.map_or_else(|| std::path::PathBuf::from(u), |d| d.join(u));
                Engine::new(RobotModel::from_urdf_file(&path)?)
            }
            (None, None) => Engine::pr2(),
        }
    }

    /// Any robot of a profile.
    pub fn from_robot(spec: Robot) -> Result<Engine, EngineError> {
        let world_err = |e: crate::world::WorldError| EngineError::World(e.to_string());
        let body =
            RobotCollision::for_arm(&spec.model, &collision_spec(&spec)).map_err(world_err)?;
        let (ik_offset, limits, continuous, reach) = match &spec.solver {
            ArmSolver::Pr2 { ik, frame } => (*frame, ik.limits(), ik.is_continuous(), 1.0),
            _ => {
                let (_, reach) = spec.arm.shoulder(0.0);
                let reach = reach + spec.arm.base_slack();
                (
                    Pose::IDENTITY,
                    spec.arm.limits(),
                    spec.arm.is_continuous(),
                    reach,
                )
            }
        };
        let torso_offset = spec
            .torso_joint
            .as_deref()
            .and_then(|t| spec.model.joint_index(t))
            .map_or(Pose::IDENTITY, |j| spec.model.joints[j].origin);
        let ready = ready_pose(&spec, &limits)?;
        if let Some((link, what)) = body.arm_hit(
            &CollisionWorld::empty(),
            &Pose::IDENTITY,
            body.torso_limits().0,
            &ready,
        ) {
            return Err(EngineError::Invalid(format!(
                "{}: ready: the ready pose is in collision ({link} touches {what})",
                spec.source
            )));
        }
        Ok(Engine {
            ready,
            torso_offset,
            robot: Arc::new(spec.model.clone()),
            n_values: spec.arm.dof(),
            spec: Arc::new(spec),
            body,
            ik_offset,
            reach,
            limits,
            continuous,
        })
    }

    /// The robot's name (its profile's).
    pub fn robot_name(&self) -> &str {
        self.spec.name()
    }

    /// Number of values in an arm vector.
    pub fn arm_dof(&self) -> usize {
        self.n_values
    }

    /// The placed root frame in the world for a configuration: on the floor for mobile
    /// robots, at height `torso` for a mounted one.
    pub fn root_pose(&self, x: f64, y: f64, yaw: f64, torso: f64) -> Pose {
        let z = if self.spec.is_mounted() { torso } else { 0.0 };
        Pose::planar(x, y, z, yaw)
    }

    /// The torso joint's value for a configuration's torso value (a mounted robot has none).
    pub fn torso_joint_value(&self, torso: f64) -> f64 {
        if self.spec.is_mounted() { 0.0 } else { torso }
    }

    /// The pose of the solver's frame (PR2: base_link) in the world for a base at (x, y, yaw).
    pub fn base_link_pose(&self, x: f64, y: f64, yaw: f64) -> Pose {
        Pose::planar(x, y, 0.0, yaw).mul_pose(&self.ik_offset)
    }

    /// The solver's frame in the world for a whole configuration.
    pub fn ik_frame_pose(&self, x: f64, y: f64, yaw: f64, torso: f64) -> Pose {
        self.root_pose(x, y, yaw, torso).mul_pose(&self.ik_offset)
    }

    /// Root → the solver's frame.
    pub fn ik_offset(&self) -> Pose {
        self.ik_offset
    }

    /// Every arm solution for `target` in the solver's frame at torso joint value `torso`,
    /// sampled joints at `step`: what scoring uses. A sampled 7R arm (the Panda) gives its
    /// grid samples only; see [`Engine::solve_complete`].
    #[inline]
    pub fn solve(&self, target: &Pose, torso: f64, step: f64, out: &mut Vec<[f64; 7]>) -> usize {
        self.solve_sets(target, torso, step, false, out)
    }

    /// Is one of [`Engine::solve`]'s solutions accepted? For the PR2 solved pan by pan from
    /// the pan nearest `hint` outward, stopping at the first accepted; other solvers solve the
    /// whole set and try it from index `hint` outward. Returns the hint for next time (the
    /// accepted solution's pan or index): reach tests over many nearby poses (robust TOC, the
    /// trials) find the free branch at once. The answer is [`Engine::solve`]'s, only the work
    /// differs. `pans` and `buf` are scratch.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_first(
        &self,
        target: &Pose,
        torso: f64,
        step: f64,
        hint: f64,
        pans: &mut Vec<f64>,
        buf: &mut Vec<[f64; 7]>,
        accept: &mut dyn FnMut(&[f64; 7]) -> bool,
    ) -> Option<f64> {
        if let ArmSolver::Pr2 { ik, .. } = &self.spec.solver {
            return ik.solve_first(target, torso, step, hint, pans, buf, accept);
        }
        self.solve(target, torso, step, buf);
        let n = buf.len();
        crate::util::outward(hint.max(0.0) as usize, n)
            .find(|&i| accept(&buf[i]))
            .map(|i| i as f64)
    }

    /// As [`Engine::solve`], plus, for a sampled 7R arm, the solutions at the folds of the
    /// sampled joint's parametrisation between two samples, where a branch within the limits
    /// for less than a step ends: the complete set `ik` prints and the round trip checks.
    /// Scoring leaves them out: they lie where joints 1–6 are singular (a slight change of the
    /// sampled joint loses them), the planning figures are measured on the grid sets, and
    /// finding the folds costs the Panda 1.3–1.4× the time.
    pub fn solve_complete(
        &self,
        target: &Pose,
        torso: f64,
        step: f64,
        out: &mut Vec<[f64; 7]>,
    ) -> usize {
        self.solve_sets(target, torso, step, true, out)
    }

    #[inline]
    fn solve_sets(
        &self,
        target: &Pose,
        torso: f64,
        step: f64,
        ends: bool,
        out: &mut Vec<[f64; 7]>,
    ) -> usize {
        match &self.spec.solver {
            ArmSolver::Pr2 { ik, .. } => ik.solve(target, torso, step, out),
            ArmSolver::ClosedForm(ik) => ik.solve(target, torso, out),
            ArmSolver::Sampled7(ik) => ik.solve(target, torso, step, ends, out),
            ArmSolver::CartesianWrist(ik) => ik.solve(target, torso, out),
            ArmSolver::Sampled7Any(ik) => ik.solve(target, torso, step, out),
            ArmSolver::Numerical => self.spec.arm.solve(target, torso, out),
        }
    }

    /// Tool pose in the solver's frame.
    pub fn fk(&self, q: &[f64; 7], torso: f64) -> Pose {
        match &self.spec.solver {
            ArmSolver::Pr2 { ik, .. } => ik.fk(q, torso),
            _ => self.spec.arm.fk(q, torso),
        }
    }

    /// Does the arm at `q` (from a base placed at `base`, the root pose) touch the world or
    /// the robot? A robot that drives per goal also checks its moved body.
    #[inline]
    pub fn solution_collides(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q: &[f64; 7],
    ) -> bool {
        if self.spec.arm.base_values() > 0 {
            let moved = base.mul_pose(&self.spec.arm.base_motion(q));
            self.body.body_collides(world, &moved, torso)
                || self.body.arm_collides(world, &moved, torso, q)
        } else {
            self.body.arm_collides(world, base, torso, q)
        }
    }

    /// The arm's closest distance (m) to the world at `q`, capped at `cap` (see
    /// [`RobotCollision::arm_clearance`]); the base moved by the arm's base values first.
    pub fn arm_clearance(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q: &[f64; 7],
        cap: f64,
    ) -> f64 {
        if self.spec.arm.base_values() > 0 {
            let moved = base.mul_pose(&self.spec.arm.base_motion(q));
            self.body.arm_clearance(world, &moved, torso, q, cap)
        } else {
            self.body.arm_clearance(world, base, torso, q, cap)
        }
    }

    /// The mask of every arm shape for [`Engine::arm_sweep`], or `None` when swept checks do
    /// not apply: the base moves with the arm values (its body would sweep too) or the arm
    /// has more shapes than a mask holds.
    pub fn sweep_mask(&self) -> Option<u64> {
        let n = self.body.arm_shape_count();
        (self.spec.arm.base_values() == 0 && n <= 64)
            .then(|| if n == 64 { u64::MAX } else { (1u64 << n) - 1 })
    }

    /// One state of a swept edge check (see [`RobotCollision::arm_sweep`]): `None` when the
    /// arm touches something at `q`, else the shapes of `mask` not cleared for a piece of
    /// edge in which arm value `k` stays within `reach[k]` of `q`; shapes whose points move
    /// at most `dense` over the piece leave the mask unchecked (`dense = 0`: none do).
    #[inline]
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
        self.body
            .arm_sweep(world, base, torso, q, mask, reach, dense)
    }

    /// What the arm at `q` touches (see [`Engine::solution_collides`]).
    pub fn solution_hit(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q: &[f64; 7],
    ) -> Option<(String, String)> {
        if self.spec.arm.base_values() > 0 {
            let moved = base.mul_pose(&self.spec.arm.base_motion(q));
            self.body
                .body_hit_detail(world, &moved, torso)
                .or_else(|| self.body.arm_hit(world, &moved, torso, q))
        } else {
            self.body.arm_hit(world, base, torso, q)
        }
    }

    /// The shoulder (first arm joint) in the world for a configuration.
    pub fn shoulder(&self, x: f64, y: f64, yaw: f64, torso: f64) -> DVec3 {
        match &self.spec.solver {
            // The shoulder-pan axis sits at (−0.05, 0.188, 0.74 + torso) in base_link.
            ArmSolver::Pr2 { .. } => self.base_link_pose(x, y, yaw).transform_point(DVec3::new(
                -0.05,
                0.188,
                0.74 + torso,
            )),
            _ => {
                let (p, _) = self.spec.arm.shoulder(self.torso_joint_value(torso));
                self.root_pose(x, y, yaw, torso).transform_point(p)
            }
        }
    }

    /// The pose of the arm's mounting frame (PR2: torso_lift_link) in the world: the solver's
    /// frame raised by the torso (what the capability map is relative to).
    pub fn torso_pose(&self, x: f64, y: f64, yaw: f64, torso: f64) -> Pose {
        let lift = Pose::from_translation(DVec3::new(0.0, 0.0, self.torso_joint_value(torso)));
        self.ik_frame_pose(x, y, yaw, torso)
            .mul_pose(&self.torso_offset)
            .mul_pose(&lift)
    }

    /// The box (in the frame of [`Engine::torso_pose`] at torso 0) that holds every tool
    /// position the arm reaches, for the capability map.
    pub fn reach_box(&self) -> (DVec3, DVec3) {
        match &self.spec.solver {
            // ≈1 m from the PR2's pan axis.
            ArmSolver::Pr2 { .. } => (DVec3::new(-1.0, -0.85, -1.05), DVec3::new(1.1, 1.25, 1.0)),
            _ => {
                let (p, reach) = self.spec.arm.shoulder(0.0);
                let frame = self.ik_offset.mul_pose(&self.torso_offset).inverse();
                let c = frame.transform_point(p);
                let r = DVec3::splat(reach + self.spec.arm.base_slack());
                (c - r, c + r)
            }
        }
    }

    /// Limits of each arm value.
    pub fn limits(&self) -> &[(f64, f64); 7] {
        &self.limits
    }

    /// Which arm values are continuous (no limits).
    pub fn continuous(&self) -> &[bool; 7] {
        &self.continuous
    }

    /// The arm's geometric Jacobian (tool in the solver's frame) at `q`.
    #[inline]
    pub fn jacobian(&self, q: &[f64; 7], torso: f64) -> [[f64; 7]; 6] {
        match &self.spec.solver {
            ArmSolver::Pr2 { ik, .. } => ik.jacobian(q, torso),
            _ => self.spec.arm.jacobian(q, torso),
        }
    }

    /// Per arm value, a bound (m per unit of the value) on how far any point of the robot's
    /// collision shapes moves when the value changes (see [`RobotCollision::arm_levers`]); the
    /// base's own travel moves everything by its distance, its turn by the robot's extent.
    pub fn motion_levers(&self) -> [f64; 7] {
        let mut levers = self.body.arm_levers();
        for (k, lever) in levers
            .iter_mut()
            .enumerate()
            .take(self.spec.arm.base_values())
        {
            *lever = if self.spec.arm.values[k].prismatic {
                1.0
            } else {
                self.body.extent()
            };
        }
        levers
    }

    /// Each arm value's velocity limit (rad/s or m/s): the slowest of its URDF joints' limits
    /// divided by the joint's share of the value; [`DEFAULT_VELOCITY`] where the URDF gives none
    /// (and for the base's own travel and turn, which are no URDF joints).
    pub fn velocity_limits(&self) -> [f64; 7] {
        let mut v = [DEFAULT_VELOCITY; 7];
        for (k, value) in self.spec.arm.values.iter().enumerate().take(7) {
            let limit = value
                .joints
                .iter()
                .filter_map(|(name, share)| {
                    let j = self.robot.joint_index(name)?;
                    let vel = self.robot.joints[j].velocity?;
                    (share.abs() > 1e-12).then(|| vel / share.abs())
                })
                .fold(f64::INFINITY, f64::min);
            if limit.is_finite() {
                v[k] = limit;
            }
        }
        v
    }

    /// The arm's ready pose (the profile's `ready`): where a task's motion starts and ends.
    pub fn ready(&self) -> [f64; 7] {
        self.ready
    }

    /// Is `q` within the arm's limits (continuous values anywhere)?
    pub fn within_limits(&self, q: &[f64; 7]) -> bool {
        (0..self.n_values).all(|i| {
            self.continuous[i]
                || (q[i] >= self.limits[i].0 - 1e-9 && q[i] <= self.limits[i].1 + 1e-9)
        })
    }

    /// The arm's planar reach from the shoulder (m), the search heuristic's distance limit.
    pub fn reach(&self) -> f64 {
        self.reach
    }
}

/// Puts the robot of profile `name` (a shipped name or a `robot.ron` path, kept absolute) in
/// the scene: the torso range becomes the robot's own, and a mounted robot goes on the
/// person's support in its profile's `mount_region` (unless the scene already mounts it).
/// Returns the robot's engine.
pub fn put_robot(scene: &mut Scene, name: &str) -> Result<Engine, EngineError> {
    let loaded = crate::robot::RobotProfile::resolve(name, None)?;
    let engine = Engine::from_robot(Robot::from_profile(loaded.clone(), None)?)?;
    // A path is kept absolute: the scene resolves its own relative paths from its folder.
    let name = match std::fs::canonicalize(name) {
        Ok(p) if std::path::Path::new(name).exists() => p.display().to_string(),
        _ => name.to_string(),
    };
    let r = &mut scene.robot;
    r.profile = (name != "pr2").then_some(name);
    r.urdf = None;
    r.torso = engine.spec.torso_range();
    if engine.spec.is_mounted() {
        if r.mount.is_none() {
            let (x, y) = loaded.profile.mount_region.ok_or_else(|| {
                EngineError::Invalid(format!(
                    "{}: a mounted robot needs mount_region in its profile, or a scene with robot.mount",
                    loaded.source
                ))
            })?;
            r.mount = Some(scene.person.on.clone());
            r.base_x = x;
            r.base_y = y;
            r.base_region_yaw_deg = 0.0;
        }
    } else if r.mount.take().is_some() {
        // Off the object it was mounted on: the search box around the support again.
        if let Some(o) = scene.objects.iter().find(|o| o.name == scene.person.on) {
            let (x, y) = (o.pose.x, o.pose.y);
            r.base_x = [x - 2.0, x + 2.0];
            r.base_y = [y - 2.0, y + 2.0];
            r.base_region_yaw_deg = 0.0;
        }
    }
    Ok(engine)
}

/// The profile's `ready` as an arm vector, each name checked against the arm's values.
fn ready_pose(spec: &Robot, limits: &[(f64, f64); 7]) -> Result<[f64; 7], EngineError> {
    let names = spec.arm_value_names();
    let mut q = [0.0; 7];
    for (k, value) in q.iter_mut().enumerate().take(names.len()) {
        let (lo, hi) = limits[k];
        *value = if spec.arm.is_continuous()[k] {
            0.0
        } else {
            0.0f64.clamp(lo, hi.max(lo))
        };
    }
    for (name, v) in &spec.profile.ready {
        let Some(k) = names.iter().position(|n| n == name) else {
            return Err(EngineError::Invalid(format!(
                "{}: ready: '{name}' is not one of the arm's values ({})",
                spec.source,
                names.join(", ")
            )));
        };
        let (lo, hi) = limits[k];
        if !spec.arm.is_continuous()[k] && !(lo - 1e-9..=hi + 1e-9).contains(v) {
            return Err(EngineError::Invalid(format!(
                "{}: ready: '{name}' = {v} is outside its limits {lo}…{hi}",
                spec.source
            )));
        }
        q[k] = *v;
    }
    Ok(q)
}

/// The collision model's view of a robot: its arm joints by arm value, the torso, the
/// parked joints and the pairs to skip.
fn collision_spec(robot: &Robot) -> ArmCollisionSpec {
    let mut joints = Vec::new();
    for (k, v) in robot.arm.values.iter().enumerate() {
        for (name, share) in &v.joints {
            joints.push((name.clone(), k, *share));
        }
    }
    // Chain order (a group's joints and single joints may interleave in the file).
    joints.sort_by_key(|(name, _, _)| {
        robot
            .model
            .joint_index(name)
            .map(|j| robot.model.joints[j].child)
            .unwrap_or(usize::MAX)
    });
    ArmCollisionSpec {
        joints,
        value_limits: robot.arm.limits()[..robot.arm.dof()].to_vec(),
        torso: robot.torso_joint.clone(),
        defaults: robot.profile.parked.clone(),
        parked: Vec::new(),
        allowed: robot.profile.skip_pairs.clone(),
        footprint: !robot.is_mounted(),
    }
}
