//! Scoring a set of robot configurations for a task (paper, "Configuration Scoring"):
//! TC-reachability P_R, TC-manipulability P_M and the objective α·P_R + β(n)·P_M, with a
//! negative heuristic that pulls the search toward the goals when nothing is reachable.
//!
//! Hot path per configuration and goal: solve the full IK set (for a goal with freedom, of every
//! sample of it, see [`crate::task::Freedom::samples`]), compute JLWKI for every solution,
//! collision-check in descending JLWKI order and stop at the first free one. With clearance-
//! aware dexterity ([`ScoringParams::clearance`]) a free solution's JLWKI is weighted by its
//! clearance factor ([`FormulaParams::clearance_factor`]); as the factor is at most 1 the
//! descending order still bounds the rest, and the search stops once no raw JLWKI can beat the
//! best weighted one.

use std::cell::RefCell;
use std::sync::Arc;

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::formulas::FormulaParams;
use crate::geometry::Pose;
use crate::motion::stroke::{self as stroke_follow, StrokeFollow, StrokeScratch};
use crate::motion::{ArmSpace, DEFAULT_RESOLUTION};
use crate::task::{Preference, Task};
use crate::world::engine::{Engine, EngineError};
use crate::world::{BodyFrame, CollisionWorld, DofSpec, EnvState, Scene};

/// Errors while setting up a scoring problem.
#[derive(Debug, thiserror::Error)]
pub enum TocError {
    #[error("robot: {0}")]
    Robot(#[from] crate::robot::RobotError),
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error("world: {0}")]
    World(String),
    #[error("task '{task}': {message}")]
    Task { task: String, message: String },
    #[error("{0}")]
    Invalid(String),
}

/// The IK free-joint step used for scoring (rad).
pub const SCORING_IK_STEP: f64 = 0.1;

/// Everything about scoring that is not the scene or the task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScoringParams {
    pub formulas: FormulaParams,
    /// Safety margin (m) added to the environment and to the person's body (paper: ~3 cm).
    pub margin: f64,
    /// Margin (m) of the head (with the mouth and chin). The authors kept the head at its true
    /// size: tools for shaving or wiping work within centimetres of the face.
    pub head_margin: f64,
    /// Margin (m) of the neck and trunk. The authors inflated them too (1.8 cm on the neck,
    /// 3–5 cm on the trunk, by scaling the meshes' cross-sections 1.3×), but on our body model
    /// any trunk margin makes the chin and jaw unreachable: with 3 cm on the neck and trunk,
    /// shaving in bed falls from 8 to 4 goals and feeding from 3 to 2 (measured), so the
    /// default keeps them at true size; the limbs get `margin` as the authors'.
    #[serde(default)]
    pub trunk_margin: f64,
    /// Sampling step (rad) of the IK's free joint while scoring. 0.1 rad is the authors'
    /// (OpenRAVE ikfast's default free increment); the solver finds every feasible interval
    /// exactly and samples its ends, so no solution family is missed.
    pub ik_step: f64,
    /// Clearance-aware dexterity: D0 (m), the closest distance between the arm and the world
    /// (beyond the margins) under which a goal's JLWKI is weighted down (see
    /// [`FormulaParams::clearance_factor`]). `None`: the paper's objective, unweighted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<f64>,
}

impl Default for ScoringParams {
    fn default() -> Self {
        Self {
            formulas: FormulaParams::default(),
            margin: 0.03,
            head_margin: 0.0,
            trunk_margin: 0.0,
            ik_step: SCORING_IK_STEP,
            clearance: None,
        }
    }
}

/// The floor frame (x, y, cos yaw, sin yaw) a keep-out zone is given in: the person's support
/// by default, an object by name, a body frame at the scene's default state, or the world.
fn keep_out_frame(scene: &Scene, frame: Option<&str>, task: &str) -> Result<[f64; 4], TocError> {
    let planar = |x: f64, y: f64, yaw: f64| [x, y, yaw.cos(), yaw.sin()];
    let name = frame.unwrap_or(&scene.person.on);
    if name == "world" {
        return Ok(planar(0.0, 0.0, 0.0));
    }
    if let Some(o) = scene.objects.iter().find(|o| o.name == name) {
        return Ok(planar(o.pose.x, o.pose.y, o.pose.yaw_deg.to_radians()));
    }
    if let Ok(f) = name.parse::<BodyFrame>() {
        let inst = scene
            .instantiate(&scene.default_state())
            .map_err(|e| TocError::World(e.to_string()))?;
        let p = inst.person.frame(f);
        let x_axis = p.rotation * glam::DVec3::X;
        return Ok(planar(
            p.translation.x,
            p.translation.y,
            x_axis.y.atan2(x_axis.x),
        ));
    }
    Err(TocError::Task {
        task: task.to_string(),
        message: format!(
            "preferences: KeepOut frame \"{name}\" is neither an object of scene \"{}\", a body frame nor \"world\"",
            scene.name
        ),
    })
}

/// The paper's formulas on an engine's arm.
impl FormulaParams {
    /// Joint-limit weights T for an arm configuration (continuous joints: 1).
    pub fn arm_weights(&self, engine: &Engine, q: &[f64; 7]) -> [f64; 7] {
        let mut t = [1.0; 7];
        let (limits, continuous) = (engine.limits(), engine.continuous());
        for i in 0..engine.arm_dof() {
            if !continuous[i] {
                let (lo, hi) = limits[i];
                t[i] = self.joint_limit_weight(q[i], lo, hi);
            }
        }
        t
    }

    /// JLWKI of an arm configuration.
    pub fn arm_jlwki(&self, engine: &Engine, q: &[f64; 7], torso: f64) -> f64 {
        self.jlwki(&engine.jacobian(q, torso), &self.arm_weights(engine, q))
    }
}

/// One robot configuration: base pose, torso height and the controllable objects' DoF values
/// (in the order of [`Problem::dofs`], in the scene's units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Config {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    pub torso: f64,
    pub dofs: Vec<f64>,
}

/// The score of one configuration, goal by goal (already maximised over the free parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigScore {
    /// W(r, x_k): a collision-free IK solution exists.
    pub reached: Vec<bool>,
    /// F(r, x_k): the best JLWKI among collision-free solutions (0 when unreached).
    pub jlwki: Vec<f64>,
    /// The arm solution achieving F, and the index of the free-parameter sample it used.
    pub solutions: Vec<Option<([f64; 7], usize)>>,
    /// For each goal, the index of the goal-freedom sample that solution reaches (into
    /// [`Problem::goal_turns`]; 0 = the nominal pose, always 0 for a goal without freedom).
    pub turns: Vec<usize>,
    /// The base, torso, head or parked arm collides (or the base is in a keep-out zone).
    pub body_collides: bool,
    /// Negative pull toward the goals, used only when the whole set reaches nothing.
    pub heuristic: f64,
}

