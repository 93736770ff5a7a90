//! A scene made concrete: its controllable DoF and uncontrollable variants, and the world
//! (obstacles and the person) for one [`EnvState`].

use glam::DVec2;

use super::furniture::{self, BED_HEADREST_MAX_DEG, BED_HEIGHT_MAX, ObjectKind};
use super::person::{self, Posture};
use super::scene::{Control, DofBounds, DofSpec, EnvState, PostureOption, Scene, WorldInstance};
use super::{SceneError, WorldError};
use crate::geometry::Pose;

/// Hard limit on neck yaw (rad) when instantiating; the scene's own range may be narrower.
const NECK_YAW_HARD_LIMIT: f64 = std::f64::consts::FRAC_PI_2;

/// Which DoF of the bed a [`DofSpec`] drives.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BedDof {
    Height,
    Headrest,
}

impl Scene {
    /// What decides the solid of mesh object `i` (None for other kinds): its file, axes,
    /// pose, and the flood fill's seeds (its `seed`, or points over the robot's base region).
    pub fn room_params(&self, i: usize) -> Option<super::room::RoomParams> {
        let o = self.objects.get(i)?;
        let ObjectKind::Mesh {
            file,
            units,
            up,
            scale,
            floor,
            exclude,
            seed,
            voxel,
            simplify,
            resolved,
        } = &o.kind
        else {
            return None;
        };
        let seeds = match seed {
            Some(p) => {
                super::room::Seeds::Point(glam::DVec3::from_array(*p), self.base_region_seeds())
            }
            None => super::room::Seeds::Candidates(self.base_region_seeds()),
        };
        Some(super::room::RoomParams {
            file: resolved
                .clone()
                .unwrap_or_else(|| std::path::PathBuf::from(file)),
            units: *units,
            up: *up,
            scale: *scale,
            floor: *floor,
            exclude: exclude.clone(),
            pose: [o.pose.x, o.pose.y, o.pose.yaw_deg.to_radians()],
            voxel: *voxel,
            simplify: *simplify,
            seeds,
        })
    }

    /// Points over the robot's base region at a few heights: flood-fill seeds for mesh rooms.
    fn base_region_seeds(&self) -> Vec<glam::DVec3> {
        let r = &self.robot;
        let steps = |a: [f64; 2]| ((a[1] - a[0]) / 0.1).ceil().clamp(1.0, 40.0) as usize;
        let (nu, nv) = (steps(r.base_x), steps(r.base_y));
        let mut out = Vec::new();
        for iu in 0..=nu {
            for iv in 0..=nv {
                let u = r.base_x[0] + (r.base_x[1] - r.base_x[0]) * iu as f64 / nu as f64;
                let v = r.base_y[0] + (r.base_y[1] - r.base_y[0]) * iv as f64 / nv as f64;
                let (x, y) = r.region_to_world(u, v);
                for z in [0.15, 0.45, 0.75, 1.05, 1.35] {
                    out.push(glam::DVec3::new(x, y, z));
                }
            }
        }
        out
    }

