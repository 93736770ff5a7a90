//! A layout → the renderer's draw list: room, furniture, person, goal arrows, the robot's
//! search region, result configurations (the second as a ghost) and the heatmap. Also the
//! geometry the viewport needs for picking and for camera presets.

use glam::{DQuat, DVec2, DVec3};

use super::engine::ConfigResult;
use super::state::{Layout, Selection};
use crate::geometry::{PlacedShape, Pose, Shape};
use crate::render::scene::{RobotStyle, add_obstacle, add_person, add_robot, pr2_display_q};
use crate::render::scene::{add_freedom, add_stroke, segment};
use crate::render::{Bounds, DrawList, FloorHeatmap, FloorRect};
use crate::robot::{Robot, RobotModel};
use crate::task::Task;
use crate::world::{BodyFrame, Category, EnvState, WorldInstance};

/// Colours (sRGB). One place to tune the look of the scene.
pub mod palette {
    pub const GOAL_PENDING: [f32; 4] = crate::render::scene::GOAL_PENDING;
    pub const SEARCH_BOX: [f32; 4] = [0.18, 0.45, 0.85, 1.0];
    pub const SELECTED: [f32; 3] = [1.0, 0.55, 0.10];
}

/// What to draw besides the room.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawOptions {
    pub goals: bool,
    pub search_box: bool,
    pub robots: bool,
    pub heatmap: bool,
    pub heat_layer: HeatLayer,
    pub highlight: Option<Selection>,
}

/// Which heatmap layer is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeatLayer {
    /// The TOC score of a single configuration standing there (best yaw).
    Score,
    /// The fraction of the task's goals reachable from there (best yaw).
    Reach,
}

impl Default for DrawOptions {
    fn default() -> Self {
        DrawOptions {
            goals: true,
            search_box: true,
            robots: true,
            heatmap: true,
            heat_layer: HeatLayer::Reach,
            highlight: None,
        }
    }
}

/// A layout made drawable, plus what the viewport needs to pick and to aim cameras.
#[derive(Debug, Clone)]
pub struct SceneView {
    pub list: DrawList,
    pub world: WorldInstance,
    /// The person's head frame (for the person-view preset).
    pub head: Pose,
    /// Goal poses in the world (empty without a task).
    pub goals: Vec<Pose>,
    /// Head camera of each drawn result configuration: (eye, look-at target).
    pub robot_eyes: Vec<(DVec3, DVec3)>,
    /// What camera presets frame: furniture, person, robots and the search region (walls
    /// may run far beyond them).
    pub bounds: Bounds,
}

/// The environment state a layout is shown in: the shown result configuration's DoF values
/// when there is a fresh result, the scene's own values otherwise.
pub fn shown_state(layout: &Layout) -> EnvState {
    let scene = &layout.doc.scene;
    let mut state = scene.default_state();
    state.person_offset = layout.doc.person_offset;
    state.neck_yaw = layout.doc.view_neck_yaw;
    if let Some(c) = shown_config(layout) {
        for (v, d) in state.dofs.iter_mut().zip(scene.controllable_dofs()) {
            if let Some(x) = c.dofs.get(&d.name) {
                *v = x.clamp(d.min.min(*v), d.max.max(*v));
            }
        }
    }
    state
}

fn shown_config(layout: &Layout) -> Option<&ConfigResult> {
    if layout.result_is_stale() {
        return None;
    }
    let o = layout.outcome.as_ref()?;
    o.result.configs.get(
        layout
            .shown_config
            .min(o.result.configs.len().saturating_sub(1)),
    )
}

