//! `optimize`, `train`, `query`, `tasks`, `bench toc`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use glam::DVec2;
use indicatif::{ProgressBar, ProgressStyle};

use super::flags::{TaskListOpts, TaskOpt};
use crate::task::Task;
use crate::toc::offline::TocModel;
use crate::toc::people::{Bodies, optimize_for_bodies, parse_people};
use crate::toc::robust::{ErrorModel, ErrorModelName, RobustParams, optimize_robust};
use crate::toc::{Config, Problem, ScoringParams, SearchParams, offline, optimize};
use crate::world::Engine;
use crate::world::Scene;

/// Scoring options shared by every command that scores configurations.
#[derive(clap::Args, Debug, Clone)]
pub struct ScoringOpts {
    /// Safety margin (m) added to the environment and the person while optimising.
    #[arg(long, default_value_t = 0.03, allow_negative_numbers = true)]
    pub margin: f64,
    /// Safety margin (m) of the person's head (the authors keep the head at its true size).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub head_margin: f64,
    /// Safety margin (m) of the person's neck and trunk. The authors inflated them (1.8 cm,
    /// 3–5 cm); on this body model any trunk margin blocks the chin, so the default is 0.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub trunk_margin: f64,
    /// IK free-joint sampling step (rad) while scoring.
    #[arg(long, default_value_t = crate::toc::scoring::SCORING_IK_STEP)]
    pub ik_step: f64,
    /// The person's offset on the bed or chair (uncontrollable parameter h), "dx,dy" in m
    /// (default: the scene's `person.offset`, else 0).
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pub offset: Option<DVec2>,
    /// Discrete layout: the pose variant of each uncontrollable object, "i,j,..." (see `check`).
    #[arg(long, default_value = "")]
    pub layout: String,
    /// Plan for this robot instead of the scene's: a shipped profile (pr2, stretch3,
    /// panda_base, jaco2_wheelchair) or a robot.ron path. The torso range becomes the robot's
    /// own; a mounted robot goes on the object the person is on, in its profile's region.
    #[arg(long)]
    pub robot: Option<String>,
    /// Clearance-aware dexterity: weight each goal's JLWKI by c(d) = 1 − (1 − d/D0)², which
    /// falls as the arm's closest distance d to the environment or the person (beyond the
    /// margins) drops below D0 (m), and is 1 beyond. `--clearance` alone: D0 = 0.10 m;
    /// `--clearance=0.05` another D0 (the `=` keeps a following scene path from being read as
    /// D0). Off by default (the paper's objective).
    #[arg(
        long,
        value_name = "D0",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "0.1"
    )]
    pub clearance: Option<f64>,
}

impl ScoringOpts {
    /// The scene with `--robot`'s robot in it (unchanged without the flag).
    /// Returns the robot's engine when the flag gave one (loaded once: its meshes are read
    /// here, not again by [`load_engine`]).
    pub fn apply_robot(&self, scene: &mut Scene) -> Result<Option<Engine>> {
        self.robot
            .as_ref()
            .map(|name| use_robot(scene, name))
            .transpose()
    }

    /// The scoring settings these flags give.
    pub fn params(&self) -> ScoringParams {
        ScoringParams {
            margin: self.margin,
            head_margin: self.head_margin,
            trunk_margin: self.trunk_margin,
            ik_step: self.ik_step,
            clearance: self.clearance,
            ..ScoringParams::default()
        }
    }
}

pub fn parse_layout(s: &str) -> Result<Vec<usize>> {
    s.split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            p.parse::<usize>()
                .map_err(|_| anyhow::anyhow!("--layout: '{p}' is not a variant index"))
        })
        .collect()
}

/// Search options shared by `optimize`, `train` and the evaluation.
#[derive(clap::Args, Debug, Clone)]
pub struct SearchOpts {
    /// Largest number of configurations in the set (1 or 2 in the paper).
    #[arg(long, default_value_t = 2)]
    pub max_configs: usize,
    /// Seed of every random choice; the same seed gives the same result.
    #[arg(long, default_value_t = 1234)]
    pub seed: u64,
    /// CMA-ES population size.
    #[arg(long, default_value_t = 40)]
    pub population: usize,
    /// CMA-ES generation limit per run.
    #[arg(long, default_value_t = 1000)]
    pub max_iter: usize,
    /// Restarts with doubled population after a run that did not converge.
    #[arg(long, default_value_t = 2)]
    pub max_restarts: usize,
}

impl SearchOpts {
    pub fn params(&self) -> SearchParams {
        SearchParams {
            max_configs: self.max_configs,
            seed: self.seed,
            population: self.population,
            max_iter: self.max_iter,
            max_restarts: self.max_restarts,
            ..SearchParams::default()
        }
    }
}

/// The arm motions' settings (`--paths`, `--motions`, `evaluate --require-paths`, `bench paths`).
#[derive(clap::Args, Debug, Clone)]
pub struct MotionOpts {
    /// Timing of the motions: the fraction (0, 1] of each joint's URDF velocity limit used.
    #[arg(long, default_value_t = 0.3)]
    pub speed: f64,
    /// Straight Cartesian approach (m) along the tool axis into each goal, checked densely
    /// (0: none).
    #[arg(long, default_value_t = 0.05)]
    pub approach: f64,
    /// Largest distance (m) any point of the arm may move between two collision-checked
    /// states along a motion.
    #[arg(long, default_value_t = crate::motion::DEFAULT_RESOLUTION)]
    pub path_resolution: f64,
    /// Planner samples per blocked leg before it reports "no motion".
    #[arg(long, default_value_t = 3000)]
    pub planner_samples: usize,
}

impl MotionOpts {
    /// The settings, checked (a clear error names the flag); `seed` seeds the planner.
    pub fn params(&self, seed: u64) -> Result<crate::motion::MotionParams> {
        let p = crate::motion::MotionParams {
            resolution: self.path_resolution,
            approach: self.approach,
            speed: self.speed,
            planner: crate::motion::PlannerParams {
                max_samples: self.planner_samples,
                ..Default::default()
            },
            seed,
        };
        p.validate().map_err(|e| anyhow::anyhow!(e))?;
        Ok(p)
    }
}

/// One line per configuration's motion, for stderr.
pub fn motion_summary(problem: &Problem, motions: &[crate::motion::ConfigMotion]) -> String {
    let mut out = String::new();
    for m in motions {
        let ok = m.legs.iter().filter(|l| l.ok).count();
        out.push_str(&format!(
            "configuration {}: motion {:.1} s, {:.1} rad of joint travel, {ok}/{} legs{}\n",
            m.config + 1,
            m.duration,
            m.travel,
            m.legs.len(),
            if m.complete {
                ""
            } else {
                " (some without a motion)"
            }
        ));
        for l in m.legs.iter().filter(|l| !l.ok) {
            let to = match l.to_goal {
                Some(g) => format!("goal {g} ({})", problem.task.goals[g].frame),
                None => "the ready pose".into(),
            };
            out.push_str(&format!(
                "  no motion to {to}: {}\n",
                l.reason.as_deref().unwrap_or("unknown")
            ));
        }
    }
    out
}