/// Why one goal is or is not reached from a configuration (best over the free parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalDiagnosis {
    pub goal: usize,
    pub frame: String,
    /// IK solutions that exist ignoring collisions.
    pub ik_solutions: usize,
    /// Of those, the collision-free ones.
    pub collision_free: usize,
    /// Best JLWKI among the collision-free solutions (0 when none).
    pub best_jlwki: f64,
    /// For an unreached goal with IK solutions: what the best-JLWKI solution's arm touches
    /// (arm link, then a scene object or body part in words, "the bed", "the person's chin",
    /// or a robot link name).
    pub blocked_by: Option<(String, String)>,
    /// For a goal with freedom, the sample of the best collision-free solution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn: Option<crate::task::ToolTurn>,
    /// For a stroke: how far it is followed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke: Option<StrokeDiagnosis>,
}

/// How far a stroke is followed from a configuration, and where and why it is lost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrokeDiagnosis {
    pub name: String,
    /// Waypoints of the placed stroke (at most 1 cm and 5° apart).
    pub waypoints: usize,
    /// Waypoints followed from its start.
    pub followed: usize,
    /// The fraction of its steps followed (1: to the end).
    pub fraction: f64,
    /// The first waypoint no chain reaches (0-based), and why, in words.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lost_at: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
    /// The arm's states along the followed part, one per waypoint (for motions and pictures).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 7]>,
}

/// Why a configuration reaches what it reaches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigDiagnosis {
    /// The body link that touches the world (then no goal is reachable), if any.
    pub body_hit: Option<String>,
    /// What that link touches, in words ("the wall", "the person's left shin").
    #[serde(default)]
    pub body_hit_what: Option<String>,
    pub keep_out: bool,
    pub goals: Vec<GoalDiagnosis>,
}

/// The score of a set of configurations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetScore {
    pub objective: f64,
    pub reachability: f64,
    pub manipulability: f64,
    /// Indices of the configurations in the best-scoring subset (the others add nothing).
    pub used: Vec<usize>,
}

/// A world prepared for one free-parameter sample: collision geometry and the goals in the world.
struct PreparedWorld {
    collision: CollisionWorld,
    goals: Vec<Pose>,
    /// Each stroke's waypoints in the world (see [`crate::task::Stroke::place`]).
    strokes: Vec<Vec<Pose>>,
}

/// Reused buffers, one per thread: the hot path does not allocate after warm-up.
#[derive(Default)]
struct Scratch {
    solutions: Vec<[f64; 7]>,
    /// The solutions of every sample of a goal's freedom, with the sample's index.
    candidates: Vec<([f64; 7], usize)>,
    order: Vec<(f64, usize)>,
    /// Stroke waypoints in the solver's frame, and the stroke follower's buffers.
    targets: Vec<Pose>,
    stroke: StrokeScratch,
    /// Per goal, where the solution last found free was (see [`Scratch::any_free_solution`]),
    /// and the pans it solves.
    free_hint: Vec<f64>,
    pans: Vec<f64>,
}

impl Scratch {
    /// Is any of goal `k`'s IK solutions at `target` free? Solved and tried from the branch
    /// found free last time for that goal outward ([`Engine::solve_first`]): the error
    /// samples of robust TOC and the trials move a goal a little, and the same branch is
    /// usually free again, so most reach tests solve one pan of the PR2's arm instead of
    /// all of them. Only the work changes, never the answer.
    fn any_free_solution(
        &mut self,
        k: usize,
        mut free: impl FnMut(&[f64; 7]) -> bool,
        engine: &Engine,
        target: &Pose,
        torso: f64,
        step: f64,
    ) -> bool {
        if self.free_hint.len() <= k {
            self.free_hint.resize(k + 1, f64::NAN);
        }
        let hint = self.free_hint[k];
        match engine.solve_first(
            target,
            torso,
            step,
            if hint.is_finite() { hint } else { 0.0 },
            &mut self.pans,
            &mut self.solutions,
            &mut free,
        ) {
            Some(h) => {
                self.free_hint[k] = h;
                true
            }
            None => false,
        }
    }

