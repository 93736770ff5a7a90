//! Validation of a [`Scene`]: every value checked, errors naming the field (e.g.
//! `objects[1] "bed": headrest_deg`).

use super::SceneError;
use super::body::{MASS_RANGE, STATURE_RANGE};
use super::furniture::{self, BED_HEADREST_MAX_DEG, BED_HEIGHT_MAX, ObjectKind};
use super::scene::{
    BodyModel, Control, DofBounds, FloorPose, MAX_REGION_POINTS, Placement, PostureOption,
    SCENE_VERSION, Scene, degrees_vec,
};

/// The PR2 torso lift range (m), used to check the torso bounds of scenes with the shipped robot.
const PR2_TORSO_RANGE: [f64; 2] = [0.0, 0.33];

impl Scene {
    /// Checks every value; the error names the field (e.g. `objects[1] "bed": headrest_deg`).
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_as(&self.display_name())
    }

    pub(super) fn validate_as(&self, file: &str) -> Result<(), SceneError> {
        let err = |message: String| SceneError::Invalid {
            file: file.to_string(),
            message,
        };
        if self.version != SCENE_VERSION {
            return Err(SceneError::Version {
                file: file.to_string(),
                found: self.version,
            });
        }
        range_ok("room.floor_x", self.room.floor_x, true).map_err(err)?;
        range_ok("room.floor_y", self.room.floor_y, true).map_err(err)?;

        let mut names: Vec<&str> = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            let at = format!("objects[{i}] \"{}\"", o.name);
            if o.name.trim().is_empty() {
                return Err(err(format!("objects[{i}]: name is empty")));
            }
            if names.contains(&o.name.as_str()) {
                return Err(err(format!("{at}: name is used by another object")));
            }
            names.push(&o.name);
            floor_pose_ok(&format!("{at}: pose"), &o.pose).map_err(err)?;
            kind_ok(&at, &o.kind).map_err(err)?;
            if matches!(o.kind, ObjectKind::Mesh { .. })
                && (o.control != Control::Fixed || !o.placement.is_fixed())
            {
                return Err(err(format!(
                    "{at}: a Mesh stays where it is: control and placement must be Fixed"
                )));
            }
            match &o.control {
                Control::Fixed => {}
                Control::Controllable {
                    height,
                    headrest_deg,
                } => {
                    let ObjectKind::Bed {
                        height: h,
                        headrest_deg: a,
                    } = o.kind
                    else {
                        return Err(err(format!(
                            "{at}: control = Controllable, but a {} has no controllable DoF \
                             (only a Bed has: height, headrest_deg)",
                            o.kind.kind_name()
                        )));
                    };
                    if *height == DofBounds::Fixed && *headrest_deg == DofBounds::Fixed {
                        return Err(err(format!(
                            "{at}: control = Controllable with every DoF Fixed; write `control: Fixed`"
                        )));
                    }
                    bounds_ok(
                        &format!("{at}: control.height"),
                        height,
                        [0.0, BED_HEIGHT_MAX],
                        h,
                    )
                    .map_err(err)?;
                    bounds_ok(
                        &format!("{at}: control.headrest_deg"),
                        headrest_deg,
                        [0.0, BED_HEADREST_MAX_DEG],
                        a,
                    )
                    .map_err(err)?;
                }
                Control::Uncontrollable { poses } => {
                    if poses.is_empty() {
                        return Err(err(format!(
                            "{at}: control = Uncontrollable needs at least one alternative in `poses`"
                        )));
                    }
                    for (k, p) in poses.iter().enumerate() {
                        floor_pose_ok(&format!("{at}: control.poses[{k}]"), p).map_err(err)?;
                    }
                }
            }
            placement_ok(&at, &o.placement).map_err(err)?;
            if o.placement == Placement::Optional && o.name == self.person.on {
                return Err(err(format!(
                    "{at}: placement = Optional, but the person is on it (person.on); \
                     move it with Region or Poses instead"
                )));
            }
        }

        let p = &self.person;
        match self.objects.iter().position(|o| o.name == p.on) {
            None => {
                return Err(err(format!(
                    "person.on = \"{}\": no object has that name (objects: {})",
                    p.on,
                    names.join(", ")
                )));
            }
            Some(i) => {
                let o = &self.objects[i];
                if !matches!(
                    o.kind,
                    ObjectKind::Bed { .. } | ObjectKind::Wheelchair { .. }
                ) {
                    return Err(err(format!(
                        "person.on = \"{}\": objects[{i}] is a {}; the person lies on a Bed or sits in a Wheelchair",
                        p.on,
                        o.kind.kind_name()
                    )));
                }
                if matches!(o.control, Control::Uncontrollable { .. }) {
                    return Err(err(format!(
                        "person.on = \"{}\": the person's support cannot be Uncontrollable \
                         (use person.offset_x / offset_y for an uncertain position)",
                        p.on
                    )));
                }
                if p.posture == PostureOption::ArmsOnArmrests
                    && !matches!(o.kind, ObjectKind::Wheelchair { .. })
                {
                    return Err(err(format!(
                        "person.posture = ArmsOnArmrests: only a person in a wheelchair has arm \
                         rests; \"{}\" is a {}",
                        p.on,
                        o.kind.kind_name()
                    )));
                }
                if let PostureOption::Turned(deg) = p.posture {
                    if !matches!(o.kind, ObjectKind::Bed { .. }) {
                        return Err(err(format!(
                            "person.posture = Turned({deg}): only a person lying in a bed can be \
                             turned; \"{}\" is a {}",
                            p.on,
                            o.kind.kind_name()
                        )));
                    }
                    if !(deg.is_finite() && deg.abs() <= 45.0) {
                        return Err(err(format!(
                            "person.posture = Turned({deg}): the angle must be within ±45° \
                             (a bolster turns a person 15–30°)"
                        )));
                    }
                }
            }
        }
        p.model.validate().map_err(err)?;
        range_ok("person.offset_x", p.offset_x, false).map_err(err)?;
        range_ok("person.offset_y", p.offset_y, false).map_err(err)?;
        for (field, r) in [
            ("person.offset_x", p.offset_x),
            ("person.offset_y", p.offset_y),
        ] {
            if r[0] < -0.5 || r[1] > 0.5 {
                return Err(err(format!(
                    "{field} = ({}, {}) m: offsets beyond ±0.5 m would put the person off the support",
                    r[0], r[1]
                )));
            }
        }
        if let Some(o) = p.offset {
            if !(o[0].is_finite() && o[1].is_finite()) {
                return Err(err(format!(
                    "person.offset = ({}, {}) must be finite numbers",
                    o[0], o[1]
                )));
            }
            if o[0].abs() > 0.5 || o[1].abs() > 0.5 {
                return Err(err(format!(
                    "person.offset = ({}, {}) m: beyond ±0.5 m the person is off the support",
                    o[0], o[1]
                )));
            }
        }
        range_ok("person.neck_yaw_deg", p.neck_yaw_deg, false).map_err(err)?;
        if p.neck_yaw_deg[0] < -90.0 || p.neck_yaw_deg[1] > 90.0 {
            return Err(err(format!(
                "person.neck_yaw_deg = ({}, {}) is outside -90…90",
                p.neck_yaw_deg[0], p.neck_yaw_deg[1]
            )));
        }
        if self.free_neck_yaw.is_empty() {
            return Err(err(
                "free_neck_yaw_deg is empty; list at least one sample (e.g. [0.0])".to_string(),
            ));
        }
        let [lo, hi] = p.neck_yaw_range();
        for (k, &b) in self.free_neck_yaw.iter().enumerate() {
            if !b.is_finite() || b < lo - 1e-9 || b > hi + 1e-9 {
                return Err(err(format!(
                    "free_neck_yaw_deg[{k}] = {} is outside person.neck_yaw_deg {}…{}",
                    degrees_vec::exact_degrees(b),
                    p.neck_yaw_deg[0],
                    p.neck_yaw_deg[1]
                )));
            }
        }

        let r = &self.robot;
        if let Some(p) = &r.profile {
            if p.trim().is_empty() {
                return Err(err(
                    "robot.profile is empty (use None for the shipped PR2)".to_string()
                ));
            }
            if r.urdf.is_some() {
                return Err(err(
                    "robot: give a profile or a urdf, not both (the profile names its URDF)"
                        .to_string(),
                ));
            }
        }
        if let Some(m) = &r.mount
            && !self.objects.iter().any(|o| &o.name == m)
        {
            return Err(err(format!(
                "robot.mount = \"{m}\": no object of that name"
            )));
        }
        if let Some(u) = &r.urdf
            && u.trim().is_empty()
        {
            return Err(err(
                "robot.urdf is an empty path (use None for the shipped PR2)".to_string(),
            ));
        }
        if !r.base_region_yaw_deg.is_finite() {
            return Err(err(format!(
                "robot.base_region_yaw_deg = {} must be a finite angle in degrees",
                r.base_region_yaw_deg
            )));
        }
        let from_room = r.base_region == super::scene::BaseRegion::FromRoom;
        let unset = |v: [f64; 2]| v[0].is_nan() && v[1].is_nan();
        for (field, v) in [("robot.base_x", r.base_x), ("robot.base_y", r.base_y)] {
            if unset(v) && !from_room {
                return Err(err(format!(
                    "{field} is missing: give the base region's bounds, or `base_region: \
                     FromRoom` with a Mesh room"
                )));
            }
        }
        if from_room
            && !self
                .objects
                .iter()
                .any(|o| matches!(o.kind, ObjectKind::Mesh { .. }))
        {
            return Err(err(
                "robot.base_region = FromRoom needs a Mesh object (the room) in the scene".into(),
            ));
        }
        if !(from_room && unset(r.base_x)) {
            range_ok("robot.base_x", r.base_x, false).map_err(err)?;
        }
        if !(from_room && unset(r.base_y)) {
            range_ok("robot.base_y", r.base_y, false).map_err(err)?;
        }
        range_ok("robot.torso", r.torso, false).map_err(err)?;
        // As for object poses: beyond a kilometre is a typing error, and the search's
        // distances from such bounds overflow to infinity.
        for (field, v) in [
            ("robot.base_x", r.base_x),
            ("robot.base_y", r.base_y),
            ("robot.torso", r.torso),
        ] {
            if v[0].is_nan() {
                continue;
            }
            if v[0].abs() > 1000.0 || v[1].abs() > 1000.0 {
                return Err(err(format!(
                    "{field} = ({}, {}) reaches more than 1 km away",
                    v[0], v[1]
                )));
            }
        }
        if r.torso[0] < 0.0 {
            return Err(err(format!(
                "robot.torso = ({}, {}): the torso lift cannot be negative",
                r.torso[0], r.torso[1]
            )));
        }
        if r.urdf.is_none() && r.profile.is_none() && r.torso[1] > PR2_TORSO_RANGE[1] + 1e-12 {
            return Err(err(format!(
                "robot.torso = ({}, {}) is outside the PR2's torso range {}…{} m",
                r.torso[0], r.torso[1], PR2_TORSO_RANGE[0], PR2_TORSO_RANGE[1]
            )));
        }
        Ok(())
    }
}

