//! A robot ready to plan with: its profile, the URDF model (a pedestal added when the profile
//! asks for one), the arm chain and the IK solver picked for it.

use std::path::Path;

use super::RobotError;
use super::arm::{ArmChain, ArmQ};
use super::ik::pr2::{ArmSide, Pr2ArmIk};
use super::mesh::PackagePaths;
use super::model::RobotModel;
use super::profile::{
    BUILTIN_PR2_URDF, LoadedProfile, Placement, RobotProfile, Solver, ToolOffset,
};
use crate::geometry::Pose;

/// The pedestal link and lift joint a `Pedestal` placement adds to the URDF.
pub const PEDESTAL_LINK: &str = "toc_base";
pub const PEDESTAL_LIFT: &str = "toc_lift";

/// The IK solver of a robot. All but `Pr2` work in the root frame, on the profile's
/// [`ArmChain`] (its FK and Jacobian are theirs too).
#[derive(Debug, Clone)]
pub enum ArmSolver {
    /// The PR2 arm's analytic solver; it works in base_link, `frame` = root → base_link.
    Pr2 { ik: Box<Pr2ArmIk>, frame: Pose },
    /// Closed-form 6R (spherical wrist, parallel or intersecting shoulder axes) in the root
    /// frame.
    ClosedForm(Box<super::arm::ClosedForm6>),
    /// 7R with the last joint sampled and six closed-form (spherical shoulder), root frame.
    Sampled7(Box<super::arm::Sampled7>),
    /// Three translations and a 3R wrist, closed form (Stretch), root frame.
    CartesianWrist(Box<super::arm::CartesianWrist>),
    /// 7R with one joint sampled and the folded 6R chain in closed form, root frame.
    Sampled7Any(Box<super::arm::Sampled7Any>),
    /// [`ArmChain::solve`] in the root frame.
    Numerical,
}

impl ArmSolver {
    pub fn name(&self) -> &'static str {
        match self {
            ArmSolver::Pr2 { .. } => "analytic PR2 (one joint sampled, six closed-form)",
            ArmSolver::ClosedForm(_) => "closed-form 6R (subproblem decomposition)",
            ArmSolver::Sampled7(_) => "sampled 7R (last joint sampled, six closed-form)",
            ArmSolver::CartesianWrist(_) => "closed-form: three translations and a 3R wrist",
            ArmSolver::Sampled7Any(_) => {
                "sampled 7R (one joint sampled, the folded six closed-form)"
            }
            ArmSolver::Numerical => "numerical (seeded multi-start damped least squares)",
        }
    }
}

/// A loaded robot (module docs).
#[derive(Debug, Clone)]
pub struct Robot {
    pub profile: RobotProfile,
    /// Where the profile came from.
    pub source: String,
    pub model: RobotModel,
    pub arm: ArmChain,
    pub solver: ArmSolver,
    /// The link the configuration places.
    pub root: String,
    /// The joint set per configuration (a torso or lift), if any.
    pub torso_joint: Option<String>,
}

fn rpy_pose(xyz: [f64; 3], rpy_deg: [f64; 3]) -> Pose {
    Pose::from_xyz_rpy(xyz, rpy_deg.map(f64::to_radians))
}

impl Robot {
    /// The shipped PR2 with its profile.
    pub fn pr2() -> Result<Robot, RobotError> {
        Self::load("pr2", None)
    }

    /// A shipped profile by name or a `robot.ron` path (relative to `relative_to`).
    pub fn load(name_or_path: &str, relative_to: Option<&Path>) -> Result<Robot, RobotError> {
        Self::from_profile(RobotProfile::resolve(name_or_path, relative_to)?, None)
    }

    /// A URDF with a PR2-like left arm, planned with the PR2's profile (a scene's `urdf:`).
    pub fn pr2_like(model: RobotModel) -> Result<Robot, RobotError> {
        Self::from_profile(RobotProfile::resolve("pr2", None)?, Some(model))
    }

