//! `fk`, `ik`, `bench ik`.
//!
//! The default robot is the shipped PR2 and the chain base_link → l_gripper_tool_frame; its
//! joint vector is the seven left-arm joints, with the torso height given separately.
//! For any chain, a joint named `torso_lift_joint` is set by `--torso` and the other movable
//! joints are the `--joints` / solution values, in chain order. Chains base_link →
//! `{l,r}_gripper_tool_frame` of a PR2-shaped robot use the analytic solver; all others the
//! numerical one.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::Pose;
use crate::robot::{ArmSide, Chain, DEFAULT_IK_STEP, NumericIk, Pr2ArmIk, RobotModel};

/// Which robot file and chain to use (default: the shipped PR2 left arm).
#[derive(clap::Args, Debug, Clone)]
pub struct RobotSelect {
    /// A robot profile (pr2, stretch3, panda_base, jaco2_wheelchair, or a robot.ron path):
    /// its arm values, tool frame and solver; poses are in the frame the configuration places
    /// (the profile's root link). `bench ik --robot` runs its IK round trip.
    #[arg(long, conflicts_with = "urdf")]
    pub robot: Option<String>,
    /// Robot URDF file (default: the shipped PR2).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Base link of the chain.
    #[arg(long, default_value = "base_link")]
    pub base: String,
    /// Tip link of the chain.
    #[arg(long, default_value = "l_gripper_tool_frame")]
    pub tip: String,
    /// Where a `package://NAME/...` mesh of the URDF is: NAME=DIR (repeatable). Also searched:
    /// the folders in TOC_PACKAGE_PATH (each holding package folders), then beside the URDF.
    #[arg(long, value_parser = crate::robot::mesh::PackagePaths::parse_pair)]
    pub package_path: Vec<(String, PathBuf)>,
}

#[derive(clap::Args, Debug)]
pub struct FkArgs {
    #[command(flatten)]
    pub robot: RobotSelect,
    /// Joint values (rad or m), comma-separated, in chain order. PR2 left arm: shoulder pan,
    /// shoulder lift, upper-arm roll, elbow flex, forearm roll, wrist flex, wrist roll.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub joints: Vec<f64>,
    /// Torso lift height (m); default 0.
    #[arg(long, allow_hyphen_values = true)]
    pub torso: Option<f64>,
}

#[derive(clap::Args, Debug)]
pub struct IkArgs {
    #[command(flatten)]
    pub robot: RobotSelect,
    /// Tool pose in the chain base frame: x,y,z,qx,qy,qz,qw.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "poses",
        required_unless_present = "poses"
    )]
    pub pose: Option<Vec<f64>>,
    /// JSON-lines file of `{"pose":[x,y,z,qx,qy,qz,qw],"torso":H}`; one output line per input line.
    #[arg(long)]
    pub poses: Option<PathBuf>,
    /// Torso lift height (m); default 0 (in --poses, the default for lines without "torso").
    #[arg(long, allow_hyphen_values = true)]
    pub torso: Option<f64>,
    /// Sampling step of the free joint (rad), analytic solvers only. A sampled 7R arm (the
    /// Panda) also gets the solutions at the folds of the sampled joint between two samples
    /// (where two branches meet), so a branch within the limits for less than a step is not
    /// lost.
    #[arg(long)]
    pub step: Option<f64>,
}

/// A loaded robot, its chain and the solver that fits it.
struct Selected {
    model: RobotModel,
    chain: Chain,
    /// Chain position of `torso_lift_joint`, if the chain has one.
    torso_k: Option<usize>,
    analytic: Option<Pr2ArmIk>,
    label: String,
}

