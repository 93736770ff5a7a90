//! Arm motions on the command line: `bench paths` (planning speed and the census of the
//! paper's answers) and `export --ros2` (base poses and arm trajectories as ROS 2 YAML;
//! `export --glb` is in `share_cmds`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use super::flags::TaskListOpts;
use super::toc_cmds::{
    MotionOpts, ScoringOpts, SearchOpts, load_problem, load_result, optimize_with_progress,
};
use crate::toc::Config;
use crate::toc::paths::optimize_paths;

#[derive(clap::Args, Debug)]
pub struct BenchPathsArgs {
    /// Robot profiles (each must stand in every scene: mobile robots).
    #[arg(long, value_delimiter = ',', default_value = "pr2,panda_base")]
    pub robots: Vec<String>,
    /// Instead of timing: for every scene × task (PR2 unless --robots names one robot), does
    /// the paper's TOC answer have a motion to each of its goals? Which fail, and why?
    #[arg(long)]
    pub census: bool,
    /// Plan each configuration this many times and keep the fastest run's times (the motion
    /// is the same every time): takes the machine's noise out of the figures.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Write the figures (or the census) as Markdown to this file too.
    #[arg(long = "paths-out")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub motion: MotionOpts,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn scoring_for(robot: &str) -> ScoringOpts {
    let mut opts = super::toc_cmds::default_scoring();
    opts.robot = (robot != "pr2").then(|| robot.to_string());
    opts
}

