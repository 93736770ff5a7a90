//! Scene → draw list: robot configurations (link visuals at FK poses), goal arrows, and
//! (with the world layer) the room, furniture and person.

use super::{Arrow, Bounds, DrawList, FloorHeatmap, FloorRect};
use crate::geometry::{PlacedShape, Pose, Shape};
use crate::robot::RobotModel;
use crate::task::Freedom;
use crate::world::{Category, Obstacle, PersonInstance, WorldInstance};
use glam::{DQuat, DVec3};

/// Scene colours (sRGB). One place to tune what each thing looks like.
pub use crate::colormap::palette;

/// How a robot configuration is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RobotStyle {
    /// The URDF's own colours.
    Solid,
    /// Colours pulled toward `tint` and drawn translucent with `alpha` (a second
    /// configuration, shown without hiding the first).
    Ghost { tint: [f32; 3], alpha: f32 },
}

impl RobotStyle {
    /// The default ghost: a light cyan at 35 % opacity.
    pub const GHOST: RobotStyle = RobotStyle::Ghost {
        tint: [0.35, 0.78, 0.95],
        alpha: 0.35,
    };

    fn color(&self, c: [f32; 4]) -> [f32; 4] {
        match *self {
            RobotStyle::Solid => c,
            RobotStyle::Ghost { tint, alpha } => {
                let mix = |a: f32, b: f32| a * 0.35 + b * 0.65;
                [
                    mix(c[0], tint[0]),
                    mix(c[1], tint[1]),
                    mix(c[2], tint[2]),
                    alpha.min(c[3]),
                ]
            }
        }
    }
}

/// Appends every visual of `model` at joint vector `q` with its root placed at `base`
/// (for the PR2 the root is base_footprint on the floor). `poses` is scratch space.
pub fn add_robot(
    list: &mut DrawList,
    model: &RobotModel,
    q: &[f64],
    base: &Pose,
    style: RobotStyle,
    poses: &mut Vec<Pose>,
) {
    model.link_poses(q, poses);
    for (link, pose) in model.links.iter().zip(poses.iter()) {
        let world = base.mul_pose(pose);
        for v in &link.visuals {
            let bounds = PlacedShape {
                pose: world.mul_pose(&v.shape.pose),
                shape: v.shape.shape,
            };
            match &v.mesh {
                Some((mesh, at)) => list.meshes.push(super::MeshItem {
                    mesh: mesh.clone(),
                    pose: world.mul_pose(at),
                    color: style.color(v.color),
                    bounds,
                }),
                None => list.push(bounds, style.color(v.color)),
            }
        }
    }
}

/// Goal arrow colours: reached (green) and not reached (red), sRGB.
pub const REACHED: [f32; 4] = [0.12, 0.72, 0.26, 1.0];
pub const NOT_REACHED: [f32; 4] = [0.86, 0.16, 0.13, 1.0];
/// Length of a goal arrow (m).
pub const GOAL_ARROW_LENGTH: f64 = 0.12;
/// Goals and strokes before any result.
pub const GOAL_PENDING: [f32; 4] = [0.96, 0.62, 0.10, 1.0];

/// A goal pose as an arrow ending at the goal position and pointing along the goal's
/// approach axis (the tool frame's +x, the PR2 gripper's pointing direction).
pub fn goal_arrow(goal: &Pose, reached: bool) -> Arrow {
    let dir = goal.transform_vector(DVec3::X);
    Arrow {
        from: goal.translation - dir * GOAL_ARROW_LENGTH,
        to: goal.translation,
        color: if reached { REACHED } else { NOT_REACHED },
    }
}

/// One robot configuration to draw: base_footprint in the world and a full joint vector.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPose {
    pub base: Pose,
    pub q: Vec<f64>,
}

/// What [`build_draw_list`] draws.
#[derive(Debug, Clone, Copy)]
pub struct SceneView<'a> {
    pub world: &'a WorldInstance,
    /// The robot model and its configurations: the first solid, the others as ghosts.
    pub robot: Option<(&'a RobotModel, &'a [RobotPose])>,
    /// Goal poses in the world with "reached" flags.
    pub goals: &'a [(Pose, bool)],
    /// Each goal's freedom (drawn as a ring or a cone; empty: none).
    pub freedoms: &'a [crate::task::Freedom],
    /// Strokes: waypoints in the world and the steps followed (`None`: no result).
    pub strokes: &'a [(Vec<Pose>, Option<usize>)],
    pub heatmap: Option<&'a FloorHeatmap>,
    /// The room's floor; `None` draws the footprint plus a margin.
    pub floor: Option<FloorRect>,
}

/// What a camera should frame: everything but the walls (which may run far beyond the
/// furniture and would shrink the interesting part of the picture).
pub fn focus_bounds(view: &SceneView<'_>) -> Option<Bounds> {
    let mut only = view.world.clone();
    only.obstacles.retain(|o| o.category != Category::Wall);
    let list = build_draw_list(&SceneView {
        world: &only,
        floor: None,
        ..*view
    });
    list.bounds()
}

