//! Cameras: a look-at camera, presets fitted to a scene's bounds, and an orbit camera.

use crate::geometry::{PlacedShape, Pose};
use glam::dcamera::rh::{proj::directx::perspective, view::look_at_mat4};
use glam::{DMat4, DVec3, DVec4};

/// An axis-aligned box in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: DVec3,
    pub max: DVec3,
}

impl Bounds {
    /// Contains nothing; including any point makes it valid.
    pub const EMPTY: Bounds = Bounds {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    pub fn new(min: DVec3, max: DVec3) -> Bounds {
        Bounds { min, max }
    }

    pub fn is_valid(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.min.cmple(self.max).all()
    }

    pub fn include_point(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Grows to contain the shape's local box transformed by its pose (conservative).
    pub fn include_shape(&mut self, s: &PlacedShape) {
        let h = s.shape.half_extents();
        let r = s.pose.rotation_matrix();
        // Extent of a rotated box along each world axis: Σ |R_ij| h_j.
        let ext = DVec3::new(
            r.x_axis.x.abs() * h.x + r.y_axis.x.abs() * h.y + r.z_axis.x.abs() * h.z,
            r.x_axis.y.abs() * h.x + r.y_axis.y.abs() * h.y + r.z_axis.y.abs() * h.z,
            r.x_axis.z.abs() * h.x + r.y_axis.z.abs() * h.y + r.z_axis.z.abs() * h.z,
        );
        self.include_point(s.pose.translation - ext);
        self.include_point(s.pose.translation + ext);
    }

    pub fn union(&self, other: &Bounds) -> Bounds {
        Bounds {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            DVec3::new(a.x, a.y, a.z),
            DVec3::new(b.x, a.y, a.z),
            DVec3::new(a.x, b.y, a.z),
            DVec3::new(b.x, b.y, a.z),
            DVec3::new(a.x, a.y, b.z),
            DVec3::new(b.x, a.y, b.z),
            DVec3::new(a.x, b.y, b.z),
            DVec3::new(b.x, b.y, b.z),
        ]
    }
}

/// A perspective look-at camera (right-handed, z up in the world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    pub fov_y_deg: f64,
}

impl Camera {
    /// Default vertical field of view of the presets.
    pub const DEFAULT_FOV_Y_DEG: f64 = 40.0;

    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, fov_y_deg: f64) -> Camera {
        Camera {
            eye,
            target,
            up,
            fov_y_deg,
        }
    }

    /// True when the camera defines a usable view (finite, eye ≠ target, up not along the view).
    pub fn is_valid(&self) -> bool {
        let f = self.target - self.eye;
        self.eye.is_finite()
            && self.target.is_finite()
            && self.up.is_finite()
            && f.length() > 1e-9
            && f.normalize().cross(self.up).length() > 1e-9
            && self.fov_y_deg > 1.0
            && self.fov_y_deg < 170.0
    }

    pub fn view(&self) -> DMat4 {
        look_at_mat4(self.eye, self.target, self.up)
    }

    /// Near and far planes that enclose `bounds` (depth 0..1, wgpu convention).
    pub fn depth_range(&self, bounds: &Bounds) -> (f64, f64) {
        let view = self.view();
        let mut zmax: f64 = 0.0;
        for c in bounds.corners() {
            let d = -(view * c.extend(1.0)).z;
            zmax = zmax.max(d);
        }
        let far = zmax * 1.05 + 0.1;
        // The nearest corner may be behind the eye (inside the room); a near plane of
        // far/2000 keeps Depth32Float precision far better than needed at room scale.
        let near = (far / 2000.0).max(0.005);
        (near, far)
    }

    pub fn projection(&self, aspect: f64, near: f64, far: f64) -> DMat4 {
        perspective(self.fov_y_deg.to_radians(), aspect, near, far)
    }

    /// World → clip space for an image of the given aspect (width / height).
    pub fn view_proj(&self, aspect: f64, bounds: &Bounds) -> DMat4 {
        let (near, far) = self.depth_range(bounds);
        self.projection(aspect, near, far) * self.view()
    }

