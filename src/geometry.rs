//! Rigid poses and primitive shapes shared by every layer.
//!
//! The robot's URDF geometry, the world's furniture, the person's body and the renderer's
//! draw list are all made of these few primitives, so collision and drawing agree on shape.

use glam::{DMat3, DMat4, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// A rigid transform: rotate by `rotation`, then translate by `translation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub translation: DVec3,
    pub rotation: DQuat,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        translation: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
    };

    pub fn new(translation: DVec3, rotation: DQuat) -> Self {
        Self {
            translation,
            rotation,
        }
    }

    pub fn from_translation(translation: DVec3) -> Self {
        Self::new(translation, DQuat::IDENTITY)
    }

    pub fn from_rotation(rotation: DQuat) -> Self {
        Self::new(DVec3::ZERO, rotation)
    }

    /// URDF convention: fixed-axis roll (x), pitch (y), yaw (z), i.e. R = Rz(yaw)·Ry(pitch)·Rx(roll).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let q = DQuat::from_rotation_z(rpy[2])
            * DQuat::from_rotation_y(rpy[1])
            * DQuat::from_rotation_x(rpy[0]);
        Self::new(DVec3::from_array(xyz), q)
    }

    /// A planar pose on the floor: position (x, y, z) and a yaw about +z.
    pub fn planar(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        Self::new(DVec3::new(x, y, z), DQuat::from_rotation_z(yaw))
    }

    /// `self ∘ other`: first `other`, then `self` (frame composition parent·child).
    pub fn mul_pose(&self, other: &Pose) -> Pose {
        Pose {
            translation: self.translation + self.rotation * other.translation,
            rotation: self.rotation * other.rotation,
        }
    }

    pub fn inverse(&self) -> Pose {
        let inv = self.rotation.inverse();
        Pose {
            translation: -(inv * self.translation),
            rotation: inv,
        }
    }

    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.translation + self.rotation * p
    }

    pub fn transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }

    pub fn rotation_matrix(&self) -> DMat3 {
        DMat3::from_quat(self.rotation)
    }

    pub fn to_mat4(&self) -> DMat4 {
        DMat4::from_rotation_translation(self.rotation, self.translation)
    }

    /// Angle (rad) of the relative rotation between two orientations, in [0, π].
    pub fn angle_to(&self, other: &Pose) -> f64 {
        let d = (self.rotation.inverse() * other.rotation).normalize();
        2.0 * d.w.abs().min(1.0).acos()
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.translation.is_finite() && self.rotation.is_finite()
    }

    /// `[x, y, z, qx, qy, qz, qw]`, the order used by every JSON file and CLI flag.
    pub fn to_array(&self) -> [f64; 7] {
        let t = self.translation;
        let q = self.rotation;
        [t.x, t.y, t.z, q.x, q.y, q.z, q.w]
    }

    /// Inverse of [`Pose::to_array`]; the quaternion is normalised. `None` for a zero or
    /// non-finite quaternion.
    pub fn from_array(a: [f64; 7]) -> Option<Pose> {
        let q = DQuat::from_xyzw(a[3], a[4], a[5], a[6]);
        let len = q.length();
        if !len.is_finite() || len < 1e-12 || !a[..3].iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(Pose::new(DVec3::new(a[0], a[1], a[2]), q / len))
    }
}

/// A primitive solid, centred on its local origin.
///
/// Cylinders and capsules run along their local **z** axis (as URDF cylinders do).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A box with the given half extents along x, y, z.
    Cuboid {
        half_extents: DVec3,
    },
    Sphere {
        radius: f64,
    },
    /// A cylinder along z: `half_height` from the centre to each cap.
    Cylinder {
        radius: f64,
        half_height: f64,
    },
    /// A capsule along z: segment from −half_height to +half_height, swept by `radius`.
    Capsule {
        radius: f64,
        half_height: f64,
    },
    /// The convex hull of a mesh, registered in [`hulls`] under `id`; its vertices lie in the
    /// box of `half_extents` about the origin (the mesh's bounding box).
    Hull {
        id: u32,
        half_extents: DVec3,
    },
}

impl Shape {
    pub fn cuboid(sx: f64, sy: f64, sz: f64) -> Shape {
        Shape::Cuboid {
            half_extents: DVec3::new(sx, sy, sz) * 0.5,
        }
    }

    /// The same shape grown by `margin` on every side (a safety margin for planning).
    pub fn inflated(&self, margin: f64) -> Shape {
        match *self {
            Shape::Cuboid { half_extents } => Shape::Cuboid {
                half_extents: half_extents + DVec3::splat(margin),
            },
            Shape::Sphere { radius } => Shape::Sphere {
                radius: radius + margin,
            },
            Shape::Cylinder {
                radius,
                half_height,
            } => Shape::Cylinder {
                radius: radius + margin,
                half_height: half_height + margin,
            },
            Shape::Capsule {
                radius,
                half_height,
            } => Shape::Capsule {
                radius: radius + margin,
                half_height,
            },
            // Grown as its bounding box (conservative).
            Shape::Hull { half_extents, .. } if margin > 0.0 => Shape::Cuboid {
                half_extents: half_extents + DVec3::splat(margin),
            },
            Shape::Hull { .. } => *self,
        }
    }