impl BodyModel {
    fn validate(&self) -> Result<(), String> {
        let Some((stature, mass, segments)) = self.measurements() else {
            return Ok(());
        };
        if !(STATURE_RANGE[0]..=STATURE_RANGE[1]).contains(&stature) {
            return Err(format!(
                "person.model.stature = {stature} m is not a plausible adult stature ({}…{} m; \
                 the unit is metres)",
                STATURE_RANGE[0], STATURE_RANGE[1]
            ));
        }
        if !(MASS_RANGE[0]..=MASS_RANGE[1]).contains(&mass) {
            return Err(format!(
                "person.model.mass = {mass} kg is not a plausible adult mass ({}…{} kg)",
                MASS_RANGE[0], MASS_RANGE[1]
            ));
        }
        segments.validate(stature)
    }
}

/// Checks a placement's numbers: finite, ordered, a grid of at most [`MAX_REGION_POINTS`].
fn placement_ok(at: &str, p: &Placement) -> Result<(), String> {
    match p {
        Placement::Fixed | Placement::Optional => Ok(()),
        Placement::Region {
            x,
            y,
            step,
            yaw_deg,
        } => {
            range_ok(&format!("{at}: placement.x"), *x, false)?;
            range_ok(&format!("{at}: placement.y"), *y, false)?;
            if x.iter().chain(y).any(|v| v.abs() > 1000.0) {
                return Err(format!("{at}: placement is more than 1 km away"));
            }
            if !(step.is_finite() && *step >= 0.01) {
                return Err(format!(
                    "{at}: placement.step = {step}: the grid step must be at least 0.01 m"
                ));
            }
            let n = |r: [f64; 2]| ((r[1] - r[0]) / step + 1e-9).floor() + 1.0;
            let points = n(*x) * n(*y) * yaw_deg.len().max(1) as f64;
            if points > MAX_REGION_POINTS as f64 {
                return Err(format!(
                    "{at}: placement holds {points} poses (more than {MAX_REGION_POINTS}); \
                     use a larger step or fewer yaws"
                ));
            }
            for (k, a) in yaw_deg.iter().enumerate() {
                if !(a.is_finite() && a.abs() <= 360.0) {
                    return Err(format!(
                        "{at}: placement.yaw_deg[{k}] = {a}: must be within ±360°"
                    ));
                }
            }
            Ok(())
        }
        Placement::Poses(poses) => {
            if poses.is_empty() {
                return Err(format!(
                    "{at}: placement = Poses([]) lists no pose; write at least one, or remove it"
                ));
            }
            for (k, q) in poses.iter().enumerate() {
                floor_pose_ok(&format!("{at}: placement[{k}]"), q)?;
            }
            Ok(())
        }
    }
}

