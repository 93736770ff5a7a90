//! Placement instructions a person can follow with a tape measure: the centre of each base as
//! distances from two named edges of the person's bed or chair, the way the base faces, the
//! torso or mount height and the bed's settings. The numbers are stored rounded as stated
//! (centimetres, whole degrees), and [`BaseInstruction::base_pose`] puts the base back from
//! them: the test that what the page says is where the result stands.

use glam::DVec3;

use super::view::ShareScene;
pub use super::view::SupportKind;
use crate::geometry::Pose;
use crate::world::WorldInstance;

/// An edge line of an object's floor footprint, in the object's own frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    /// The smallest x (a bed's head end, a chair's back).
    MinX,
    /// The largest x (a bed's foot end, a chair's front).
    MaxX,
    /// The largest y (the left side of the person on it).
    MaxY,
    /// The smallest y (their right side).
    MinY,
}

impl Edge {
    /// The edge's name on a support ("head end", "left side (the patient's left)").
    pub fn name(self, kind: SupportKind) -> &'static str {
        match (kind, self) {
            (SupportKind::Bed, Edge::MinX) => "head end",
            (SupportKind::Bed, Edge::MaxX) => "foot end",
            (SupportKind::Wheelchair, Edge::MinX) => "back",
            (SupportKind::Wheelchair, Edge::MaxX) => "front",
            (SupportKind::Other, Edge::MinX) => "back (−x) edge",
            (SupportKind::Other, Edge::MaxX) => "front (+x) edge",
            (SupportKind::Other, Edge::MaxY) => "left (+y) edge",
            (SupportKind::Other, Edge::MinY) => "right (−y) edge",
            (_, Edge::MaxY) => "left side (the patient's left)",
            (_, Edge::MinY) => "right side (the patient's right)",
        }
    }

    /// The direction (object frame) pointing at this edge from inside.
    pub fn outward(self) -> DVec3 {
        match self {
            Edge::MinX => -DVec3::X,
            Edge::MaxX => DVec3::X,
            Edge::MaxY => DVec3::Y,
            Edge::MinY => -DVec3::Y,
        }
    }

    /// The angle (rad, object frame) of [`Edge::outward`].
    pub fn angle(self) -> f64 {
        let o = self.outward();
        o.y.atan2(o.x)
    }
}

/// A distance from an edge line, perpendicular to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeMeasure {
    pub edge: Edge,
    /// Metres, rounded to the centimetre as stated.
    pub distance: f64,
    /// Beyond the edge (away from the object) rather than inside its span.
    pub outside: bool,
}

impl EdgeMeasure {
    /// The coordinate (object frame) this measure states, given the footprint.
    fn coordinate(&self, fp: &Footprint) -> f64 {
        let (line, out) = match self.edge {
            Edge::MinX => (fp.x[0], -1.0),
            Edge::MaxX => (fp.x[1], 1.0),
            Edge::MinY => (fp.y[0], -1.0),
            Edge::MaxY => (fp.y[1], 1.0),
        };
        line + out
            * if self.outside {
                self.distance
            } else {
                -self.distance
            }
    }
}

/// An object's footprint on the floor in its own frame: x and y ranges (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    pub x: [f64; 2],
    pub y: [f64; 2],
}

/// The footprint of `object` (by name) in `world`, in the frame `frame` (the object's floor
/// pose): the box around its parts' boxes. `None` if it has no parts.
pub fn footprint(world: &WorldInstance, object: &str, frame: &Pose) -> Option<Footprint> {
    let inv = frame.inverse();
    let mut x = [f64::INFINITY, f64::NEG_INFINITY];
    let mut y = [f64::INFINITY, f64::NEG_INFINITY];
    for o in world.obstacles.iter().filter(|o| o.name == object) {
        for p in &o.parts {
            let h = p.shape.half_extents();
            for k in 0..8 {
                let c = DVec3::new(
                    if k & 1 == 0 { -h.x } else { h.x },
                    if k & 2 == 0 { -h.y } else { h.y },
                    if k & 4 == 0 { -h.z } else { h.z },
                );
                let w = inv.transform_point(p.pose.transform_point(c));
                x = [x[0].min(w.x), x[1].max(w.x)];
                y = [y[0].min(w.y), y[1].max(w.y)];
            }
        }
    }
    x[0].is_finite().then_some(Footprint { x, y })
}