/// "a,b" → (a, b), with a clear message.
pub fn parse_pair(s: &str) -> Result<DVec2, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(format!("expected two numbers 'dx,dy', got '{s}'"));
    }
    let a: f64 = parts[0]
        .parse()
        .map_err(|_| format!("'{}' is not a number", parts[0]))?;
    let b: f64 = parts[1]
        .parse()
        .map_err(|_| format!("'{}' is not a number", parts[1]))?;
    if !a.is_finite() || !b.is_finite() {
        return Err(format!("'{s}' must be finite"));
    }
    Ok(DVec2::new(a, b))
}

/// "a,b,c" → [a, b, c].
pub fn parse_list(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|p| {
            let v: f64 = p
                .trim()
                .parse()
                .map_err(|_| format!("'{p}' is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("'{p}' must be finite"))
            }
        })
        .collect()
}

/// The robot a scene asks for: its profile, its URDF (relative to the scene file) or the
/// shipped PR2.
pub fn load_engine(scene: &Scene, scene_path: &Path) -> Result<Engine> {
    Ok(Engine::for_scene(scene, Some(scene_path))?)
}

/// Puts the robot of profile `name` in the scene (see [`crate::world::engine::put_robot`]).
pub fn use_robot(scene: &mut Scene, name: &str) -> Result<Engine> {
    let was_mounted = scene.robot.mount.is_some();
    let engine = crate::world::engine::put_robot(scene, name)?;
    let r = &scene.robot;
    if let (Some(on), false) = (&r.mount, was_mounted) {
        eprintln!(
            "note: {name} is mounted on \"{on}\" (the person's support), in x {:?}, y {:?} m of its frame, at a height of {:?} m",
            r.base_x, r.base_y, r.torso
        );
    }
    Ok(engine)
}

/// Loads a scene and a task into a scoring problem.
pub fn load_problem(scene_path: &Path, task: &str, opts: &ScoringOpts) -> Result<Problem> {
    let mut scene = Scene::load(scene_path)?;
    let flagged = opts.apply_robot(&mut scene)?;
    let task = Task::resolve(task)?;
    let engine = Arc::new(match flagged {
        Some(engine) => engine,
        None => load_engine(&scene, scene_path)?,
    });
    let params = opts.params();
    let offset = opts
        .offset
        .or(scene.person.offset.map(DVec2::from_array))
        .unwrap_or(DVec2::ZERO);
    let problem = Problem::new(engine, scene, task, offset, params)
        .with_context(|| format!("setting up task on {}", scene_path.display()))?;
    let layout = parse_layout(&opts.layout)?;
    if layout.is_empty() {
        Ok(problem)
    } else {
        Ok(problem.with_layout(&layout)?)
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    let style = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed})")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    pb.set_style(style.progress_chars("=> "));
    pb.set_prefix(what.to_string());
    pb
}

/// Prints JSON to stdout and, when asked, writes it to a file atomically.
pub fn emit_json<T: serde::Serialize>(value: &T, out: Option<&Path>) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    if let Some(path) = out {
        crate::util::write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    println!("{text}");
    Ok(())
}

/// The error model the robust objective and the Monte-Carlo evaluation assume: a named
/// model, each σ flag overriding one value.
#[derive(clap::Args, Debug, Clone)]
pub struct ErrorOpts {
    /// `paper` (the paper's text: person σ 2.5 cm along the support and 5 cm across, head yaw
    /// 5° when seated, robot base 1 cm / 5° per configuration) or `authors-code` (the authors'
    /// evaluation code: the same person shift, the whole seated body turned 2.5°, no head yaw,
    /// no base error).
    #[arg(long, value_enum, default_value_t = ErrorModelName::Paper)]
    pub error_model: ErrorModelName,
    /// Person translation σ along the support's x (m).
    #[arg(long)]
    pub sigma_person_x: Option<f64>,
    /// Person translation σ along the support's y (m).
    #[arg(long)]
    pub sigma_person_y: Option<f64>,
    /// Head yaw σ (degrees).
    #[arg(long)]
    pub sigma_head_yaw: Option<f64>,
    /// Whole-body yaw σ (degrees) of the person on the support.
    #[arg(long)]
    pub sigma_body_yaw: Option<f64>,
    /// Robot base σ in x and y (m), in the robot's own frame.
    #[arg(long)]
    pub sigma_base_xy: Option<f64>,
    /// Robot base yaw σ (degrees).
    #[arg(long)]
    pub sigma_base_yaw: Option<f64>,
}

impl ErrorOpts {
    fn overrides(&self) -> [(&'static str, Option<f64>); 6] {
        [
            ("sigma-person-x", self.sigma_person_x),
            ("sigma-person-y", self.sigma_person_y),
            ("sigma-head-yaw", self.sigma_head_yaw),
            ("sigma-body-yaw", self.sigma_body_yaw),
            ("sigma-base-xy", self.sigma_base_xy),
            ("sigma-base-yaw", self.sigma_base_yaw),
        ]
    }

    /// The error model for a problem: the named one, then each σ flag given.
    pub fn errors(&self, problem: &Problem) -> ErrorModel {
        let mut e = ErrorModel::for_problem(self.error_model, problem);
        let fields = [
            &mut e.person_sigma_x,
            &mut e.person_sigma_y,
            &mut e.head_yaw_sigma_deg,
            &mut e.body_yaw_sigma_deg,
            &mut e.base_sigma_xy,
            &mut e.base_sigma_yaw_deg,
        ];
        for (field, (_, v)) in fields.into_iter().zip(self.overrides()) {
            if let Some(v) = v {
                *field = v;
            }
        }
        e
    }

    /// The model's name and the flags that override it, for reports.
    pub fn describe(&self) -> String {
        let over: Vec<String> = self
            .overrides()
            .iter()
            .filter_map(|(n, v)| v.map(|v| format!("--{n} {v}")))
            .collect();
        let base = match self.error_model {
            ErrorModelName::Paper => {
                "paper (person σ 2.5 cm along the support, 5 cm across; head yaw 5° when seated; robot base 1 cm, 5° per configuration)"
            }
            ErrorModelName::AuthorsCode => {
                "authors-code (person σ 2.5 cm along the support, 5 cm across; the whole seated body turned 2.5°; no head yaw; no base error)"
            }
        };
        if over.is_empty() {
            base.to_string()
        } else {
            format!("{base}, overridden by {}", over.join(" "))
        }
    }
}

/// What `optimize` maximises.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ObjectiveKind {
    /// The paper's objective: P_R + 0.1·0.95^(n−1)·P_M on the planning world.
    #[default]
    Toc,
    /// The estimated probability that every goal is reached under the error model (then the
    /// fraction of goals, then P_M).
    Robust,
}

