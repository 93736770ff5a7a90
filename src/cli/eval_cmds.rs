//! `heatmap`, `robustness`, `evaluate`, `compare`.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};

use super::flags::{OutDir, TaskListOpts, TaskOpt};
use super::toc_cmds::{
    ErrorOpts, ScoringOpts, SearchOpts, emit_json, load_problem, load_result,
    optimize_with_progress, progress_bar,
};
use crate::eval::baselines::Method;
use crate::eval::capmap::{CapMap, CapMapSpec, default_cache_dir};
use crate::eval::experiment::{self, CSV_HEADER, EvalRow, TRIALS_HEADER, result_configs};
use crate::eval::heatmap::{Heatmap, HeatmapSpec, base_heatmap};
use crate::eval::monte_carlo::{McParams, robustness_map};
use crate::eval::{plots, report};
use crate::toc::{Config, Problem};

/// Monte-Carlo trials and their error model.
#[derive(clap::Args, Debug, Clone)]
pub struct McOpts {
    /// Monte-Carlo trials per method.
    #[arg(long, default_value_t = 200)]
    pub trials: usize,
    /// Seed of the trial errors (shared by every method: common random numbers).
    #[arg(long, default_value_t = 100)]
    pub mc_seed: u64,
    #[command(flatten)]
    pub errors: ErrorOpts,
    /// A trial counts only if every goal has a collision-free arm motion in that trial's world
    /// (ready → goals → ready, re-planned with the person moved); slower.
    #[arg(long)]
    pub require_paths: bool,
}

impl McOpts {
    pub fn params(&self, problem: &Problem) -> McParams {
        let mut p = McParams::with_errors(self.trials, self.mc_seed, &self.errors.errors(problem));
        if self.require_paths {
            p.paths = Some(crate::motion::MotionParams {
                seed: self.mc_seed,
                ..Default::default()
            });
        }
        p
    }

    /// The error model and the trials, for reports.
    pub fn describe(&self) -> String {
        format!(
            "{}; {} trials, seed {}{}",
            self.errors.describe(),
            self.trials,
            self.mc_seed,
            if self.require_paths {
                "; a trial counts only with a collision-free arm motion to every goal"
            } else {
                ""
            }
        )
    }
}

/// The heatmap of single base poses at a configuration's torso and DoF values, with the floor
/// outlines of that world.
fn heatmap_at(
    problem: &Problem,
    at: &Config,
    resolution: f64,
    yaw_step_deg: f64,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Heatmap, Vec<plots::Outline>)> {
    let spec = HeatmapSpec {
        resolution,
        yaw_step_deg,
        torso: at.torso,
        dofs: at.dofs.clone(),
        x: None,
        y: None,
    };
    let h = base_heatmap(problem, &spec, &AtomicBool::new(false), progress)
        .map_err(|e| anyhow::anyhow!("heatmap: {e}"))?;
    let world = problem.world_instance(&at.dofs)?;
    Ok((h, report::floor_outlines(&world)))
}

#[derive(clap::Args, Debug)]
pub struct HeatmapArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    #[command(flatten)]
    pub task: TaskOpt,
    /// Cell size (m).
    #[arg(long, default_value_t = 0.05)]
    pub resolution: f64,
    /// Yaw sampling step (degrees).
    #[arg(long, default_value_t = 45.0)]
    pub yaw_step: f64,
    /// Torso height (m); default: the optimised one from --result, else the middle of its range.
    #[arg(long, allow_negative_numbers = true)]
    pub torso: Option<f64>,
    /// Controllable DoF values "name=value,..." (SI units: m, rad); default: from --result or the scene.
    #[arg(long, allow_hyphen_values = true)]
    pub dofs: Option<String>,
    /// A result from `optimize`: its torso and DoF values are used and its configurations marked.
    #[arg(long)]
    pub result: Option<PathBuf>,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    /// Where to write the heatmap JSON (also what `render --heatmap` reads).
    #[arg(long)]
    pub out_json: Option<PathBuf>,
    /// Where to write the PNG (reach fraction and TOC score side by side).
    #[arg(long)]
    pub out_png: Option<PathBuf>,
}