/// `bench paths`: planning time per leg over the shipped results, or the census.
pub fn bench_paths(a: &BenchPathsArgs, scenes: &[PathBuf], tasks: &TaskListOpts) -> Result<()> {
    if a.census {
        return census(a, scenes, tasks);
    }
    let motion = a.motion.params(a.search.seed)?;
    let mut report = String::new();
    writeln!(
        report,
        "| robot | scene | task | configs | legs | planner runs | legs without a motion | planning (ms) | optimize (s) | optimize --paths (s) | ratio |"
    )?;
    writeln!(report, "|---|---|---|---|---|---|---|---|---|---|---|")?;
    let mut legs_all: Vec<f64> = Vec::new();
    // Goal to goal, and from or back to the ready pose.
    let (mut legs_between, mut legs_ready): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let mut per_config: Vec<f64> = Vec::new();
    let (mut planner_legs, mut failed_legs, mut total_legs) = (0usize, 0usize, 0usize);
    let mut ratios = Vec::new();
    for robot in &a.robots {
        for scene in scenes {
            for task in tasks.names() {
                let problem = match load_problem(scene, &task, &scoring_for(robot)) {
                    Ok(p) => p,
                    Err(e) => {
                        eprintln!("skipped {robot} on {}: {e:#}", scene.display());
                        continue;
                    }
                };
                let t0 = Instant::now();
                let result = optimize_with_progress(&problem, &a.search, "optimize")?;
                let t_opt = t0.elapsed().as_secs_f64();
                let configs: Vec<Config> = result
                    .configs
                    .iter()
                    .map(|c| c.to_config(&problem))
                    .collect();
                // Serial, one configuration at a time, for clean timings.
                let mut planned = Vec::new();
                let mut ms = 0.0;
                let scores: Vec<_> = configs.iter().map(|c| problem.score_config(c)).collect();
                let served = crate::toc::paths::served_goals(
                    &crate::toc::paths::assign_goals(&scores, problem.goal_count()),
                    configs.len(),
                );
                for (i, (c, goals)) in configs.iter().zip(&served).enumerate() {
                    let mut fastest = None;
                    for _ in 0..a.repeat {
                        let t = Instant::now();
                        let p = crate::toc::paths::plan_config(&problem, c, goals, &motion, i)?;
                        let dt = t.elapsed().as_secs_f64();
                        if fastest.as_ref().is_none_or(|(best, _)| dt < *best) {
                            fastest = Some((dt, p));
                        }
                    }
                    let Some((dt, p)) = fastest else {
                        continue;
                    };
                    ms += dt * 1e3;
                    // Each leg's own checks and planning, plus an even share of the
                    // configuration's setup (IK sets, worlds): all the time is counted.
                    let legs = p.leg_seconds.len().max(1);
                    let own: f64 = p.leg_seconds.iter().sum();
                    let setup = (dt - own).max(0.0) / legs as f64;
                    per_config.push(dt);
                    for (l, s) in p.motion.legs.iter().zip(&p.leg_seconds) {
                        legs_all.push(s + setup);
                        if l.from_goal.is_some() && l.to_goal.is_some() {
                            legs_between.push(s + setup);
                        } else {
                            legs_ready.push(s + setup);
                        }
                    }
                    planned.push(p);
                }
                let t1 = Instant::now();
                let (_, _, how) = optimize_paths(
                    &problem,
                    &a.search.params(),
                    &motion,
                    &AtomicBool::new(false),
                    &mut |_| {},
                )?;
                let t_paths = t1.elapsed().as_secs_f64();
                let legs: usize = planned.iter().map(|p| p.motion.legs.len()).sum();
                let failed: usize = planned
                    .iter()
                    .map(|p| p.motion.legs.iter().filter(|l| !l.ok).count())
                    .sum();
                let planner: usize = planned.iter().map(|p| p.planner_runs).sum();
                total_legs += legs;
                failed_legs += failed;
                planner_legs += planned
                    .iter()
                    .map(|p| p.motion.legs.iter().filter(|l| l.planned).count())
                    .sum::<usize>();
                ratios.push(t_paths / t_opt);
                writeln!(
                    report,
                    "| {robot} | {} | {task} | {} | {legs} | {planner} | {failed} | {ms:.1} | {t_opt:.2} | {t_paths:.2} | {:.2} |",
                    scene
                        .file_name()
                        .map_or(String::new(), |f| f.to_string_lossy().into()),
                    configs.len(),
                    t_paths / t_opt
                )?;
                let _ = how;
            }
        }
    }
    legs_all.sort_by(f64::total_cmp);
    legs_between.sort_by(f64::total_cmp);
    legs_ready.sort_by(f64::total_cmp);
    per_config.sort_by(f64::total_cmp);
    ratios.sort_by(f64::total_cmp);
    writeln!(report)?;
    writeln!(
        report,
        "per leg (its checks and planning, plus its share of the configuration's IK sets): median {:.3} ms, 95th percentile {:.3} ms, max {:.3} ms over {} legs",
        1e3 * percentile(&legs_all, 0.5),
        1e3 * percentile(&legs_all, 0.95),
        1e3 * legs_all.last().copied().unwrap_or(f64::NAN),
        legs_all.len()
    )?;
    for (what, legs) in [
        ("goal to goal", &legs_between),
        ("from or back to the ready pose", &legs_ready),
    ] {
        writeln!(
            report,
            "  {what}: median {:.3} ms, 95th percentile {:.3} ms over {} legs",
            1e3 * percentile(legs, 0.5),
            1e3 * percentile(legs, 0.95),
            legs.len()
        )?;
    }
    writeln!(
        report,
        "per configuration: median {:.2} ms, 95th percentile {:.2} ms",
        1e3 * percentile(&per_config, 0.5),
        1e3 * percentile(&per_config, 0.95)
    )?;
    writeln!(
        report,
        "legs: {total_legs}; straight {} ({:.0} %), planner {planner_legs} ({:.0} %), no motion {failed_legs}",
        total_legs - planner_legs - failed_legs,
        100.0 * (total_legs - planner_legs - failed_legs) as f64 / total_legs.max(1) as f64,
        100.0 * planner_legs as f64 / total_legs.max(1) as f64
    )?;
    writeln!(
        report,
        "optimize --paths / optimize: median {:.2}×, max {:.2}× (targets: leg median ≤ 1 ms, 95th ≤ 20 ms, ratio ≤ 2×)",
        percentile(&ratios, 0.5),
        ratios.last().copied().unwrap_or(f64::NAN)
    )?;
    emit_report(&report, a.out.as_deref())
}

/// Prints a Markdown report and, when asked, writes it to a file too (atomically).
fn emit_report(report: &str, out: Option<&Path>) -> Result<()> {
    print!("{report}");
    if let Some(out) = out {
        write(out, report)?;
    }
    Ok(())
}