    /// Pixel position (x right, y down, origin top-left) of a world point, `None` when behind
    /// the camera. Tests use it to find where an object lands in an image.
    pub fn project(&self, p: DVec3, width: u32, height: u32, bounds: &Bounds) -> Option<[f64; 2]> {
        let clip: DVec4 = self.view_proj(width as f64 / height as f64, bounds) * p.extend(1.0);
        if clip.w <= 1e-9 {
            return None;
        }
        let ndc = clip / clip.w;
        Some([
            (ndc.x * 0.5 + 0.5) * width as f64,
            (0.5 - ndc.y * 0.5) * height as f64,
        ])
    }

    /// Places the eye along `-forward` from the bounds' centre so every corner of `bounds`
    /// fits the frustum with a small margin, then re-centres the projected box.
    pub fn fit(bounds: &Bounds, forward: DVec3, up: DVec3, fov_y_deg: f64, aspect: f64) -> Camera {
        let f = forward.normalize();
        let r = f.cross(up).normalize();
        let u = r.cross(f);
        let margin = 0.94;
        let tan_y = (fov_y_deg.to_radians() * 0.5).tan() * margin;
        let tan_x = tan_y * aspect;
        let mut target = bounds.center();
        let mut dist = 1.0;
        for _ in 0..3 {
            dist = 0.0f64;
            for c in bounds.corners() {
                let p = c - target;
                let (x, y, z) = (p.dot(r), p.dot(u), p.dot(f));
                dist = dist.max(x.abs() / tan_x - z).max(y.abs() / tan_y - z);
            }
            dist = dist.max(0.1);
            // Centre the projected extents on the image.
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for c in bounds.corners() {
                let p = c - target;
                let depth = (dist + p.dot(f)).max(1e-6);
                let (sx, sy) = (p.dot(r) / depth, p.dot(u) / depth);
                x0 = x0.min(sx);
                x1 = x1.max(sx);
                y0 = y0.min(sy);
                y1 = y1.max(sy);
            }
            target += r * ((x0 + x1) * 0.5 * dist) + u * ((y0 + y1) * 0.5 * dist);
        }
        Camera::look_at(target - f * dist, target, up, fov_y_deg)
    }
}

/// Standard views, computed from the scene's bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CameraPreset {
    /// Straight down, +x to the right, +y up the image.
    Top,
    /// From the front-right (−y, +x side), 35° above the horizon.
    Iso,
    /// From −y, nearly horizontal.
    Side,
    /// From the person's eyes along their gaze (needs a focus pose; see [`CameraPreset::camera`]).
    PersonView,
}

impl CameraPreset {
    pub const ALL: [CameraPreset; 4] = [
        CameraPreset::Top,
        CameraPreset::Iso,
        CameraPreset::Side,
        CameraPreset::PersonView,
    ];

