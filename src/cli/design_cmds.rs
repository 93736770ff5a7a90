//! `design` (the layout optimiser), `merge` (sweeps split into shards) and the shard side of
//! `train`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::eval_cmds::McOpts;
use super::flags::{OutDir, TaskListOpts};
use super::toc_cmds::{ScoringOpts, SearchOpts, load_engine, progress_bar};
use crate::eval::design::{
    Criterion, Design, DesignCache, DesignSetup, LayoutRecord, Move, apply_layout, assemble,
    enumerate_layouts, run_shard,
};
use crate::task::Task;
use crate::toc::offline::{ModelEntry, TocModel};
use crate::util::{SHARD_FORMAT, ShardFile, parse_shard, shard_file_name, write_atomic};
use crate::world::Scene;

/// The long help of `design` (on its subcommand).
pub const DESIGN_LONG_ABOUT: &str = "Searches the layouts the scene allows — every object with a `placement` \
(Region: a grid over a box of the floor, with yaw steps; Poses: a list; Optional: in the room or \
not) — for the best room score over the chosen tasks.\n\nCoarse to fine: every layout is first \
scored by the best set of one or two configurations among TOC's global starts (reachability); \
the best --finalists layouts and the shipped one then get TOC's full search and a Monte-Carlo \
success rate per task, all with the same trials (common random numbers), and are ranked by the \
--criterion. Layouts where a moved object leaves the floor or overlaps another object or the \
person are listed with the reason and not scored.\n\nWrites design.md, design.csv, design.json, \
a scene file per finalist (layout-1.ron is the best; each opens in the app), TOC's result per \
finalist and task, and a picture of the top three.\n\nWith --shard K/N it does only its part of \
the layouts and writes OUT/shard-K-of-N.json; `toc-studio merge OUT` then writes what one run \
would have (see scripts/slurm/README.md). With --cache DIR, finished layout × task results are \
kept and reused by the next run.";

#[derive(clap::Args, Debug)]
#[command(mut_arg("tasks", |a| a.default_value("shaving,feeding")))]
#[command(mut_arg("out", |a| a.help(
    "Output folder, created if missing: design.md, design.csv, design.json, the finalists' scenes \
     and results and the pictures (with --shard: only its shard file)"
)))]
pub struct DesignArgs {
    /// Scene file (RON) with at least one object's `placement`.
    pub scene: PathBuf,
    #[command(flatten)]
    pub tasks: TaskListOpts,
    /// Room score: mean | worst | configs (fewest configurations, then mean) |
    /// weighted:TASK=W,TASK=W (success weighted per task).
    #[arg(long, default_value = "mean")]
    pub criterion: String,
    /// Layouts (besides the shipped one) that get the full search and Monte-Carlo.
    #[arg(long, default_value_t = 6)]
    pub finalists: usize,
    #[command(flatten)]
    pub search: SearchOpts,
    #[command(flatten)]
    pub scoring: ScoringOpts,
    #[command(flatten)]
    pub mc: McOpts,
    /// Skip the pictures of the top three.
    #[arg(long)]
    pub no_pictures: bool,
    /// Keep every finished layout × task result in this folder and reuse it on the next run
    /// (entries are keyed by the layout, the task and every setting, so a changed setting
    /// computes afresh).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Only this part of the layouts, K/N (1-based): writes OUT/shard-K-of-N.json.
    #[arg(long)]
    pub shard: Option<String>,
    #[command(flatten)]
    pub out: OutDir,
}

/// What every shard of one design shares; `merge` checks it is the same in all of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignHeader {
    /// The scene file's text as parsed (layouts are applied to it).
    pub scene: String,
    /// Where the scene was read from (its URDF is found from there).
    pub scene_path: String,
    pub tasks: Vec<String>,
    pub criterion: Criterion,
    pub finalists: usize,
    /// The search, scoring and Monte-Carlo settings, as text.
    pub settings: String,
    pub mc_description: String,
    /// Pictures of the top three were asked for (`merge` draws them too).
    pub pictures: bool,
}

type DesignShard = ShardFile<DesignHeader, LayoutRecord>;