/// `bench paths --census`: every shipped scene × task, the paper's answer's motions.
fn census(a: &BenchPathsArgs, scenes: &[PathBuf], tasks: &TaskListOpts) -> Result<()> {
    let motion = a.motion.params(a.search.seed)?;
    let robot = a.robots.first().map_or("pr2", String::as_str);
    let tasks = tasks.names();
    let mut report = String::new();
    writeln!(
        report,
        "| scene | task | goals reached | with a motion | legs planned around | goals without a motion (why) |"
    )?;
    writeln!(report, "|---|---|---|---|---|---|")?;
    let (mut answers, mut incomplete) = (0, 0);
    for scene in scenes {
        for task in &tasks {
            let problem = load_problem(scene, task, &scoring_for(robot))?;
            let result = optimize_with_progress(&problem, &a.search, "optimize")?;
            let planned = crate::toc::paths::result_motions(&problem, &result, &motion)?;
            let reached: Vec<usize> = {
                let mut g: Vec<usize> = result
                    .configs
                    .iter()
                    .flat_map(|c| c.goals_reached.iter().copied())
                    .collect();
                g.sort();
                g.dedup();
                g
            };
            let with: Vec<usize> = reached
                .iter()
                .copied()
                .filter(|g| {
                    planned
                        .iter()
                        .any(|p| p.motion.goals_with_motion().contains(g))
                })
                .collect();
            let planned_legs: usize = planned
                .iter()
                .map(|p| p.motion.legs.iter().filter(|l| l.planned).count())
                .sum();
            let why: Vec<String> = reached
                .iter()
                .filter(|g| !with.contains(g))
                .map(|&g| {
                    let reason = planned
                        .iter()
                        .find_map(|p| p.motion.leg_to(g).and_then(|l| l.reason.clone()))
                        .unwrap_or_default();
                    format!("{g} ({}): {reason}", problem.task.goals[g].frame)
                })
                .collect();
            answers += 1;
            if with.len() < reached.len() {
                incomplete += 1;
            }
            let line = format!(
                "| {} | {task} | {} | {} | {planned_legs} | {} |",
                scene
                    .file_name()
                    .map_or(String::new(), |f| f.to_string_lossy().into()),
                reached.len(),
                with.len(),
                if why.is_empty() {
                    "—".to_string()
                } else {
                    why.join("; ")
                }
            );
            eprintln!("{line}");
            writeln!(report, "{line}")?;
        }
    }
    writeln!(report)?;
    writeln!(
        report,
        "{incomplete} of {answers} answers of the paper's TOC have a goal that no motion reaches ({robot})."
    )?;
    emit_report(&report, a.out.as_deref())
}

/// What `export --help` explains: its two forms.
pub const EXPORT_LONG_ABOUT: &str = "Write a result for a real robot or for people.\n\n\
  toc-studio export R.json --ros2 DIR\n    \
    the result's base poses (geometry_msgs/PoseStamped) and arm motions\n    \
    (trajectory_msgs/JointTrajectory) as ROS 2 YAML; R.json needs motions\n    \
    (optimize --paths or --motions).\n\n\
  toc-studio export SCENE.ron --result R.json [--heatmap H.json] --glb OUT.glb [--boxes-only]\n    \
    the room, furniture, person, the robot at each configuration (its meshes stored once),\n    \
    the goals, the heatmap and the motions as animations, in glTF 2.0 binary (Y-up, metres).";

#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// `--ros2`: the result JSON with motions (`optimize --paths` or `--motions`). `--glb`: the
    /// scene file (RON) the `--result` was made in.
    #[arg(value_name = "RESULT_OR_SCENE")]
    pub input: PathBuf,
    /// Write ROS 2 YAML into this folder: `base_pose_N.yaml` (geometry_msgs/PoseStamped,
    /// frame `map`) and `arm_trajectory_N.yaml` (trajectory_msgs/JointTrajectory) per
    /// configuration, in the layout `ros2 topic echo` prints.
    #[arg(long, conflicts_with = "glb")]
    pub ros2: Option<PathBuf>,
    /// `--ros2`: the robot profile the result must come from (default: the result's own).
    /// `--glb`: the profile `optimize --robot` put in the scene (default: the scene's robot).
    #[arg(long)]
    pub robot: Option<String>,
    #[command(flatten)]
    pub glb: super::share_cmds::GlbArgs,
}

/// `export R.json --ros2 DIR` or `export SCENE --result R.json --glb OUT.glb`.
pub fn export_cmd(a: &ExportArgs) -> Result<()> {
    if a.glb.glb.is_some() {
        return super::share_cmds::export_glb(&a.input, &a.glb, a.robot.as_deref());
    }
    let Some(ros2) = &a.ros2 else {
        bail!(
            "export {}: say what to write: --ros2 DIR (ROS 2 YAML of a result) or --result R.json --glb OUT.glb (glTF of a scene)",
            a.input.display()
        );
    };
    if a.glb.result.is_some() || a.glb.heatmap.is_some() || a.glb.boxes_only {
        bail!("export --ros2: --result, --heatmap and --boxes-only go with --glb");
    }
    ros2_export(&a.input, ros2, a.robot.as_deref())
}