/// Builds the draw list of a layout: the room, the robot and the task's goals (strokes as
/// polylines on the body, goal freedom as a ring or a cone).
pub fn build(
    layout: &Layout,
    robot: Option<&Robot>,
    task: Option<&Task>,
    opts: &DrawOptions,
) -> Result<SceneView, String> {
    let goals: Vec<(BodyFrame, Pose)> = task
        .map(|t| t.goals.iter().map(|g| (g.frame, g.pose)).collect())
        .unwrap_or_default();
    let scene = &layout.doc.scene;
    let state = shown_state(layout);
    let world = scene.instantiate(&state).map_err(|e| e.to_string())?;
    let mut list = DrawList {
        floor: Some(FloorRect {
            x: scene.room.floor_x,
            y: scene.room.floor_y,
        }),
        ..Default::default()
    };
    let selected_object = match opts.highlight {
        Some(Selection::Object(i)) => Some(i),
        _ => None,
    };
    // Everything but the walls: what the camera presets frame.
    let mut focus = Bounds::EMPTY;
    for (i, o) in world.obstacles.iter().enumerate() {
        let start = list.items.len();
        add_obstacle(&mut list, o);
        if selected_object == Some(i) {
            tint(&mut list.items[start..]);
        }
        if o.category != Category::Wall {
            for p in &o.parts {
                focus.include_shape(p);
            }
        }
    }
    let start = list.items.len();
    add_person(&mut list, &world.person);
    if opts.highlight == Some(Selection::Person) {
        tint(&mut list.items[start..]);
    }
    for (_, p) in &world.person.parts {
        focus.include_shape(p);
    }
    for (x, y) in scene.robot.region_corners() {
        focus.include_point(DVec3::new(x, y, 0.0));
    }

    // Goals in this world.
    let goal_poses: Vec<Pose> = goals
        .iter()
        .map(|(f, p)| world.person.place(*f, p))
        .collect();
    // While the layout is edited, the live re-score of the result's configurations.
    let reached: Option<Vec<bool>> = match (layout.live_score(), &layout.outcome) {
        (Some(live), _) => Some(
            (0..goal_poses.len())
                .map(|k| live.reached.iter().any(|r| r.contains(&k)))
                .collect(),
        ),
        (None, Some(o)) => Some(
            (0..goal_poses.len())
                .map(|k| {
                    o.result
                        .configs
                        .iter()
                        .any(|c| c.goals_reached.contains(&k))
                })
                .collect(),
        ),
        (None, None) => None,
    };
    if opts.goals {
        for (k, g) in goal_poses.iter().enumerate() {
            let mut a = crate::render::scene::goal_arrow(g, true);
            a.color = match &reached {
                Some(r) if r.get(k) == Some(&true) => crate::render::scene::REACHED,
                Some(_) => crate::render::scene::NOT_REACHED,
                None => palette::GOAL_PENDING,
            };
            let color = a.color;
            list.arrows.push(a);
            if let Some(t) = task {
                add_freedom(&mut list, g, t.goals[k].freedom, color);
            }
        }
        if let Some(t) = task {
            add_strokes(&mut list, t, &world, layout, reached.as_deref());
        }
    }

    if opts.search_box {
        let r = &scene.robot;
        let sel = opts.highlight == Some(Selection::Robot);
        let c = if sel {
            highlight(palette::SEARCH_BOX)
        } else {
            palette::SEARCH_BOX
        };
        outline(&mut list, r, if sel { 0.03 } else { 0.018 }, c);
    }

    let mut robot_eyes = Vec::new();
    if let (Some(robot), Some(o), true) = (robot, &layout.outcome, opts.robots) {
        let model = &robot.model;
        let mut poses = Vec::new();
        let stale = layout.result_is_stale();
        let n = o.result.configs.len();
        // The shown configuration solid, the others as ghosts.
        let shown = layout.shown_config.min(n.saturating_sub(1));
        let order: Vec<usize> = std::iter::once(shown)
            .chain((0..n).filter(|&i| i != shown))
            .collect();
        let playing = layout
            .shown_motion()
            .and_then(|m| layout.playback.t.map(|t| (m, t)));
        for (rank, &ci) in order.iter().enumerate() {
            let c = &o.result.configs[ci];
            let (q, base) = match playing {
                Some((m, t)) if ci == shown => motion_q(robot, c, &m.positions_at(t)),
                _ => robot_q(robot, c, layout.shown_goal),
            };
            let style = if rank == 0 && !stale {
                RobotStyle::Solid
            } else {
                RobotStyle::GHOST
            };
            add_robot(&mut list, model, &q, &base, style, &mut poses);
            robot_eyes.push((ci, robot_eye(model, &poses, &base, c, &goal_poses)));
        }
        robot_eyes.sort_by_key(|(ci, _)| *ci);
        if let Some(m) = layout.shown_motion()
            && let Some(c) = o.result.configs.get(shown)
        {
            add_motion_trace(&mut list, robot, c, m, &goal_poses);
        }
    }
    let robot_eyes = robot_eyes.into_iter().map(|(_, e)| e).collect();

    if opts.heatmap
        && let Some(h) = &layout.heatmap
    {
        let d = &h.data;
        // Cells where nothing is reached stay blank, so the floor shows where to stand.
        let blank_zero = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .map(|&x| if x > 0.0 { x } else { f64::NAN })
                .collect()
        };
        let (values, vmax, label) = match opts.heat_layer {
            HeatLayer::Score => (blank_zero(&d.score), d.score_max, "TOC score"),
            HeatLayer::Reach => (blank_zero(&d.reach), 1.0, "Goals reached (fraction)"),
        };
        list.floor_heatmap = Some(FloorHeatmap {
            x: d.x,
            y: d.y,
            nx: d.nx,
            ny: d.ny,
            values,
            vmin: 0.0,
            vmax,
            label: label.into(),
            blocked: d.blocked.clone(),
        });
    }

    for item in &list.items[start..] {
        focus.include_shape(&item.shape);
    }
    let bounds = if focus.is_valid() {
        focus
    } else {
        list.bounds_with_floor().unwrap_or(Bounds::new(
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 1.0),
        ))
    };
    let head = world.person.frame(BodyFrame::Head);
    Ok(SceneView {
        list,
        head,
        goals: goal_poses,
        robot_eyes,
        bounds,
        world,
    })
}

