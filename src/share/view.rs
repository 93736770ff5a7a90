//! A result placed in its scene: what the GLB, the page and the instructions are made of.

use std::sync::Arc;

use super::ShareError;
use crate::geometry::Pose;
use crate::robot::Robot;
use crate::robot::arm::ArmQ;
use crate::robot::profile::MAX_ARM_VALUES;
use crate::toc::{OptimizeResult, Problem};
use crate::world::{BodyFrame, DofSpec, WorldInstance};

/// What kind of thing the person is on: it names the edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupportKind {
    Bed,
    Wheelchair,
    Other,
}

/// One configuration of the result, ready to draw.
#[derive(Debug, Clone)]
pub struct ConfigView {
    /// The result's base pose: x, y (m), yaw (rad).
    pub base: [f64; 3],
    /// The torso (or lift, or a mounted arm's height) value.
    pub torso: f64,
    /// Where the robot's root frame stands (the base pose, a mounted arm's height, the base's
    /// own travel to the goal it is drawn at).
    pub root: Pose,
    /// The full URDF joint vector it is drawn with (the arm at its first reached goal).
    pub q: Vec<f64>,
    /// The controllable DoF of the scene at this configuration (bed height, head rest).
    pub settings: Vec<(DofSpec, f64)>,
    pub goals_reached: Vec<usize>,
    /// The world at this configuration's DoF values.
    pub world: WorldInstance,
}

/// A goal of the task in the world (at the first configuration's DoF values).
#[derive(Debug, Clone)]
pub struct GoalView {
    pub index: usize,
    pub frame: BodyFrame,
    pub pose: Pose,
    /// The first configuration that reaches it, if any.
    pub reached_by: Option<usize>,
    /// For a stroke: its waypoints in the world (empty for a goal).
    pub stroke: Vec<Pose>,
}

/// One configuration's arm motion as joint vectors over time.
#[derive(Debug, Clone)]
pub struct MotionView {
    pub config: usize,
    /// Seconds from the start, increasing.
    pub times: Vec<f64>,
    /// Full URDF joint vectors, one per time.
    pub q: Vec<Vec<f64>>,
    /// The root's pose per time (a base that drives per goal moves).
    pub root: Vec<Pose>,
}

/// A floor heatmap (the `heatmap` command's JSON): row-major, x fastest, NaN = no data.
#[derive(Debug, Clone, PartialEq)]
pub struct SharedHeatmap {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
    pub vmin: f64,
    pub vmax: f64,
    pub label: String,
    /// Cells where the base cannot stand at all (empty: none flagged).
    pub blocked: Vec<bool>,
}

impl SharedHeatmap {
    /// Parses heatmap JSON; errors name `source` and the field.
    pub fn from_json_str(text: &str, source: &str) -> Result<SharedHeatmap, ShareError> {
        let h: crate::eval::heatmap::HeatmapFile = serde_json::from_str(text)
            .map_err(|e| ShareError(format!("{source}: not a heatmap file: {e}")))?;
        let n = h.nx.saturating_mul(h.ny);
        if h.nx == 0 || h.ny == 0 || h.nx > 4096 || h.ny > 4096 {
            return Err(ShareError(format!(
                "{source}: nx = {}, ny = {} must be 1…4096",
                h.nx, h.ny
            )));
        }
        if h.values.len() != n {
            return Err(ShareError(format!(
                "{source}: values has {} entries for nx · ny = {n}",
                h.values.len()
            )));
        }
        let ok = |r: [f64; 2]| r.iter().all(|v| v.is_finite()) && r[1] > r[0];
        if !ok(h.x) || !ok(h.y) {
            return Err(ShareError(format!(
                "{source}: x {:?} and y {:?} must be finite ranges [min, max] with min < max",
                h.x, h.y
            )));
        }
        let blocked = h.blocked.unwrap_or_default();
        if !blocked.is_empty() && blocked.len() != n {
            return Err(ShareError(format!(
                "{source}: blocked has {} entries for nx · ny = {n}",
                blocked.len()
            )));
        }
        let values: Vec<f64> = h.values.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        let finite = || values.iter().copied().filter(|v| v.is_finite());
        let vmin = h
            .vmin
            .unwrap_or_else(|| finite().fold(f64::INFINITY, f64::min));
        let vmax = h
            .vmax
            .unwrap_or_else(|| finite().fold(f64::NEG_INFINITY, f64::max));
        let (vmin, vmax) = if vmin.is_finite() && vmax.is_finite() && vmax > vmin {
            (vmin, vmax)
        } else {
            (0.0, 1.0)
        };
        Ok(SharedHeatmap {
            x: h.x,
            y: h.y,
            nx: h.nx,
            ny: h.ny,
            values,
            vmin,
            vmax,
            label: h.label.unwrap_or_else(|| "score".into()),
            blocked,
        })
    }