/// A finite `[min, max]` with min ≤ max (min < max when `strict`).
fn range_ok(field: &str, r: [f64; 2], strict: bool) -> Result<(), String> {
    if !(r[0].is_finite() && r[1].is_finite()) {
        return Err(format!(
            "{field} = ({}, {}) must be finite numbers",
            r[0], r[1]
        ));
    }
    if r[0] > r[1] || (strict && r[0] == r[1]) {
        return Err(format!(
            "{field} = ({}, {}): the minimum must be {} the maximum",
            r[0],
            r[1],
            if strict { "below" } else { "at most" }
        ));
    }
    Ok(())
}

fn floor_pose_ok(at: &str, p: &FloorPose) -> Result<(), String> {
    for (name, v) in [("x", p.x), ("y", p.y), ("yaw_deg", p.yaw_deg)] {
        if !v.is_finite() {
            return Err(format!("{at}.{name} = {v} must be a finite number"));
        }
    }
    if p.x.abs() > 1000.0 || p.y.abs() > 1000.0 {
        return Err(format!("{at} = ({}, {}) is more than 1 km away", p.x, p.y));
    }
    Ok(())
}

fn positive(at: &str, field: &str, v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{at}: {field} = {v} must be a finite number"));
    }
    if v <= 0.0 {
        return Err(format!("{at}: {field} = {v} must be greater than 0"));
    }
    if v > 100.0 {
        return Err(format!("{at}: {field} = {v} m is implausibly large"));
    }
    Ok(())
}