impl Selected {
    fn load(r: &RobotSelect) -> anyhow::Result<Selected> {
        let (model, label) = match &r.urdf {
            Some(p) => (
                RobotModel::from_urdf_file_with(
                    p,
                    &crate::robot::mesh::PackagePaths::new(r.package_path.clone()),
                )?,
                p.display().to_string(),
            ),
            None => (RobotModel::pr2()?, "pr2 (built in)".to_string()),
        };
        for w in &model.warnings {
            eprintln!("warning: {w}");
        }
        let chain = model.chain(&r.base, &r.tip)?;
        let torso_k = chain
            .joints
            .iter()
            .position(|&j| model.joints[j].name == "torso_lift_joint");
        let side = match r.tip.as_str() {
            "l_gripper_tool_frame" => Some(ArmSide::Left),
            "r_gripper_tool_frame" => Some(ArmSide::Right),
            _ => None,
        };
        let analytic = match side {
            Some(side) if r.base == "base_link" => match Pr2ArmIk::new(&model, side) {
                Ok(ik) => Some(ik),
                Err(e) => {
                    eprintln!("note: using the numerical solver: {e}");
                    None
                }
            },
            _ => None,
        };
        Ok(Selected {
            model,
            chain,
            torso_k,
            analytic,
            label,
        })
    }

    /// Number of values in `--joints` and in each solution.
    fn n_free(&self) -> usize {
        self.chain.dof() - usize::from(self.torso_k.is_some())
    }

    fn torso_value(&self, torso: Option<f64>, what: &str) -> anyhow::Result<f64> {
        let Some(k) = self.torso_k else {
            if torso.is_some() {
                bail!(
                    "{what}: the chain {} has no torso_lift_joint",
                    self.chain_name()
                );
            }
            return Ok(0.0);
        };
        let h = torso.unwrap_or(0.0);
        let joint = &self.model.joints[self.chain.joints[k]];
        let (lo, hi) = joint.range();
        if !h.is_finite() || h < lo || h > hi {
            bail!(
                "{what}: torso height {h} is outside the limits [{lo}, {hi}] of torso_lift_joint"
            );
        }
        Ok(h)
    }

    fn chain_name(&self) -> String {
        format!(
            "{} → {}",
            self.model.links[self.chain.base].name, self.model.links[self.chain.tip].name
        )
    }

    /// Full chain vector from the free values and the torso height.
    fn chain_q(&self, free: &[f64], torso: f64) -> Vec<f64> {
        let mut q = free.to_vec();
        if let Some(k) = self.torso_k {
            q.insert(k, torso);
        }
        q
    }

    fn free_part(&self, q: &[f64]) -> Vec<f64> {
        q.iter()
            .enumerate()
            .filter(|(k, _)| Some(*k) != self.torso_k)
            .map(|(_, v)| *v)
            .collect()
    }

    fn numeric(&self) -> NumericIk<'_> {
        NumericIk::new(&self.model, self.chain.clone())
    }

    /// Writes `{"solutions":[...]}` for one target (as [`IkOut`] would), without building
    /// the nested vectors when the analytic solver answers.
    fn write_solutions(
        &self,
        numeric: &NumericIk,
        target: &Pose,
        torso: f64,
        step: f64,
        buf: &mut Vec<[f64; 7]>,
        out: &mut Vec<u8>,
    ) -> anyhow::Result<()> {
        #[derive(Serialize)]
        struct Sets<'a> {
            solutions: &'a [[f64; 7]],
        }
        match &self.analytic {
            Some(ik) => {
                ik.solve(target, torso, step, buf);
                serde_json::to_writer(&mut *out, &Sets { solutions: buf })?;
            }
            None => {
                let solutions = self.solve(numeric, target, torso, step, buf);
                serde_json::to_writer(&mut *out, &IkOut { solutions })?;
            }
        }
        Ok(())
    }

    /// Every solution (free joints only) for one target.
    fn solve(
        &self,
        numeric: &NumericIk,
        target: &Pose,
        torso: f64,
        step: f64,
        buf: &mut Vec<[f64; 7]>,
    ) -> Vec<Vec<f64>> {
        match &self.analytic {
            Some(ik) => {
                ik.solve(target, torso, step, buf);
                buf.iter().map(|s| s.to_vec()).collect()
            }
            None => {
                let mut fixed = vec![None; self.chain.dof()];
                if let Some(k) = self.torso_k {
                    fixed[k] = Some(torso);
                }
                numeric
                    .solve(target, &fixed)
                    .iter()
                    .map(|q| self.free_part(q))
                    .collect()
            }
        }
    }
}