    /// A heatmap computed by [`crate::eval::heatmap::base_heatmap`] (its TOC score).
    pub fn from_heatmap(h: &crate::eval::heatmap::Heatmap) -> SharedHeatmap {
        SharedHeatmap {
            x: h.x,
            y: h.y,
            nx: h.nx,
            ny: h.ny,
            values: h.values.clone(),
            vmin: h.vmin,
            vmax: if h.vmax > h.vmin {
                h.vmax
            } else {
                h.vmin + 1.0
            },
            label: h.label.clone(),
            blocked: h.blocked.clone(),
        }
    }

    /// Is cell (i, j) flagged as blocked?
    pub fn is_blocked(&self, i: usize, j: usize) -> bool {
        self.blocked.get(j * self.nx + i).copied().unwrap_or(false)
    }
}

/// A result in its scene (module docs).
#[derive(Debug, Clone)]
pub struct ShareScene {
    /// The scene's own name and the task's.
    pub scene_name: String,
    pub task: String,
    pub task_title: String,
    pub robot: Arc<Robot>,
    /// The world shown: the first configuration's DoF values (the scene's defaults without
    /// configurations).
    pub world: WorldInstance,
    /// The name of the object the person is on, its kind and its floor pose.
    pub support: String,
    pub support_kind: SupportKind,
    pub support_pose: Pose,
    pub configs: Vec<ConfigView>,
    pub goals: Vec<GoalView>,
    pub motions: Vec<MotionView>,
    pub heatmap: Option<SharedHeatmap>,
}