    /// With `base_region: FromRoom`: the base region in the support's axes, the person's
    /// body (at the default state) grown by [`super::scene::FROM_ROOM_REACH`], cut to the mesh
    /// rooms' extent. Other scenes are left as they are.
    pub fn resolve_base_region(&mut self) -> Result<(), WorldError> {
        use super::scene::BaseRegion;
        if self.robot.base_region != BaseRegion::FromRoom {
            return Ok(());
        }
        let yaw = self.support().map_or(0.0, |o| o.pose.yaw_deg);
        // Seeds for the flood fill while the region is unknown: the room's floor box.
        let mut provisional = self.clone();
        provisional.robot.base_region_yaw_deg = 0.0;
        provisional.robot.base_x = self.room.floor_x;
        provisional.robot.base_y = self.room.floor_y;
        let world = provisional.instantiate(&provisional.default_state())?;
        self.robot.base_region_yaw_deg = yaw;
        let to_region = |p: glam::DVec3| self.robot.world_to_region(p.x, p.y);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (_, part) in &world.person.parts {
            let (u, v) = to_region(part.pose.translation);
            lo = [lo[0].min(u), lo[1].min(v)];
            hi = [hi[0].max(u), hi[1].max(v)];
        }
        let reach = super::scene::FROM_ROOM_REACH;
        let (mut rlo, mut rhi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for o in &world.obstacles {
            if let Some(m) = &o.mesh {
                for t in &m.0.tris {
                    for p in t {
                        let (u, v) = to_region(*p);
                        rlo = [rlo[0].min(u), rlo[1].min(v)];
                        rhi = [rhi[0].max(u), rhi[1].max(v)];
                    }
                }
            }
        }
        let bx = [(lo[0] - reach).max(rlo[0]), (hi[0] + reach).min(rhi[0])];
        let by = [(lo[1] - reach).max(rlo[1]), (hi[1] + reach).min(rhi[1])];
        if !(bx[0] < bx[1] && by[0] < by[1]) {
            return Err(WorldError::Scene(SceneError::Invalid {
                file: self.display_name(),
                message: "robot.base_region = FromRoom: the room mesh leaves no floor within \
                          reach of the person"
                    .into(),
            }));
        }
        let round = |v: f64| (v * 1000.0).round() / 1000.0;
        self.robot.base_x = bx.map(round);
        self.robot.base_y = by.map(round);
        Ok(())
    }

    /// Resolves mesh files against the scene file's folder.
    pub fn resolve_mesh_files(&mut self, scene_path: &std::path::Path) {
        for o in &mut self.objects {
            if let ObjectKind::Mesh { file, resolved, .. } = &mut o.kind {
                *resolved = Some(super::room::resolve(Some(scene_path), file));
            }
        }
    }

    /// The controllable DoF of every object, in object order (bed: height, then head-rest).
    pub fn controllable_dofs(&self) -> Vec<DofSpec> {
        self.dof_map()
            .into_iter()
            .map(|(_, _, spec)| spec)
            .collect()
    }

    /// (object index, which DoF, spec) for every controllable DoF.
    fn dof_map(&self) -> Vec<(usize, BedDof, DofSpec)> {
        let mut out = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            let (
                Control::Controllable {
                    height,
                    headrest_deg,
                },
                ObjectKind::Bed {
                    height: h,
                    headrest_deg: a,
                },
            ) = (&o.control, &o.kind)
            else {
                continue;
            };
            let bounds = |b: &DofBounds, full: [f64; 2]| match *b {
                DofBounds::Full => Some(full),
                DofBounds::Range(lo, hi) => Some([lo, hi]),
                DofBounds::Fixed => None,
            };
            if let Some([lo, hi]) = bounds(height, [0.0, BED_HEIGHT_MAX]) {
                out.push((
                    i,
                    BedDof::Height,
                    DofSpec {
                        name: format!("{}.height", o.name),
                        min: lo,
                        max: hi,
                        default: *h,
                        unit: "m",
                    },
                ));
            }
            if let Some([lo, hi]) = bounds(headrest_deg, [0.0, BED_HEADREST_MAX_DEG]) {
                out.push((
                    i,
                    BedDof::Headrest,
                    DofSpec {
                        name: format!("{}.headrest", o.name),
                        min: lo.to_radians(),
                        max: hi.to_radians(),
                        default: a.to_radians(),
                        unit: "rad",
                    },
                ));
            }
        }
        out
    }

    /// Uncontrollable objects with alternative poses: (object name, number of variants
    /// including `pose`), in object order; the index order of `variants` in
    /// [`Scene::instantiate_variant`].
    pub fn uncontrollable_objects(&self) -> Vec<(String, usize)> {
        self.objects
            .iter()
            .filter_map(|o| match &o.control {
                Control::Uncontrollable { poses } => Some((o.name.clone(), poses.len() + 1)),
                _ => None,
            })
            .collect()
    }

    /// DoF at their defaults, the person at `person.offset` (or 0 clamped into its range),
    /// neck yaw 0 (clamped into the neck range).
    pub fn default_state(&self) -> EnvState {
        let p = &self.person;
        let clamp = |r: [f64; 2]| 0.0f64.max(r[0]).min(r[1]);
        let person_offset = match p.offset {
            Some([x, y]) => DVec2::new(x, y),
            None => DVec2::new(clamp(p.offset_x), clamp(p.offset_y)),
        };
        EnvState {
            dofs: self.controllable_dofs().iter().map(|d| d.default).collect(),
            person_offset,
            neck_yaw: clamp(p.neck_yaw_range()),
            person_yaw: 0.0,
        }
    }

    /// The world for a state, every uncontrollable object at its nominal `pose`.
    pub fn instantiate(&self, state: &EnvState) -> Result<WorldInstance, WorldError> {
        self.instantiate_variant(state, &[])
    }