#[derive(Serialize)]
struct FkOut {
    position: [f64; 3],
    quaternion: [f64; 4],
}

#[derive(Serialize)]
struct IkOut {
    solutions: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseLine {
    pose: [f64; 7],
    torso: Option<f64>,
}

/// A profile's robot for `fk`/`ik --robot`, with its torso check.
struct ProfileArm {
    engine: crate::world::Engine,
}

impl ProfileArm {
    fn load(name: &str) -> anyhow::Result<ProfileArm> {
        let engine = crate::world::Engine::from_robot(crate::robot::Robot::load(name, None)?)?;
        eprintln!(
            "{}: arm values {} (solver: {}); poses in the frame of {}",
            engine.robot_name(),
            engine.spec.arm_value_names().join(", "),
            engine.spec.solver.name(),
            engine.spec.root
        );
        Ok(ProfileArm { engine })
    }

    fn torso_value(&self, t: Option<f64>, what: &str) -> anyhow::Result<f64> {
        let (lo, hi) = self.engine.spec.arm.torso_limits();
        let h = t.unwrap_or(lo);
        if !(h.is_finite() && h >= lo - 1e-12 && h <= hi + 1e-12) {
            bail!(
                "{what}: torso value {h} is outside {}'s range [{lo}, {hi}]",
                self.engine.robot_name()
            );
        }
        Ok(h)
    }
}

fn fk_profile(a: &FkArgs, name: &str) -> anyhow::Result<()> {
    let p = ProfileArm::load(name)?;
    let n = p.engine.arm_dof();
    if a.joints.len() != n {
        bail!(
            "--joints: expected {n} values for {} ({}), got {}",
            name,
            p.engine.spec.arm_value_names().join(", "),
            a.joints.len()
        );
    }
    if let Some(i) = a.joints.iter().position(|v| !v.is_finite()) {
        bail!("--joints: value {} is not finite", i + 1);
    }
    let mut q = [0.0; 7];
    q[..n].copy_from_slice(&a.joints);
    if !p.engine.spec.arm.within_limits(&q) {
        eprintln!("warning: a joint value is outside its limits");
    }
    let torso = p.torso_value(a.torso, "--torso")?;
    print_pose(&p.engine.spec.arm.fk(&q, torso))
}

/// Prints a tool pose as `fk` does: position and quaternion (w ≥ 0).
fn print_pose(t: &Pose) -> anyhow::Result<()> {
    let r = if t.rotation.w < 0.0 {
        -t.rotation
    } else {
        t.rotation
    };
    let out = FkOut {
        position: t.translation.to_array(),
        quaternion: [r.x, r.y, r.z, r.w],
    };
    println!("{}", serde_json::to_string(&out)?);
    Ok(())
}

/// The targets of `ik`: `--pose` with `--torso`, or every line of `--poses`.
fn ik_jobs(
    a: &IkArgs,
    torso_value: &(dyn Fn(Option<f64>, &str) -> anyhow::Result<f64> + Sync),
) -> anyhow::Result<Vec<(Pose, f64)>> {
    match (&a.pose, &a.poses) {
        (Some(p), _) => Ok(vec![(
            pose_from(p, "--pose")?,
            torso_value(a.torso, "--torso")?,
        )]),
        (None, Some(file)) => read_pose_lines(file, a.torso, torso_value),
        (None, None) => bail!("give --pose or --poses"),
    }
}

/// Solves `jobs` in parallel (chunks of `chunk`, each with its own `init()` scratch) and writes
/// one line per job to stdout in input order, through one buffer.
fn write_in_order<S>(
    jobs: &[(Pose, f64)],
    chunk: usize,
    init: impl Fn() -> S + Sync,
    write: impl Fn(&mut S, &Pose, f64, &mut Vec<u8>) -> anyhow::Result<()> + Sync,
) -> anyhow::Result<()> {
    use rayon::prelude::*;
    use std::io::Write;
    let mut stdout = std::io::BufWriter::with_capacity(1 << 20, std::io::stdout().lock());
    for batch in jobs.chunks(1 << 16) {
        let parts: Vec<Vec<u8>> = batch
            .par_chunks(chunk)
            .map(|c| -> anyhow::Result<Vec<u8>> {
                let mut scratch = init();
                let mut out = Vec::with_capacity(c.len() * 256);
                for (target, torso) in c {
                    write(&mut scratch, target, *torso, &mut out)?;
                    out.push(b'\n');
                }
                Ok(out)
            })
            .collect::<anyhow::Result<_>>()?;
        for part in parts {
            stdout.write_all(&part)?;
        }
    }
    stdout.flush()?;
    Ok(())
}

fn ik_profile(a: &IkArgs, name: &str) -> anyhow::Result<()> {
    let p = ProfileArm::load(name)?;
    let step = check_step(a.step, true)?;
    let jobs = ik_jobs(a, &|t, w| p.torso_value(t, w))?;
    let n = p.engine.arm_dof();
    let to_ik = p.engine.ik_offset().inverse();
    write_in_order(
        &jobs,
        256,
        || Vec::with_capacity(64),
        |buf, target, torso, out| {
            p.engine
                .solve_complete(&to_ik.mul_pose(target), torso, step, buf);
            let solutions: Vec<&[f64]> = buf.iter().map(|q| &q[..n]).collect();
            serde_json::to_writer(out, &serde_json::json!({ "solutions": solutions }))?;
            Ok(())
        },
    )
}

pub fn fk(a: &FkArgs) -> anyhow::Result<()> {
    if let Some(name) = &a.robot.robot {
        return fk_profile(a, name);
    }
    let sel = Selected::load(&a.robot)?;
    let n = sel.n_free();
    if a.joints.len() != n {
        bail!(
            "--joints: expected {n} values for the chain {}, got {}",
            sel.chain_name(),
            a.joints.len()
        );
    }
    if let Some(i) = a.joints.iter().position(|v| !v.is_finite()) {
        bail!("--joints: value {} is not finite", i + 1);
    }
    let torso = sel.torso_value(a.torso, "--torso")?;
    let q = sel.chain_q(&a.joints, torso);
    for (k, &j) in sel.chain.joints.iter().enumerate() {
        let joint = &sel.model.joints[j];
        let (lo, hi) = joint.range();
        if joint.limits.is_some() && (q[k] < lo || q[k] > hi) {
            eprintln!(
                "warning: joint '{}' = {} is outside its limits [{lo}, {hi}]",
                joint.name, q[k]
            );
        }
    }
    print_pose(&sel.chain.fk(&sel.model, &q))
}

fn pose_from(values: &[f64], what: &str) -> anyhow::Result<Pose> {
    let arr: [f64; 7] = values.try_into().map_err(|_| {
        anyhow::anyhow!(
            "{what}: expected 7 values x,y,z,qx,qy,qz,qw, got {}",
            values.len()
        )
    })?;
    Pose::from_array(arr)
        .ok_or_else(|| anyhow::anyhow!("{what}: values must be finite and the quaternion non-zero"))
}

fn check_step(step: Option<f64>, analytic: bool) -> anyhow::Result<f64> {
    match step {
        Some(s) if !analytic => {
            eprintln!("note: --step {s} is ignored by the numerical solver");
            Ok(DEFAULT_IK_STEP)
        }
        Some(s) if !(1e-4..=1.0).contains(&s) => {
            bail!("--step must be between 0.0001 and 1 rad, got {s}")
        }
        Some(s) => Ok(s),
        None => Ok(DEFAULT_IK_STEP),
    }
}

pub fn ik(a: &IkArgs) -> anyhow::Result<()> {
    if let Some(name) = &a.robot.robot {
        return ik_profile(a, name);
    }
    let sel = Selected::load(&a.robot)?;
    let step = check_step(a.step, sel.analytic.is_some())?;
    let jobs = ik_jobs(a, &|t, w| sel.torso_value(t, w))?;
    // Solved in parallel, in batches written in input order through one buffer.
    write_in_order(
        &jobs,
        1024,
        || (sel.numeric(), Vec::with_capacity(64)),
        |(numeric, buf), target, torso, out| {
            sel.write_solutions(numeric, target, torso, step, buf, out)
        },
    )
}

/// Parses every line first, so a bad line stops the command before any output.
fn read_pose_lines(
    file: &Path,
    torso: Option<f64>,
    torso_value: &(dyn Fn(Option<f64>, &str) -> anyhow::Result<f64> + Sync),
) -> anyhow::Result<Vec<(Pose, f64)>> {
    use rayon::prelude::*;
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("{}: cannot read the poses file", file.display()))?;
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    // Parsed in parallel; the first bad line (in file order) is the one reported.
    let parsed: Vec<anyhow::Result<(Pose, f64)>> = lines
        .par_iter()
        .map(|&(i, line)| {
            let at = || format!("{}:{}", file.display(), i + 1);
            let parsed: PoseLine = serde_json::from_str(line).with_context(|| {
                format!(
                    "{}: expected {{\"pose\":[x,y,z,qx,qy,qz,qw],\"torso\":H}}",
                    at()
                )
            })?;
            let pose = pose_from(&parsed.pose, &format!("{}: \"pose\"", at()))?;
            let h = torso_value(parsed.torso.or(torso), &format!("{}: \"torso\"", at()))?;
            Ok((pose, h))
        })
        .collect();
    parsed.into_iter().collect()
}