    /// `order` = the candidates by descending JLWKI (ties in candidate order).
    fn rank_by_jlwki(&mut self, f: &FormulaParams, engine: &Engine, torso: f64) {
        self.order.clear();
        for (i, (q, _)) in self.candidates.iter().enumerate() {
            self.order.push((f.arm_jlwki(engine, q, torso), i));
        }
        self.order
            .sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// The samples of a goal's freedom that share a tool axis: the axis's tilt (a rotation in the
/// tool frame) and each sample's index and roll (rad).
type AxisGroup = (Pose, Vec<(usize, f64)>);

/// One scoring problem: scene, task, the uncontrollable parameters h, and the parameters.
pub struct Problem {
    pub engine: Arc<Engine>,
    pub scene: Scene,
    pub task: Task,
    /// h: the person's offset on the bed or chair (m).
    pub person_offset: DVec2,
    /// The whole body's yaw on its support (rad): 0 but in error samples.
    pub person_yaw: f64,
    /// b: the free-parameter samples (neck yaw, rad).
    pub neck_yaws: Vec<f64>,
    /// Controllable DoF, bounds narrowed by the task's preferences.
    pub dofs: Vec<DofSpec>,
    pub params: ScoringParams,
    /// The discrete layout: for each uncontrollable object (in
    /// [`Scene::uncontrollable_objects`] order) the index of its pose variant; empty = nominal.
    pub layout: Vec<usize>,
    /// Keep-out zones: the floor frame they are in (x, y, cos yaw, sin yaw) and the rectangle.
    keep_out: Vec<([f64; 4], [f64; 2], [f64; 2])>,
    /// When nothing is controllable, the worlds never change: one per neck yaw, built once.
    fixed_worlds: Option<Vec<PreparedWorld>>,
    /// Per goal, the samples of its freedom (nominal first) and their rotations in the tool
    /// frame, built once so scoring does not allocate.
    turns: Vec<Vec<(crate::task::ToolTurn, Pose)>>,
    /// Per goal with freedom, its samples grouped by tool axis: the axis's tilt (a rotation in
    /// the tool frame) and the samples rolled about it (index into `turns`, roll in rad), both
    /// in coarse-to-fine order. Used when [`Problem::roll_joint`] is set.
    axis_groups: Vec<Vec<AxisGroup>>,
    /// The arm's last joint when it is a continuous roll about the tool's x axis through the
    /// tool point (the PR2's wrist roll): then a rolled goal's IK solutions are the nominal
    /// ones with that joint turned, their JLWKI unchanged (the Jacobian only turns about the
    /// tool axis; continuous joints have weight 1), and a free roll costs collision checks,
    /// not IK solves.
    /// With it, the first arm segment that joint moves: the shapes before it are checked
    /// once per solution, only the rest once per roll.
    roll_joint: Option<(usize, usize)>,
}

/// Lower and upper bounds of one configuration's coordinates `[x, y, yaw, torso, dofs...]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigBounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Problem {
    pub fn new(
        engine: Arc<Engine>,
        scene: Scene,
        task: Task,
        person_offset: DVec2,
        params: ScoringParams,
    ) -> Result<Problem, TocError> {
        let mut problem = Problem::unprepared(engine, scene, task, person_offset, params)?;
        problem.prepare()?;
        Ok(problem)
    }

    /// [`Problem::new`] without building the worlds, for constructors that set more first.
    fn unprepared(
        engine: Arc<Engine>,
        scene: Scene,
        task: Task,
        person_offset: DVec2,
        params: ScoringParams,
    ) -> Result<Problem, TocError> {
        for (name, v) in [
            ("margin", params.margin),
            ("head margin", params.head_margin),
            ("trunk margin", params.trunk_margin),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(TocError::Invalid(format!(
                    "{name} = {v} must be a finite number >= 0"
                )));
            }
        }
        if let Some(d0) = params.clearance
            && !(d0.is_finite() && d0 > 0.0)
        {
            return Err(TocError::Invalid(format!(
                "clearance = {d0} must be a finite distance > 0 (m)"
            )));
        }
        if !(params.ik_step.is_finite() && params.ik_step > 0.0) {
            return Err(TocError::Invalid(format!(
                "ik step = {} must be a finite number > 0",
                params.ik_step
            )));
        }
        let scene = scene.with_mount_resolved().map_err(TocError::Invalid)?;
        let [lo, hi] = engine.spec.torso_range();
        let t = scene.robot.torso;
        if t[0] < lo - 1e-9 || t[1] > hi + 1e-9 {
            return Err(TocError::Invalid(format!(
                "robot.torso = ({}, {}) is outside {}'s {} range ({lo}, {hi}) m",
                t[0],
                t[1],
                engine.robot_name(),
                if engine.spec.is_mounted() {
                    "mount height"
                } else {
                    "torso"
                }
            )));
        }
        let mut dofs = scene.controllable_dofs();
        let mut keep_out = Vec::new();
        for p in &task.preferences {
            match p {
                Preference::DofRange { dof, min, max } => {
                    // A preference for an object the scene does not have (a wheelchair scene
                    // and a bed preference) does not apply. Angles are written in degrees.
                    if let Some(d) = dofs.iter_mut().find(|d| &d.name == dof) {
                        let (min, max) = &if d.unit == "rad" {
                            (min.to_radians(), max.to_radians())
                        } else {
                            (*min, *max)
                        };
                        let (lo, hi) = (d.min.max(*min), d.max.min(*max));
                        if lo > hi {
                            return Err(TocError::Task {
                                task: task.name.clone(),
                                message: format!(
                                    "preference {dof} in [{min}, {max}] does not overlap the scene's range [{}, {}]",
                                    d.min, d.max
                                ),
                            });
                        }
                        d.min = lo;
                        d.max = hi;
                        d.default = d.default.clamp(lo, hi);
                    }
                }
                Preference::KeepOut { x, y, frame } => keep_out.push((
                    keep_out_frame(&scene, frame.as_deref(), &task.name)?,
                    *x,
                    *y,
                )),
            }
        }
        let turns: Vec<Vec<(crate::task::ToolTurn, Pose)>> = task
            .goals
            .iter()
            .map(|g| {
                g.freedom
                    .samples()
                    .into_iter()
                    .map(|t| (t, Pose::new(DVec3::ZERO, t.rotation())))
                    .collect()
            })
            .collect();
        let axis_groups = turns.iter().map(|t| axis_groups(t)).collect();
        let roll_joint = roll_joint(&engine);
        let mut neck_yaws = scene.free_neck_yaw.clone();
        if neck_yaws.is_empty() {
            neck_yaws.push(0.0);
        }
        Ok(Problem {
            engine,
            scene,
            task,
            person_offset,
            person_yaw: 0.0,
            neck_yaws,
            dofs,
            params,
            layout: Vec::new(),
            keep_out,
            fixed_worlds: None,
            turns,
            axis_groups,
            roll_joint,
        })
    }

    /// This problem's search space (DoF bounds after preferences) in another scene, person
    /// place, parameters or layout: every variant below is one of these, its worlds built once.
    fn derived(
        &self,
        scene: Scene,
        person_offset: DVec2,
        person_yaw: f64,
        params: ScoringParams,
        layout: &[usize],
    ) -> Result<Problem, TocError> {
        let mut p = Problem::unprepared(
            self.engine.clone(),
            scene,
            self.task.clone(),
            person_offset,
            params,
        )?;
        p.dofs = self.dofs.clone();
        p.person_yaw = person_yaw;
        p.layout = layout.to_vec();
        p.prepare()?;
        Ok(p)
    }

    /// Checks the scene instantiates for every free-parameter sample, and caches the worlds
    /// when nothing in them is controllable.
    fn prepare(&mut self) -> Result<(), TocError> {
        self.fixed_worlds = None;
        let defaults: Vec<f64> = self.dofs.iter().map(|d| d.default).collect();
        let mut worlds = Vec::with_capacity(self.neck_yaws.len());
        for &b in &self.neck_yaws {
            worlds.push(self.prepare_world(&defaults, b)?);
        }
        if self.dofs.is_empty() {
            self.fixed_worlds = Some(worlds);
        }
        Ok(())
    }

    /// The same problem in another discrete layout (a pose variant per uncontrollable object).
    pub fn with_layout(&self, layout: &[usize]) -> Result<Problem, TocError> {
        let objects = self.scene.uncontrollable_objects();
        if layout.len() > objects.len() {
            return Err(TocError::Invalid(format!(
                "layout names {} variants but the scene has {} uncontrollable objects",
                layout.len(),
                objects.len()
            )));
        }
        for ((name, n), &v) in objects.iter().zip(layout) {
            if v >= *n {
                return Err(TocError::Invalid(format!(
                    "layout: '{name}' has {n} poses (0…{}), not {v}",
                    n - 1
                )));
            }
        }
        self.derived(
            self.scene.clone(),
            self.person_offset,
            self.person_yaw,
            self.params,
            layout,
        )
    }