/// `export R.json --ros2 DIR`.
fn ros2_export(result_path: &Path, ros2: &Path, robot: Option<&str>) -> Result<()> {
    let result = load_result(result_path)?;
    let file = result_path.display().to_string();
    if result.motions.is_empty() {
        bail!(
            "{file}: motions: the result has no arm motions; run `toc-studio optimize ... --paths` (or --motions) first"
        );
    }
    let name = robot.map_or_else(|| result.robot.clone(), str::to_string);
    let robot = crate::robot::Robot::load(&name, None)
        .with_context(|| format!("loading robot '{name}' for {file}"))?;
    if robot.name() != result.robot {
        bail!(
            "{file}: robot: the result is for '{}', not '{}'",
            result.robot,
            robot.name()
        );
    }
    let values = robot.arm_value_names();
    for (i, m) in result.motions.iter().enumerate() {
        if m.joint_names != values {
            bail!(
                "{file}: motions[{i}].joint_names: {:?} are not {}'s arm values {:?} (a motion from another robot)",
                m.joint_names,
                robot.name(),
                values
            );
        }
        if m.config >= result.configs.len() {
            bail!(
                "{file}: motions[{i}].config = {} but the result has {} configuration(s)",
                m.config,
                result.configs.len()
            );
        }
        if let Some((j, p)) = m
            .points
            .iter()
            .enumerate()
            .find(|(_, p)| p.positions.len() != values.len() || !p.time.is_finite())
        {
            bail!(
                "{file}: motions[{i}].points[{j}]: {} positions for {} arm values (or a bad time {})",
                p.positions.len(),
                values.len(),
                p.time
            );
        }
    }
    if !ros2.is_dir() {
        std::fs::create_dir_all(ros2).with_context(|| format!("creating {}", ros2.display()))?;
    }
    let joints = ros_joints(&robot);
    let mut written = Vec::new();
    for (i, c) in result.configs.iter().enumerate() {
        let path = ros2.join(format!("base_pose_{}.yaml", i + 1));
        write(&path, &pose_stamped_yaml(c.base))?;
        written.push(path);
    }
    for m in &result.motions {
        let path = ros2.join(format!("arm_trajectory_{}.yaml", m.config + 1));
        write(&path, &joint_trajectory_yaml(&joints, m))?;
        written.push(path);
    }
    for p in &written {
        println!("{}", p.display());
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<()> {
    crate::util::write_atomic(path, text.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// The URDF joints a trajectory drives: each arm value's joints with their shares (a group's
/// joints share its value); the base's own travel and turn keep their value names.
fn ros_joints(robot: &crate::robot::Robot) -> Vec<(String, usize, f64)> {
    let mut out = Vec::new();
    for (k, v) in robot.arm.values.iter().enumerate() {
        if v.joints.is_empty() {
            out.push((v.name.clone(), k, 1.0));
        }
        for (name, share) in &v.joints {
            out.push((name.clone(), k, *share));
        }
    }
    out
}

/// A float as YAML prints it (`ros2 topic echo` writes plain decimals).
fn y(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{v:.1}")
    } else {
        format!("{v}")
    }
}

/// geometry_msgs/PoseStamped of a base pose (x, y, yaw) in `map`.
pub fn pose_stamped_yaml(base: [f64; 3]) -> String {
    let (s, c) = (0.5 * base[2]).sin_cos();
    format!(
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: map\npose:\n  position:\n    x: {}\n    y: {}\n    z: 0.0\n  orientation:\n    x: 0.0\n    y: 0.0\n    z: {}\n    w: {}\n",
        y(base[0]),
        y(base[1]),
        y(s),
        y(c)
    )
}

/// trajectory_msgs/JointTrajectory of a motion.
pub fn joint_trajectory_yaml(
    joints: &[(String, usize, f64)],
    m: &crate::motion::ConfigMotion,
) -> String {
    let mut out = String::from(
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\njoint_names:\n",
    );
    for (name, _, _) in joints {
        let _ = writeln!(out, "- {name}");
    }
    out.push_str("points:\n");
    for p in &m.points {
        out.push_str("- positions:\n");
        for (_, k, share) in joints {
            let _ = writeln!(out, "  - {}", y(p.positions[*k] * share));
        }
        out.push_str("  velocities: []\n  accelerations: []\n  effort: []\n");
        let sec = p.time.floor();
        let nanosec = ((p.time - sec) * 1e9).round().min(999_999_999.0);
        let _ = writeln!(
            out,
            "  time_from_start:\n    sec: {}\n    nanosec: {}",
            sec as i64, nanosec as i64
        );
    }
    out
}