/// The whole scene as a draw list.
pub fn build_draw_list(view: &SceneView<'_>) -> DrawList {
    let mut list = DrawList {
        floor: view.floor,
        floor_heatmap: view.heatmap.cloned(),
        ..DrawList::default()
    };
    for o in &view.world.obstacles {
        add_obstacle(&mut list, o);
    }
    add_person(&mut list, &view.world.person);
    if let Some((model, configs)) = view.robot {
        let mut poses = Vec::new();
        for (k, c) in configs.iter().enumerate() {
            let style = if k == 0 {
                RobotStyle::Solid
            } else {
                RobotStyle::GHOST
            };
            add_robot(&mut list, model, &c.q, &c.base, style, &mut poses);
        }
    }
    list.arrows.extend(
        view.goals
            .iter()
            .map(|(g, reached)| goal_arrow(g, *reached)),
    );
    for ((g, reached), f) in view.goals.iter().zip(view.freedoms) {
        add_freedom(
            &mut list,
            g,
            *f,
            if *reached { REACHED } else { NOT_REACHED },
        );
    }
    for (pts, followed) in view.strokes {
        add_stroke(&mut list, pts, *followed);
    }
    list
}

/// A capsule from `a` to `b` (nothing when they coincide).
pub fn segment(list: &mut DrawList, a: DVec3, b: DVec3, radius: f64, color: [f32; 4]) {
    let d = b - a;
    let len = d.length();
    if len < 1e-6 {
        return;
    }
    list.items.push(crate::render::DrawItem {
        shape: PlacedShape {
            shape: Shape::Capsule {
                radius,
                half_height: 0.5 * len,
            },
            pose: Pose::new(0.5 * (a + b), DQuat::from_rotation_arc(DVec3::Z, d / len)),
        },
        color,
    });
}

/// A goal's freedom around its arrow: a ring about the tool axis for a free roll, the cone
/// the axis may lie in, both for a cone with a free roll, three rings for a free orientation.
pub fn add_freedom(list: &mut DrawList, goal: &Pose, freedom: Freedom, color: [f32; 4]) {
    const RING: f64 = 0.03;
    let axis = goal.transform_vector(DVec3::X);
    let (u, v) = (
        goal.transform_vector(DVec3::Y),
        goal.transform_vector(DVec3::Z),
    );
    let ring = |list: &mut DrawList, centre: DVec3, a: DVec3, b: DVec3, r: f64| {
        let n = 20;
        for i in 0..n {
            let (t0, t1) = (
                std::f64::consts::TAU * i as f64 / n as f64,
                std::f64::consts::TAU * (i + 1) as f64 / n as f64,
            );
            let p = |t: f64| centre + (a * t.cos() + b * t.sin()) * r;
            segment(list, p(t0), p(t1), 0.0025, color);
        }
    };
    let back = goal.translation - axis * 0.5 * GOAL_ARROW_LENGTH;
    match freedom {
        Freedom::Fixed => {}
        Freedom::AboutToolAxis => ring(list, back, u, v, RING),
        Freedom::Cone(c) | Freedom::ConeAboutToolAxis(c) => {
            // The cone's surface lines from the goal back along the axis, and its rim.
            let half = c.degrees().to_radians();
            let len = GOAL_ARROW_LENGTH;
            let (r, h) = (len * half.sin(), len * half.cos());
            let rim = goal.translation - axis * h;
            for i in 0..8 {
                let t = std::f64::consts::TAU * i as f64 / 8.0;
                let p = rim + (u * t.cos() + v * t.sin()) * r;
                segment(list, goal.translation, p, 0.002, color);
            }
            if r > 1e-4 {
                ring(list, rim, u, v, r);
            }
            if matches!(freedom, Freedom::ConeAboutToolAxis(_)) {
                ring(list, back, u, v, RING);
            }
        }
        Freedom::Position => {
            for (a, b) in [(u, v), (axis, u), (axis, v)] {
                ring(list, goal.translation, a, b, RING);
            }
        }
    }
}

/// A stroke as a polyline through its waypoints: green over the first `followed` steps, red
/// beyond; grey (`None`) before any result.
pub fn add_stroke(list: &mut DrawList, pts: &[Pose], followed: Option<usize>) {
    for (i, w) in pts.windows(2).enumerate() {
        let color = match followed {
            None => GOAL_PENDING,
            Some(f) if i < f => REACHED,
            Some(_) => NOT_REACHED,
        };
        segment(list, w[0].translation, w[1].translation, 0.005, color);
    }
}