impl ShareScene {
    /// Places `result` in `problem`'s scene. `source` (the result's path) names it in errors:
    /// a result from another scene, task or robot, DoF the scene does not have, arm vectors or
    /// motions of another robot are refused.
    pub fn new(
        problem: &Problem,
        result: &OptimizeResult,
        source: &str,
    ) -> Result<ShareScene, ShareError> {
        let err = |m: String| ShareError(format!("{source}: {m}"));
        let robot = problem.engine.spec.clone();
        if result.scene != problem.scene.name {
            return Err(err(format!(
                "scene: the result is for scene \"{}\", not \"{}\" (share it with that scene's file)",
                result.scene, problem.scene.name
            )));
        }
        if result.robot != robot.name() {
            return Err(err(format!(
                "robot: the result is for robot \"{}\", but the scene's robot is \"{}\"",
                result.robot,
                robot.name()
            )));
        }
        if result.task != problem.task.name {
            return Err(err(format!(
                "task: the result is for task \"{}\", not \"{}\"",
                result.task, problem.task.name
            )));
        }
        let values = robot.arm_value_names();
        if !result.arm_joints.is_empty() && result.arm_joints != values {
            return Err(err(format!(
                "arm_joints: {:?} are not {}'s arm values {:?}",
                result.arm_joints,
                robot.name(),
                values
            )));
        }
        let goals_n = problem.goal_count();
        let mounted = robot.is_mounted();
        let place = |base: [f64; 3], torso: f64, arm: Option<&ArmQ>| -> (Pose, Vec<f64>) {
            let z = if mounted { torso } else { 0.0 };
            let joint_torso = if mounted { 0.0 } else { torso };
            let travel = arm.map_or(Pose::IDENTITY, |a| robot.arm.base_motion(a));
            (
                Pose::planar(base[0], base[1], z, base[2]).mul_pose(&travel),
                robot.display_q(joint_torso, arm),
            )
        };
        let mut configs = Vec::new();
        for (k, c) in result.configs.iter().enumerate() {
            for name in c.dofs.keys() {
                if !problem.dofs.iter().any(|d| &d.name == name) {
                    return Err(err(format!(
                        "configs[{k}].dofs.{name}: the scene has no such DoF (it has: {})",
                        problem
                            .dofs
                            .iter()
                            .map(|d| d.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )));
                }
            }
            if let Some(g) = c.goals_reached.iter().find(|&&g| g >= goals_n) {
                return Err(err(format!(
                    "configs[{k}].goals_reached: goal {g} does not exist (the task has {goals_n})"
                )));
            }
            let config = c.to_config(problem);
            for (d, v) in problem.dofs.iter().zip(&config.dofs) {
                let tol = 1e-6 * (1.0 + d.max.abs());
                if *v < d.min - tol || *v > d.max + tol {
                    return Err(err(format!(
                        "configs[{k}].dofs.{} = {v} is outside [{}, {}] {}",
                        d.name, d.min, d.max, d.unit
                    )));
                }
            }
            let world = problem
                .world_instance(&config.dofs)
                .map_err(|e| err(format!("configs[{k}]: {e}")))?;
            let arm = c.arm.iter().flatten().next().map(|a| {
                let mut q = [0.0; MAX_ARM_VALUES];
                q[..a.len().min(MAX_ARM_VALUES)].copy_from_slice(&a[..a.len().min(MAX_ARM_VALUES)]);
                q
            });
            let (root, q) = place(c.base, c.torso, arm.as_ref());
            configs.push(ConfigView {
                base: c.base,
                torso: c.torso,
                root,
                q,
                settings: problem.dofs.iter().cloned().zip(config.dofs).collect(),
                goals_reached: c.goals_reached.clone(),
                world,
            });
        }
        let world = match configs.first() {
            Some(c) => c.world.clone(),
            None => problem
                .world_instance(&problem.dofs.iter().map(|d| d.default).collect::<Vec<_>>())
                .map_err(|e| err(format!("the scene's default state: {e}")))?,
        };
        let goals = problem
            .task
            .goals
            .iter()
            .enumerate()
            .map(|(i, g)| GoalView {
                index: i,
                frame: g.frame,
                pose: world.person.place(g.frame, &g.pose),
                reached_by: configs.iter().position(|c| c.goals_reached.contains(&i)),
                stroke: g
                    .stroke
                    .map(|si| problem.task.strokes[si].place(&world.person))
                    .unwrap_or_default(),
            })
            .collect();
        let mut motions = Vec::new();
        for (i, m) in result.motions.iter().enumerate() {
            if m.joint_names != values {
                return Err(err(format!(
                    "motions[{i}].joint_names: {:?} are not {}'s arm values {values:?} (a motion from another robot)",
                    m.joint_names,
                    robot.name()
                )));
            }
            let Some(c) = result.configs.get(m.config) else {
                return Err(err(format!(
                    "motions[{i}].config = {} but the result has {} configuration(s)",
                    m.config,
                    result.configs.len()
                )));
            };
            let mut view = MotionView {
                config: m.config,
                times: Vec::new(),
                q: Vec::new(),
                root: Vec::new(),
            };
            for (j, p) in m.points.iter().enumerate() {
                let last = view.times.last().copied().unwrap_or(f64::NEG_INFINITY);
                if p.positions.len() != values.len()
                    || p.positions.len() > MAX_ARM_VALUES
                    || !p.time.is_finite()
                    || !p.positions.iter().all(|v| v.is_finite())
                {
                    return Err(err(format!(
                        "motions[{i}].points[{j}]: {} positions for {} arm values (or a value that is not a finite number)",
                        p.positions.len(),
                        values.len()
                    )));
                }
                if p.time < last {
                    return Err(err(format!(
                        "motions[{i}].points[{j}].time = {} goes back in time",
                        p.time
                    )));
                }
                // Keyframe times must increase strictly; a repeated time adds nothing.
                if p.time == last {
                    continue;
                }
                let mut a = [0.0; MAX_ARM_VALUES];
                a[..p.positions.len()].copy_from_slice(&p.positions);
                let (root, q) = place(c.base, c.torso, Some(&a));
                view.times.push(p.time);
                view.q.push(q);
                view.root.push(root);
            }
            if view.times.len() >= 2 {
                motions.push(view);
            }
        }
        let on = &problem.scene.person.on;
        let Some(object) = problem.scene.objects.iter().find(|o| &o.name == on) else {
            return Err(err(format!(
                "the scene's person.on = \"{on}\" is not one of its objects"
            )));
        };
        // An uncontrollable support stands where the problem's layout puts it.
        let uncontrollable = problem.scene.uncontrollable_objects();
        let mut floor = object.pose;
        if let crate::world::Control::Uncontrollable { poses } = &object.control
            && let Some(k) = uncontrollable.iter().position(|(n, _)| n == on)
            && let Some(&v) = problem.layout.get(k)
            && v > 0
            && let Some(p) = poses.get(v - 1)
        {
            floor = *p;
        }
        let support_kind = match object.kind {
            crate::world::ObjectKind::Bed { .. } => SupportKind::Bed,
            crate::world::ObjectKind::Wheelchair { .. } => SupportKind::Wheelchair,
            _ => SupportKind::Other,
        };
        Ok(ShareScene {
            support_kind,
            support_pose: floor.pose(),
            scene_name: problem.scene.name.clone(),
            task: problem.task.name.clone(),
            task_title: problem.task.title.clone(),
            robot,
            world,
            support: problem.scene.person.on.clone(),
            configs,
            goals,
            motions,
            heatmap: None,
        })
    }
}