fn parse_dofs(problem: &Problem, text: &str) -> Result<Vec<f64>> {
    let mut values: Vec<f64> = problem.dofs.iter().map(|d| d.default).collect();
    for item in text.split(',').filter(|s| !s.trim().is_empty()) {
        let Some((name, v)) = item.split_once('=') else {
            bail!("--dofs: '{item}' is not name=value");
        };
        let Some(i) = problem.dofs.iter().position(|d| d.name == name.trim()) else {
            bail!(
                "--dofs: unknown DoF '{}'; this scene has: {}",
                name.trim(),
                problem
                    .dofs
                    .iter()
                    .map(|d| d.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        };
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--dofs: '{v}' is not a number"))?;
        let d = &problem.dofs[i];
        if !(v.is_finite() && v >= d.min && v <= d.max) {
            bail!(
                "--dofs: {} = {v} is outside {}…{} {}",
                d.name,
                d.min,
                d.max,
                d.unit
            );
        }
        values[i] = v;
    }
    Ok(values)
}

pub fn heatmap_cmd(a: &HeatmapArgs) -> Result<()> {
    let problem = load_problem(&a.scene, a.task.as_str(), &a.scoring)?;
    let result = a.result.as_deref().map(load_result).transpose()?;
    let first = result
        .as_ref()
        .and_then(|r| r.configs.first())
        .map(|c| c.to_config(&problem));
    let b = problem.config_bounds();
    let torso = a
        .torso
        .or(first.as_ref().map(|c| c.torso))
        .unwrap_or(0.5 * (b.lower[3] + b.upper[3]));
    let dofs = match (&a.dofs, &first) {
        (Some(t), _) => parse_dofs(&problem, t)?,
        (None, Some(c)) => c.dofs.clone(),
        (None, None) => problem.dofs.iter().map(|d| d.default).collect(),
    };
    let at = Config {
        torso,
        dofs,
        ..first.clone().unwrap_or(Config {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            torso,
            dofs: vec![],
        })
    };
    let pb = progress_bar(1, "heatmap");
    let (h, outlines) = heatmap_at(&problem, &at, a.resolution, a.yaw_step, &|d, n| {
        pb.set_length(n as u64);
        pb.set_position(d as u64);
    })?;
    pb.finish_and_clear();
    if let Some(png) = &a.out_png {
        let markers = result
            .as_ref()
            .map(|r| report::config_markers(&r.configs))
            .unwrap_or_default();
        report::heatmap_png(png, &h, &outlines, &markers, (1600, 700))?;
        eprintln!("wrote {}", png.display());
    }
    if let Some(out) = &a.out_json {
        crate::util::write_atomic(out, serde_json::to_string(&h)?.as_bytes())
            .with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    if a.out_json.is_none() && a.out_png.is_none() {
        emit_json(&h, None)?;
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct RobustnessArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    #[command(flatten)]
    pub task: TaskOpt,
    /// A result from `optimize` (default: optimise now).
    #[arg(long)]
    pub result: Option<PathBuf>,
    /// Half width of the person-offset grid along x (m).
    #[arg(long, default_value_t = 0.1)]
    pub half_x: f64,
    /// Half width of the person-offset grid along y (m).
    #[arg(long, default_value_t = 0.15)]
    pub half_y: f64,
    /// Grid step (m).
    #[arg(long, default_value_t = 0.01)]
    pub step: f64,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    /// Where to write the PNG (goals reached over the person-offset grid, one panel per
    /// configuration and one for the set).
    #[arg(long)]
    pub out_png: PathBuf,
    /// Where to write the robustness map JSON.
    #[arg(long)]
    pub out_json: Option<PathBuf>,
}

pub fn robustness_cmd(a: &RobustnessArgs) -> Result<()> {
    let problem = load_problem(&a.scene, a.task.as_str(), &a.scoring)?;
    let result = match &a.result {
        Some(p) => load_result(p)?,
        None => optimize_with_progress(&problem, &a.search, "optimize")?,
    };
    let configs = result_configs(&problem, &result);
    let m = robustness_map(&problem, &configs, a.half_x, a.half_y, a.step, 0.0)?;
    let title = format!("{} · {}", problem.scene.name, problem.task.name);
    let width = 560 * (m.per_config.len() + usize::from(m.per_config.len() > 1)) as u32;
    report::robustness_png(&a.out_png, &title, &m, (width, 560))?;
    eprintln!(
        "wrote {} (success area {:.0} % of the grid)",
        a.out_png.display(),
        100.0 * m.success_area
    );
    if let Some(out) = &a.out_json {
        crate::util::write_atomic(out, serde_json::to_string(&m)?.as_bytes())?;
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
#[command(mut_arg("out", |a| a.help(
    "Output folder, created if missing: results.json, results.csv, trials.csv, report.md and the \
     figures (and people.csv with --people)"
)))]
pub struct EvaluateArgs {
    /// Scene files (RON).
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
    #[command(flatten)]
    pub tasks: TaskListOpts,
    /// Methods to compare.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "toc,robust-toc,toc-paths,ik,capmap,capmap-collision"
    )]
    pub methods: Vec<Method>,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    #[command(flatten)]
    pub mc: McOpts,
    /// Capability-map grid spacing (m).
    #[arg(long, default_value_t = 0.05)]
    pub capmap_resolution: f64,
    /// Where capability maps are cached.
    #[arg(long)]
    pub cache_dir: Option<PathBuf>,
    /// Heatmap cell size (m) for the report's figures; 0 skips heatmaps.
    #[arg(long, default_value_t = 0.05)]
    pub heatmap_resolution: f64,
    /// Configurations sampled for the score-vs-accuracy figure; 0 skips it.
    #[arg(long, default_value_t = 30)]
    pub score_samples: usize,
    /// Also score every method's set for these bodies, e.g. "Female5,Male50,Male95"
    /// (Monte-Carlo success per body in people.csv and the report).
    #[arg(long)]
    pub people: Option<String>,
    #[command(flatten)]
    pub out: OutDir,
}