/// Where one configuration's base goes (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BaseInstruction {
    pub config: usize,
    /// The object measured from (the person's support), its kind, its floor pose and
    /// footprint at this configuration.
    pub object: String,
    pub kind: SupportKind,
    pub object_pose: Pose,
    pub footprint: Footprint,
    /// From the end lines (x) and from the side lines (y).
    pub along: EdgeMeasure,
    pub across: EdgeMeasure,
    /// The edge the front of the base points toward, and how far it is turned from pointing
    /// straight at it (whole degrees, anticlockwise seen from above).
    pub facing: Edge,
    pub turn_deg: f64,
    /// "torso lift" or "mount height" with its value (m), if the robot has one.
    pub height: Option<(String, f64)>,
    /// The scene's settings at this configuration, as people say them ("bed height",
    /// "0.09 m").
    pub settings: Vec<(String, String)>,
}

fn round_to(v: f64, step: f64) -> f64 {
    let r = (v / step).round() * step;
    if r == 0.0 { 0.0 } else { r }
}

fn measure(v: f64, lo: f64, hi: f64, low: Edge, high: Edge) -> EdgeMeasure {
    let (edge, distance, outside) = if v < lo {
        (low, lo - v, true)
    } else if v > hi {
        (high, v - hi, true)
    } else if v - lo <= hi - v {
        (low, v - lo, false)
    } else {
        (high, hi - v, false)
    };
    EdgeMeasure {
        edge,
        distance: round_to(distance, 0.01),
        outside,
    }
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI { r - t } else { r }
}

impl BaseInstruction {
    /// The base pose (x, y, yaw) these instructions state, measured from the footprint and
    /// the object pose they name.
    pub fn base_pose(&self, object_pose: &Pose, footprint: &Footprint) -> [f64; 3] {
        let u = self.along.coordinate(footprint);
        let v = self.across.coordinate(footprint);
        let w = object_pose.transform_point(DVec3::new(u, v, 0.0));
        let axis = object_pose.transform_vector(DVec3::X);
        let object_yaw = axis.y.atan2(axis.x);
        [
            w.x,
            w.y,
            wrap(object_yaw + self.facing.angle() + self.turn_deg.to_radians()),
        ]
    }

    /// One paragraph a person follows with a tape measure.
    pub fn text(&self) -> String {
        let of = format!("the {}'s", self.object);
        let part = |m: &EdgeMeasure, toward: Edge| {
            if m.outside {
                format!(
                    "{:.2} m out from {of} {}",
                    m.distance,
                    m.edge.name(self.kind)
                )
            } else {
                format!(
                    "{:.2} m in from {of} {} (toward its {})",
                    m.distance,
                    m.edge.name(self.kind),
                    toward.name(self.kind)
                )
            }
        };
        let opposite = |e: Edge| match e {
            Edge::MinX => Edge::MaxX,
            Edge::MaxX => Edge::MinX,
            Edge::MinY => Edge::MaxY,
            Edge::MaxY => Edge::MinY,
        };
        let mut s = format!(
            "Centre of the base {} and {}; the front of the base points toward {of} {}",
            part(&self.along, opposite(self.along.edge)),
            part(&self.across, opposite(self.across.edge)),
            self.facing.name(self.kind)
        );
        if self.turn_deg != 0.0 {
            s.push_str(&format!(
                ", turned {:.0}° {} (seen from above)",
                self.turn_deg.abs(),
                if self.turn_deg > 0.0 {
                    "anticlockwise"
                } else {
                    "clockwise"
                }
            ));
        }
        s.push('.');
        if let Some((what, v)) = &self.height {
            s.push_str(&format!(" {what}: {v:.2} m."));
        }
        if !self.settings.is_empty() {
            let list: Vec<String> = self
                .settings
                .iter()
                .map(|(what, v)| format!("{what} to {v}"))
                .collect();
            s.push_str(&format!(" Set {}.", list.join(" and ")));
        }
        s
    }
}

