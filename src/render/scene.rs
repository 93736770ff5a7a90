//! Scene → draw list: robot configurations (link visuals at FK poses), goal arrows, and
//! (with the world layer) the room, furniture and person.

use super::{Arrow, Bounds, DrawList, FloorHeatmap, FloorRect};
use crate::geometry::{PlacedShape, Pose, Shape};
use crate::robot::RobotModel;
use crate::world::{Category, Obstacle, PersonInstance, WorldInstance};
use glam::DVec3;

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
    list
}

/// An obstacle's parts coloured by category. Beds: the base on the floor dark grey, the
/// frame (head/footboard, the platform things rest on) grey, the cushions (parts nothing
/// rests on) mattress blue. Wheelchairs: dark, tyres black, the overlap table light.
pub fn add_obstacle(list: &mut DrawList, o: &Obstacle) {
    if let Some(room) = &o.mesh {
        // A mesh room: its triangles in its own colour (the mean vertex colour or the base
        // colour), sRGB.
        let r = &room.0;
        let srgb = |c: f32| {
            let c = c.clamp(0.0, 1.0);
            if c <= 0.003_130_8 {
                c * 12.92
            } else {
                1.055 * c.powf(1.0 / 2.4) - 0.055
            }
        };
        let half = (r.max - r.min) * 0.5;
        list.meshes.push(crate::render::MeshItem {
            mesh: r.draw_mesh(),
            pose: Pose::IDENTITY,
            color: [srgb(r.color[0]), srgb(r.color[1]), srgb(r.color[2]), 1.0],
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