    /// Every discrete layout of the scene: the cartesian product of the uncontrollable objects'
    /// pose variants (one empty layout when there are none).
    pub fn layouts(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new()];
        for (_, n) in self.scene.uncontrollable_objects() {
            out = out
                .into_iter()
                .flat_map(|l| {
                    (0..n).map(move |v| {
                        let mut l = l.clone();
                        l.push(v);
                        l
                    })
                })
                .collect();
        }
        out
    }

    /// The same problem for another body in the same place (scene, task, offset, layout and
    /// search space unchanged).
    pub fn with_body(&self, model: crate::world::BodyModel) -> Result<Problem, TocError> {
        let mut scene = self.scene.clone();
        scene.person.model = model;
        scene
            .validate()
            .map_err(|e| TocError::World(e.to_string()))?;
        self.derived(
            scene,
            self.person_offset,
            self.person_yaw,
            self.params,
            &self.layout,
        )
    }

    /// The same problem with another person offset and margin (e.g. a training sample).
    pub fn with_person(&self, person_offset: DVec2, margin: f64) -> Result<Problem, TocError> {
        self.variant(person_offset, margin, 0.0)
    }

    /// The same problem with another person offset, margin, and every free neck-yaw sample
    /// turned by `neck_yaw_error` (rad): the Monte-Carlo test worlds.
    pub fn variant(
        &self,
        person_offset: DVec2,
        margin: f64,
        neck_yaw_error: f64,
    ) -> Result<Problem, TocError> {
        self.variant_turned(person_offset, margin, neck_yaw_error, 0.0)
    }

    /// [`Problem::variant`] with the whole body also turned by `person_yaw` (rad) on its
    /// support.
    pub fn variant_turned(
        &self,
        person_offset: DVec2,
        margin: f64,
        neck_yaw_error: f64,
        person_yaw: f64,
    ) -> Result<Problem, TocError> {
        let mut params = self.params;
        params.margin = margin;
        params.head_margin = params.head_margin.min(margin);
        params.trunk_margin = params.trunk_margin.min(margin);
        let mut scene = self.scene.clone();
        for b in scene.free_neck_yaw.iter_mut() {
            *b += neck_yaw_error;
        }
        if scene.free_neck_yaw.is_empty() && neck_yaw_error != 0.0 {
            scene.free_neck_yaw.push(neck_yaw_error);
        }
        self.derived(
            scene,
            person_offset,
            self.person_yaw + person_yaw,
            params,
            &self.layout,
        )
    }

    fn prepare_world(&self, dofs: &[f64], neck_yaw: f64) -> Result<PreparedWorld, TocError> {
        let state = EnvState {
            dofs: dofs.to_vec(),
            person_offset: self.person_offset,
            neck_yaw,
            person_yaw: self.person_yaw,
        };
        let inst = self
            .scene
            .instantiate_variant(&state, &self.layout)
            .map_err(|e| TocError::World(e.to_string()))?;
        let goals = self
            .task
            .goals
            .iter()
            .map(|g| inst.person.place(g.frame, &g.pose))
            .collect();
        let (m, head, trunk) = (
            self.params.margin,
            self.params.head_margin,
            self.params.trunk_margin,
        );
        let person_margin = |f: BodyFrame| match f {
            BodyFrame::Head | BodyFrame::Mouth | BodyFrame::Chin => head,
            BodyFrame::Neck | BodyFrame::Torso => trunk,
            _ => m,
        };
        let strokes = self
            .task
            .strokes
            .iter()
            .map(|st| st.place(&inst.person))
            .collect();
        Ok(PreparedWorld {
            collision: CollisionWorld::with_part_margins(&inst, m, &person_margin),
            goals,
            strokes,
        })
    }

    /// The world of this problem (its person offset and layout) at given DoF values, with the
    /// neck straight: what pictures of the scene show.
    pub fn world_instance(&self, dofs: &[f64]) -> Result<crate::world::WorldInstance, TocError> {
        let state = EnvState {
            dofs: dofs.to_vec(),
            person_offset: self.person_offset,
            neck_yaw: 0.0,
            person_yaw: self.person_yaw,
        };
        self.scene
            .instantiate_variant(&state, &self.layout)
            .map_err(|e| TocError::World(e.to_string()))
    }

    /// Goal poses in the world for given DoF values and neck yaw.
    pub fn goal_poses(&self, dofs: &[f64], neck_yaw: f64) -> Result<Vec<Pose>, TocError> {
        Ok(self.prepare_world(dofs, neck_yaw)?.goals)
    }

    pub fn goal_count(&self) -> usize {
        self.task.goals.len()
    }

    /// Does scoring turn the arm's last joint for a free roll instead of solving IK per roll
    /// (see `roll_joint`)?
    pub fn rolls_by_joint(&self) -> bool {
        self.roll_joint.is_some()
    }

    /// The same problem solving IK for every freedom sample, for tests of the roll shortcut.
    #[doc(hidden)]
    pub fn without_roll_shortcut(mut self) -> Problem {
        self.roll_joint = None;
        self
    }

    /// The samples of goal `k`'s freedom scoring tries, nominal first.
    pub fn goal_turns(&self, k: usize) -> impl Iterator<Item = crate::task::ToolTurn> + '_ {
        self.turns[k].iter().map(|(t, _)| *t)
    }

    /// Goal `k`'s world pose `goal` turned by its freedom sample `turn` (the pose itself for
    /// the nominal sample, unchanged to the bit).
    pub fn turned_goal(&self, k: usize, goal: &Pose, turn: usize) -> Pose {
        if turn == 0 {
            *goal
        } else {
            goal.mul_pose(&self.turns[k][turn].1)
        }
    }

    /// The clearance factor of an arm solution ([`FormulaParams::clearance_factor`] of its
    /// closest distance to the world), 1 when clearance-aware dexterity is off.
    fn clearance_factor(
        &self,
        world: &CollisionWorld,
        base: &Pose,
        torso: f64,
        q: &[f64; 7],
    ) -> f64 {
        match self.params.clearance {
            None => 1.0,
            Some(d0) => {
                let d = self.engine.arm_clearance(world, base, torso, q, d0);
                self.params.formulas.clearance_factor(d, d0)
            }
        }
    }

    /// The farthest planar distance (m) from the base's centre at which a goal may still be
    /// reached: the arm's reach from the shoulder-pan axis plus the axis's offset from the
    /// base centre (PR2: 1.0 + 0.2 m), with room to spare.
    pub fn base_reach(&self) -> f64 {
        self.engine.reach() + 0.25
    }

    /// Bounds of one configuration's search coordinates `[u, v, yaw, torso, dofs...]`: the base
    /// position in the base region's axes (the world's unless the scene turns the region) and
    /// the yaw relative to them, so that a room drawn at any angle is searched alike.
    pub fn config_bounds(&self) -> ConfigBounds {
        let r = &self.scene.robot;
        let turn = std::f64::consts::TAU + 1e-4;
        let mut lower = vec![r.base_x[0], r.base_y[0], -turn, r.torso[0]];
        let mut upper = vec![r.base_x[1], r.base_y[1], turn, r.torso[1]];
        for d in &self.dofs {
            lower.push(d.min);
            upper.push(d.max);
        }
        ConfigBounds { lower, upper }
    }

    /// Coordinates per configuration.
    pub fn config_dim(&self) -> usize {
        4 + self.dofs.len()
    }

    /// Splits a search vector (see [`Problem::config_bounds`]) into world configurations.
    pub fn decode(&self, v: &[f64]) -> Vec<Config> {
        let r = &self.scene.robot;
        let turn = r.base_region_yaw_deg.to_radians();
        v.chunks(self.config_dim())
            .map(|c| {
                let (x, y) = r.region_to_world(c[0], c[1]);
                Config {
                    x,
                    y,
                    yaw: c[2] + turn,
                    torso: c[3],
                    dofs: c[4..].to_vec(),
                }
            })
            .collect()
    }

    /// World configurations as one search vector (the inverse of [`Problem::decode`]).
    pub fn encode(&self, configs: &[Config]) -> Vec<f64> {
        let r = &self.scene.robot;
        let turn = r.base_region_yaw_deg.to_radians();
        let mut v = Vec::with_capacity(configs.len() * self.config_dim());
        for c in configs {
            let (u, w) = r.world_to_region(c.x, c.y);
            // Local yaw in (−π, π], well inside the search's ±2π bounds.
            let yaw = std::f64::consts::PI
                - (std::f64::consts::PI - (c.yaw - turn)).rem_euclid(std::f64::consts::TAU);
            v.extend_from_slice(&[u, w, yaw, c.torso]);
            v.extend_from_slice(&c.dofs);
        }
        v
    }

    /// The same configuration with its base clamped into the base region and its torso and
    /// DoF into their bounds.
    pub fn clamp_config(&self, c: &Config) -> Config {
        let b = self.config_bounds();
        let r = &self.scene.robot;
        let (x, y) = r.clamp_to_region(c.x, c.y);
        Config {
            x,
            y,
            yaw: c.yaw,
            torso: c.torso.clamp(b.lower[3], b.upper[3]),
            dofs: c
                .dofs
                .iter()
                .enumerate()
                .map(|(i, v)| v.clamp(b.lower[4 + i], b.upper[4 + i]))
                .collect(),
        }
    }

    fn in_keep_out(&self, x: f64, y: f64) -> bool {
        self.keep_out.iter().any(|(f, kx, ky)| {
            let (dx, dy) = (x - f[0], y - f[1]);
            let (lx, ly) = (f[2] * dx + f[3] * dy, -f[3] * dx + f[2] * dy);
            lx >= kx[0] && lx <= kx[1] && ly >= ky[0] && ly <= ky[1]
        })
    }

    /// The prepared worlds (one per free-parameter sample) at these DoF values: the cached
    /// ones when nothing is controllable, else built into `built`.
    fn worlds_at<'a>(
        &'a self,
        dofs: &[f64],
        built: &'a mut Vec<PreparedWorld>,
    ) -> &'a [PreparedWorld] {
        match &self.fixed_worlds {
            Some(w) => w,
            None => {
                built.extend(
                    self.neck_yaws
                        .iter()
                        .filter_map(|&b| self.prepare_world(dofs, b).ok()),
                );
                built
            }
        }
    }

    /// The worlds of a configuration's DoF values, one per free-parameter sample (neck yaw):
    /// the collision world and the goal poses in the world frame, for the arm-motion planner.
    pub fn with_worlds<R>(
        &self,
        dofs: &[f64],
        f: impl FnOnce(&[(&CollisionWorld, &[Pose])]) -> R,
    ) -> R {
        let mut built = Vec::new();
        let worlds = self.worlds_at(dofs, &mut built);
        let views: Vec<(&CollisionWorld, &[Pose])> = worlds
            .iter()
            .map(|w| (&w.collision, &w.goals[..]))
            .collect();
        f(&views)
    }

    /// Scores one configuration: W and F for every goal, maximised over the free parameters.
    pub fn score_config(&self, c: &Config) -> ConfigScore {
        let n = self.goal_count();
        let mut score = ConfigScore {
            reached: vec![false; n],
            jlwki: vec![0.0; n],
            solutions: vec![None; n],
            turns: vec![0; n],
            body_collides: false,
            heuristic: 0.0,
        };
        let engine = &*self.engine;
        let base = engine.root_pose(c.x, c.y, c.yaw, c.torso);
        let to_base = engine.ik_frame_pose(c.x, c.y, c.yaw, c.torso).inverse();
        let torso = engine.torso_joint_value(c.torso);
        let f = &self.params.formulas;
        let mut built = Vec::new();
        let worlds = self.worlds_at(&c.dofs, &mut built);
        let keep_out = self.in_keep_out(c.x, c.y);
        let mut any_body_free = false;
        SCRATCH.with(|s| {
            let s = &mut *s.borrow_mut();
            for (bi, w) in worlds.iter().enumerate() {
                if keep_out || engine.body.body_collides(&w.collision, &base, torso) {
                    continue;
                }
                any_body_free = true;
                for (k, goal) in w.goals.iter().enumerate() {
                    // A stroke's F comes from the first head pose it is followed in.
                    if let Some(si) = self.task.goals[k].stroke {
                        if !score.reached[k]
                            && let Some((q0, worst)) =
                                self.follow_stroke(s, w, si, &to_base, &base, torso, true)
                        {
                            score.reached[k] = true;
                            score.jlwki[k] = worst;
                            score.solutions[k] = Some((q0, bi));
                        }
                        continue;
                    }
                    // The roll shortcut stops at the first free solution; clearance weighting
                    // needs the general loop's bound instead.
                    if self.turns[k].len() > 1
                        && self.params.clearance.is_none()
                        && let Some(j) = self.roll_joint
                    {
                        self.score_rolled_goal(
                            s, &mut score, k, j, goal, &to_base, w, bi, &base, torso,
                        );
                        continue;
                    }
                    s.candidates.clear();
                    for t in 0..self.turns[k].len() {
                        let target = to_base.mul_pose(&self.turned_goal(k, goal, t));
                        engine.solve(&target, torso, self.params.ik_step, &mut s.solutions);
                        s.candidates.extend(s.solutions.iter().map(|q| (*q, t)));
                    }
                    if s.candidates.is_empty() {
                        continue;
                    }
                    s.rank_by_jlwki(f, engine, torso);
                    for &(value, i) in &s.order {
                        // Only a better solution than one found for another b can change F
                        // (weighting by clearance only lowers a value).
                        if score.reached[k] && value <= score.jlwki[k] {
                            break;
                        }
                        let (q, t) = s.candidates[i];
                        if !engine.solution_collides(&w.collision, &base, torso, &q) {
                            let weighted = if self.params.clearance.is_some() {
                                value * self.clearance_factor(&w.collision, &base, torso, &q)
                            } else {
                                value
                            };
                            if !score.reached[k] || weighted > score.jlwki[k] {
                                score.reached[k] = true;
                                score.jlwki[k] = weighted;
                                score.solutions[k] = Some((q, bi));
                                score.turns[k] = t;
                            }
                            if self.params.clearance.is_none() {
                                break;
                            }
                        }
                    }
                }
            }
        });
        score.body_collides = !any_body_free;
        score.heuristic =
            self.heuristic(c, worlds.first().map(|w| &w.goals[..]), score.body_collides);
        score
    }

    /// Follows stroke `si` in world `w` ([`crate::motion::stroke::follow`]): the chain's first
    /// state and, with `score`, its worst JLWKI (weighted by clearance when that is on; 0
    /// without `score`), when the stroke is followed to its end.
    #[allow(clippy::too_many_arguments)]
    fn follow_stroke(
        &self,
        s: &mut Scratch,
        w: &PreparedWorld,
        si: usize,
        to_base: &Pose,
        base: &Pose,
        torso: f64,
        score: bool,
    ) -> Option<([f64; 7], f64)> {
        let engine = &*self.engine;
        let space = ArmSpace::new(engine, &w.collision, *base, torso, DEFAULT_RESOLUTION);
        s.targets.clear();
        s.targets
            .extend(w.strokes[si].iter().map(|p| to_base.mul_pose(p)));
        if !stroke_follow::follow(&space, &s.targets, self.params.ik_step, &mut s.stroke) {
            return None;
        }
        let q0 = *s.stroke.path.first()?;
        if !score {
            return Some((q0, 0.0));
        }
        let f = &self.params.formulas;
        let worst = s
            .stroke
            .path
            .iter()
            .map(|q| {
                f.arm_jlwki(engine, q, torso) * self.clearance_factor(&w.collision, base, torso, q)
            })
            .fold(f64::INFINITY, f64::min);
        Some((q0, worst))
    }

    /// Stroke `si` followed from configuration `c` in its first world in which it is followed
    /// to the end (else in the first world, as far as it goes), for explanations and motions:
    /// the follow, and the world's index.
    pub fn stroke_follow(&self, c: &Config, si: usize) -> Option<(StrokeFollow, usize)> {
        let engine = &*self.engine;
        let base = engine.root_pose(c.x, c.y, c.yaw, c.torso);
        let to_base = engine.ik_frame_pose(c.x, c.y, c.yaw, c.torso).inverse();
        let torso = engine.torso_joint_value(c.torso);
        let mut built = Vec::new();
        let worlds = self.worlds_at(&c.dofs, &mut built);
        let mut first: Option<(StrokeFollow, usize)> = None;
        let mut scratch = StrokeScratch::default();
        for (bi, w) in worlds.iter().enumerate() {
            if engine.body.body_collides(&w.collision, &base, torso) {
                continue;
            }
            let space = ArmSpace::new(engine, &w.collision, base, torso, DEFAULT_RESOLUTION);
            let targets: Vec<Pose> = w
                .strokes
                .get(si)?
                .iter()
                .map(|p| to_base.mul_pose(p))
                .collect();
            let f =
                stroke_follow::follow_detail(&space, &targets, self.params.ik_step, &mut scratch);
            if f.complete() {
                return Some((f, bi));
            }
            if first.as_ref().is_none_or(|(g, _)| f.followed > g.followed) {
                first = Some((f, bi));
            }
        }
        first
    }

    /// Stroke `si`'s waypoints in the world at these DoF values (first head pose).
    pub fn stroke_waypoints(&self, dofs: &[f64], si: usize) -> Result<Vec<Pose>, TocError> {
        Ok(self
            .prepare_world(dofs, self.neck_yaws[0])?
            .strokes
            .get(si)
            .cloned()
            .unwrap_or_default())
    }

    /// [`Problem::score_config`]'s goal `k` (with freedom) on an arm whose joint `j` rolls the
    /// tool: one IK solve per tool axis, then the solutions in descending JLWKI, each tried
    /// at the axis's rolls coarse to fine; the first collision-free one is the best.
    #[allow(clippy::too_many_arguments)]
    fn score_rolled_goal(
        &self,
        s: &mut Scratch,
        score: &mut ConfigScore,
        k: usize,
        (j, moved): (usize, usize),
        goal: &Pose,
        to_base: &Pose,
        w: &PreparedWorld,
        bi: usize,
        base: &Pose,
        torso: f64,
    ) {
        let engine = &*self.engine;
        let f = &self.params.formulas;
        s.candidates.clear();
        for (gi, (tilt, _)) in self.axis_groups[k].iter().enumerate() {
            let target = to_base.mul_pose(&goal.mul_pose(tilt));
            engine.solve(&target, torso, self.params.ik_step, &mut s.solutions);
            s.candidates.extend(s.solutions.iter().map(|q| (*q, gi)));
        }
        s.rank_by_jlwki(f, engine, torso);
        for &(value, i) in &s.order {
            if score.reached[k] && value <= score.jlwki[k] {
                return;
            }
            let (q, gi) = s.candidates[i];
            // What the roll does not move collides alike at every roll.
            if engine
                .body
                .arm_part_collides(&w.collision, base, torso, &q, 0..moved)
            {
                continue;
            }
            for &(t, roll) in &self.axis_groups[k][gi].1 {
                let q = rolled(q, j, roll);
                if !engine
                    .body
                    .arm_part_collides(&w.collision, base, torso, &q, moved..usize::MAX)
                {
                    score.reached[k] = true;
                    score.jlwki[k] = value;
                    score.solutions[k] = Some((q, bi));
                    score.turns[k] = t;
                    return;
                }
            }
        }
    }

    /// [`Problem::reach_more_goals`]'s goal `k` (with freedom) on an arm whose joint `j` rolls
    /// the tool: one IK solve per tool axis, each solution tried at the axis's rolls.
    #[allow(clippy::too_many_arguments)]
    fn reach_rolled_goal(
        &self,
        s: &mut Scratch,
        k: usize,
        (j, moved): (usize, usize),
        goal: &Pose,
        to_base: &Pose,
        w: &PreparedWorld,
        base: &Pose,
        torso: f64,
        ignore_arm_collisions: bool,
    ) -> bool {
        let engine = &*self.engine;
        for (tilt, rolls) in &self.axis_groups[k] {
            let target = to_base.mul_pose(&goal.mul_pose(tilt));
            engine.solve(&target, torso, self.params.ik_step, &mut s.solutions);
            if ignore_arm_collisions {
                if !s.solutions.is_empty() {
                    return true;
                }
                continue;
            }
            for q in &s.solutions {
                if engine
                    .body
                    .arm_part_collides(&w.collision, base, torso, q, 0..moved)
                {
                    continue;
                }
                for &(_, roll) in rolls {
                    let q = rolled(*q, j, roll);
                    if !engine.body.arm_part_collides(
                        &w.collision,
                        base,
                        torso,
                        &q,
                        moved..usize::MAX,
                    ) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// W alone, goal by goal: `reached[k]` is set when goal k has a collision-free IK solution
    /// at some free-parameter sample (no JLWKI, the first free solution will do), or, with
    /// `ignore_arm_collisions`, any IK solution from a base that does not collide. Cheaper than
    /// [`Problem::score_config`]: what the robust objective and grid bounds need. Returns
    /// false when the body collides at every sample (then nothing is reached).
    pub fn reached_goals(
        &self,
        c: &Config,
        ignore_arm_collisions: bool,
        reached: &mut [bool],
    ) -> bool {
        reached.iter_mut().for_each(|r| *r = false);
        self.reach_more_goals(c, ignore_arm_collisions, reached)
    }

    /// As [`Problem::reached_goals`], adding to `reached` and checking only the goals not
    /// already in it: a set's later configurations need not solve what an earlier one
    /// reached.
    pub fn reach_more_goals(
        &self,
        c: &Config,
        ignore_arm_collisions: bool,
        reached: &mut [bool],
    ) -> bool {
        let engine = &*self.engine;
        let base = engine.root_pose(c.x, c.y, c.yaw, c.torso);
        let to_base = engine.ik_frame_pose(c.x, c.y, c.yaw, c.torso).inverse();
        let torso = engine.torso_joint_value(c.torso);
        if self.in_keep_out(c.x, c.y) {
            return false;
        }
        let mut built = Vec::new();
        let worlds = self.worlds_at(&c.dofs, &mut built);
        let mut any_body_free = false;
        SCRATCH.with(|s| {
            let s = &mut *s.borrow_mut();
            for w in worlds {
                if reached.iter().all(|r| *r) {
                    break;
                }
                if engine.body.body_collides(&w.collision, &base, torso) {
                    continue;
                }
                any_body_free = true;
                for (k, goal) in w.goals.iter().enumerate() {
                    if reached[k] {
                        continue;
                    }
                    if let Some(si) = self.task.goals[k].stroke {
                        reached[k] = if ignore_arm_collisions {
                            w.strokes[si].iter().all(|p| {
                                engine.solve(
                                    &to_base.mul_pose(p),
                                    torso,
                                    self.params.ik_step,
                                    &mut s.solutions,
                                );
                                !s.solutions.is_empty()
                            })
                        } else {
                            self.follow_stroke(s, w, si, &to_base, &base, torso, false)
                                .is_some()
                        };
                        continue;
                    }
                    if self.turns[k].len() > 1
                        && let Some(j) = self.roll_joint
                    {
                        reached[k] = self.reach_rolled_goal(
                            s,
                            k,
                            j,
                            goal,
                            &to_base,
                            w,
                            &base,
                            torso,
                            ignore_arm_collisions,
                        );
                        continue;
                    }
                    // Any sample of the goal's freedom will do: stop at the first reached.
                    for t in 0..self.turns[k].len() {
                        let target = to_base.mul_pose(&self.turned_goal(k, goal, t));
                        reached[k] = if ignore_arm_collisions {
                            engine.solve(&target, torso, self.params.ik_step, &mut s.solutions);
                            !s.solutions.is_empty()
                        } else {
                            s.any_free_solution(
                                k,
                                |q| !engine.solution_collides(&w.collision, &base, torso, q),
                                engine,
                                &target,
                                torso,
                                self.params.ik_step,
                            )
                        };
                        if reached[k] {
                            break;
                        }
                    }
                }
            }
        });
        any_body_free
    }

    /// Explains [`Problem::score_config`] goal by goal: how many IK solutions exist, how many
    /// are collision-free, and what blocks the best one. Slow (checks every solution); for
    /// people, not for the search.
    pub fn diagnose(&self, c: &Config) -> ConfigDiagnosis {
        let engine = &*self.engine;
        let base = engine.root_pose(c.x, c.y, c.yaw, c.torso);
        let to_base = engine.ik_frame_pose(c.x, c.y, c.yaw, c.torso).inverse();
        let torso = engine.torso_joint_value(c.torso);
        let f = &self.params.formulas;
        let mut goals: Vec<GoalDiagnosis> = self
            .task
            .goals
            .iter()
            .enumerate()
            .map(|(k, g)| GoalDiagnosis {
                goal: k,
                frame: g.frame.to_string(),
                ik_solutions: 0,
                collision_free: 0,
                best_jlwki: 0.0,
                blocked_by: None,
                turn: None,
                stroke: None,
            })
            .collect();
        let mut body_hit = None;
        let mut sols = Vec::new();
        for &b in &self.neck_yaws {
            let Ok(w) = self.prepare_world(&c.dofs, b) else {
                continue;
            };
            if let Some(hit) = engine.body.body_hit_detail(&w.collision, &base, torso) {
                body_hit = Some(hit);
                continue;
            }
            for (k, goal) in w.goals.iter().enumerate() {
                if self.task.goals[k].stroke.is_some() {
                    continue;
                }
                let free_goal = self.turns[k].len() > 1;
                let d = &mut goals[k];
                let mut count = 0;
                let mut free = 0;
                let mut best_blocked: Option<(f64, (String, String))> = None;
                for t in 0..self.turns[k].len() {
                    engine.solve(
                        &to_base.mul_pose(&self.turned_goal(k, goal, t)),
                        torso,
                        self.params.ik_step,
                        &mut sols,
                    );
                    count += sols.len();
                    for q in &sols {
                        let value = f.arm_jlwki(engine, q, torso);
                        match engine.solution_hit(&w.collision, &base, torso, q) {
                            None => {
                                free += 1;
                                let value =
                                    value * self.clearance_factor(&w.collision, &base, torso, q);
                                // Samples that tie (rolls of one solution differ by
                                // rounding only) go to the coarser one, as in scoring.
                                let better = if free_goal {
                                    d.turn.is_none() || value > d.best_jlwki + 1e-9
                                } else {
                                    value > d.best_jlwki
                                };
                                if better {
                                    d.best_jlwki = d.best_jlwki.max(value);
                                    if free_goal {
                                        d.turn = Some(self.turns[k][t].0);
                                    }
                                }
                            }
                            Some(hit) => {
                                if best_blocked.as_ref().is_none_or(|(v, _)| value > *v) {
                                    best_blocked = Some((value, hit));
                                }
                            }
                        }
                    }
                }
                d.ik_solutions = d.ik_solutions.max(count);
                d.collision_free = d.collision_free.max(free);
                if d.collision_free == 0 {
                    d.blocked_by = best_blocked.map(|(_, h)| h);
                } else {
                    d.blocked_by = None;
                }
            }
        }
        for (k, g) in self.task.goals.iter().enumerate() {
            let Some(si) = g.stroke else { continue };
            let Some((follow, bi)) = self.stroke_follow(c, si) else {
                continue;
            };
            let d = &mut goals[k];
            if let Ok(w) =
                self.prepare_world(&c.dofs, self.neck_yaws[bi.min(self.neck_yaws.len() - 1)])
            {
                if let Some(start) = w.strokes[si].first() {
                    engine.solve(
                        &to_base.mul_pose(start),
                        torso,
                        self.params.ik_step,
                        &mut sols,
                    );
                    d.ik_solutions = sols.len();
                    d.collision_free = sols
                        .iter()
                        .filter(|q| !engine.solution_collides(&w.collision, &base, torso, q))
                        .count();
                }
                if follow.complete() {
                    d.best_jlwki = follow
                        .path
                        .iter()
                        .map(|q| {
                            f.arm_jlwki(engine, q, torso)
                                * self.clearance_factor(&w.collision, &base, torso, q)
                        })
                        .fold(f64::INFINITY, f64::min);
                }
            }
            d.blocked_by = follow.lost.as_ref().and_then(|l| l.blocked_by.clone());
            d.stroke = Some(StrokeDiagnosis {
                name: self.task.strokes[si].name.clone(),
                waypoints: follow.waypoints,
                followed: follow.followed,
                fraction: follow.fraction(),
                lost_at: follow.lost.as_ref().map(|l| l.waypoint),
                why: follow.lost.map(|l| l.why),
                path: follow.path,
            });
        }
        if goals.iter().any(|g| g.ik_solutions > 0) {
            body_hit = None;
        }
        let (body_hit, body_hit_what) = body_hit.unzip();
        ConfigDiagnosis {
            body_hit,
            body_hit_what,
            keep_out: self.in_keep_out(c.x, c.y),
            goals,
        }
    }

    /// Does the robot's body (base, torso, head, parked arm) collide at this configuration, or
    /// stand in a keep-out zone? (At the first free-parameter sample.)
    pub fn body_collides(&self, c: &Config) -> bool {
        if self.in_keep_out(c.x, c.y) {
            return true;
        }
        let base = self.engine.root_pose(c.x, c.y, c.yaw, c.torso);
        let torso = self.engine.torso_joint_value(c.torso);
        let check = |w: &PreparedWorld| self.engine.body.body_collides(&w.collision, &base, torso);
        match &self.fixed_worlds {
            Some(w) => w.first().is_none_or(check),
            None => self
                .prepare_world(&c.dofs, self.neck_yaws[0])
                .map_or(true, |w| check(&w)),
        }
    }

    /// The pull-toward-the-goals heuristic of a configuration, for objectives that do not call
    /// [`Problem::score_config`] (the capability-map baseline).
    pub fn heuristic_for(&self, c: &Config, body_collides: bool) -> f64 {
        match self.goal_poses(&c.dofs, self.neck_yaws[0]) {
            Ok(goals) => self.heuristic(c, Some(&goals), body_collides),
            Err(_) => -1.0,
        }
    }

    /// Negative pull toward the goals (objective < 0 whenever nothing is reachable):
    /// colliding bases are pushed out of the obstacles, free bases toward arm's reach.
    fn heuristic(&self, c: &Config, goals: Option<&[Pose]>, body_collides: bool) -> f64 {
        let Some(goals) = goals.filter(|g| !g.is_empty()) else {
            return -1.0;
        };
        let base_link = self.engine.base_link_pose(c.x, c.y, c.yaw);
        let shoulder = self.engine.shoulder(c.x, c.y, c.yaw, c.torso);
        let planar_min = goals
            .iter()
            .map(|g| (g.translation - base_link.translation).truncate().length())
            .fold(f64::INFINITY, f64::min);
        if body_collides {
            -0.2 - 0.1 * (2.0 - planar_min).max(0.0)
        } else {
            let excess: f64 = goals
                .iter()
                .map(|g| ((g.translation - shoulder).length() - self.engine.reach()).max(0.0))
                .sum::<f64>()
                / goals.len() as f64;
            -0.01 - 0.1 * excess
        }
    }

    /// Scores a set of configurations: the best of its non-empty subsets, so a configuration
    /// that adds nothing is dropped rather than paying β's penalty.
    pub fn score_set(&self, scores: &[ConfigScore]) -> SetScore {
        let n = self.goal_count() as f64;
        let f = &self.params.formulas;
        let m = scores.len().min(16);
        let mut best: Option<SetScore> = None;
        for mask in 1u32..(1u32 << m) {
            let mut pr = 0.0;
            let mut pm = 0.0;
            for k in 0..self.goal_count() {
                let mut w = false;
                let mut fk: f64 = 0.0;
                for (i, s) in scores.iter().enumerate().take(m) {
                    if mask & (1 << i) != 0 {
                        w |= s.reached[k];
                        fk = fk.max(s.jlwki[k]);
                    }
                }
                pr += if w { 1.0 } else { 0.0 };
                pm += fk;
            }
            pr /= n;
            pm /= n;
            let size = mask.count_ones() as usize;
            let objective = f.alpha * pr + f.beta(size) * pm;
            let better = match &best {
                None => true,
                Some(b) => {
                    objective > b.objective + 1e-15
                        || (objective >= b.objective - 1e-15 && size < b.used.len())
                }
            };
            if better {
                best = Some(SetScore {
                    objective,
                    reachability: pr,
                    manipulability: pm,
                    used: (0..m).filter(|i| mask & (1 << i) != 0).collect(),
                });
            }
        }
        let mut best = best.unwrap_or(SetScore {
            objective: -1.0,
            reachability: 0.0,
            manipulability: 0.0,
            used: vec![],
        });
        if best.reachability == 0.0 && best.manipulability == 0.0 {
            best.objective = if scores.is_empty() {
                -1.0
            } else {
                scores.iter().map(|s| s.heuristic).sum::<f64>() / scores.len() as f64
            };
            best.used = (0..scores.len()).collect();
        }
        best
    }

    /// Objective of a search vector holding one or more configurations.
    pub fn objective(&self, v: &[f64]) -> f64 {
        let scores: Vec<ConfigScore> = self
            .decode(v)
            .iter()
            .map(|c| self.score_config(c))
            .collect();
        self.score_set(&scores).objective
    }
}

/// `q` with joint `j` turned by `roll` (rad), wrapped into (−π, π] as the solvers report
/// continuous joints.
fn rolled(mut q: [f64; 7], j: usize, roll: f64) -> [f64; 7] {
    if roll != 0.0 {
        let t = std::f64::consts::TAU;
        let mut a = (q[j] + roll).rem_euclid(t);
        if a > std::f64::consts::PI {
            a -= t;
        }
        q[j] = a;
    }
    q
}

/// A goal's freedom samples grouped by tool axis (see `Problem::axis_groups`): groups in the
/// order their first sample appears, each group's rolls in sample order.
fn axis_groups(turns: &[(crate::task::ToolTurn, Pose)]) -> Vec<AxisGroup> {
    let mut groups: Vec<((f64, f64), AxisGroup)> = Vec::new();
    for (i, (t, _)) in turns.iter().enumerate() {
        let key = (
            t.tilt_deg,
            if t.tilt_deg == 0.0 {
                0.0
            } else {
                t.azimuth_deg
            },
        );
        let roll = t.roll_deg.to_radians();
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, (_, rolls))) => rolls.push((i, roll)),
            None => {
                let axis = crate::task::ToolTurn {
                    roll_deg: 0.0,
                    ..*t
                };
                let tilt = Pose::new(DVec3::ZERO, axis.rotation());
                groups.push((key, (tilt, vec![(i, roll)])));
            }
        }
    }
    groups.into_iter().map(|(_, g)| g).collect()
}