/// The full joint vector of a result configuration and where its root stands: the PR2's
/// torso, parked right arm and left arm at the IK solution of goal `goal` (or the first goal
/// the configuration reaches); another robot's arm values the same way, a mounted robot at
/// its height, a robot that drives per goal where it drove.
pub fn robot_q(robot: &Robot, c: &ConfigResult, goal: Option<usize>) -> (Vec<f64>, Pose) {
    let arm = match goal {
        Some(k) => c.arm.get(k).copied().flatten(),
        None => None,
    }
    .or_else(|| c.arm.iter().flatten().next().copied());
    if robot.name() == "pr2" {
        let base = Pose::planar(c.base[0], c.base[1], 0.0, c.base[2]);
        return (pr2_display_q(&robot.model, c.torso, arm.as_ref()), base);
    }
    let mounted = robot.is_mounted();
    let z = if mounted { c.torso } else { 0.0 };
    let travel = arm.map_or(Pose::IDENTITY, |a| robot.arm.base_motion(&a));
    let base = Pose::planar(c.base[0], c.base[1], z, c.base[2]).mul_pose(&travel);
    let torso = if mounted { 0.0 } else { c.torso };
    (robot.display_q(torso, arm.as_ref()), base)
}

/// The joint vector and root of a configuration with its arm at `arm` (a motion's values).
pub fn motion_q(robot: &Robot, c: &ConfigResult, arm: &[f64]) -> (Vec<f64>, Pose) {
    let mut with_arm = c.clone();
    with_arm.arm = vec![Some(arm_vector(arm))];
    robot_q(robot, &with_arm, Some(0))
}

/// A motion point's arm values as an arm vector (unused values 0).
fn arm_vector(arm: &[f64]) -> [f64; 7] {
    let mut q = [0.0; 7];
    for (d, v) in q.iter_mut().zip(arm) {
        *d = *v;
    }
    q
}

/// The tool's world position for arm values `arm` of configuration `c`.
fn tool_point(robot: &Robot, c: &ConfigResult, arm: &[f64]) -> DVec3 {
    let q = arm_vector(arm);
    let mounted = robot.is_mounted();
    let root = Pose::planar(
        c.base[0],
        c.base[1],
        if mounted { c.torso } else { 0.0 },
        c.base[2],
    );
    let torso = if mounted { 0.0 } else { c.torso };
    root.mul_pose(&robot.arm.fk(&q, torso)).translation
}

/// Trace colour of the tool tip along a motion, and of a leg without one.
const TRACE: [f32; 4] = [0.10, 0.75, 0.95, 1.0];
const NO_MOTION: [f32; 4] = [0.90, 0.15, 0.12, 1.0];

