//! The kinematic tree, forward kinematics of every link, chains and their Jacobians.

use glam::{DQuat, DVec3};

use super::RobotError;
use crate::geometry::{PlacedShape, Pose};

/// The shipped PR2 model (see the comment at the top of the file for its conventions).
const PR2_URDF: &str = include_str!("../../assets/robots/pr2/pr2.urdf");
const PR2_SOURCE: &str = "assets/robots/pr2/pr2.urdf (built in)";

/// Joint types the model supports (URDF floating/planar/spherical are rejected on load).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Fixed,
    Revolute,
    Continuous,
    Prismatic,
}

impl JointKind {
    pub fn is_movable(self) -> bool {
        self != JointKind::Fixed
    }
}

/// A joint: `child frame = parent frame ∘ origin ∘ motion(q)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Link indices.
    pub parent: usize,
    pub child: usize,
    /// Child frame at q = 0 in the parent link frame.
    pub origin: Pose,
    /// Unit axis in the joint frame (meaningless for fixed joints).
    pub axis: DVec3,
    /// Position limits for revolute and prismatic joints; `None` for continuous and fixed.
    pub limits: Option<(f64, f64)>,
    /// Index into the full joint vector `q` (movable joints only).
    pub q_index: Option<usize>,
    /// The URDF's velocity limit (rad/s or m/s), when it gives a positive one.
    pub velocity: Option<f64>,
}

/// A rotation by `q` about `axis`, or a translation by `q` along it when `prismatic`.
#[inline]
pub fn axis_motion(axis: DVec3, prismatic: bool, q: f64) -> Pose {
    if prismatic {
        Pose::from_translation(axis * q)
    } else {
        Pose::from_rotation(DQuat::from_axis_angle(axis, q))
    }
}

impl Joint {
    /// The joint's own motion at value `q` (rotation about or translation along the axis).
    pub fn motion(&self, q: f64) -> Pose {
        match self.kind {
            JointKind::Fixed => Pose::IDENTITY,
            kind => axis_motion(self.axis, kind == JointKind::Prismatic, q),
        }
    }

    /// Child frame in the parent link frame at value `q`.
    pub fn transform(&self, q: f64) -> Pose {
        match self.kind {
            JointKind::Fixed => self.origin,
            _ => self.origin.mul_pose(&self.motion(q)),
        }
    }

    /// Limits used for sampling and clamping: continuous joints get (-π, π).
    pub fn range(&self) -> (f64, f64) {
        match (self.kind, self.limits) {
            (JointKind::Fixed, _) => (0.0, 0.0),
            (_, Some(l)) => l,
            (_, None) => (-std::f64::consts::PI, std::f64::consts::PI),
        }
    }
}

/// A visual shape with its colour (RGBA, 0..1); the pose is relative to the link frame. A
/// URDF mesh keeps its triangles (`mesh`, placed in the link frame by its pose) for drawing;
/// `shape` is then the box that bounds it.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    pub shape: PlacedShape,
    pub color: [f32; 4],
    pub mesh: Option<(std::sync::Arc<super::mesh::TriMesh>, Pose)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    /// The joint whose child this link is (`None` only for the root, `links[0]`).
    pub parent_joint: Option<usize>,
    pub child_joints: Vec<usize>,
    pub visuals: Vec<Visual>,
    /// Collision shapes in the link frame.
    pub collisions: Vec<PlacedShape>,
}

/// A robot's kinematic tree.
///
/// Links are stored parents-first (`links[0]` is the root and every link comes after its
/// parent), so one forward pass computes every link pose. Joints keep their file order, and
/// movable joints are numbered in that order (`q_index`).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    /// Non-fatal findings while loading (e.g. skipped mesh geometry), each naming its link.
    pub warnings: Vec<String>,
}

impl RobotModel {
    /// The shipped PR2 (embedded in the binary).
    pub fn pr2() -> Result<RobotModel, RobotError> {
        Self::from_urdf_str(PR2_URDF, PR2_SOURCE)
    }