    pub fn name(self) -> &'static str {
        match self {
            CameraPreset::Top => "top",
            CameraPreset::Iso => "iso",
            CameraPreset::Side => "side",
            CameraPreset::PersonView => "person",
        }
    }

    /// The camera for `bounds` and an image of the given aspect (width / height).
    ///
    /// `focus` is the person's head pose (x out of the face, z toward the crown) for
    /// [`CameraPreset::PersonView`]: the eye sits just in front of the face looking along the
    /// gaze, tilted 30° toward the chin.
    /// Without a focus the person view is a standing eye height (1.6 m) at the bounds' front
    /// edge looking at the centre. The other presets ignore `focus`.
    pub fn camera(self, bounds: &Bounds, aspect: f64, focus: Option<&Pose>) -> Camera {
        let fov = Camera::DEFAULT_FOV_Y_DEG;
        match self {
            // A narrow field of view keeps walls from splaying outward seen from above.
            CameraPreset::Top => Camera::fit(bounds, -DVec3::Z, DVec3::Y, 22.0, aspect),
            CameraPreset::Iso => {
                let (az, el) = ((-60.0f64).to_radians(), 35.0f64.to_radians());
                let from = DVec3::new(az.cos() * el.cos(), az.sin() * el.cos(), el.sin());
                Camera::fit(bounds, -from, DVec3::Z, fov, aspect)
            }
            CameraPreset::Side => {
                let el = 8.0f64.to_radians();
                let from = DVec3::new(0.0, -el.cos(), el.sin());
                Camera::fit(bounds, -from, DVec3::Z, fov, aspect)
            }
            CameraPreset::PersonView => match focus {
                Some(head) => {
                    // Along the gaze, tilted 30° toward the chin so the body and whoever
                    // stands beside it come into view; image up = toward the crown.
                    let (s, c) = 30.0f64.to_radians().sin_cos();
                    let dir = head.transform_vector(DVec3::new(c, 0.0, -s));
                    let eye = head.transform_point(DVec3::new(0.10, 0.0, 0.03));
                    let up = head.transform_vector(DVec3::Z);
                    Camera::look_at(eye, eye + dir, up, 70.0)
                }
                None => {
                    let c = bounds.center();
                    let eye = DVec3::new(c.x, bounds.min.y, 1.6);
                    Camera::look_at(eye, DVec3::new(c.x, c.y, 0.6), DVec3::Z, 60.0)
                }
            },
        }
    }
}

impl std::str::FromStr for CameraPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "top" => Ok(CameraPreset::Top),
            "iso" => Ok(CameraPreset::Iso),
            "side" => Ok(CameraPreset::Side),
            "person" | "person_view" | "personview" => Ok(CameraPreset::PersonView),
            _ => Err(format!(
                "unknown camera preset '{s}' (expected top, iso, side or person)"
            )),
        }
    }
}

impl std::fmt::Display for CameraPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A camera orbiting a target: yaw about +z from +x, pitch above the horizon (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    pub yaw: f64,
    pub pitch: f64,
    pub distance: f64,
    pub target: DVec3,
}

impl OrbitCamera {
    /// Pitch stays inside ±89° so the view never flips over the pole.
    pub const MAX_PITCH: f64 = 89.0 * std::f64::consts::PI / 180.0;
    pub const MIN_DISTANCE: f64 = 0.05;

    /// The orbit that reproduces a look-at camera's eye and target (z up).
    pub fn from_camera(cam: &Camera) -> OrbitCamera {
        let d = cam.eye - cam.target;
        let distance = d.length().max(Self::MIN_DISTANCE);
        OrbitCamera {
            yaw: d.y.atan2(d.x),
            pitch: (d.z / distance)
                .clamp(-1.0, 1.0)
                .asin()
                .clamp(-Self::MAX_PITCH, Self::MAX_PITCH),
            distance,
            target: cam.target,
        }
    }