    /// Builds the robot of a profile; `model` replaces the profile's URDF when given.
    pub fn from_profile(
        loaded: LoadedProfile,
        model: Option<RobotModel>,
    ) -> Result<Robot, RobotError> {
        let p = &loaded.profile;
        let model = match model {
            Some(m) => m,
            None => load_model(&loaded)?,
        };
        let (root, torso_joint) = match &p.placement {
            Placement::Pedestal { lift, .. } => (
                PEDESTAL_LINK.to_string(),
                lift.map(|_| PEDESTAL_LIFT.to_string()),
            ),
            _ => (
                p.root_link
                    .clone()
                    .unwrap_or_else(|| model.links[0].name.clone()),
                p.torso.clone(),
            ),
        };
        let named = |e: RobotError| RobotError::Urdf {
            source_name: loaded.source.clone(),
            message: e.to_string(),
        };
        let ToolOffset { xyz, rpy_deg } = p.tool;
        let arm = ArmChain::new(
            &model,
            p,
            &root,
            torso_joint.as_deref(),
            rpy_pose(xyz, rpy_deg),
        )
        .map_err(named)?;
        let pr2 = || -> Result<ArmSolver, RobotError> {
            let ik = Pr2ArmIk::new(&model, ArmSide::Left)?;
            let frame = model
                .joint_index("base_footprint_joint")
                .map_or(Pose::IDENTITY, |j| model.joints[j].origin);
            Ok(ArmSolver::Pr2 {
                ik: Box::new(ik),
                frame,
            })
        };
        let closed = || {
            arm.closed_form()
                .map(|c| ArmSolver::ClosedForm(Box::new(c)))
                .or_else(|| arm.sampled_7r().map(|c| ArmSolver::Sampled7(Box::new(c))))
                .or_else(|| {
                    arm.cartesian_wrist()
                        .map(|c| ArmSolver::CartesianWrist(Box::new(c)))
                })
                .or_else(|| {
                    arm.sampled_7r_any()
                        .map(|c| ArmSolver::Sampled7Any(Box::new(c)))
                })
        };
        let solver = match p.solver {
            Solver::Pr2 => pr2().map_err(named)?,
            Solver::Numerical => ArmSolver::Numerical,
            Solver::ClosedForm => closed().ok_or_else(|| RobotError::Urdf {
                source_name: loaded.source.clone(),
                message: "solver: ClosedForm needs six revolute arm joints with a spherical wrist and two parallel or intersecting shoulder axes, or seven with a spherical shoulder and joints 5 and 6 intersecting".into(),
            })?,
            Solver::Auto => pr2()
                .ok()
                .or_else(closed)
                .unwrap_or(ArmSolver::Numerical),
        };
        Ok(Robot {
            profile: loaded.profile.clone(),
            source: loaded.source.clone(),
            model,
            arm,
            solver,
            root,
            torso_joint,
        })
    }

    pub fn name(&self) -> &str {
        &self.profile.name
    }

    /// Is the robot fixed to an object (the configuration's torso value is its height)?
    pub fn is_mounted(&self) -> bool {
        self.profile.placement == Placement::Mounted
    }

    /// The range of the configuration's torso value: the torso joint's limits, a mounted
    /// robot's height range, or (0, 0).
    pub fn torso_range(&self) -> [f64; 2] {
        if let Some(r) = self.profile.torso_range {
            return r;
        }
        let (lo, hi) = self.arm.torso_limits();
        [lo, hi]
    }

    /// The names of the arm values, in arm-vector order.
    pub fn arm_value_names(&self) -> Vec<String> {
        self.arm.values.iter().map(|v| v.name.clone()).collect()
    }