#[derive(clap::Args, Debug)]
pub struct OptimizeArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    #[command(flatten)]
    pub task: TaskOpt,
    /// `toc` (the paper's) or `robust` (success under the error model, see --error-model).
    #[arg(long, value_enum, default_value_t = ObjectiveKind::Toc)]
    pub objective: ObjectiveKind,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    #[command(flatten)]
    pub errors: ErrorOpts,
    /// Plan one set for several bodies, e.g. "Female5,Male50,Male95": a goal counts as reached
    /// only if reached for every one (the scene's own body is replaced by these).
    #[arg(long)]
    pub people: Option<String>,
    /// Robust objective: error samples during the search and fresh ones to rank the finalists.
    #[arg(long, default_value_t = 32)]
    pub robust_samples: usize,
    #[arg(long, default_value_t = 400)]
    pub robust_final_samples: usize,
    /// Robust objective: safety margin (m) of the sampled worlds.
    #[arg(long, default_value_t = 0.01)]
    pub robust_margin: f64,
    /// Also write the result JSON to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Exit with code 2 (after printing the result) when some goal is reached by no
    /// configuration; the warning on stderr says what blocks each one.
    #[arg(long)]
    pub fail_if_unreachable: bool,
    /// Path-aware TOC: a goal counts as reached only if the arm's motion to it exists (ready →
    /// goals in the task's order → ready, collision-free); the answer carries its motions.
    #[arg(long, conflicts_with = "motions")]
    pub paths: bool,
    /// Keep the paper's answer and add each configuration's motion to it (`motions`).
    #[arg(long)]
    pub motions: bool,
    #[command(flatten)]
    pub motion: MotionOpts,
}

/// Reads a result JSON written by `optimize`.
pub fn load_result(path: &Path) -> Result<crate::toc::OptimizeResult> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(crate::toc::OptimizeResult::from_json_str(
        &text,
        &path.display().to_string(),
    )?)
}

/// A search's progress on `pb`: one step per stage, the stage and its generation.
fn stage_progress(pb: &ProgressBar) -> impl FnMut(&crate::toc::Progress) + '_ {
    move |p| {
        pb.set_length(p.stages as u64);
        pb.set_position(p.stage_index as u64);
        pb.set_message(format!("{}: gen {}", p.stage, p.generation));
    }
}

/// Runs the search with a progress bar on stderr (one step per search stage).
pub fn optimize_with_progress(
    problem: &Problem,
    search: &SearchOpts,
    what: &str,
) -> Result<crate::toc::OptimizeResult> {
    let pb = progress_bar(3, what);
    let result = optimize(
        problem,
        &search.params(),
        &AtomicBool::new(false),
        &mut |p| {
            pb.set_length(p.stages as u64);
            pb.set_position(p.stage_index as u64);
            pb.set_message(format!(
                "{}: gen {} evals {} best {:.4}",
                p.stage, p.generation, p.evaluations, p.best_objective
            ));
        },
    )?;
    pb.finish_and_clear();
    Ok(result)
}