/// An obstacle's parts coloured by category. Beds: the base on the floor dark grey, the
/// frame (head/footboard, the platform things rest on) grey, the cushions (parts nothing
/// rests on) mattress blue. Wheelchairs: dark, tyres black, the overlap table light.
pub fn add_obstacle(list: &mut DrawList, o: &Obstacle) {
    if let Some(room) = &o.mesh {
        // A mesh room: its triangles in its own colour (the mean vertex colour or the base
        // colour), sRGB.
        let r = &room.0;
        let half = (r.max - r.min) * 0.5;
        list.meshes.push(crate::render::MeshItem {
            mesh: r.draw_mesh(),
            pose: Pose::IDENTITY,
            color: r.display_color(),
            bounds: crate::geometry::PlacedShape {
                pose: Pose::from_translation((r.min + r.max) * 0.5),
                shape: Shape::Cuboid { half_extents: half },
            },
        });
    }
    let boxes: Vec<Bounds> = o
        .parts
        .iter()
        .map(|p| {
            let mut b = Bounds::EMPTY;
            b.include_shape(p);
            b
        })
        .collect();
    for (i, part) in o.parts.iter().enumerate() {
        let color = match o.category {
            Category::Wall => palette::WALL,
            Category::Furniture | Category::Room => palette::WOOD,
            Category::Bed => bed_part_color(i, &boxes),
            Category::Wheelchair => match part.shape {
                Shape::Cylinder { .. } => palette::TYRE,
                _ if boxes[i].min.z > 0.7 && boxes[i].size().z < 0.05 => palette::TRAY,
                _ => palette::WHEELCHAIR,
            },
        };
        list.push(*part, color);
    }
}

fn bed_part_color(i: usize, boxes: &[Bounds]) -> [f32; 4] {
    let b = &boxes[i];
    let size = b.size();
    if b.min.z < 0.01 {
        return palette::BED_BASE;
    }
    if size.x.min(size.y) < 0.1 {
        return palette::BED_FRAME;
    }
    let supports_another = boxes.iter().enumerate().any(|(j, o)| {
        j != i
            && (o.min.z - b.max.z).abs() < 0.01
            && o.min.x < b.max.x - 0.01
            && o.max.x > b.min.x + 0.01
            && o.min.y < b.max.y - 0.01
            && o.max.y > b.min.y + 0.01
    });
    if supports_another {
        palette::BED_FRAME
    } else {
        palette::MATTRESS
    }
}

/// The person's solids: skin for head, neck, forearms and hands, a shirt on the trunk and
/// upper arms, trousers on the legs, socks on the feet.
pub fn add_person(list: &mut DrawList, person: &PersonInstance) {
    for (frame, part) in &person.parts {
        let color = palette::person(*frame);
        list.push(*part, color);
    }
}

/// A PR2 joint vector for drawing: torso lift, the right arm parked as the collision model
/// parks it, the left arm at `left_arm` (IK order) or [`LEFT_ARM_READY`], head level.
pub fn pr2_display_q(model: &RobotModel, torso: f64, left_arm: Option<&[f64; 7]>) -> Vec<f64> {
    let mut q = model.default_q();
    let mut set = |name: &str, v: f64| {
        if let Some(j) = model.joint_index(name) {
            let joint = &model.joints[j];
            if let Some(k) = joint.q_index {
                let (lo, hi) = joint.range();
                q[k] = v.clamp(lo, hi);
            }
        }
    };
    set("torso_lift_joint", torso);
    for (name, v) in crate::world::DEFAULT_PARKED_RIGHT_ARM {
        set(name, v);
    }
    let arm = left_arm.copied().unwrap_or(LEFT_ARM_READY);
    for (name, v) in crate::robot::PR2_ARM_JOINTS.iter().zip(arm) {
        set(&format!("l_{name}"), v);
    }
    q
}

/// The left arm's pose when no solution is given: swung out to the left, elbow bent, clear
/// of the parked right arm (IK order).
pub const LEFT_ARM_READY: [f64; 7] = [1.1, 0.0, 0.3, -1.3, 0.0, -0.6, 0.0];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_visuals_follow_the_base() {
        let model = RobotModel::pr2().expect("shipped PR2");
        let q = model.default_q();
        let mut poses = Vec::new();
        let mut a = DrawList::default();
        add_robot(
            &mut a,
            &model,
            &q,
            &Pose::IDENTITY,
            RobotStyle::Solid,
            &mut poses,
        );
        let n: usize = model.links.iter().map(|l| l.visuals.len()).sum();
        assert_eq!(a.items.len(), n);
        assert!(n > 10);
        let base = Pose::planar(1.0, 2.0, 0.0, 0.5);
        let mut b = DrawList::default();
        add_robot(&mut b, &model, &q, &base, RobotStyle::GHOST, &mut poses);
        for (x, y) in a.items.iter().zip(&b.items) {
            let expect = base.transform_point(x.shape.pose.translation);
            assert!((expect - y.shape.pose.translation).length() < 1e-9);
            assert!(y.color[3] < 1.0);
        }
        // The PR2 stands on the floor: lowest point near z = 0, top near 1.1–1.7 m.
        let bounds = a.bounds().unwrap();
        assert!(bounds.min.z.abs() < 0.03, "{:?}", bounds.min);
        assert!(bounds.max.z > 1.0 && bounds.max.z < 1.8, "{:?}", bounds.max);
    }

    #[test]
    fn goal_arrow_ends_at_the_goal() {
        let g = Pose::planar(0.5, 0.5, 1.0, std::f64::consts::FRAC_PI_2);
        let a = goal_arrow(&g, true);
        assert!((a.to - g.translation).length() < 1e-12);
        assert!(((a.to - a.from).normalize() - DVec3::Y).length() < 1e-12);
        assert_eq!(goal_arrow(&g, false).color, NOT_REACHED);
    }
}