/// Each stroke as a polyline on the body: green as far as the result's configurations follow
/// it, red beyond (the whole of it by the live re-score while the layout is edited, which
/// says only reached or not), grey before any result.
fn add_strokes(
    list: &mut DrawList,
    task: &Task,
    world: &WorldInstance,
    layout: &Layout,
    reached: Option<&[bool]>,
) {
    for (k, g) in task.goals.iter().enumerate() {
        let Some(si) = g.stroke else { continue };
        let pts = task.strokes[si].place(&world.person);
        let steps = pts.len().saturating_sub(1).max(1);
        // Steps followed: the best of the result's configurations, scaled to these waypoints.
        let followed: Option<usize> = match reached {
            None => None,
            Some(r) if r.get(k) == Some(&true) => Some(steps),
            Some(_) if layout.live_score().is_some() => Some(0),
            Some(_) => Some(
                layout
                    .outcome
                    .iter()
                    .flat_map(|o| o.result.configs.iter())
                    .flat_map(|c| c.strokes.iter().filter(|p| p.goal == k))
                    .map(|p| p.steps_followed_of(steps))
                    .max()
                    .unwrap_or(0),
            ),
        };
        add_stroke(list, &pts, followed);
    }
}

/// The tool tip's path along the shown motion (sampled every 0.1 s), and a red line into each
/// goal the motion cannot reach.
fn add_motion_trace(
    list: &mut DrawList,
    robot: &Robot,
    c: &ConfigResult,
    m: &crate::motion::ConfigMotion,
    goals: &[Pose],
) {
    let steps = ((m.duration / 0.1).ceil() as usize).clamp(1, 2000);
    let mut prev = None;
    for i in 0..=steps {
        let p = tool_point(
            robot,
            c,
            &m.positions_at(m.duration * i as f64 / steps as f64),
        );
        if let Some(a) = prev {
            segment(list, a, p, 0.004, TRACE);
        }
        prev = Some(p);
    }
    for leg in m.legs.iter().filter(|l| !l.ok) {
        let (Some(g), Some(first)) = (leg.to_goal, m.points.get(leg.start)) else {
            continue;
        };
        if let Some(goal) = goals.get(g) {
            let from = tool_point(robot, c, &first.positions);
            segment(list, from, goal.translation, 0.006, NO_MOTION);
        }
    }
}

/// Eye and target for "view from this configuration": the robot's head, looking at the goals.
fn robot_eye(
    model: &RobotModel,
    link_poses: &[Pose],
    base: &Pose,
    c: &ConfigResult,
    goals: &[Pose],
) -> (DVec3, DVec3) {
    let eye = ["head_tilt_link", "head_plate_frame", "head_pan_link"]
        .iter()
        .find_map(|n| model.link_index(n))
        .and_then(|i| link_poses.get(i))
        .map(|p| base.mul_pose(p).transform_point(DVec3::new(0.08, 0.0, 0.1)))
        .unwrap_or_else(|| DVec3::new(c.base[0], c.base[1], 1.3 + c.torso));
    let target = if goals.is_empty() {
        base.transform_point(DVec3::new(1.0, 0.0, 0.6))
    } else {
        goals.iter().map(|g| g.translation).sum::<DVec3>() / goals.len() as f64
    };
    (eye, target)
}

/// Pulls the colours of freshly added items toward the selection colour.
fn tint(items: &mut [crate::render::DrawItem]) {
    for it in items {
        it.color = highlight(it.color);
    }
}

fn highlight(c: [f32; 4]) -> [f32; 4] {
    let s = palette::SELECTED;
    [
        c[0] * 0.45 + s[0] * 0.55,
        c[1] * 0.45 + s[1] * 0.55,
        c[2] * 0.45 + s[2] * 0.55,
        c[3],
    ]
}

/// A rectangle outline on the floor of thin flat bars.
/// The base region's outline on the floor: four bars along the region's (possibly turned) axes.
fn outline(list: &mut DrawList, r: &crate::world::RobotPlacement, width: f64, color: [f32; 4]) {
    let h = 0.004;
    let rot = Pose::planar(0.0, 0.0, 0.0, r.base_region_yaw_deg.to_radians());
    let bar = |list: &mut DrawList, u: f64, v: f64, sx: f64, sy: f64| {
        let (x, y) = r.region_to_world(u, v);
        list.push(
            PlacedShape {
                pose: Pose::new(DVec3::new(x, y, h / 2.0), rot.rotation),
                shape: Shape::cuboid(sx, sy, h),
            },
            color,
        );
    };
    let (x, y) = (r.base_x, r.base_y);
    let (cx, cy) = (0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1]));
    let (w, d) = (x[1] - x[0], y[1] - y[0]);
    bar(list, cx, y[0], w + width, width);
    bar(list, cx, y[1], w + width, width);
    bar(list, x[0], cy, width, d + width);
    bar(list, x[1], cy, width, d + width);
}