/// The arm's last joint if it is continuous and turning it by φ turns the tool by φ about its
/// own x axis, fixing the tool point (checked on a few configurations to 1e-9).
fn roll_joint(engine: &Engine) -> Option<(usize, usize)> {
    let n = engine.arm_dof();
    let j = n.checked_sub(1)?;
    // A robot whose base moves with the arm values checks its body too: not split.
    if !engine.continuous()[j] || engine.spec.arm.base_values() > 0 {
        return None;
    }
    let moved = engine.body.first_segment_moved_by(j)?;
    let limits = engine.limits();
    for s in 0..4 {
        let mut q = [0.0; 7];
        for (i, v) in q.iter_mut().enumerate().take(n) {
            let (lo, hi) = limits[i];
            let (lo, hi) = if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            let u = ((i * 7 + s * 3) % 10) as f64 / 10.0 + 0.05;
            *v = lo + (hi - lo) * u;
        }
        let a = engine.fk(&q, 0.0);
        for roll in [0.7, -2.1] {
            let mut r = q;
            r[j] += roll;
            let b = engine.fk(&r, 0.0);
            let want = a.mul_pose(&Pose::new(DVec3::ZERO, glam::DQuat::from_rotation_x(roll)));
            if (b.translation - want.translation).length() > 1e-9
                || b.rotation.dot(want.rotation).abs() < 1.0 - 1e-12
            {
                return None;
            }
        }
    }
    Some((j, moved))
}