    pub fn eye(&self) -> DVec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + DVec3::new(cp * cy, cp * sy, sp) * self.distance
    }

    pub fn camera(&self, fov_y_deg: f64) -> Camera {
        Camera::look_at(self.eye(), self.target, DVec3::Z, fov_y_deg)
    }

    /// Rotates by the given angles (radians); pitch is clamped.
    pub fn orbit(&mut self, d_yaw: f64, d_pitch: f64) {
        self.yaw = (self.yaw + d_yaw).rem_euclid(std::f64::consts::TAU);
        self.pitch = (self.pitch + d_pitch).clamp(-Self::MAX_PITCH, Self::MAX_PITCH);
    }

    /// Multiplies the distance (factor < 1 zooms in).
    pub fn zoom(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance * factor).max(Self::MIN_DISTANCE);
        }
    }

    /// Moves the target in the view plane by (right, up) metres.
    pub fn pan(&mut self, right: f64, up: f64) {
        let f = (self.target - self.eye()).normalize();
        let r = f.cross(DVec3::Z).normalize_or_zero();
        let u = r.cross(f);
        self.target += r * right + u * up;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> Bounds {
        Bounds::new(DVec3::new(-2.0, -1.5, 0.0), DVec3::new(2.0, 1.5, 2.5))
    }

    #[test]
    fn presets_keep_every_corner_in_view() {
        let b = room();
        for preset in [CameraPreset::Top, CameraPreset::Iso, CameraPreset::Side] {
            let cam = preset.camera(&b, 4.0 / 3.0, None);
            assert!(cam.is_valid(), "{preset}");
            for c in b.corners() {
                let p = cam.project(c, 320, 240, &b).expect("in front");
                assert!(
                    (-0.5..=320.5).contains(&p[0]) && (-0.5..=240.5).contains(&p[1]),
                    "{preset}: corner {c} lands at {p:?}"
                );
            }
        }
    }

    #[test]
    fn fit_is_tight_on_one_axis() {
        // The fitted box touches the margin on at least one side (not a loose sphere fit).
        let b = room();
        let cam = CameraPreset::Iso.camera(&b, 4.0 / 3.0, None);
        let mut ext = [f64::MAX, f64::MIN, f64::MAX, f64::MIN];
        for c in b.corners() {
            let p = cam.project(c, 320, 240, &b).unwrap();
            ext = [
                ext[0].min(p[0]),
                ext[1].max(p[0]),
                ext[2].min(p[1]),
                ext[3].max(p[1]),
            ];
        }
        let wfrac = (ext[1] - ext[0]) / 320.0;
        let hfrac = (ext[3] - ext[2]) / 240.0;
        assert!(wfrac.max(hfrac) > 0.9, "{wfrac} {hfrac}");
        // And it is centred.
        assert!(((ext[0] + ext[1]) * 0.5 - 160.0).abs() < 2.0);
        assert!(((ext[2] + ext[3]) * 0.5 - 120.0).abs() < 2.0);
    }

    #[test]
    fn top_view_has_x_right_y_up() {
        let b = room();
        let cam = CameraPreset::Top.camera(&b, 4.0 / 3.0, None);
        let o = cam.project(DVec3::ZERO, 320, 240, &b).unwrap();
        let px = cam.project(DVec3::X, 320, 240, &b).unwrap();
        let py = cam.project(DVec3::Y, 320, 240, &b).unwrap();
        assert!(px[0] > o[0] + 10.0 && (px[1] - o[1]).abs() < 1.0);
        assert!(py[1] < o[1] - 10.0 && (py[0] - o[0]).abs() < 1.0);
    }

    #[test]
    fn orbit_round_trips_a_camera() {
        let cam = Camera::look_at(
            DVec3::new(3.0, -2.0, 2.5),
            DVec3::new(0.5, 0.2, 0.7),
            DVec3::Z,
            45.0,
        );
        let orbit = OrbitCamera::from_camera(&cam);
        assert!((orbit.eye() - cam.eye).length() < 1e-9);
        let mut o = orbit;
        o.orbit(0.0, 10.0);
        assert!(o.pitch <= OrbitCamera::MAX_PITCH);
        o.zoom(0.0);
        assert_eq!(o.distance, orbit.distance);
        o.zoom(1e-9);
        assert_eq!(o.distance, OrbitCamera::MIN_DISTANCE);
    }

    #[test]
    fn person_view_looks_along_the_gaze() {
        let head = Pose::planar(1.0, 0.0, 1.2, std::f64::consts::FRAC_PI_2);
        let cam = CameraPreset::PersonView.camera(&room(), 1.0, Some(&head));
        let dir = (cam.target - cam.eye).normalize();
        // Gaze along +y (head x), tilted 30° toward the chin (−z of an upright head).
        assert!((dir.y - 30f64.to_radians().cos()).abs() < 1e-9, "{dir}");
        assert!(dir.z < -0.49, "{dir}");
        assert!("person".parse::<CameraPreset>().unwrap() == CameraPreset::PersonView);
        assert!("front".parse::<CameraPreset>().is_err());
    }
}