    /// The text of the shipped PR2 URDF.
    pub fn pr2_urdf_text() -> &'static str {
        PR2_URDF
    }

    /// Number of movable joints, i.e. the length of a full joint vector.
    pub fn dof(&self) -> usize {
        self.joints.iter().filter(|j| j.q_index.is_some()).count()
    }

    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Position of a movable joint in the full joint vector.
    pub fn q_index(&self, joint_name: &str) -> Option<usize> {
        self.joint_index(joint_name)
            .and_then(|j| self.joints[j].q_index)
    }

    /// The movable joints in `q` order (movable joints are numbered in file order).
    pub fn movable_joints(&self) -> impl Iterator<Item = &Joint> {
        self.joints.iter().filter(|j| j.q_index.is_some())
    }

    /// Zero for every joint, clamped into its limits.
    pub fn default_q(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.dof()];
        for j in &self.joints {
            if let Some(i) = j.q_index {
                let (lo, hi) = j.range();
                q[i] = 0.0_f64.clamp(lo, hi);
            }
        }
        q
    }

    /// Pose of every link in the root frame (base_footprint for the PR2), indexed like `links`.
    ///
    /// `q` is a full joint vector (length `dof()`). The buffer is cleared and reused.
    pub fn link_poses(&self, q: &[f64], out: &mut Vec<Pose>) {
        debug_assert!(q.len() >= self.dof(), "joint vector shorter than dof()");
        out.clear();
        out.resize(self.links.len(), Pose::IDENTITY);
        for i in 1..self.links.len() {
            if let Some(j) = self.links[i].parent_joint {
                let joint = &self.joints[j];
                let v = joint.q_index.map_or(0.0, |k| q[k]);
                out[i] = out[joint.parent].mul_pose(&joint.transform(v));
            }
        }
    }

    /// The chain of joints from `base_link` down to `tip_link` (`base_link` must be an ancestor).
    pub fn chain(&self, base_link: &str, tip_link: &str) -> Result<Chain, RobotError> {
        let unknown = |link: &str| RobotError::UnknownLink {
            robot: self.name.clone(),
            link: link.to_string(),
        };
        let base = self
            .link_index(base_link)
            .ok_or_else(|| unknown(base_link))?;
        let tip = self.link_index(tip_link).ok_or_else(|| unknown(tip_link))?;
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            match self.links[link].parent_joint {
                Some(j) => {
                    path.push(j);
                    link = self.joints[j].parent;
                }
                None => {
                    return Err(RobotError::NoChain {
                        robot: self.name.clone(),
                        base: base_link.to_string(),
                        tip: tip_link.to_string(),
                        reason: format!("'{base_link}' is not an ancestor of '{tip_link}'"),
                    });
                }
            }
        }
        path.reverse();
        let joints: Vec<usize> = path
            .iter()
            .copied()
            .filter(|&j| self.joints[j].kind.is_movable())
            .collect();
        Ok(Chain {
            base,
            tip,
            joints,
            path,
        })
    }

    /// Number of movable joints on the tree path between two links (0 for links welded
    /// together by fixed joints). Self-collision checks use it to skip neighbouring links.
    pub fn movable_joints_between(&self, a: usize, b: usize) -> usize {
        let ancestors = |mut l: usize| {
            let mut v = vec![l];
            while let Some(j) = self.links[l].parent_joint {
                l = self.joints[j].parent;
                v.push(l);
            }
            v
        };
        let pa = ancestors(a);
        let pb = ancestors(b);
        let common = pa.iter().find(|l| pb.contains(l)).copied().unwrap_or(0);
        let count = |path: &[usize]| {
            path.iter()
                .take_while(|&&l| l != common)
                .filter(|&&l| {
                    self.links[l]
                        .parent_joint
                        .is_some_and(|j| self.joints[j].kind.is_movable())
                })
                .count()
        };
        count(&pa) + count(&pb)
    }
}

/// A path of joints from a base link to a tip link.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Link indices.
    pub base: usize,
    pub tip: usize,
    /// The movable joints, base → tip; `q_chain[k]` is the value of `joints[k]`.
    pub joints: Vec<usize>,
    /// Every joint on the path (fixed ones included), base → tip.
    path: Vec<usize>,
}

impl Chain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Every joint on the path, fixed ones included.
    pub fn path(&self) -> &[usize] {
        &self.path
    }

    /// Limits of the chain joints (continuous joints: (-π, π)).
    pub fn ranges(&self, model: &RobotModel) -> Vec<(f64, f64)> {
        self.joints
            .iter()
            .map(|&j| model.joints[j].range())
            .collect()
    }

    /// Tip pose in the base frame. `q_chain` has one value per movable chain joint.
    pub fn fk(&self, model: &RobotModel, q_chain: &[f64]) -> Pose {
        let mut t = Pose::IDENTITY;
        let mut k = 0;
        for &j in &self.path {
            let joint = &model.joints[j];
            if joint.kind.is_movable() {
                t = t.mul_pose(&joint.transform(q_chain[k]));
                k += 1;
            } else {
                t = t.mul_pose(&joint.origin);
            }
        }
        t
    }

    /// The 6×n geometric Jacobian of the tip, one column per chain joint:
    /// `[vx, vy, vz, wx, wy, wz]`, the linear velocity of the tip origin stacked over the
    /// angular velocity, both in the base frame. `out` must have at least `dof()` columns.
    pub fn jacobian(&self, model: &RobotModel, q_chain: &[f64], out: &mut [[f64; 6]]) {
        let mut t = Pose::IDENTITY;
        let mut k = 0;
        // First pass: store each joint's origin and axis (base frame) in its column.
        for &j in &self.path {
            let joint = &model.joints[j];
            t = t.mul_pose(&joint.origin);
            if joint.kind.is_movable() {
                let z = t.rotation * joint.axis;
                let p = t.translation;
                out[k] = [p.x, p.y, p.z, z.x, z.y, z.z];
                t = t.mul_pose(&joint.motion(q_chain[k]));
                k += 1;
            }
        }
        let tip = t.translation;
        // Second pass: turn (origin, axis) into velocity columns.
        for (col, &j) in out.iter_mut().zip(&self.joints) {
            let p = DVec3::new(col[0], col[1], col[2]);
            let z = DVec3::new(col[3], col[4], col[5]);
            *col = match model.joints[j].kind {
                JointKind::Prismatic => [z.x, z.y, z.z, 0.0, 0.0, 0.0],
                _ => {
                    let v = z.cross(tip - p);
                    [v.x, v.y, v.z, z.x, z.y, z.z]
                }
            };
        }
    }
}