    /// The full URDF joint vector for drawing a configuration: parked joints, the torso, and
    /// the arm at `arm` (or the model's defaults).
    pub fn display_q(&self, torso: f64, arm: Option<&ArmQ>) -> Vec<f64> {
        let mut q = self.model.default_q();
        for (name, v) in &self.profile.parked {
            if let Some(j) = self.model.joint_index(name)
                && let Some(k) = self.model.joints[j].q_index
            {
                let (lo, hi) = self.model.joints[j].range();
                q[k] = v.clamp(lo, hi);
            }
        }
        let torso = self.torso_joint.as_deref().map(|n| (n, torso));
        match arm {
            Some(a) => self.arm.apply(&self.model, a, torso, &mut q),
            None => {
                let mut mid = [0.0; super::profile::MAX_ARM_VALUES];
                for (k, v) in self.arm.values.iter().enumerate() {
                    mid[k] = 0.0_f64.clamp(v.lower, v.upper);
                }
                self.arm.apply(&self.model, &mid, torso, &mut q);
            }
        }
        q
    }
}

/// The profile's URDF as a model, its meshes found through the profile's packages, with the
/// pedestal link added for a `Pedestal` placement.
fn load_model(loaded: &LoadedProfile) -> Result<RobotModel, RobotError> {
    let p = &loaded.profile;
    let (text, path) = if p.urdf == BUILTIN_PR2_URDF {
        (RobotModel::pr2_urdf_text().to_string(), None)
    } else {
        let path = loaded.locate(&p.urdf, "urdf")?;
        let text = std::fs::read_to_string(&path).map_err(|source| RobotError::Io {
            path: path.display().to_string(),
            source,
        })?;
        (text, Some(path))
    };
    let mut explicit = Vec::new();
    for (name, dir) in &p.packages {
        explicit.push((
            name.clone(),
            loaded.locate(dir, &format!("packages[{name}]"))?,
        ));
    }
    let packages = PackagePaths::new(explicit);
    let source_name = path.as_ref().map_or_else(
        || "assets/robots/pr2/pr2.urdf (built in)".to_string(),
        |p| p.display().to_string(),
    );
    let load = |t: &str| {
        RobotModel::from_urdf_text(
            t,
            &source_name,
            path.as_deref(),
            &packages,
            &p.non_manifold_ok,
        )
    };
    let model = load(&text)?;
    match &p.placement {
        Placement::Pedestal {
            size,
            arm_xyz,
            lift,
        } => {
            let arm_root = model.links[0].name.clone();
            let [sx, sy, sz] = *size;
            let [ax, ay, az] = *arm_xyz;
            let (kind, limit) = match lift {
                Some([lo, hi]) => (
                    "prismatic",
                    format!(
                        "<axis xyz=\"0 0 1\"/><limit lower=\"{lo}\" upper=\"{hi}\" effort=\"100\" velocity=\"0.2\"/>"
                    ),
                ),
                None => ("fixed", String::new()),
            };
            let extra = format!(
                "<link name=\"{PEDESTAL_LINK}\"><visual><origin xyz=\"0 0 {hz}\"/><geometry><box size=\"{sx} {sy} {sz}\"/></geometry><material name=\"toc_pedestal\"><color rgba=\"0.36 0.38 0.42 1\"/></material></visual><collision><origin xyz=\"0 0 {hz}\"/><geometry><box size=\"{sx} {sy} {sz}\"/></geometry></collision></link>\
                 <joint name=\"{PEDESTAL_LIFT}\" type=\"{kind}\"><parent link=\"{PEDESTAL_LINK}\"/><child link=\"{arm_root}\"/><origin xyz=\"{ax} {ay} {az}\"/>{limit}</joint>\n",
                hz = sz / 2.0
            );
            let Some(end) = text.rfind("</robot>") else {
                return Err(RobotError::Urdf {
                    source_name,
                    message: "no </robot> closing tag".into(),
                });
            };
            let mut joined = text[..end].to_string();
            joined.push_str(&extra);
            joined.push_str(&text[end..]);
            load(&joined)
        }
        _ => Ok(model),
    }
}