/// A ray (origin, unit direction) in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
}

impl Ray {
    /// Where the ray meets the horizontal plane z = `z`, if it does (in front of the origin).
    pub fn hit_plane_z(&self, z: f64) -> Option<DVec2> {
        if self.dir.z.abs() < 1e-9 {
            return None;
        }
        let t = (z - self.origin.z) / self.dir.z;
        (t > 0.0).then(|| (self.origin + self.dir * t).truncate())
    }
}

/// Distance along the ray to a placed shape (its bounding box for non-boxes), if hit.
pub fn ray_hit(ray: &Ray, shape: &PlacedShape) -> Option<f64> {
    let inv: DQuat = shape.pose.rotation.inverse();
    let o = inv * (ray.origin - shape.pose.translation);
    let d = inv * ray.dir;
    let h = shape.shape.half_extents();
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for a in 0..3 {
        let (oa, da, ha) = (o[a], d[a], h[a]);
        if da.abs() < 1e-12 {
            if oa.abs() > ha {
                return None;
            }
        } else {
            let (mut ta, mut tb) = ((-ha - oa) / da, (ha - oa) / da);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}

/// What the ray hits first: an object (by index), the person, or nothing.
pub fn pick(view: &SceneView, ray: &Ray) -> Option<Selection> {
    let mut best: Option<(f64, Selection)> = None;
    let mut consider = |t: Option<f64>, s: Selection| {
        if let Some(t) = t
            && best.is_none_or(|(b, _)| t < b)
        {
            best = Some((t, s));
        }
    };
    for (i, o) in view.world.obstacles.iter().enumerate() {
        for p in &o.parts {
            consider(ray_hit(ray, p), Selection::Object(i));
        }
    }
    for (_, p) in &view.world.person.parts {
        consider(ray_hit(ray, p), Selection::Person);
    }
    best.map(|(_, s)| s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::state::{Layout, builtin_default_scene};

    #[test]
    fn default_scene_draws_room_person_and_search_box() {
        let layout = Layout::new("A", builtin_default_scene(), None);
        let v = build(&layout, None, None, &DrawOptions::default()).expect("draws");
        v.list.validate().expect("valid draw list");
        // Wall (1 part) + bed (8 parts) + person + 4 search-box bars.
        assert!(
            v.list.items.len() > 1 + 8 + 4 + 10,
            "{}",
            v.list.items.len()
        );
        assert!(v.list.arrows.is_empty());
        assert!(v.bounds.max.x >= 3.0 && v.bounds.min.y <= -1.7 && v.bounds.max.z < 1.5);
    }

    #[test]
    fn picking_finds_the_bed_from_above() {
        let layout = Layout::new("A", builtin_default_scene(), None);
        let v = build(&layout, None, None, &DrawOptions::default()).unwrap();
        let down = Ray {
            origin: DVec3::new(1.8, 0.3, 5.0),
            dir: -DVec3::Z,
        };
        assert_eq!(pick(&v, &down), Some(Selection::Object(1)));
        let wall = Ray {
            origin: DVec3::new(-0.0925, 1.0, 5.0),
            dir: -DVec3::Z,
        };
        assert_eq!(pick(&v, &wall), Some(Selection::Object(0)));
        let nothing = Ray {
            origin: DVec3::new(3.0, -1.8, 5.0),
            dir: -DVec3::Z,
        };
        assert_eq!(pick(&v, &nothing), None);
        assert!((down.hit_plane_z(0.0).unwrap() - DVec2::new(1.8, 0.3)).length() < 1e-12);
    }

    #[test]
    fn ray_box_distance() {
        let b = PlacedShape {
            pose: Pose::planar(0.0, 0.0, 1.0, 0.7),
            shape: Shape::cuboid(1.0, 1.0, 1.0),
        };
        let r = Ray {
            origin: DVec3::new(0.0, 0.0, 10.0),
            dir: -DVec3::Z,
        };
        assert!((ray_hit(&r, &b).unwrap() - 8.5).abs() < 1e-9);
        let miss = Ray {
            origin: DVec3::new(2.0, 0.0, 10.0),
            dir: -DVec3::Z,
        };
        assert!(ray_hit(&miss, &b).is_none());
    }
}