/// One body's Monte-Carlo success: (person, success rate, Wilson 95 % interval).
type BodySuccess = (String, f64, (f64, f64));

/// Monte-Carlo success of a set for each body.
fn success_per_body(
    problem: &Problem,
    configs: &[Config],
    models: &[crate::world::BodyModel],
    mc: &McParams,
) -> Result<Vec<BodySuccess>> {
    models
        .iter()
        .map(|m| {
            let p = problem.with_body(*m)?;
            let r = crate::eval::monte_carlo::monte_carlo(&p, configs, mc)?;
            let wins = r.successes.iter().filter(|s| **s).count();
            Ok((
                m.name(),
                r.success_rate,
                crate::eval::stats::wilson_interval(
                    wins,
                    r.successes.len(),
                    crate::eval::stats::Z95,
                ),
            ))
        })
        .collect()
}

/// The pairs the paper leaves out: cleaning the legs in the wheelchair (the overlap table
/// blocks the thighs) unless asked for by name.
fn skipped(problem: &Problem, all: bool) -> bool {
    all && problem.task.name == "cleaning-legs" && problem.scene.posture_kind() == Some("seated")
}

pub fn evaluate_cmd(a: &EvaluateArgs) -> Result<()> {
    a.out.create()?;
    let tasks = a.tasks.names();
    let all = a.tasks.is_all();
    let mut rows: Vec<EvalRow> = Vec::new();
    let mut figures = report::ReportFigures::default();
    let mut notes = Vec::new();
    let cancel = AtomicBool::new(false);
    let mut capmap: Option<CapMap> = None;
    let total = (a.scenes.len() * tasks.len()) as u64;
    let pb = progress_bar(total, "evaluate");
    let mut fig9_done = a.score_samples == 0;
    let people = a
        .people
        .as_deref()
        .map(crate::toc::people::parse_people)
        .transpose()
        .map_err(|e| anyhow::anyhow!("--people: {e}"))?;
    let mut people_rows: Vec<String> = Vec::new();
    for scene_path in &a.scenes {
        for task in &tasks {
            let problem = load_problem(scene_path, task, &a.scoring)?;
            if skipped(&problem, all) {
                notes.push(format!(
                    "{}: {} left out, as in the paper (the overlap table blocks the thighs).",
                    problem.scene.name, task
                ));
                pb.inc(1);
                continue;
            }
            if capmap.is_none() && a.methods.iter().any(Method::needs_capmap) {
                let spec = CapMapSpec {
                    resolution: a.capmap_resolution,
                    ..CapMapSpec::default()
                };
                pb.set_message("building the capability map (cached for next time)");
                let dir = a.cache_dir.clone().unwrap_or_else(default_cache_dir);
                capmap = Some(
                    CapMap::load_or_build(&problem.engine, spec, &dir, &|_, _| {})
                        .map_err(anyhow::Error::msg)?,
                );
            }
            let mc = a.mc.params(&problem);
            let label = format!("{} · {}", problem.scene.name, task);
            let new_rows = experiment::evaluate_pair(
                &problem,
                &a.methods,
                capmap.as_ref(),
                &a.search.params(),
                &mc,
                &cancel,
                &mut |m, p| {
                    pb.set_message(format!("{label} · {m}: {} gen {}", p.stage, p.generation))
                },
            )?;
            let stem = format!("{}__{}", slug(&problem.scene.name), slug(task));
            if let Some(toc) = new_rows.iter().find(|r| r.method == Method::Toc) {
                let configs = result_configs(&problem, &toc.result);
                if a.heatmap_resolution > 0.0
                    && let Some(first) = configs.first()
                {
                    let (h, outlines) =
                        heatmap_at(&problem, first, a.heatmap_resolution, 45.0, &|_, _| {})?;
                    let file = format!("heatmap__{stem}.png");
                    report::heatmap_png(
                        &a.out.join(&file),
                        &h,
                        &outlines,
                        &report::config_markers(&toc.result.configs),
                        (1600, 700),
                    )?;
                    figures.heatmaps.push((label.clone(), file));
                }
                if configs.len() > 1 {
                    let m = robustness_map(&problem, &configs, 0.1, 0.15, 0.01, 0.0)?;
                    let file = format!("robustness__{stem}.png");
                    report::robustness_png(&a.out.join(&file), &label, &m, (560 * 3, 560))?;
                    figures.robustness.push((label.clone(), file));
                }
                if !fig9_done
                    && (task == "wiping-mouth" || tasks.len() == 1)
                    && let Some(first) = configs.first()
                {
                    let mc_small = McParams {
                        trials: mc.trials.min(100),
                        ..mc
                    };
                    let sa = experiment::score_vs_accuracy(
                        &problem,
                        first,
                        a.score_samples,
                        a.score_samples * 40,
                        &mc_small,
                        a.search.seed,
                    )?;
                    if sa.points.is_empty() {
                        // Nothing to plot (no sampled configuration reaches every goal): say so,
                        // and keep the rest of the report.
                        eprintln!(
                            "note: {label}: no configuration sampled near the result reaches every goal, so there is no score-vs-accuracy figure"
                        );
                    } else {
                        let file = format!("score_vs_accuracy__{stem}.png");
                        plots::scatter_png(
                            &a.out.join(&file),
                            &plots::Scatter {
                                title: format!(
                                    "{label}: TOC score vs accuracy (Spearman ρ = {})",
                                    sa.rho_mean.map_or("n/a".into(), |r| format!("{r:.2}"))
                                ),
                                x_label: "TOC score".into(),
                                y_label: "mean accuracy over trials".into(),
                                points: sa.points.iter().map(|p| (p.0, p.1)).collect(),
                                y_err: Some(sa.points.iter().map(|p| p.2).collect()),
                            },
                            (900, 600),
                        )?;
                        crate::util::write_atomic(
                            &a.out.join(format!("score_vs_accuracy__{stem}.json")),
                            serde_json::to_string_pretty(&sa)?.as_bytes(),
                        )?;
                        figures.score_vs_accuracy = Some((
                            format!("{label} ({} configurations)", sa.points.len()),
                            file,
                        ));
                    }
                    fig9_done = true;
                }
            }
            if let Some(models) = &people {
                for r in &new_rows {
                    let configs = result_configs(&problem, &r.result);
                    for (person, rate, ci) in success_per_body(&problem, &configs, models, &mc)? {
                        people_rows.push(format!(
                            "{},{},{},{person},{rate:.4},{:.4},{:.4}",
                            problem.scene.name, task, r.method, ci.0, ci.1
                        ));
                    }
                }
            }
            rows.extend(new_rows);
            pb.inc(1);
        }
    }
    pb.finish_and_clear();
    let mut scenes: Vec<String> = Vec::new();
    for r in &rows {
        if !scenes.contains(&r.scene) {
            scenes.push(r.scene.clone());
        }
    }
    for s in &scenes {
        let file = format!("success__{}.png", slug(s));
        report::success_chart(&a.out.join(&file), s, &rows, (1400, 600))?;
        figures.charts.push((s.clone(), file));
    }
    let summary = experiment::summarize(&rows);
    let json = serde_json::json!({ "summary": summary, "rows": rows, "notes": notes });
    crate::util::write_atomic(
        &a.out.join("results.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    for r in &rows {
        csv.push_str(&r.csv());
        csv.push('\n');
    }
    crate::util::write_atomic(&a.out.join("results.csv"), csv.as_bytes())?;
    let mut trials = String::from(TRIALS_HEADER);
    trials.push('\n');
    for r in &rows {
        for line in r.trials_csv() {
            trials.push_str(&line);
            trials.push('\n');
        }
    }
    crate::util::write_atomic(&a.out.join("trials.csv"), trials.as_bytes())?;
    if people.is_some() {
        let mut text = String::from("scene,task,method,person,success_rate,ci_low,ci_high\n");
        for line in &people_rows {
            text.push_str(line);
            text.push('\n');
        }
        crate::util::write_atomic(&a.out.join("people.csv"), text.as_bytes())?;
        notes.push(format!(
            "Every set was also scored for the bodies {} (people.csv).",
            a.people.as_deref().unwrap_or_default()
        ));
    }
    crate::util::write_atomic(
        &a.out.join("report.md"),
        report::markdown(&rows, &summary, &figures, &notes, &a.mc.describe()).as_bytes(),
    )?;
    for m in &summary {
        eprintln!(
            "{:<18} mean success {:>5.1} % over {} pairs{}",
            m.method.to_string(),
            100.0 * m.mean_success_rate,
            m.pairs,
            m.p_value
                .map_or(String::new(), |p| format!(", p vs TOC {p:.2e}"))
        );
    }
    eprintln!(
        "wrote {}/report.md, results.json, results.csv",
        a.out.display()
    );
    Ok(())
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The first layout (scene file).
    pub scene_a: PathBuf,
    /// The second layout (scene file).
    pub scene_b: PathBuf,
    #[command(flatten)]
    pub task: TaskOpt,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    #[command(flatten)]
    pub mc: McOpts,
    /// Heatmap cell size (m).
    #[arg(long, default_value_t = 0.05)]
    pub resolution: f64,
    /// Paired heatmap PNG (layout A left, B right).
    #[arg(long)]
    pub out_png: Option<PathBuf>,
    /// Comparison JSON.
    #[arg(long)]
    pub out_json: Option<PathBuf>,
}

pub fn compare_cmd(a: &CompareArgs) -> Result<()> {
    let mut entries = Vec::new();
    let mut plots_data = Vec::new();
    for path in [&a.scene_a, &a.scene_b] {
        let problem = load_problem(path, a.task.as_str(), &a.scoring)?;
        let r =
            optimize_with_progress(&problem, &a.search, &format!("optimize {}", path.display()))?;
        let configs = result_configs(&problem, &r);
        let mc = crate::eval::monte_carlo::monte_carlo(&problem, &configs, &a.mc.params(&problem))?;
        let first = configs.first().cloned();
        if let (Some(first), true) = (first, a.out_png.is_some()) {
            let (h, outlines) = heatmap_at(&problem, &first, a.resolution, 45.0, &|_, _| {})?;
            plots_data.push((h, outlines, report::config_markers(&r.configs)));
        }
        entries.push(serde_json::json!({
            "scene": path.display().to_string(),
            "name": problem.scene.name,
            "configs_needed": r.configs.len(),
            "objective": r.objective,
            "reachability": r.reachability,
            "manipulability": r.manipulability,
            "mc_success_rate": mc.success_rate,
            "mc_success_std": mc.success_std,
            "trials": mc.successes.len(),
            "result": r,
        }));
    }
    println!(
        "{:<34} {:>8} {:>10} {:>7} {:>7} {:>10}",
        "layout", "configs", "objective", "P_R", "P_M", "MC success"
    );
    for e in &entries {
        println!(
            "{:<34} {:>8} {:>10.4} {:>7.3} {:>7.3} {:>9.1}%",
            e["scene"].as_str().unwrap_or(""),
            e["configs_needed"],
            e["objective"].as_f64().unwrap_or(f64::NAN),
            e["reachability"].as_f64().unwrap_or(f64::NAN),
            e["manipulability"].as_f64().unwrap_or(f64::NAN),
            100.0 * e["mc_success_rate"].as_f64().unwrap_or(f64::NAN)
        );
    }
    if let Some(png) = &a.out_png
        && plots_data.len() == 2
    {
        let vmax = plots_data.iter().map(|p| p.0.vmax).fold(0.0, f64::max);
        let masked: Vec<Vec<f64>> = plots_data
            .iter()
            .map(|(h, _, _)| crate::eval::report::blocked_as_nan(&h.values, &h.blocked))
            .collect();
        let panels: Vec<plots::HeatmapPlot> = plots_data
            .iter()
            .zip(&masked)
            .map(|((h, outlines, markers), values)| plots::HeatmapPlot {
                title: format!("{} · {}: TOC score", h.scene, h.task),
                x_range: h.x,
                y_range: h.y,
                nx: h.nx,
                ny: h.ny,
                values,
                vmin: 0.0,
                vmax,
                colorbar_label: "TOC score".into(),
                nan_label: "base collides",
                outlines: outlines.clone(),
                markers: markers.clone(),
            })
            .collect();
        plots::grid_panels_png(png, &panels, (1600, 700))?;
        eprintln!("wrote {}", png.display());
    }
    if let Some(out) = &a.out_json {
        crate::util::write_atomic(out, serde_json::to_string_pretty(&entries)?.as_bytes())?;
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
#[command(mut_arg("tasks", |a| a.default_value("shaving,feeding")))]
pub struct PeopleArgs {
    /// Scene files (RON).
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
    #[command(flatten)]
    pub tasks: TaskListOpts,
    /// The bodies to plan for and to score on.
    #[arg(long, default_value = "Female5,Male50,Male95")]
    pub people: String,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    #[command(flatten)]
    pub mc: McOpts,
    /// Output folder for people.md and people.csv (default: print the table only).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `people`: TOC's set for the scene's own body against one set planned for every listed body,
/// each scored by Monte-Carlo success on every body.
pub fn people_cmd(a: &PeopleArgs) -> Result<()> {
    let models = crate::toc::people::parse_people(&a.people)
        .map_err(|e| anyhow::anyhow!("--people: {e}"))?;
    let names: Vec<String> = models.iter().map(|m| m.name()).collect();
    let mut md = format!(
        "Monte-Carlo success ({}).\n\n| scene | task | planned for | configs | {} |\n|---|---|---|---|{}\n",
        a.mc.describe(),
        names.join(" | "),
        "---|".repeat(names.len())
    );
    let mut csv =
        String::from("scene,task,planned_for,configs,person,success_rate,ci_low,ci_high\n");
    let tasks = a.tasks.names();
    let pb = progress_bar((a.scenes.len() * tasks.len()) as u64, "people");
    for scene_path in &a.scenes {
        for task in &tasks {
            let problem = load_problem(scene_path, task, &a.scoring)?;
            let mc = a.mc.params(&problem);
            let own = optimize_with_progress(&problem, &a.search, "optimize")?;
            let bodies = crate::toc::people::Bodies::new(&problem, &models)?;
            let all = crate::toc::people::optimize_for_bodies(
                &bodies,
                &a.search.params(),
                &AtomicBool::new(false),
                &mut |_| {},
            )?;
            for (label, r) in [
                (problem.scene.person.model.name(), &own),
                ("all of them".to_string(), &all),
            ] {
                let configs = result_configs(&problem, r);
                let scores = success_per_body(&problem, &configs, &models, &mc)?;
                md.push_str(&format!(
                    "| {} | {task} | {label} | {} | {} |\n",
                    problem.scene.name,
                    configs.len(),
                    scores
                        .iter()
                        .map(|s| format!("{:.1} %", 100.0 * s.1))
                        .collect::<Vec<_>>()
                        .join(" | ")
                ));
                for (person, rate, ci) in &scores {
                    csv.push_str(&format!(
                        "{},{task},{label},{},{person},{rate:.4},{:.4},{:.4}\n",
                        problem.scene.name,
                        configs.len(),
                        ci.0,
                        ci.1
                    ));
                }
            }
            pb.inc(1);
        }
    }
    pb.finish_and_clear();
    print!("{md}");
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        crate::util::write_atomic(&dir.join("people.md"), md.as_bytes())?;
        crate::util::write_atomic(&dir.join("people.csv"), csv.as_bytes())?;
        eprintln!("wrote {}/people.md, people.csv", dir.display());
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
#[command(mut_arg("out", |a| a.help(
    "Output folder, created if missing: survey.md, survey.csv, the results and the pictures"
)))]
pub struct SurveyArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    #[command(flatten)]
    pub tasks: TaskListOpts,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    #[command(flatten)]
    pub mc: McOpts,
    /// Skip the pictures (one per task of where the robot stands).
    #[arg(long)]
    pub no_pictures: bool,
    #[command(flatten)]
    pub out: OutDir,
}