pub fn optimize_cmd(a: &OptimizeArgs) -> Result<()> {
    let problem = load_problem(&a.scene, a.task.as_str(), &a.scoring)?;
    if let Some(list) = &a.people {
        if a.objective != ObjectiveKind::Toc {
            bail!("--people plans with the paper's objective; leave out --objective robust");
        }
        let models = parse_people(list).map_err(|e| anyhow::anyhow!("--people: {e}"))?;
        let bodies = Bodies::new(&problem, &models)?;
        let pb = progress_bar(3, "optimize");
        let result = optimize_for_bodies(
            &bodies,
            &a.search.params(),
            &AtomicBool::new(false),
            &mut stage_progress(&pb),
        )?;
        pb.finish_and_clear();
        let configs: Vec<Config> = result
            .configs
            .iter()
            .map(|c| c.to_config(&problem))
            .collect();
        let per = bodies.per_body(&configs);
        for b in &per {
            eprintln!(
                "{}: {} of {} goals (P_R {:.3})",
                b.person,
                b.goals_reached.len(),
                problem.goal_count(),
                b.reachability
            );
        }
        let mut json = serde_json::to_value(&result)?;
        json["people"] = serde_json::to_value(&per)?;
        return emit_json(&json, a.out.as_deref());
    }
    if (a.paths || a.motions) && a.objective != ObjectiveKind::Toc {
        bail!(
            "--paths and --motions work with the paper's objective; leave out --objective robust"
        );
    }
    match a.objective {
        ObjectiveKind::Toc => {
            let motion = a.motion.params(a.search.seed)?;
            let result = if a.paths {
                let pb = progress_bar(3, "optimize --paths");
                let (result, _, how) = crate::toc::paths::optimize_paths(
                    &problem,
                    &a.search.params(),
                    &motion,
                    &AtomicBool::new(false),
                    &mut stage_progress(&pb),
                )?;
                pb.finish_and_clear();
                eprintln!(
                    "paths: {} candidate set(s) path-checked in {:.2} s; the paper's answer scores {:.4}, {:.4} with motions required",
                    how.candidates_checked,
                    how.planning_seconds,
                    how.nominal_objective,
                    how.nominal_path_objective
                );
                eprint!("{}", motion_summary(&problem, &result.motions));
                result
            } else {
                let mut result = optimize_with_progress(&problem, &a.search, "optimize")?;
                if a.motions {
                    result.motions = crate::toc::paths::result_motions(&problem, &result, &motion)?
                        .into_iter()
                        .map(|p| p.motion)
                        .collect();
                    eprint!("{}", motion_summary(&problem, &result.motions));
                }
                result
            };
            emit_json(&result, a.out.as_deref())?;
            let what = a.scene.display().to_string();
            if let Some((unreachable, report)) =
                super::unreachable::unreached_report(&problem, &result, &what)
            {
                eprintln!("warning: {report}");
                if a.fail_if_unreachable {
                    return Err(unreachable.into());
                }
            }
            Ok(())
        }
        ObjectiveKind::Robust => {
            let rp = RobustParams {
                search_samples: a.robust_samples,
                final_samples: a.robust_final_samples,
                margin: a.robust_margin,
                seed: a.search.seed,
                ..RobustParams::new(a.errors.errors(&problem))
            };
            let pb = progress_bar(3, "robust");
            let (result, summary) = optimize_robust(
                &problem,
                &a.search.params(),
                &rp,
                None,
                &AtomicBool::new(false),
                &mut |p| {
                    pb.set_length(p.stages as u64);
                    pb.set_position(p.stage_index as u64);
                    pb.set_message(format!(
                        "{}: gen {} best {:.4}",
                        p.stage, p.generation, p.best_objective
                    ));
                },
            )?;
            pb.finish_and_clear();
            eprintln!(
                "robust: every goal reached in {:.1} % of {} sampled errors ({}), TOC's set {:.1} %",
                100.0 * summary.score.success,
                summary.score.samples,
                a.errors.describe(),
                100.0 * summary.toc.success
            );
            let mut json = serde_json::to_value(&result)?;
            json["objective_kind"] = "robust".into();
            json["robust"] = serde_json::to_value(&summary)?;
            emit_json(&json, a.out.as_deref())
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct ExplainArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    #[command(flatten)]
    pub task: TaskOpt,
    /// A result from `optimize`: explain each of its configurations.
    #[arg(long, conflicts_with = "config")]
    pub result: Option<PathBuf>,
    /// One configuration "x,y,yaw_deg,torso" (DoF at the scene's defaults).
    #[arg(long, allow_hyphen_values = true)]
    pub config: Option<String>,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Leave out the arm motions (by default each goal says whether the motion to it exists).
    #[arg(long)]
    pub no_motion: bool,
    /// Seed of the motion planner.
    #[arg(long, default_value_t = 1234)]
    pub seed: u64,
    #[command(flatten)]
    pub motion: MotionOpts,
}

/// The motion column of `explain` for goal `g` of configuration `i`.
fn motion_words(planned: &[crate::toc::paths::PlannedConfig], i: usize, g: usize) -> String {
    let Some(p) = planned.get(i) else {
        return String::new();
    };
    match p.motion.leg_to(g) {
        Some(l) if l.ok => format!(
            "motion: {:.1} s, {:.1} rad of joint travel{}",
            p.motion.time_at(l.end) - p.motion.time_at(l.start),
            l.travel,
            if l.planned { " (planned around)" } else { "" }
        ),
        Some(l) => format!("no motion: {}", l.reason.as_deref().unwrap_or("unknown")),
        None => match planned
            .iter()
            .position(|o| o.motion.leg_to(g).is_some_and(|l| l.ok))
        {
            Some(j) => format!("served by configuration {}", j + 1),
            None => String::new(),
        },
    }
}

/// Why each goal is or is not reached: IK solutions, collision-free ones, what blocks them.
pub fn explain_cmd(a: &ExplainArgs) -> Result<()> {
    let problem = load_problem(&a.scene, a.task.as_str(), &a.scoring)?;
    let configs: Vec<Config> = match (&a.result, &a.config) {
        (Some(path), _) => load_result(path)?
            .configs
            .iter()
            .map(|c| c.to_config(&problem))
            .collect(),
        (None, Some(text)) => {
            let v = parse_list(text).map_err(|e| anyhow::anyhow!("--config: {e}"))?;
            if v.len() != 4 {
                bail!(
                    "--config: expected x,y,yaw_deg,torso, got {} numbers",
                    v.len()
                );
            }
            vec![Config {
                x: v[0],
                y: v[1],
                yaw: v[2].to_radians(),
                torso: v[3],
                dofs: problem.dofs.iter().map(|d| d.default).collect(),
            }]
        }
        (None, None) => bail!("give --result R.json or --config x,y,yaw_deg,torso"),
    };
    let diagnoses: Vec<_> = configs.iter().map(|c| problem.diagnose(c)).collect();
    let planned = if a.no_motion {
        Vec::new()
    } else {
        crate::toc::paths::plan_set(&problem, &configs, &a.motion.params(a.seed)?)?
    };
    if a.json {
        // Each configuration's diagnosis, with its motion under "motion".
        let mut v = serde_json::to_value(&diagnoses)?;
        if let Some(list) = v.as_array_mut() {
            for (d, p) in list.iter_mut().zip(&planned) {
                d["motion"] = serde_json::to_value(&p.motion)?;
            }
        }
        return emit_json(&v, None);
    }
    for (i, (c, d)) in configs.iter().zip(&diagnoses).enumerate() {
        println!(
            "config {}: base ({:.3}, {:.3}) yaw {:.1}° torso {:.3}",
            i + 1,
            c.x,
            c.y,
            c.yaw.to_degrees(),
            c.torso
        );
        if let Some(why) = super::unreachable::body_reason(d) {
            println!("  {why}: no goal can be reached");
            continue;
        }
        println!(
            "  {:>4} {:<18} {:>6} {:>6} {:>6}  blocked by",
            "goal", "frame", "IK", "free", "JLWKI"
        );
        for g in &d.goals {
            let why = super::unreachable::goal_reason(g);
            let followed = g
                .stroke
                .as_ref()
                .is_none_or(|st| st.followed == st.waypoints);
            let motion = if g.collision_free > 0 && followed {
                motion_words(&planned, i, g.goal)
            } else {
                String::new()
            };
            // A goal with freedom: the sample of it the best free solution reaches.
            let turn = g.turn.map_or(String::new(), |t| {
                format!(
                    "{}tool tilted {:.0}° (toward {:.0}°), rolled {:.0}°",
                    if why.is_empty() { "" } else { "; " },
                    t.tilt_deg,
                    t.azimuth_deg,
                    t.roll_deg
                )
            });
            println!(
                "  {:>4} {:<18} {:>6} {:>6} {:>6.3}  {}{}{}",
                g.goal,
                g.frame,
                g.ik_solutions,
                g.collision_free,
                g.best_jlwki,
                why,
                turn,
                if motion.is_empty() {
                    String::new()
                } else {
                    format!("; {motion}")
                }
            );
            if let Some(st) = &g.stroke
                && st.followed == st.waypoints
            {
                println!(
                    "  {:>4} {:<18} stroke '{}' followed to its end: {} waypoints, worst JLWKI {:.3}",
                    "", "", st.name, st.waypoints, g.best_jlwki
                );
            }
        }
        if let Some(p) = planned.get(i) {
            let back = p.motion.legs.iter().find(|l| l.to_goal.is_none());
            println!(
                "  motion: {:.1} s, {:.1} rad of joint travel{}",
                p.motion.duration,
                p.motion.travel,
                match back {
                    Some(l) if !l.ok => format!(
                        "; no way back to the ready pose: {}",
                        l.reason.as_deref().unwrap_or("unknown")
                    ),
                    _ => String::new(),
                }
            );
        }
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    #[command(flatten)]
    pub task: TaskOpt,
    /// Person offsets along x (m) to train on.
    #[arg(long, default_value = "-0.05,0,0.05", allow_hyphen_values = true)]
    pub grid_x: String,
    /// Person offsets along y (m) to train on.
    #[arg(long, default_value = "-0.1,0,0.1", allow_hyphen_values = true)]
    pub grid_y: String,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    /// Only this part of the samples, K/N (1-based): OUT is then a folder and gets
    /// shard-K-of-N.json (`toc-studio merge OUT` makes the model).
    #[arg(long)]
    pub shard: Option<String>,
    /// Model file to write (JSON).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn train_cmd(a: &TrainArgs) -> Result<()> {
    let problem = load_problem(&a.scene, a.task.as_str(), &a.scoring)?;
    let gx = parse_list(&a.grid_x).map_err(|e| anyhow::anyhow!("--grid-x: {e}"))?;
    let gy = parse_list(&a.grid_y).map_err(|e| anyhow::anyhow!("--grid-y: {e}"))?;
    let offsets: Vec<DVec2> = gx
        .iter()
        .flat_map(|&x| gy.iter().map(move |&y| DVec2::new(x, y)))
        .collect();
    let shard = match &a.shard {
        Some(s) => crate::util::parse_shard(s).map_err(anyhow::Error::msg)?,
        None => (1, 1),
    };
    let pb = progress_bar(offsets.len() as u64, "train");
    let cancel = AtomicBool::new(false);
    let (model, indices, total) = offline::train_shard(
        &problem,
        &offsets,
        &a.search.params(),
        shard,
        &cancel,
        &|done, all| {
            pb.set_length(all as u64);
            pb.set_position(done as u64)
        },
    )?;
    pb.finish_and_clear();
    if a.shard.is_some() {
        let (k, n) = shard;
        let mut header = model.clone();
        header.entries.clear();
        let file = crate::util::ShardFile {
            format: crate::util::SHARD_FORMAT.into(),
            command: "train".into(),
            shard: k,
            of: n,
            total,
            header,
            items: indices.into_iter().zip(model.entries).collect::<Vec<_>>(),
        };
        std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
        let path = a.out.join(crate::util::shard_file_name(k, n));
        crate::util::write_atomic(&path, serde_json::to_string_pretty(&file)?.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "wrote {} ({} of {total} samples); `toc-studio merge {}` once every shard is done",
            path.display(),
            file.items.len(),
            a.out.display()
        );
        return Ok(());
    }
    model.save(&a.out)?;
    eprintln!(
        "wrote {} ({} samples)",
        a.out.display(),
        model.entries.len()
    );
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct QueryArgs {
    /// Model file written by `train`.
    pub model: PathBuf,
    /// The observed person offset ĥ, "dx,dy" (m).
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pub offset: DVec2,
    /// The observed discrete layout, "i,j,..." (default: nominal).
    #[arg(long, default_value = "")]
    pub layout: String,
}

pub fn query_cmd(a: &QueryArgs) -> Result<()> {
    let model = TocModel::load(&a.model)?;
    let layout = parse_layout(&a.layout)?;
    let t = Instant::now();
    let Some(entry) = model.query_in(a.offset, &layout) else {
        bail!(
            "{}: the model has no entry for layout {layout:?}",
            a.model.display()
        );
    };
    let micros = t.elapsed().as_secs_f64() * 1e6;
    let out = serde_json::json!({
        "observed": [a.offset.x, a.offset.y],
        "nearest": entry.offset,
        "layout": entry.layout,
        "distance": (DVec2::from_array(entry.offset) - a.offset).length(),
        "configs": entry.configs,
        "objective": entry.objective,
        "reachability": entry.reachability,
        "manipulability": entry.manipulability,
        "lookup_microseconds": micros,
        "task": model.provenance.task,
        "scene": model.provenance.scene,
    });
    emit_json(&out, None)
}

#[derive(clap::Args, Debug)]
pub struct TasksArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn tasks_cmd(a: &TasksArgs) -> Result<()> {
    let tasks = Task::all_builtin()?;
    let extra = Task::all_extra()?;
    if a.json {
        let v: Vec<_> = tasks
            .iter()
            .chain(&extra)
            .map(|t| {
                let mut v = serde_json::json!({
                    "name": t.name, "title": t.title,
                    "goals": t.goals.len() - t.strokes.len(),
                    "strokes": t.strokes.len(),
                    "frames": t.frames().iter().map(|f| f.to_string()).collect::<Vec<_>>(),
                    "description": t.description,
                });
                if t.has_freedom() {
                    v["freedom"] = freedom_summary(t).into();
                }
                if t.has_strokes() {
                    v["stroke_list"] = t
                        .strokes
                        .iter()
                        .map(|s| serde_json::json!({
                            "name": s.name,
                            "frames": s.frames().iter().map(|f| f.to_string()).collect::<Vec<_>>(),
                            "length_m": s.nominal_length(),
                        }))
                        .collect::<Vec<_>>()
                        .into();
                }
                v
            })
            .collect();
        return emit_json(&v, None);
    }
    let row = |t: &Task| {
        let frames: Vec<String> = t.frames().iter().map(|f| f.to_string()).collect();
        println!(
            "{:<26} {:>5} {:>7}  {}",
            t.name,
            t.goals.len() - t.strokes.len(),
            t.strokes.len(),
            frames.join(", ")
        );
    };
    println!("{:<26} {:>5} {:>7}  frames", "task", "goals", "strokes");
    for t in &tasks {
        row(t);
    }
    println!();
    println!("beyond the paper (goals with freedom, strokes; run by name, not part of `all`):");
    for t in &extra {
        row(t);
        if t.has_freedom() {
            println!("{:<26} {:>5} {:>7}  {}", "", "", "", freedom_summary(t));
        }
        for s in &t.strokes {
            println!(
                "{:<26} {:>5} {:>7}  stroke '{}': {:.2} m through {}, followed at waypoints {} cm and {}° apart",
                "",
                "",
                "",
                s.name,
                s.nominal_length(),
                s.frames()
                    .iter()
                    .map(|f| f.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                crate::task::STROKE_STEP * 100.0,
                crate::task::STROKE_TURN_DEG
            );
        }
        if !t.description.is_empty() {
            println!("{:<26} {:>5} {:>7}  {}", "", "", "", t.description);
        }
    }
    Ok(())
}

/// A task's goal freedom in words: "6 goals ConeAboutToolAxis(15°): 384 IK samples each".
fn freedom_summary(t: &Task) -> String {
    use crate::task::Freedom;
    let mut parts: Vec<(String, usize)> = Vec::new();
    for g in &t.goals {
        let name = match g.freedom {
            Freedom::Fixed => "6-DoF".to_string(),
            Freedom::AboutToolAxis => "free roll".to_string(),
            Freedom::Cone(c) => format!("axis within {}°", c.degrees()),
            Freedom::ConeAboutToolAxis(c) => format!("axis within {}°, free roll", c.degrees()),
            Freedom::Position => "position only".to_string(),
        };
        let name = format!("{name} ({} samples)", g.freedom.samples().len());
        match parts.iter_mut().find(|(n, _)| *n == name) {
            Some((_, k)) => *k += 1,
            None => parts.push((name, 1)),
        }
    }
    parts
        .iter()
        .map(|(n, k)| format!("{k} goals {n}"))
        .collect::<Vec<_>>()
        .join("; ")
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchTocArgs {
    /// Scene files to time `optimize` on.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "scenes/bed_wall.ron,scenes/wheelchair.ron"
    )]
    pub scenes: Vec<PathBuf>,
    #[command(flatten)]
    pub tasks: TaskListOpts,
    /// `bench toc`: also time the robust objective (paper error model) per task.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub robust: bool,
    /// `bench grid`: base position step (m) of the exhaustive grid.
    #[arg(long, default_value_t = 0.05)]
    pub grid_resolution: f64,
    /// `bench grid`: yaw step (degrees).
    #[arg(long, default_value_t = 15.0)]
    pub grid_yaw_step: f64,
    /// `bench grid`: torso step (m).
    #[arg(long, default_value_t = 0.05)]
    pub grid_torso_step: f64,
}

/// `bench frames`: every scene and task optimised as drawn, turned by 90°, 180° and 270° (the
/// base region redrawn as a plain world-axis box) and turned by 37° and moved; fails (exit ≠ 0)
/// if an objective differs by more than 0.01 or the number of configurations changes.
pub fn bench_frames(a: &BenchTocArgs) -> Result<()> {
    let mut failures = Vec::new();
    let total = Instant::now();
    let cases = [
        (0.0, 0.0, 90.0),
        (0.0, 0.0, 180.0),
        (0.0, 0.0, 270.0),
        (1.3, -0.8, 37.0),
    ];
    for scene_path in &a.scenes {
        let scene = Scene::load(scene_path)?;
        let engine = Arc::new(load_engine(&scene, scene_path)?);
        for name in &a.tasks.names() {
            let task = Task::resolve(name)?;
            let run = |s: Scene| -> Result<crate::toc::OptimizeResult> {
                let p = Problem::new(
                    engine.clone(),
                    s,
                    task.clone(),
                    DVec2::ZERO,
                    ScoringParams::default(),
                )?;
                Ok(optimize(
                    &p,
                    &SearchParams::default(),
                    &AtomicBool::new(false),
                    &mut |_| {},
                )?)
            };
            let r0 = run(scene.clone())?;
            let mut line = format!(
                "{:<22} {:<24} {:.4} ({})",
                scene_path.display().to_string(),
                name,
                r0.objective,
                r0.configs.len()
            );
            for (dx, dy, yaw) in cases {
                let mut moved = scene.transformed(dx, dy, yaw);
                if yaw % 90.0 == 0.0 {
                    moved = moved.with_world_axis_region();
                }
                let r = run(moved)?;
                let ok = (r.objective - r0.objective).abs() <= 0.01
                    && r.configs.len() == r0.configs.len();
                line += &format!(
                    "  {yaw}°: {:.4} ({}){}",
                    r.objective,
                    r.configs.len(),
                    if ok { "" } else { " DIFFERS" }
                );
                if !ok {
                    failures.push(format!("{} {name} {yaw}°", scene_path.display()));
                }
            }
            println!("{line}");
        }
    }
    println!("total {:.0} s", total.elapsed().as_secs_f64());
    if !failures.is_empty() {
        bail!("the answer depends on the drawing: {}", failures.join(", "));
    }
    Ok(())
}

/// `bench grid`: for every scene and task, the search's single-configuration optimum against
/// the best pose of an exhaustive grid; fails (exit ≠ 0) if the grid beats the search by more
/// than 0.005.
pub fn bench_grid(a: &BenchTocArgs) -> Result<()> {
    let spec = crate::eval::grid::GridSpec {
        resolution: a.grid_resolution,
        yaw_step_deg: a.grid_yaw_step,
        torso_step: a.grid_torso_step,
    };
    println!(
        "grid: {} m, {}°, torso {} m, DoF at default and bounds; threads: {}",
        spec.resolution,
        spec.yaw_step_deg,
        spec.torso_step,
        rayon::current_num_threads()
    );
    let mut failures = Vec::new();
    let total = Instant::now();
    for scene in &a.scenes {
        for name in &a.tasks.names() {
            let p = load_problem(scene, name, &default_scoring())?;
            let t = Instant::now();
            let single = SearchParams {
                max_configs: 1,
                ..SearchParams::default()
            };
            let r = optimize(&p, &single, &AtomicBool::new(false), &mut |_| {})?;
            let search_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let g = crate::eval::grid::grid_best_above(
                &p,
                &spec,
                r.objective - 0.02,
                &AtomicBool::new(false),
                &|_, _| {},
            )?;
            let grid = g.best.as_ref().map(|b| b.0);
            let ok = grid.is_none_or(|v| r.objective >= v - 0.005);
            println!(
                "{:<22} {:<24} search {:.4} ({:.1} s)  grid {}  ({} poses, {} scored, {:.1} s)  {}",
                scene.display().to_string(),
                name,
                r.objective,
                search_s,
                grid.map_or(format!("< {:.4}", g.threshold), |v| format!("{v:.4}")),
                g.poses,
                g.scored,
                t.elapsed().as_secs_f64(),
                if ok { "ok" } else { "GRID BETTER" }
            );
            if !ok {
                failures.push(format!("{} {name}", scene.display()));
            }
        }
    }
    println!("total {:.0} s", total.elapsed().as_secs_f64());
    if !failures.is_empty() {
        bail!("the grid beats the search on: {}", failures.join(", "));
    }
    Ok(())
}

pub fn bench_toc(a: &BenchTocArgs) -> Result<()> {
    let names = a.tasks.names();
    let Some(first) = names.first() else {
        bail!("--tasks names no task");
    };
    let threads = rayon::current_num_threads();
    println!("threads: {threads}");
    for scene in &a.scenes {
        let problem = load_problem(scene, first, &default_scoring())?;
        // Objective evaluations per second at the starts (single configuration).
        let starts = crate::toc::search::initial_configs(&problem)?;
        let v = problem.encode(&starts[0..1]);
        let n = 400;
        let t = Instant::now();
        use rayon::prelude::*;
        let s: f64 = (0..n)
            .into_par_iter()
            .map(|i| problem.objective(&jitter(&v, i)))
            .sum();
        let rate = n as f64 / t.elapsed().as_secs_f64();
        println!(
            "{}: {:.0} objective evaluations/s ({} threads; checksum {s:.3})",
            scene.display(),
            rate,
            threads
        );
        let (mut worst_toc, mut worst_robust) = (0.0f64, 0.0f64);
        for name in &names {
            let p = load_problem(scene, name, &default_scoring())?;
            let t = Instant::now();
            let r = optimize(
                &p,
                &SearchParams::default(),
                &AtomicBool::new(false),
                &mut |_| {},
            )?;
            let toc_s = t.elapsed().as_secs_f64();
            worst_toc = worst_toc.max(toc_s);
            println!(
                "  optimize {:<24} {:>6.2} s  {:>7} evals  {} config(s)  P_R {:.3}  P_M {:.3}  objective {:.4}",
                name,
                toc_s,
                r.evaluations,
                r.configs.len(),
                r.reachability,
                r.manipulability,
                r.objective
            );
            if a.robust {
                // The whole robust run, its own TOC search included.
                let rp = RobustParams::new(ErrorModel::for_problem(ErrorModelName::Paper, &p));
                let t = Instant::now();
                let (rr, summary) = optimize_robust(
                    &p,
                    &SearchParams::default(),
                    &rp,
                    None,
                    &AtomicBool::new(false),
                    &mut |_| {},
                )?;
                let robust_s = t.elapsed().as_secs_f64();
                worst_robust = worst_robust.max(robust_s);
                println!(
                    "  robust   {:<24} {:>6.2} s  {} config(s)  success {:.1} % (TOC's set {:.1} %) on {} samples",
                    name,
                    robust_s,
                    rr.configs.len(),
                    100.0 * summary.score.success,
                    100.0 * summary.toc.success,
                    summary.score.samples
                );
            }
        }
        println!(
            "  slowest: optimize {worst_toc:.2} s (target 10 s){}",
            if a.robust {
                format!(", robust {worst_robust:.2} s (target 30 s)")
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

/// The scoring options' defaults (as the flags' defaults), for benchmarks.
pub fn default_scoring() -> ScoringOpts {
    ScoringOpts {
        margin: 0.03,
        head_margin: 0.0,
        trunk_margin: 0.0,
        ik_step: crate::toc::scoring::SCORING_IK_STEP,
        offset: None,
        layout: String::new(),
        robot: None,
        clearance: None,
    }
}

/// A deterministic small perturbation of a search vector, for benchmarking.
fn jitter(v: &[f64], i: usize) -> Vec<f64> {
    v.iter()
        .enumerate()
        .map(|(j, x)| x + 0.05 * (((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5))
        .collect()
}

/// `bench tasks`: the cost of goal freedom. For each scene and each limb or face task, the
/// time to score one candidate configuration (TOC's own coarse-map starts, each scored
/// several times) with the task's goals as 6-DoF poses and with every goal's roll free (24
/// samples at 15°), and the ratio (fastest of three alternating rounds each); then the shipped
/// tasks that use freedom.
pub fn bench_tasks(a: &BenchTocArgs) -> Result<()> {
    use crate::task::Freedom;
    let reps = 5;
    let time_per_candidate = |p: &Problem, configs: &[Config]| -> (f64, f64) {
        let t = Instant::now();
        let mut reached = 0.0;
        for _ in 0..reps {
            for c in configs {
                let s = p.score_config(c);
                reached += s.reached.iter().filter(|r| **r).count() as f64;
            }
        }
        let n = (reps * configs.len()).max(1) as f64;
        (
            t.elapsed().as_secs_f64() * 1e3 / n,
            reached / n / p.goal_count() as f64,
        )
    };
    println!(
        "| scene | task | goals | candidates | 6-DoF (ms) | free roll, 24 samples (ms) | ratio | IK per roll (ms) | ratio | reached: 6-DoF / free roll |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for scene_path in &a.scenes {
        for task in ["shaving", "cleaning-arms", "cleaning-legs"] {
            let p = load_problem(scene_path, task, &default_scoring())?;
            let mut free_task = p.task.clone();
            for g in &mut free_task.goals {
                g.freedom = Freedom::AboutToolAxis;
            }
            let q = Problem::new(
                p.engine.clone(),
                p.scene.clone(),
                free_task,
                p.person_offset,
                p.params,
            )?;
            // The same without turning the wrist roll: what an arm whose last joint does not
            // roll the tool pays (an IK solve per roll).
            let slow = Problem::new(
                p.engine.clone(),
                p.scene.clone(),
                q.task.clone(),
                p.person_offset,
                p.params,
            )?
            .without_roll_shortcut();
            let configs = crate::toc::search::initial_configs(&p)?;
            // Alternating rounds, the fastest of each: warm-up and other load cancel out.
            let (mut fixed, mut free, mut r_fixed, mut r_free) =
                (f64::INFINITY, f64::INFINITY, 0.0, 0.0);
            for _ in 0..3 {
                let (t, r) = time_per_candidate(&p, &configs);
                (fixed, r_fixed) = (fixed.min(t), r);
                let (t, r) = time_per_candidate(&q, &configs);
                (free, r_free) = (free.min(t), r);
            }
            let (per_roll, _) = time_per_candidate(&slow, &configs);
            println!(
                "| {} | {task} | {} | {} | {fixed:.3} | {free:.3} | {:.2}× | {per_roll:.3} | {:.2}× | {r_fixed:.2} / {r_free:.2} |",
                p.scene.name,
                p.goal_count(),
                configs.len(),
                free / fixed,
                per_roll / fixed
            );
        }
        for task in ["sponge-bath-forearms", "sponge-bath-shins"] {
            let p = load_problem(scene_path, task, &default_scoring())?;
            let samples: usize = (0..p.goal_count()).map(|k| p.goal_turns(k).count()).sum();
            let configs = crate::toc::search::initial_configs(&p)?;
            let (t, r) = time_per_candidate(&p, &configs);
            println!(
                "| {} | {task} | {} ({samples} samples) | {} | – | {t:.3} | – | – | – | {r:.2} |",
                p.scene.name,
                p.goal_count(),
                configs.len(),
            );
        }
    }
    bench_strokes(a)
}

/// A 30-waypoint stroke (0.29 m along the left forearm, past the wrist and the elbow) as one
/// task.
const BENCH_STROKE: &str = "(name: \"bench-stroke\", strokes: [(name: \"left forearm\", path: [Line(frame: \"left_forearm\", from: (0.27, 0.11, 0.0), to: (-0.02, 0.11, 0.0), quaternion: (0.5, -0.5, -0.5, 0.5))])])";

/// `bench tasks`' strokes: scoring one candidate for a 30-waypoint stroke (target ≤ 2 ms),
/// over TOC's coarse-map starts and over those that follow it to the end, against the same
/// waypoints as 30 separate 6-DoF goals.
fn bench_strokes(a: &BenchTocArgs) -> Result<()> {
    use crate::task::{Freedom, Goal};
    let tasks = [
        Task::from_ron_str(BENCH_STROKE, "bench stroke")?,
        Task::builtin("wiping-forearms")?,
        Task::builtin("pulling-sleeves")?,
    ];
    println!();
    println!(
        "| scene | task | stroke waypoints | candidates | followed | per candidate (ms) | per following candidate (ms) | as separate goals (ms) | ratio |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for scene_path in &a.scenes {
        let base = load_problem(scene_path, "cleaning-arms", &default_scoring())?;
        for task in &tasks {
            let p = Problem::new(
                base.engine.clone(),
                base.scene.clone(),
                task.clone(),
                base.person_offset,
                base.params,
            )?;
            let defaults: Vec<f64> = p.dofs.iter().map(|d| d.default).collect();
            // Every stroke's waypoints as separate goals, in the frame the stroke starts in.
            let world = p.world_instance(&defaults)?;
            let mut goals = Vec::new();
            for (si, st) in task.strokes.iter().enumerate() {
                let frame = world.person.frame(st.frame()).inverse();
                for w in p.stroke_waypoints(&defaults, si)? {
                    goals.push(Goal {
                        frame: st.frame(),
                        pose: frame.mul_pose(&w),
                        freedom: Freedom::Fixed,
                        stroke: None,
                    });
                }
            }
            let waypoints = goals.len();
            let mut goals_task = task.clone();
            goals_task.strokes.clear();
            goals_task.order = (0..goals.len()).collect();
            goals_task.goals = goals;
            let q = Problem::new(
                base.engine.clone(),
                base.scene.clone(),
                goals_task,
                base.person_offset,
                base.params,
            )?;
            // TOC's coarse-map starts and its answer's configurations.
            let mut configs = crate::toc::search::initial_configs(&p)?;
            let cancel = AtomicBool::new(false);
            let r = optimize(&p, &SearchParams::default(), &cancel, &mut |_| {})?;
            configs.extend(r.configs.iter().map(|c| c.to_config(&p)));
            let following: Vec<Config> = configs
                .iter()
                .filter(|c| p.score_config(c).reached.iter().any(|r| *r))
                .cloned()
                .collect();
            let time = |p: &Problem, cs: &[Config]| -> f64 {
                let mut best = f64::INFINITY;
                for _ in 0..3 {
                    let t = Instant::now();
                    for c in cs {
                        std::hint::black_box(p.score_config(c));
                    }
                    best = best.min(t.elapsed().as_secs_f64() * 1e3 / cs.len().max(1) as f64);
                }
                best
            };
            let all = time(&p, &configs);
            let (follow, separate, ratio) = if following.is_empty() {
                ("–".to_string(), "–".to_string(), "–".to_string())
            } else {
                let (f, g) = (time(&p, &following), time(&q, &following));
                (
                    format!("{f:.3}"),
                    format!("{g:.3}"),
                    format!("{:.2}×", f / g),
                )
            };
            println!(
                "| {} | {} | {waypoints} | {} | {} | {all:.3} | {follow} | {separate} | {ratio} |",
                p.scene.name,
                task.name,
                configs.len(),
                following.len(),
            );
        }
    }
    Ok(())
}

/// `bench live`: what the app does after an edit, on each scene's shaving task (8 goals): the
/// support moved 5 cm, then (1) the result's configurations re-scored in the new layout (the
/// first feedback, target ≤ 100 ms), (2) the coarse heatmap (15 cm), (3) the full heatmap at
/// the app's default 10 cm (target ≤ 1 s), (4) the re-optimisation warm-started from the
/// previous result (target ≤ 2 s), against a full search.
pub fn bench_live(a: &BenchTocArgs) -> Result<()> {
    use crate::eval::heatmap::{HeatmapSpec, base_heatmap};
    let threads = rayon::current_num_threads();
    println!("threads: {threads}");
    println!(
        "| scene | re-score (ms) | heatmap 15 cm (s) | heatmap 10 cm (s) | warm re-optimisation (s) | full search (s) | P_R: before / moved / warm / full |"
    );
    println!("|---|---|---|---|---|---|---|");
    let cancel = AtomicBool::new(false);
    for scene_path in &a.scenes {
        let p = load_problem(scene_path, "shaving", &default_scoring())?;
        let r = optimize(&p, &SearchParams::default(), &cancel, &mut |_| {})?;
        let mut moved = p.scene.clone();
        let support = moved
            .objects
            .iter_mut()
            .find(|o| o.name == p.scene.person.on)
            .context("the scene has no support")?;
        support.pose.x += 0.05;
        let t = Instant::now();
        let q = Problem::new(
            p.engine.clone(),
            moved,
            p.task.clone(),
            p.person_offset,
            p.params,
        )?;
        let scores: Vec<_> = r
            .configs
            .iter()
            .map(|c| q.score_config(&c.to_config(&q)))
            .collect();
        let live = q.score_set(&scores);
        let t_first = t.elapsed().as_secs_f64();
        let c0 = r.configs[0].to_config(&q);
        let spec = |res: f64| HeatmapSpec {
            resolution: res,
            yaw_step_deg: 45.0,
            torso: c0.torso,
            dofs: c0.dofs.clone(),
            x: None,
            y: None,
        };
        let time_heatmap = |res: f64| -> Result<f64> {
            let t = Instant::now();
            base_heatmap(&q, &spec(res), &cancel, &|_, _| {}).map_err(anyhow::Error::msg)?;
            Ok(t.elapsed().as_secs_f64())
        };
        let t_coarse = time_heatmap(0.15)?;
        let t_hm = time_heatmap(0.10)?;
        let warm_from: Vec<Config> = r.configs.iter().map(|c| c.to_config(&q)).collect();
        let t = Instant::now();
        let w = crate::toc::search::optimize_warm(
            &q,
            &SearchParams::default(),
            &warm_from,
            &cancel,
            &mut |_| {},
        )?;
        let t_warm = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let full = optimize(&q, &SearchParams::default(), &cancel, &mut |_| {})?;
        let t_full = t.elapsed().as_secs_f64();
        println!(
            "| {} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} / {:.2} / {:.2} / {:.2} |",
            scene_path.display(),
            t_first * 1e3,
            t_coarse,
            t_hm,
            t_warm,
            t_full,
            r.reachability,
            live.reachability,
            w.reachability,
            full.reachability
        );
    }
    println!("targets: re-score ≤ 100 ms, heatmap ≤ 1 s, warm re-optimisation ≤ 2 s");
    Ok(())
}