    /// The world for a state, with uncontrollable object `k` (in
    /// [`Scene::uncontrollable_objects`] order) at its variant `variants[k]` (0 = `pose`,
    /// i = `poses[i-1]`); missing entries mean 0.
    pub fn instantiate_variant(
        &self,
        state: &EnvState,
        variants: &[usize],
    ) -> Result<WorldInstance, WorldError> {
        let map = self.dof_map();
        if state.dofs.len() != map.len() {
            return Err(WorldError::State(format!(
                "expected {} DoF values ({}), got {}",
                map.len(),
                map.iter()
                    .map(|(_, _, d)| d.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                state.dofs.len()
            )));
        }
        for ((_, which, spec), &v) in map.iter().zip(&state.dofs) {
            let (lo, hi) = match which {
                BedDof::Height => (0.0, BED_HEIGHT_MAX),
                BedDof::Headrest => (0.0, BED_HEADREST_MAX_DEG.to_radians()),
            };
            if !(v.is_finite() && v >= lo - 1e-9 && v <= hi + 1e-9) {
                return Err(WorldError::State(format!(
                    "{} = {v} {} is outside the physical range {lo}…{hi}",
                    spec.name, spec.unit
                )));
            }
        }
        if !state.person_offset.is_finite() {
            return Err(WorldError::State(format!(
                "person_offset = {} must be finite",
                state.person_offset
            )));
        }
        if !(state.person_yaw.is_finite() && state.person_yaw.abs() <= NECK_YAW_HARD_LIMIT) {
            return Err(WorldError::State(format!(
                "person_yaw = {} rad must be finite and within ±90°",
                state.person_yaw
            )));
        }
        if !(state.neck_yaw.is_finite() && state.neck_yaw.abs() <= NECK_YAW_HARD_LIMIT) {
            return Err(WorldError::State(format!(
                "neck_yaw = {} rad must be finite and within ±90°",
                state.neck_yaw
            )));
        }
        let uncontrollable = self.uncontrollable_objects();
        if variants.len() > uncontrollable.len() {
            return Err(WorldError::State(format!(
                "{} variant indices given for {} uncontrollable objects",
                variants.len(),
                uncontrollable.len()
            )));
        }
        for (k, &v) in variants.iter().enumerate() {
            if v >= uncontrollable[k].1 {
                return Err(WorldError::State(format!(
                    "object \"{}\": variant {v} does not exist (it has {})",
                    uncontrollable[k].0, uncontrollable[k].1
                )));
            }
        }

        let mut obstacles = Vec::with_capacity(self.objects.len());
        let mut person_support: Option<(Pose, Posture)> = None;
        let mut uncontrollable_index = 0;
        for (i, o) in self.objects.iter().enumerate() {
            let mut floor = o.pose;
            if let Control::Uncontrollable { poses } = &o.control {
                let v = variants.get(uncontrollable_index).copied().unwrap_or(0);
                uncontrollable_index += 1;
                if v > 0 {
                    floor = poses[v - 1];
                }
            }
            let (height, headrest) = match o.kind {
                ObjectKind::Bed {
                    height,
                    headrest_deg,
                } => {
                    let mut h = height;
                    let mut a = headrest_deg.to_radians();
                    for ((oi, which, _), &v) in map.iter().zip(&state.dofs) {
                        if *oi == i {
                            match which {
                                BedDof::Height => h = v,
                                BedDof::Headrest => a = v,
                            }
                        }
                    }
                    (
                        h.clamp(0.0, BED_HEIGHT_MAX),
                        a.clamp(0.0, BED_HEADREST_MAX_DEG.to_radians()),
                    )
                }
                _ => (0.0, 0.0),
            };
            let pose = floor.pose();
            let mut obstacle = furniture::build(&o.name, &o.kind, &pose, height, headrest);
            if matches!(o.kind, ObjectKind::Mesh { .. }) {
                let r = &self.robot;
                let key = format!(
                    "{:?}|{:?}|{:?}|{:?}|{:?}|{}",
                    o.kind, o.pose, r.base_x, r.base_y, r.mount, r.base_region_yaw_deg
                );
                let params = || self.room_params(i).expect("a mesh object");
                let solid = super::room::load_keyed(&key, params).map_err(|message| {
                    WorldError::Scene(SceneError::Invalid {
                        file: self.display_name(),
                        message: format!("objects[{i}] \"{}\": {message}", o.name),
                    })
                })?;
                obstacle.mesh = Some(furniture::RoomRef(solid));
            }
            if o.name == self.person.on {
                person_support = match o.kind {
                    ObjectKind::Bed { .. } => Some((
                        pose.mul_pose(&Pose::from_translation(glam::DVec3::new(0.0, 0.0, height))),
                        Posture::Supine { headrest },
                    )),
                    ObjectKind::Wheelchair { .. } => Some((
                        pose,
                        if self.person.posture == PostureOption::ArmsOnArmrests {
                            Posture::SeatedArmrests
                        } else {
                            Posture::Seated
                        },
                    )),
                    _ => None,
                };
            }
            obstacles.push(obstacle);
        }
        let (support, posture) = person_support.ok_or_else(|| {
            WorldError::Scene(SceneError::Invalid {
                file: self.display_name(),
                message: format!(
                    "person.on = \"{}\" is not a Bed or Wheelchair of this scene",
                    self.person.on
                ),
            })
        })?;
        let roll = match self.person.posture {
            PostureOption::Turned(deg) => deg.to_radians(),
            PostureOption::Default | PostureOption::ArmsOnArmrests => 0.0,
        };
        let person = person::build(
            &self.person.model.body(),
            posture,
            &support,
            state.person_offset,
            state.neck_yaw,
            state.person_yaw,
            roll,
        );
        Ok(WorldInstance { obstacles, person })
    }
}