/// `survey`: every task in one room — configurations needed, P_R, P_M, Monte-Carlo success
/// with its interval, which goals fail and why, and a picture of where the robot stands.
pub fn survey_cmd(a: &SurveyArgs) -> Result<()> {
    a.out.create()?;
    let tasks = a.tasks.names();
    let mut renderer = if a.no_pictures {
        None
    } else {
        match crate::render::OffscreenRenderer::new() {
            Ok(r) => Some(r),
            Err(e) => {
                eprintln!("warning: no pictures ({e}); the table is written all the same");
                None
            }
        }
    };
    let mut md = String::new();
    let mut csv = String::from(
        "task,configs,reachability,manipulability,success_rate,ci_low,ci_high,goals_not_reached\n",
    );
    let pb = progress_bar(tasks.len() as u64, "survey");
    let mut scene_name = String::new();
    let mut rows = Vec::new();
    for task in &tasks {
        let problem = load_problem(&a.scene, task, &a.scoring)?;
        scene_name = problem.scene.name.clone();
        pb.set_message(task.clone());
        let row = crate::eval::survey::survey_task(
            &problem,
            &a.search.params(),
            &a.mc.params(&problem),
            &a.scene.display().to_string(),
            &std::sync::atomic::AtomicBool::new(false),
            &mut |_| {},
        )
        .map_err(anyhow::Error::msg)?;
        let stem = slug(task);
        let result_file = a.out.join(format!("result__{stem}.json"));
        crate::util::write_atomic(
            &result_file,
            serde_json::to_string_pretty(&row.result)?.as_bytes(),
        )?;
        let mut picture = None;
        if let Some(rend) = renderer.as_mut() {
            let file = format!("survey__{stem}.png");
            super::render_cmds::save_result_picture(
                rend,
                &a.scene,
                &result_file,
                task,
                None,
                &a.out.join(&file),
            )?;
            picture = Some(file);
        }
        csv.push_str(&format!(
            "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},\"{}\"\n",
            task,
            row.configs,
            row.reachability,
            row.manipulability,
            row.success_rate,
            row.ci.0,
            row.ci.1,
            row.why.join("; ").replace('"', "'")
        ));
        rows.push((row, picture));
        pb.inc(1);
    }
    pb.finish_and_clear();
    md.push_str(&format!(
        "# Task survey: {scene_name}\n\nMonte-Carlo success: {}.\n\n| task | configurations | P_R | P_M | success (95 % CI) | goals not reached, and why |\n|---|---|---|---|---|---|\n",
        a.mc.describe()
    ));
    for (r, _) in &rows {
        md.push_str(&format!(
            "| {} | {} | {:.3} | {:.3} | {:.1} % ({:.1}–{:.1} %) | {} |\n",
            r.task,
            r.configs,
            r.reachability,
            r.manipulability,
            100.0 * r.success_rate,
            100.0 * r.ci.0,
            100.0 * r.ci.1,
            if r.why.is_empty() {
                "–".to_string()
            } else {
                r.why.join("<br>")
            }
        ));
    }
    for (r, pic) in &rows {
        if let Some(p) = pic {
            md.push_str(&format!("\n**{}**\n\n![{}]({p})\n", r.task, r.task));
        }
    }
    crate::util::write_atomic(&a.out.join("survey.md"), md.as_bytes())?;
    crate::util::write_atomic(&a.out.join("survey.csv"), csv.as_bytes())?;
    print!("{}", md.split("\n\n**").next().unwrap_or(&md));
    eprintln!("wrote {}/survey.md, survey.csv", a.out.display());
    Ok(())
}