#[derive(Serialize)]
struct SolverFigures {
    poses_per_s: f64,
    mean_solutions: f64,
    solved_fraction: f64,
}

#[derive(Serialize)]
struct BenchOut {
    robot: String,
    chain: [String; 2],
    poses: usize,
    seed: u64,
    step: Option<f64>,
    numerical_restarts: usize,
    analytic: Option<SolverFigures>,
    /// Full solution sets: every restart runs, distinct solutions kept.
    numerical: SolverFigures,
    /// analytic / numerical poses per second (full sets).
    ratio: Option<f64>,
    /// The numerical solver stopping at its first solution, for reference.
    numerical_first_solution: SolverFigures,
}

const BENCH_POSES: usize = 200;
const BENCH_SEED: u64 = 1;
const BENCH_MIN_SECONDS: f64 = 1.0;

/// Runs `solve` over all poses, repeating until `BENCH_MIN_SECONDS` have passed.
fn time_solver(
    targets: &[(Pose, f64)],
    mut solve: impl FnMut(&Pose, f64) -> usize,
) -> SolverFigures {
    let start = Instant::now();
    let (mut solved, mut solutions, mut count) = (0usize, 0usize, 0usize);
    loop {
        for (t, h) in targets {
            let n = solve(t, *h);
            solved += usize::from(n > 0);
            solutions += n;
            count += 1;
        }
        if start.elapsed().as_secs_f64() >= BENCH_MIN_SECONDS {
            break;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    SolverFigures {
        poses_per_s: count as f64 / secs,
        mean_solutions: solutions as f64 / count as f64,
        solved_fraction: solved as f64 / count as f64,
    }
}

/// `bench ik --robot NAME`: the profile's solver over seeded random configurations.
fn bench_profile_ik(name: &str) -> anyhow::Result<()> {
    let engine = crate::world::Engine::from_robot(crate::robot::Robot::load(name, None)?)?;
    let n = match engine.spec.solver {
        crate::robot::ArmSolver::Numerical => 5_000,
        _ => 100_000,
    };
    eprintln!(
        "bench ik: {n} seeded configurations of {} ({} arm values: {}), solver: {}, single thread",
        engine.robot_name(),
        engine.arm_dof(),
        engine.spec.arm_value_names().join(", "),
        engine.spec.solver.name()
    );
    // The step TOC scores with: what a planning run asks of a sampled solver.
    let step = crate::toc::scoring::SCORING_IK_STEP;
    eprintln!("sampled joints at the scoring step {step} rad");
    let r = crate::toc::ik_check::round_trip(&engine, n, BENCH_SEED, step);
    println!(
        "{:>10.0} poses/s, {:.1} solutions per pose, {:.2}% solved, original back {:.2}% (within {:.0e}; {:.2}% carried by its self-motion onto a returned solution within one step of the sampled joint), worst error {:.1e} m / {:.1e} rad, all within limits: {}",
        r.poses_per_second,
        r.mean_solutions,
        100.0 * r.solved as f64 / r.poses as f64,
        100.0 * r.original_found as f64 / r.poses as f64,
        r.match_tol,
        100.0 * r.original_within_step as f64 / r.poses as f64,
        r.worst_position,
        r.worst_rotation,
        r.all_within_limits
    );
    println!(
        "{:>10.0} poses/s, {:.1} solutions per pose: the sets scoring uses{}",
        r.scoring_poses_per_second,
        r.scoring_mean_solutions,
        if r.scoring_mean_solutions == r.mean_solutions {
            " (the same sets)"
        } else {
            " (the grid samples without the folds)"
        }
    );
    Ok(())
}

pub fn bench_ik(r: &RobotSelect) -> anyhow::Result<()> {
    if let Some(name) = &r.robot {
        return bench_profile_ik(name);
    }
    let sel = Selected::load(r)?;
    // Seeded reachable poses: FK of random joint vectors within the limits.
    let mut rng = ChaCha8Rng::seed_from_u64(BENCH_SEED);
    let ranges = sel.chain.ranges(&sel.model);
    let targets: Vec<(Pose, f64)> = (0..BENCH_POSES)
        .map(|_| {
            let q: Vec<f64> = ranges
                .iter()
                .map(|&(lo, hi)| {
                    if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    }
                })
                .collect();
            let torso = sel.torso_k.map_or(0.0, |k| q[k]);
            (sel.chain.fk(&sel.model, &q), torso)
        })
        .collect();
    eprintln!(
        "bench ik: {} seeded poses on {} ({}), single thread",
        targets.len(),
        sel.chain_name(),
        sel.label
    );
    let analytic = sel.analytic.as_ref().map(|ik| {
        let mut buf = Vec::with_capacity(256);
        let f = time_solver(&targets, |t, h| ik.solve(t, h, DEFAULT_IK_STEP, &mut buf));
        eprintln!(
            "analytic  (step {DEFAULT_IK_STEP} rad): {:>10.0} poses/s, {:.1} solutions per pose",
            f.poses_per_s, f.mean_solutions
        );
        f
    });
    let numeric = sel.numeric();
    let mut fixed = vec![None; sel.chain.dof()];
    let numerical = time_solver(&targets, |t, h| {
        if let Some(k) = sel.torso_k {
            fixed[k] = Some(h);
        }
        numeric.solve(t, &fixed).len()
    });
    eprintln!(
        "numerical ({} restarts):   {:>10.0} poses/s, {:.1} solutions per pose, {:.1}% solved",
        numeric.params.restarts,
        numerical.poses_per_s,
        numerical.mean_solutions,
        100.0 * numerical.solved_fraction
    );
    let ratio = analytic
        .as_ref()
        .map(|a| a.poses_per_s / numerical.poses_per_s);
    if let Some(x) = ratio {
        eprintln!("ratio analytic/numerical (full sets): {x:.0}×");
    }
    let numerical_first_solution = time_solver(&targets, |t, h| {
        if let Some(k) = sel.torso_k {
            fixed[k] = Some(h);
        }
        usize::from(numeric.solve_first(t, &fixed).is_some())
    });
    eprintln!(
        "numerical, first solution only: {:>10.0} poses/s, {:.1}% solved",
        numerical_first_solution.poses_per_s,
        100.0 * numerical_first_solution.solved_fraction
    );
    let out = BenchOut {
        robot: sel.label.clone(),
        chain: [
            sel.model.links[sel.chain.base].name.clone(),
            sel.model.links[sel.chain.tip].name.clone(),
        ],
        poses: targets.len(),
        seed: BENCH_SEED,
        step: analytic.as_ref().map(|_| DEFAULT_IK_STEP),
        numerical_restarts: numeric.params.restarts,
        analytic,
        numerical,
        ratio,
        numerical_first_solution,
    };
    println!("{}", serde_json::to_string(&out)?);
    Ok(())
}