pub fn design_cmd(a: &DesignArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let mut scene = Scene::load(&a.scene)?;
    let flagged = a.scoring.apply_robot(&mut scene)?;
    let tasks = a.tasks.names();
    if tasks.is_empty() {
        bail!("--tasks names no task");
    }
    let loaded: Vec<Task> = tasks
        .iter()
        .map(|t| Task::resolve(t).map_err(anyhow::Error::from))
        .collect::<Result<_>>()?;
    let criterion = Criterion::parse(&a.criterion, &tasks).map_err(anyhow::Error::msg)?;
    let layouts =
        enumerate_layouts(&scene).map_err(|e| anyhow::anyhow!("{}: {e}", a.scene.display()))?;
    let (k, n) = match &a.shard {
        Some(s) => parse_shard(s).map_err(anyhow::Error::msg)?,
        None => (1, 1),
    };
    let engine = Arc::new(match flagged {
        Some(engine) => engine,
        None => load_engine(&scene, &a.scene)?,
    });
    let mc = a.mc.clone();
    let mc_of = move |p: &crate::toc::Problem| mc.params(p);
    let setup = DesignSetup {
        engine,
        scene: scene.clone(),
        tasks: loaded,
        scoring: a.scoring.params(),
        search: a.search.params(),
        mc: &mc_of,
        criterion: criterion.clone(),
        finalists: a.finalists,
        cache: match &a.cache {
            Some(d) => Some(DesignCache::new(d).map_err(anyhow::Error::msg)?),
            None => None,
        },
    };
    let header = DesignHeader {
        scene: scene.to_ron_string()?,
        scene_path: a.scene.display().to_string(),
        tasks: tasks.clone(),
        criterion: criterion.clone(),
        finalists: a.finalists,
        settings: format!(
            "search {:?}; scoring {:?}; mc trials {} seed {} errors {:?}",
            setup.search, setup.scoring, a.mc.trials, a.mc.mc_seed, a.mc.errors
        ),
        mc_description: a.mc.describe(),
        pictures: !a.no_pictures,
    };
    eprintln!(
        "design: {} layouts of {} × {} tasks{}",
        layouts.len(),
        scene.name,
        tasks.len(),
        if n > 1 {
            format!(", shard {k}/{n}")
        } else {
            String::new()
        }
    );
    let pb = progress_bar(layouts.len().div_ceil(n) as u64, "design");
    let cancel = AtomicBool::new(false);
    let records = run_shard(&setup, &layouts, k, n, &cancel, &|stage, done, total| {
        pb.set_message(stage.to_string());
        pb.set_length(total as u64);
        pb.set_position(done as u64);
    })
    .map_err(anyhow::Error::msg)?;
    pb.finish_and_clear();
    if let (Some(c), Some(d)) = (&setup.cache, &a.cache) {
        eprintln!("cache {}: {} entries", d.display(), c.len());
    }
    a.out.create()?;
    if a.shard.is_some() {
        let file = ShardFile {
            format: SHARD_FORMAT.into(),
            command: "design".into(),
            shard: k,
            of: n,
            total: layouts.len(),
            header,
            items: records,
        };
        let path = a.out.join(shard_file_name(k, n));
        write_atomic(&path, serde_json::to_string_pretty(&file)?.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "wrote {} in {:.1} s; `toc-studio merge {}` once every shard is done",
            path.display(),
            start.elapsed().as_secs_f64(),
            a.out.display()
        );
        return Ok(());
    }
    let design = assemble(records, layouts.len(), a.finalists, &criterion, &tasks)
        .map_err(anyhow::Error::msg)?;
    write_design(a.out.path(), &header, &design, a.no_pictures)?;
    eprintln!("design took {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

/// The moves of a layout in words ("as shipped" for none); `plain` for a CSV cell.
fn moves_text(moves: &[Move], plain: bool) -> String {
    if moves.is_empty() {
        "as shipped".into()
    } else {
        crate::eval::design::describe_moves(moves, plain)
    }
}

/// Writes the design's files (the same from one run or from merged shards).
fn write_design(out: &Path, h: &DesignHeader, d: &Design, no_pictures: bool) -> Result<()> {
    let scene = Scene::from_ron_str(&h.scene, &h.scene_path)?;
    let c = &d.criterion;
    let shipped = d.shipped();
    let mut md = format!(
        "# Layout design: {}\n\n{} layouts, {} of them buildable; tasks: {}. Room score: {}. \
         Monte-Carlo: {}. The coarse score is the criterion over the tasks' reachability from \
         the best start set; the finalists got TOC's full search.\n\n",
        scene.name,
        d.layouts_total,
        d.layouts_valid,
        d.tasks.join(", "),
        c.describe(),
        h.mc_description
    );
    if let (Some(best), Some(s)) = (d.ranked.first(), shipped) {
        md.push_str(&format!(
            "**Best: layout {}** ({}) — room score {:.3} with {} configurations, against the \
             shipped layout's {:.3} with {} (rank {} of {}).\n\n",
            best.index,
            moves_text(&best.moves, false),
            best.room_score(c).unwrap_or(0.0),
            best.fine_configs().unwrap_or(0),
            s.room_score(c).unwrap_or(0.0),
            s.fine_configs().unwrap_or(0),
            d.shipped_rank().unwrap_or(0),
            d.ranked.len()
        ));
    }
    md.push_str("| rank | layout | what moves | room score | configurations |");
    for t in &d.tasks {
        md.push_str(&format!(" {t} |"));
    }
    md.push_str(" coarse score | scene file |\n|---|---|---|---|---|");
    for _ in &d.tasks {
        md.push_str("---|");
    }
    md.push_str("---|---|\n");
    let mut csv =
        String::from("rank,layout,moves,conflict,coarse_score,coarse_configs,room_score,configs");
    for t in &d.tasks {
        csv.push_str(&format!(",{t}_configs,{t}_success,{t}_ci_low,{t}_ci_high"));
    }
    csv.push('\n');
    for (i, r) in d.ranked.iter().enumerate() {
        let rank = i + 1;
        let file = format!("layout-{rank}.ron");
        let mut s = apply_layout(&scene, &r.moves);
        s.description = format!(
            "{} — layout {} of the design, rank {rank}: {}",
            scene.description,
            r.index,
            moves_text(&r.moves, false)
        );
        s.save(&out.join(&file))?;
        let fine = r.fine.as_deref().unwrap_or(&[]);
        md.push_str(&format!(
            "| {rank} | {} | {} | {:.3} | {} |",
            r.index,
            moves_text(&r.moves, false),
            r.room_score(c).unwrap_or(0.0),
            r.fine_configs().unwrap_or(0)
        ));
        for f in fine {
            md.push_str(&format!(
                " {:.1} % ({}) |",
                100.0 * f.success_rate,
                f.configs
            ));
        }
        md.push_str(&format!(" {:.3} | {file} |\n", r.coarse_score(c)));
        csv.push_str(&format!(
            "{rank},{},{},,{:.4},{},{:.4},{}",
            r.index,
            moves_text(&r.moves, true),
            r.coarse_score(c),
            r.coarse_configs(),
            r.room_score(c).unwrap_or(0.0),
            r.fine_configs().unwrap_or(0)
        ));
        for (t, f) in d.tasks.iter().zip(fine) {
            let path = out.join(format!("result__layout-{rank}__{t}.json"));
            write_atomic(&path, serde_json::to_string_pretty(&f.result)?.as_bytes())?;
            csv.push_str(&format!(
                ",{},{:.4},{:.4},{:.4}",
                f.configs, f.success_rate, f.ci[0], f.ci[1]
            ));
        }
        csv.push('\n');
    }
    for r in &d.others {
        csv.push_str(&format!(
            ",{},{},{},{:.4},{},,",
            r.index,
            moves_text(&r.moves, true),
            r.conflict.clone().unwrap_or_default().replace(',', ";"),
            r.coarse_score(c),
            r.coarse_configs()
        ));
        for _ in &d.tasks {
            csv.push_str(",,,,");
        }
        csv.pop();
        csv.push('\n');
    }
    for (i, r) in d.ranked.iter().take(3).enumerate() {
        md.push_str(&format!(
            "\n## Rank {} — layout {} ({})\n\n| task | configurations | P_R | P_M | success (95 % CI) |\n|---|---|---|---|---|\n",
            i + 1,
            r.index,
            moves_text(&r.moves, false)
        ));
        for (t, f) in d.tasks.iter().zip(r.fine.as_deref().unwrap_or(&[])) {
            md.push_str(&format!(
                "| {t} | {} | {:.3} | {:.3} | {:.1} % ({:.1}–{:.1} %) |\n",
                f.configs,
                f.reachability,
                f.manipulability,
                100.0 * f.success_rate,
                100.0 * f.ci[0],
                100.0 * f.ci[1]
            ));
        }
        if !no_pictures {
            md.push_str(&format!(
                "\n![layout {}](design__rank-{}.png)\n",
                r.index,
                i + 1
            ));
        }
    }
    let conflicts = d.others.iter().filter(|r| r.conflict.is_some()).count();
    if conflicts > 0 {
        md.push_str(&format!(
            "\n{conflicts} layouts cannot be built (listed with the reason in design.csv), e.g.: {}.\n",
            d.others
                .iter()
                .filter_map(|r| r.conflict.clone())
                .take(3)
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    if !no_pictures {
        match crate::render::OffscreenRenderer::new() {
            Ok(mut rend) => {
                for (i, r) in d.ranked.iter().take(3).enumerate() {
                    let rank = i + 1;
                    let scene_file = out.join(format!("layout-{rank}.ron"));
                    let task = &d.tasks[0];
                    let result = out.join(format!("result__layout-{rank}__{task}.json"));
                    let caption = format!(
                        "rank {rank}: layout {}, room score {:.3}, {task} shown",
                        r.index,
                        r.room_score(c).unwrap_or(0.0)
                    );
                    super::render_cmds::save_result_picture(
                        &mut rend,
                        &scene_file,
                        &result,
                        task,
                        Some(&caption),
                        &out.join(format!("design__rank-{rank}.png")),
                    )?;
                }
            }
            Err(e) => eprintln!("warning: no pictures ({e}); the tables are written all the same"),
        }
    }
    write_atomic(&out.join("design.md"), md.as_bytes())?;
    write_atomic(&out.join("design.csv"), csv.as_bytes())?;
    write_atomic(
        &out.join("design.json"),
        serde_json::to_string_pretty(d)?.as_bytes(),
    )?;
    print!("{}", md.split("\n## ").next().unwrap_or(&md));
    eprintln!(
        "wrote {}/design.md, design.csv, design.json, layout-*.ron",
        out.display()
    );
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Folder holding shard-K-of-N.json files of one `design` or `train` sweep.
    pub dir: PathBuf,
    /// Where to write what the single run would have (a folder for `design`, the model file
    /// for `train`; default: DIR for design, DIR/model.json for train).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the design's pictures (drawn when the shards were made without --no-pictures).
    #[arg(long)]
    pub no_pictures: bool,
}

/// Reads every shard file of a sweep and checks they belong together and none is missing.
fn read_shards(dir: &Path) -> Result<(String, Vec<serde_json::Value>)> {
    let mut found = Vec::new();
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    for e in entries {
        let e = e?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with("shard-") && name.ends_with(".json") {
            found.push(e.path());
        }
    }
    if found.is_empty() {
        bail!(
            "{}: no shard-K-of-N.json files (made by `--shard K/N`)",
            dir.display()
        );
    }
    found.sort();
    let mut files = Vec::new();
    let mut command = None;
    let mut of = None;
    let mut header = None;
    for path in &found {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a shard file", path.display()))?;
        if v.get("format").and_then(|f| f.as_str()) != Some(SHARD_FORMAT) {
            bail!("{}: not a toc-studio shard file", path.display());
        }
        let c = v["command"].as_str().unwrap_or("").to_string();
        let n = v["of"].as_u64().unwrap_or(0);
        if *command.get_or_insert(c.clone()) != c {
            bail!(
                "{}: a `{c}` shard among `{}` shards",
                path.display(),
                command.unwrap_or_default()
            );
        }
        if *of.get_or_insert(n) != n {
            bail!(
                "{}: a shard of {n} among shards of {}",
                path.display(),
                of.unwrap_or(0)
            );
        }
        if *header.get_or_insert(v["header"].clone()) != v["header"] {
            bail!(
                "{}: made with other settings than {} (scene, tasks or search differ)",
                path.display(),
                found[0].display()
            );
        }
        files.push(v);
    }
    let n = of.unwrap_or(0) as usize;
    for k in 1..=n {
        let count = files
            .iter()
            .filter(|v| v["shard"].as_u64() == Some(k as u64))
            .count();
        if count != 1 {
            bail!(
                "{}: shard {k} of {n} is {} (found {} shard files)",
                dir.display(),
                if count == 0 { "missing" } else { "there twice" },
                files.len()
            );
        }
    }
    Ok((command.unwrap_or_default(), files))
}

pub fn merge_cmd(a: &MergeArgs) -> Result<()> {
    let (command, files) = read_shards(&a.dir)?;
    match command.as_str() {
        "design" => {
            let mut header = None;
            let mut total = 0;
            let mut records = Vec::new();
            for v in files {
                let f: DesignShard = serde_json::from_value(v).context("reading a design shard")?;
                total = f.total;
                header = Some(f.header);
                records.extend(f.items);
            }
            let Some(h) = header else {
                bail!("no shards");
            };
            let design = assemble(records, total, h.finalists, &h.criterion, &h.tasks)
                .map_err(anyhow::Error::msg)?;
            let out = a.out.clone().unwrap_or_else(|| a.dir.clone());
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            write_design(&out, &h, &design, a.no_pictures || !h.pictures)
        }
        "train" => {
            let mut header: Option<TocModel> = None;
            let mut total = 0;
            let mut items: Vec<(usize, ModelEntry)> = Vec::new();
            for v in files {
                let f: ShardFile<TocModel, (usize, ModelEntry)> =
                    serde_json::from_value(v).context("reading a train shard")?;
                total = f.total;
                header = Some(f.header);
                items.extend(f.items);
            }
            items.sort_by_key(|(i, _)| *i);
            if items.len() != total || items.iter().enumerate().any(|(i, (j, _))| i != *j) {
                bail!(
                    "the shards hold {} model entries, expected each of 0..{total} once",
                    items.len()
                );
            }
            let Some(mut model) = header else {
                bail!("no shards");
            };
            model.entries = items.into_iter().map(|(_, e)| e).collect();
            let out = a.out.clone().unwrap_or_else(|| a.dir.join("model.json"));
            model.save(&out)?;
            eprintln!("wrote {} ({} entries)", out.display(), model.entries.len());
            Ok(())
        }
        other => bail!(
            "{}: shards of `{other}`, which `merge` does not know",
            a.dir.display()
        ),
    }
}