fn kind_ok(at: &str, kind: &ObjectKind) -> Result<(), String> {
    let size3 = |s: &[f64; 3]| -> Result<(), String> {
        for (k, v) in s.iter().enumerate() {
            positive(at, &format!("size[{k}]"), *v)?;
        }
        Ok(())
    };
    match kind {
        ObjectKind::Wall {
            length,
            height,
            thickness,
        } => {
            positive(at, "length", *length)?;
            positive(at, "height", *height)?;
            positive(at, "thickness", *thickness)
        }
        ObjectKind::Box { size }
        | ObjectKind::Nightstand { size }
        | ObjectKind::Dresser { size } => size3(size),
        ObjectKind::Table { size } => {
            size3(size)?;
            if size[2] < furniture::TABLE_TOP_THICKNESS + 0.01 {
                return Err(format!(
                    "{at}: size[2] = {} (the table's height) must exceed its top's thickness {} m",
                    size[2],
                    furniture::TABLE_TOP_THICKNESS
                ));
            }
            Ok(())
        }
        ObjectKind::Bed {
            height,
            headrest_deg,
        } => {
            in_range(at, "height", *height, [0.0, BED_HEIGHT_MAX])?;
            in_range(
                at,
                "headrest_deg",
                *headrest_deg,
                [0.0, BED_HEADREST_MAX_DEG],
            )
        }
        ObjectKind::Wheelchair { .. } => Ok(()),
        ObjectKind::Mesh {
            file,
            scale,
            exclude,
            seed,
            voxel,
            simplify,
            ..
        } => {
            if !(simplify.is_finite() && (0.0..=0.05).contains(simplify)) {
                return Err(format!(
                    "{at}: simplify = {simplify} m must be within 0…0.05 (0: keep every triangle)"
                ));
            }
            if file.trim().is_empty() {
                return Err(format!(
                    "{at}: file is empty (name a .obj, .stl, .ply, .glb or .gltf)"
                ));
            }
            if !(scale.is_finite() && *scale > 0.0) {
                return Err(format!("{at}: scale = {scale} must be a positive number"));
            }
            if !(voxel.is_finite() && (0.005..=0.2).contains(voxel)) {
                return Err(format!("{at}: voxel = {voxel} m must be within 0.005…0.2"));
            }
            for (k, b) in exclude.iter().enumerate() {
                let ok = (0..3)
                    .all(|j| b.min[j].is_finite() && b.max[j].is_finite() && b.min[j] < b.max[j]);
                if !ok {
                    return Err(format!(
                        "{at}: exclude[{k}]: min {:?} must be finite and below max {:?}",
                        b.min, b.max
                    ));
                }
            }
            if let Some(p) = seed
                && !p.iter().all(|v| v.is_finite())
            {
                return Err(format!("{at}: seed = {p:?} must be finite"));
            }
            Ok(())
        }
    }
}

fn in_range(at: &str, field: &str, v: f64, r: [f64; 2]) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{at}: {field} = {v} must be a finite number"));
    }
    if v < r[0] || v > r[1] {
        return Err(format!("{at}: {field} = {v} is outside {}…{}", r[0], r[1]));
    }
    Ok(())
}

/// User bounds must lie inside the physical range and contain the kind's (starting) value.
fn bounds_ok(at: &str, b: &DofBounds, full: [f64; 2], value: f64) -> Result<(), String> {
    let DofBounds::Range(lo, hi) = *b else {
        return Ok(());
    };
    range_ok(at, [lo, hi], false)?;
    if lo < full[0] || hi > full[1] {
        return Err(format!(
            "{at} = Range({lo}, {hi}) is outside the physical range {}…{}",
            full[0], full[1]
        ));
    }
    if value < lo || value > hi {
        return Err(format!(
            "{at} = Range({lo}, {hi}) does not contain the starting value {value} given in kind"
        ));
    }
    Ok(())
}