/// "bed.height" (m) → ("the bed's height", "0.09 m"); "bed.headrest" (rad) → degrees.
fn setting(name: &str, unit: &str, v: f64) -> (String, String) {
    let (object, dof) = name.split_once('.').unwrap_or(("", name));
    let what = match dof {
        "headrest" => "head-rest angle",
        other => other,
    };
    let label = if object.is_empty() {
        what.to_string()
    } else {
        format!("the {object}'s {what}")
    };
    let value = if unit == "rad" {
        format!("{:.0}°", v.to_degrees())
    } else {
        format!("{v:.2} {unit}")
    };
    (label, value)
}

/// The instructions for every configuration of a shared scene (none when the person's
/// support has no footprint).
pub fn instructions(scene: &ShareScene) -> Vec<BaseInstruction> {
    let mut out = Vec::new();
    let mounted = scene.robot.is_mounted();
    let torso_name = if mounted {
        Some("Mount height above the floor")
    } else if scene.robot.torso_joint.is_some() {
        Some("Torso lift")
    } else {
        None
    };
    for (k, c) in scene.configs.iter().enumerate() {
        let Some(fp) = footprint(&c.world, &scene.support, &scene.support_pose) else {
            continue;
        };
        let inv = scene.support_pose.inverse();
        let p = inv.transform_point(DVec3::new(c.base[0], c.base[1], 0.0));
        let along = measure(p.x, fp.x[0], fp.x[1], Edge::MinX, Edge::MaxX);
        let across = measure(p.y, fp.y[0], fp.y[1], Edge::MinY, Edge::MaxY);
        let axis = scene.support_pose.transform_vector(DVec3::X);
        let rel = wrap(c.base[2] - axis.y.atan2(axis.x));
        let facing = [Edge::MaxX, Edge::MaxY, Edge::MinX, Edge::MinY]
            .into_iter()
            .min_by(|a, b| {
                wrap(rel - a.angle())
                    .abs()
                    .total_cmp(&wrap(rel - b.angle()).abs())
            })
            .unwrap_or(Edge::MaxX);
        let turn_deg = round_to(wrap(rel - facing.angle()).to_degrees(), 1.0);
        out.push(BaseInstruction {
            config: k,
            object: scene.support.clone(),
            kind: scene.support_kind,
            object_pose: scene.support_pose,
            footprint: fp,
            along,
            across,
            facing,
            turn_deg,
            height: torso_name.map(|n| (n.to_string(), c.torso)),
            settings: c
                .settings
                .iter()
                .map(|(d, v)| setting(&d.name, d.unit, *v))
                .collect(),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_measure_names_the_nearer_edge_and_puts_the_point_back() {
        let fp = Footprint {
            x: [0.0, 2.0],
            y: [-0.5, 0.5],
        };
        for (v, edge, outside) in [
            (0.31, Edge::MinX, false),
            (1.7, Edge::MaxX, false),
            (-0.2, Edge::MinX, true),
            (2.4, Edge::MaxX, true),
        ] {
            let m = measure(v, fp.x[0], fp.x[1], Edge::MinX, Edge::MaxX);
            assert_eq!((m.edge, m.outside), (edge, outside), "{v}");
            assert!((m.coordinate(&fp) - v).abs() < 0.005 + 1e-12, "{v}: {m:?}");
        }
        let m = measure(-0.87, fp.y[0], fp.y[1], Edge::MinY, Edge::MaxY);
        assert_eq!((m.edge, m.outside), (Edge::MinY, true));
        assert!((m.distance - 0.37).abs() < 1e-9);
    }

    #[test]
    fn settings_read_as_people_say_them() {
        assert_eq!(
            setting("bed.headrest", "rad", 30f64.to_radians()),
            ("the bed's head-rest angle".to_string(), "30°".to_string())
        );
        assert_eq!(
            setting("bed.height", "m", 0.0867),
            ("the bed's height".to_string(), "0.09 m".to_string())
        );
    }
}
