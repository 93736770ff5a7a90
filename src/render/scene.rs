//! Scene → draw list: robot configurations (link visuals at FK poses), goal arrows, and
//! (with the world layer) the room, furniture and person.

use super::{Arrow, DrawList};
use crate::geometry::{PlacedShape, Pose};
use crate::robot::RobotModel;
use glam::DVec3;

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
            list.push(
                PlacedShape {
                    pose: world.mul_pose(&v.shape.pose),
                    shape: v.shape.shape,
                },
                style.color(v.color),
            );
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