    /// Radius of the smallest sphere about the origin that contains the shape.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape::Cuboid { half_extents } => half_extents.length(),
            Shape::Sphere { radius } => radius,
            Shape::Cylinder {
                radius,
                half_height,
            } => (radius * radius + half_height * half_height).sqrt(),
            Shape::Capsule {
                radius,
                half_height,
            } => radius + half_height,
            Shape::Hull { id, half_extents } => {
                hulls::get(id).map_or(half_extents.length(), |h| h.radius)
            }
        }
    }

    /// Half extents of the shape's axis-aligned box in its own frame.
    pub fn half_extents(&self) -> DVec3 {
        match *self {
            Shape::Cuboid { half_extents } => half_extents,
            Shape::Sphere { radius } => DVec3::splat(radius),
            Shape::Cylinder {
                radius,
                half_height,
            } => DVec3::new(radius, radius, half_height),
            Shape::Capsule {
                radius,
                half_height,
            } => DVec3::new(radius, radius, half_height + radius),
            Shape::Hull { half_extents, .. } => half_extents,
        }
    }

    /// True when every dimension is finite and strictly positive (capsule length may be 0).
    pub fn is_valid(&self) -> bool {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        match *self {
            Shape::Cuboid { half_extents } => {
                pos(half_extents.x) && pos(half_extents.y) && pos(half_extents.z)
            }
            Shape::Sphere { radius } => pos(radius),
            Shape::Cylinder {
                radius,
                half_height,
            } => pos(radius) && pos(half_height),
            Shape::Capsule {
                radius,
                half_height,
            } => pos(radius) && half_height.is_finite() && half_height >= 0.0,
            Shape::Hull { id, half_extents } => {
                hulls::get(id).is_some()
                    && pos(half_extents.x)
                    && pos(half_extents.y)
                    && pos(half_extents.z)
            }
        }
    }
}

/// Convex hulls of meshes, built once per mesh and kept for the process, so that a
/// [`Shape::Hull`] stays a small `Copy` value and collision tests reach the hull without a
/// lock. Hulls are keyed (by mesh file, scale and frame), so loading a robot again reuses
/// them.
pub mod hulls {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};

    use glam::DVec3;
    use parry3d_f64::shape::ConvexPolyhedron;

    /// A registered hull.
    #[derive(Debug)]
    pub struct Hull {
        pub poly: ConvexPolyhedron,
        /// Largest distance of a vertex from the origin.
        pub radius: f64,
    }

    type Registry = (Vec<&'static Hull>, HashMap<String, u32>);

    fn registry() -> &'static Mutex<Registry> {
        static REG: OnceLock<Mutex<Registry>> = OnceLock::new();
        REG.get_or_init(|| Mutex::new((Vec::new(), HashMap::new())))
    }

    /// The hull of `points` under `key` (built on first use); None when the points span no
    /// volume (a flat mesh).
    pub fn register(key: &str, points: &[DVec3]) -> Option<u32> {
        let mut reg = registry().lock().unwrap_or_else(|p| p.into_inner());
        if let Some(&id) = reg.1.get(key) {
            return Some(id);
        }
        let poly = ConvexPolyhedron::from_convex_hull(points)?;
        let radius = poly.points().iter().map(|p| p.length()).fold(0.0, f64::max);
        let id = u32::try_from(reg.0.len()).ok()?;
        reg.0.push(Box::leak(Box::new(Hull { poly, radius })));
        reg.1.insert(key.to_string(), id);
        Some(id)
    }

    /// The hull of `id`, if registered.
    pub fn get(id: u32) -> Option<&'static Hull> {
        let reg = registry().lock().unwrap_or_else(|p| p.into_inner());
        reg.0.get(id as usize).copied()
    }
}

/// A shape placed in some parent frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlacedShape {
    pub pose: Pose,
    pub shape: Shape,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_with_inverse_is_identity() {
        let a = Pose::from_xyz_rpy([0.3, -1.0, 2.0], [0.4, -0.2, 1.3]);
        let id = a.mul_pose(&a.inverse());
        assert!(id.translation.length() < 1e-12);
        assert!(id.angle_to(&Pose::IDENTITY) < 1e-7);
    }

    #[test]
    fn rpy_is_fixed_axis_xyz() {
        // Yaw 90°: x maps to y.
        let p = Pose::from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = p.transform_vector(DVec3::X);
        assert!((v - DVec3::Y).length() < 1e-12);
        // Roll then yaw: z → (roll 90° about x) → −y → (yaw 90°) → +x.
        let p = Pose::from_xyz_rpy(
            [0.0; 3],
            [
                std::f64::consts::FRAC_PI_2,
                0.0,
                std::f64::consts::FRAC_PI_2,
            ],
        );
        let v = p.transform_vector(DVec3::Z);
        assert!((v - DVec3::X).length() < 1e-12, "{v}");
    }

    #[test]
    fn array_round_trip_normalises() {
        let p = Pose::from_array([1.0, 2.0, 3.0, 0.0, 0.0, 2.0, 0.0]).unwrap();
        assert!((p.rotation.length() - 1.0).abs() < 1e-12);
        assert!(Pose::from_array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).is_none());
        assert!(Pose::from_array([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]).is_none());
    }

    #[test]
    fn inflate_grows_every_side() {
        let s = Shape::cuboid(1.0, 2.0, 3.0).inflated(0.03);
        assert_eq!(
            s,
            Shape::Cuboid {
                half_extents: DVec3::new(0.53, 1.03, 1.53)
            }
        );
        assert!(!Shape::Sphere { radius: -1.0 }.is_valid());
        assert!(!Shape::Sphere { radius: f64::NAN }.is_valid());
    }
}
