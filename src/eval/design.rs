//! The layout optimiser: where should the movable objects go so that the robot can do every
//! chosen task? Each object's [`Placement`] gives its candidates; a layout picks one candidate
//! per movable object. Layouts are searched coarse to fine:
//!
//! 1. **Coarse**: every valid layout gets, per task, the best set of one or two configurations
//!    among TOC's own global starts (the coarse map of single poses and its complementary
//!    pairs), a cheap and good estimate of what the search will find.
//! 2. **Fine**: the best `finalists` layouts by the coarse room score (and the shipped layout)
//!    get the full TOC search and a Monte-Carlo success rate per task, every layout with the
//!    same trials (common random numbers), and are ranked by the room score.
//!
//! The work splits into shards (`--shard K/N`, layouts `i` with `i mod N = K−1`): a shard runs
//! the fine stage on *its own* best `finalists`, which always include the global finalists that
//! fall in it, so [`assemble`] gives the same answer from any split.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::monte_carlo::{McParams, monte_carlo};
use super::stats::{Z95, wilson_interval};
use crate::task::Task;
use crate::toc::search::CARDINALITY_TIE;
use crate::toc::starts::{self, StartParams};
use crate::toc::{OptimizeResult, Problem, ScoringParams, SearchParams, optimize};
use crate::world::Engine;
use crate::world::scene::Placement;
use crate::world::{Collider, Control, FloorPose, Scene};

/// Most layouts one design may hold (the product of every object's candidates).
pub const MAX_LAYOUTS: usize = 20_000;

/// One object's place in a layout: `None` = taken out of the room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Move {
    pub object: String,
    pub pose: Option<FloorPose>,
}

/// How the per-task results make one room score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Criterion {
    /// Mean Monte-Carlo success over the tasks (the default).
    Mean,
    /// The worst task's success.
    Worst,
    /// Weighted mean of the tasks' success (one weight per task, in task order).
    Weighted(Vec<f64>),
    /// Fewest configurations over all tasks first (the paper's design criterion), then the
    /// mean success.
    Configs,
}

impl Criterion {
    /// Parses `mean`, `worst`, `configs` or `weighted:TASK=W,TASK=W` (unlisted tasks weigh 0).
    pub fn parse(s: &str, tasks: &[String]) -> Result<Criterion, String> {
        match s.trim() {
            "mean" => Ok(Criterion::Mean),
            "worst" => Ok(Criterion::Worst),
            "configs" => Ok(Criterion::Configs),
            w if w.starts_with("weighted:") => {
                let mut weights = vec![0.0; tasks.len()];
                for item in w["weighted:".len()..].split(',') {
                    let (name, v) = item.split_once('=').ok_or_else(|| {
                        format!("--criterion: '{item}' is not TASK=WEIGHT (e.g. shaving=2)")
                    })?;
                    let k = tasks.iter().position(|t| t == name.trim()).ok_or_else(|| {
                        format!(
                            "--criterion: '{}' is not one of the tasks ({})",
                            name.trim(),
                            tasks.join(", ")
                        )
                    })?;
                    let v: f64 = v
                        .trim()
                        .parse()
                        .map_err(|_| format!("--criterion: weight '{v}' is not a number"))?;
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(format!("--criterion: weight {v} must be ≥ 0"));
                    }
                    weights[k] = v;
                }
                if weights.iter().sum::<f64>() <= 0.0 {
                    return Err("--criterion: the weights sum to 0".into());
                }
                Ok(Criterion::Weighted(weights))
            }
            other => Err(format!(
                "--criterion: '{other}' is not one of mean, worst, configs, weighted:TASK=W,..."
            )),
        }
    }

    /// The room score of per-task values (success rates or reachabilities).
    pub fn combine(&self, values: &[f64]) -> f64 {
        if values.is_empty() {
            return 0.0;
        }
        match self {
            Criterion::Mean | Criterion::Configs => {
                values.iter().sum::<f64>() / values.len() as f64
            }
            Criterion::Worst => values.iter().copied().fold(f64::INFINITY, f64::min),
            Criterion::Weighted(w) => {
                let total: f64 = w.iter().sum();
                values.iter().zip(w).map(|(v, w)| v * w).sum::<f64>() / total
            }
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Criterion::Mean => "mean Monte-Carlo success over the tasks".into(),
            Criterion::Worst => "the worst task's Monte-Carlo success".into(),
            Criterion::Weighted(w) => format!("weighted mean success (weights {w:?})"),
            Criterion::Configs => "fewest configurations over the tasks, then mean success".into(),
        }
    }
}

/// A task's coarse estimate: the best set of the global starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coarse {
    pub configs: usize,
    pub reachability: f64,
    pub manipulability: f64,
    pub objective: f64,
}

/// A task's full answer: TOC's set and its Monte-Carlo success.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fine {
    pub configs: usize,
    pub reachability: f64,
    pub manipulability: f64,
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate.
    pub ci: [f64; 2],
    /// TOC's result (its wall time zeroed: the record is the same on any machine).
    pub result: OptimizeResult,
}

/// Everything known about one layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayoutRecord {
    /// Position in the work list; 0 is the scene as written.
    pub index: usize,
    /// The objects moved from where the scene has them (empty for layout 0).
    pub moves: Vec<Move>,
    /// Why the layout cannot be built (objects overlapping, off the floor), if so.
    pub conflict: Option<String>,
    /// Per task, in task order (empty when in conflict).
    pub coarse: Vec<Coarse>,
    /// Per task, for the finalists.
    pub fine: Option<Vec<Fine>>,
}

impl LayoutRecord {
    /// The coarse room score: the criterion over the tasks' reachability.
    pub fn coarse_score(&self, c: &Criterion) -> f64 {
        let r: Vec<f64> = self.coarse.iter().map(|t| t.reachability).collect();
        c.combine(&r)
    }

    pub fn coarse_configs(&self) -> usize {
        self.coarse.iter().map(|t| t.configs).sum()
    }

    /// The room score of the fine stage.
    pub fn room_score(&self, c: &Criterion) -> Option<f64> {
        let f = self.fine.as_ref()?;
        let s: Vec<f64> = f.iter().map(|t| t.success_rate).collect();
        Some(c.combine(&s))
    }

    pub fn fine_configs(&self) -> Option<usize> {
        Some(self.fine.as_ref()?.iter().map(|t| t.configs).sum())
    }
}

/// What the design runs with; the same for every shard.
pub struct DesignSetup<'a> {
    pub engine: Arc<Engine>,
    pub scene: Scene,
    pub tasks: Vec<Task>,
    pub scoring: ScoringParams,
    pub search: SearchParams,
    pub mc: &'a (dyn Fn(&Problem) -> McParams + Sync),
    pub criterion: Criterion,
    /// How many layouts (besides the shipped one) get the fine stage.
    pub finalists: usize,
    /// Finished results kept between runs (None: compute everything).
    pub cache: Option<DesignCache>,
}

/// A folder of finished per-layout, per-task results, so that a design run again (more
/// candidates, another criterion, more finalists) computes only what is new. An entry's name is
/// a hash of everything that determines it: the stage, the layout's scene text, the task and
/// the settings (search, scoring, Monte-Carlo), and the cache format. An entry that does not
/// parse is computed again and overwritten.
#[derive(Debug, Clone)]
pub struct DesignCache {
    dir: std::path::PathBuf,
}

/// Bumped whenever what an entry holds, or how it is computed, changes.
const CACHE_FORMAT: &str = "toc-studio design cache 1";

impl DesignCache {
    pub fn new(dir: &std::path::Path) -> Result<DesignCache, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("cache folder {}: {e}", dir.display()))?;
        Ok(DesignCache {
            dir: dir.to_path_buf(),
        })
    }

    /// FNV-1a over the key's parts: the same on every machine and Rust version.
    fn path(&self, parts: &[&str]) -> std::path::PathBuf {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for p in std::iter::once(CACHE_FORMAT).chain(parts.iter().copied()) {
            for b in p.bytes().chain(std::iter::once(0xff)) {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
        self.dir.join(format!("{h:016x}.json"))
    }

    fn get<T: serde::de::DeserializeOwned>(&self, parts: &[&str]) -> Option<T> {
        let text = std::fs::read_to_string(self.path(parts)).ok()?;
        serde_json::from_str(&text).ok()
    }

    fn put<T: Serialize>(&self, parts: &[&str], value: &T) -> Result<(), String> {
        let path = self.path(parts);
        let text = serde_json::to_string(value).map_err(|e| e.to_string())?;
        crate::util::write_atomic(&path, text.as_bytes())
            .map_err(|e| format!("writing the cache entry {}: {e}", path.display()))
    }

    /// How many entries the folder holds.
    pub fn len(&self) -> usize {
        std::fs::read_dir(&self.dir)
            .map(|d| {
                d.filter(|e| {
                    e.as_ref()
                        .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".json"))
                })
                .count()
            })
            .unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// `compute`, or its cached value under `parts`.
fn cached<T: Serialize + serde::de::DeserializeOwned>(
    cache: Option<&DesignCache>,
    parts: &[&str],
    compute: impl FnOnce() -> Result<T, String>,
) -> Result<T, String> {
    if let Some(c) = cache
        && let Some(v) = c.get(parts)
    {
        return Ok(v);
    }
    let v = compute()?;
    if let Some(c) = cache {
        c.put(parts, &v)?;
    }
    Ok(v)
}

/// The moves in words, "bed at (0.25, 0.00, 0°), no wall" (empty for none); `plain` writes
/// them without commas, "bed x=0.25 y=0.00 yaw=0; no wall", for a CSV cell.
pub fn describe_moves(moves: &[Move], plain: bool) -> String {
    moves
        .iter()
        .map(|m| match (m.pose, plain) {
            (Some(p), false) => format!(
                "{} at ({:.2}, {:.2}, {:.0}°)",
                m.object, p.x, p.y, p.yaw_deg
            ),
            (Some(p), true) => format!(
                "{} x={:.2} y={:.2} yaw={:.0}",
                m.object, p.x, p.y, p.yaw_deg
            ),
            (None, _) => format!("no {}", m.object),
        })
        .collect::<Vec<_>>()
        .join(if plain { "; " } else { ", " })
}

/// Candidates of one movable object: its own pose first.
fn candidates(o: &crate::world::SceneObject) -> Vec<Option<FloorPose>> {
    let mut out = vec![Some(o.pose)];
    let mut push = |p: Option<FloorPose>| {
        let same = |a: &Option<FloorPose>| match (a, &p) {
            (Some(a), Some(b)) => {
                (a.x - b.x).abs() < 1e-9
                    && (a.y - b.y).abs() < 1e-9
                    && (a.yaw_deg - b.yaw_deg).abs() < 1e-9
            }
            (None, None) => true,
            _ => false,
        };
        if !out.iter().any(same) {
            out.push(p);
        }
    };
    match &o.placement {
        Placement::Fixed => {}
        Placement::Optional => push(None),
        Placement::Poses(poses) => poses.iter().for_each(|p| push(Some(*p))),
        Placement::Region {
            x,
            y,
            step,
            yaw_deg,
        } => {
            let n = |r: [f64; 2]| ((r[1] - r[0]) / step + 1e-9).floor() as usize + 1;
            let yaws = if yaw_deg.is_empty() {
                vec![o.pose.yaw_deg]
            } else {
                yaw_deg.clone()
            };
            for j in 0..n(*y) {
                for i in 0..n(*x) {
                    for &yaw in &yaws {
                        push(Some(FloorPose {
                            x: x[0] + i as f64 * step,
                            y: y[0] + j as f64 * step,
                            yaw_deg: yaw,
                        }));
                    }
                }
            }
        }
    }
    out
}

/// Every layout of the scene's movable objects, layout 0 first (the scene as written; an
/// uncontrollable object with a placement also gets its own and its alternative poses as
/// candidates, where the designer fixes it).
pub fn enumerate_layouts(scene: &Scene) -> Result<Vec<Vec<Move>>, String> {
    let movable: Vec<(&str, Vec<Option<FloorPose>>)> = scene
        .objects
        .iter()
        .filter(|o| !o.placement.is_fixed())
        .map(|o| {
            let mut c = candidates(o);
            if let Control::Uncontrollable { poses } = &o.control {
                for p in poses {
                    if !c.iter().any(|q| q.as_ref() == Some(p)) {
                        c.push(Some(*p));
                    }
                }
            }
            (o.name.as_str(), c)
        })
        .collect();
    if movable.is_empty() {
        return Err(
            "no object may be moved: give at least one object a `placement` (Region, Poses or \
             Optional)"
                .into(),
        );
    }
    let total = movable
        .iter()
        .try_fold(1usize, |n, (_, c)| n.checked_mul(c.len()))
        .filter(|&n| n <= MAX_LAYOUTS)
        .ok_or_else(|| {
            format!(
                "the placements make more than {MAX_LAYOUTS} layouts ({}); use larger steps or \
                 fewer candidates",
                movable
                    .iter()
                    .map(|(n, c)| format!("{n}: {}", c.len()))
                    .collect::<Vec<_>>()
                    .join(" × ")
            )
        })?;
    let mut out = vec![Vec::new()];
    for k in 0..total {
        let mut rest = k;
        let mut moves = Vec::new();
        for (name, c) in &movable {
            let pick = rest % c.len();
            rest /= c.len();
            moves.push(Move {
                object: name.to_string(),
                pose: c[pick],
            });
        }
        let unchanged = moves.iter().all(|m| {
            let o = scene.objects.iter().find(|o| o.name == m.object);
            o.is_some_and(|o| {
                m.pose == Some(o.pose) && !matches!(o.control, Control::Uncontrollable { .. })
            })
        });
        if k == 0 && unchanged {
            continue; // the scene as written is layout 0 already
        }
        out.push(moves);
    }
    Ok(out)
}

/// The scene of a layout: moved objects at their new pose (an uncontrollable one fixed there),
/// removed ones gone. Placements are kept, so the file can be designed again.
pub fn apply_layout(scene: &Scene, moves: &[Move]) -> Scene {
    let mut s = scene.clone();
    for m in moves {
        match m.pose {
            None => s.objects.retain(|o| o.name != m.object),
            Some(p) => {
                if let Some(o) = s.objects.iter_mut().find(|o| o.name == m.object) {
                    o.pose = p;
                    if matches!(o.control, Control::Uncontrollable { .. }) {
                        o.control = Control::Fixed;
                    }
                }
            }
        }
    }
    s
}

/// Why a layout cannot be built: a moved object off the floor or overlapping another object or
/// the person. `None` when it can.
pub fn layout_conflict(scene: &Scene, moves: &[Move]) -> Option<String> {
    let moved: Vec<&str> = moves
        .iter()
        .filter(|m| m.pose.is_some())
        .map(|m| m.object.as_str())
        .collect();
    if let Err(e) = scene.validate() {
        return Some(e.to_string());
    }
    let world = match scene.instantiate(&scene.default_state()) {
        Ok(w) => w,
        Err(e) => return Some(e.to_string()),
    };
    let placed = |p: &crate::geometry::PlacedShape| Collider::new(&p.shape).placed(&p.pose);
    let (fx, fy) = (scene.room.floor_x, scene.room.floor_y);
    let tol = 0.01;
    for (i, a) in world.obstacles.iter().enumerate() {
        if !moved.contains(&a.name.as_str()) {
            continue;
        }
        for p in &a.parts {
            let q = placed(p);
            if q.min.x < fx[0] - tol
                || q.max.x > fx[1] + tol
                || q.min.y < fy[0] - tol
                || q.max.y > fy[1] + tol
            {
                return Some(format!("the {} is off the floor", a.name));
            }
        }
        for (j, b) in world.obstacles.iter().enumerate() {
            if i == j || (j < i && moved.contains(&b.name.as_str())) {
                continue;
            }
            let hit = a.parts.iter().any(|p| {
                let q = placed(p);
                b.parts.iter().any(|r| q.overlaps(&placed(r)))
            });
            if hit {
                return Some(format!("the {} overlaps the {}", a.name, b.name));
            }
        }
        let on_support = scene.person.on == a.name;
        if !on_support {
            let hit = a.parts.iter().any(|p| {
                let q = placed(p);
                world
                    .person
                    .parts
                    .iter()
                    .any(|(_, r)| q.overlaps(&placed(r)))
            });
            if hit {
                return Some(format!("the {} overlaps the person", a.name));
            }
        }
    }
    None
}

/// The coarse stage for one layout and task: the best set among TOC's global starts, ranked
/// as the search ranks sets (fewer configurations on a tie).
fn coarse(p: &Problem) -> Coarse {
    let toc = |c: &crate::toc::Config| {
        p.score_set(std::slice::from_ref(&p.score_config(c)))
            .objective
    };
    let Ok(s) = starts::global_starts(p, &StartParams::default(), 2, &toc) else {
        return Coarse {
            configs: 0,
            reachability: 0.0,
            manipulability: 0.0,
            objective: 0.0,
        };
    };
    let mut best: Option<Coarse> = None;
    let sets = s
        .singles
        .iter()
        .map(|c| vec![c.clone()])
        .chain(s.sets.iter().flatten().cloned());
    for set in sets {
        let scores: Vec<_> = set.iter().map(|c| p.score_config(c)).collect();
        let sc = p.score_set(&scores);
        let cand = Coarse {
            configs: sc.used.len().max(1),
            reachability: sc.reachability,
            manipulability: sc.manipulability,
            objective: sc.objective,
        };
        let better = match &best {
            None => true,
            Some(b) => {
                let margin = if cand.configs > b.configs {
                    CARDINALITY_TIE
                } else if cand.configs < b.configs {
                    -CARDINALITY_TIE
                } else {
                    0.0
                };
                cand.objective > b.objective + margin
            }
        };
        if better {
            best = Some(cand);
        }
    }
    best.unwrap_or(Coarse {
        configs: 0,
        reachability: 0.0,
        manipulability: 0.0,
        objective: 0.0,
    })
}

fn problem(setup: &DesignSetup, scene: &Scene, task: &Task) -> Result<Problem, String> {
    let offset = scene
        .person
        .offset
        .map(DVec2::from_array)
        .unwrap_or(DVec2::ZERO);
    Problem::new(
        setup.engine.clone(),
        scene.clone(),
        task.clone(),
        offset,
        setup.scoring,
    )
    .map_err(|e| format!("task {}: {e}", task.name))
}

/// The fine stage for one layout: TOC's search and Monte-Carlo success per task.
fn fine(setup: &DesignSetup, scene: &Scene, cancel: &AtomicBool) -> Result<Vec<Fine>, String> {
    let mut out = Vec::new();
    let text = scene.to_ron_string().map_err(|e| e.to_string())?;
    for task in &setup.tasks {
        let p = problem(setup, scene, task)?;
        let settings = format!(
            "{:?} {:?} {:?}",
            setup.search,
            setup.scoring,
            (setup.mc)(&p)
        );
        let f = cached(
            setup.cache.as_ref(),
            &["fine", &text, &task.name, &settings],
            || fine_task(setup, &p, cancel),
        )?;
        out.push(f);
    }
    Ok(out)
}

fn fine_task(setup: &DesignSetup, p: &Problem, cancel: &AtomicBool) -> Result<Fine, String> {
    let name = &p.task.name;
    let mut r =
        optimize(p, &setup.search, cancel, &mut |_| {}).map_err(|e| format!("task {name}: {e}"))?;
    r.seconds = 0.0;
    let configs: Vec<_> = r.configs.iter().map(|c| c.to_config(p)).collect();
    let (rate, ci) = if configs.is_empty() {
        (0.0, (0.0, 0.0))
    } else {
        let mc =
            monte_carlo(p, &configs, &(setup.mc)(p)).map_err(|e| format!("task {name}: {e}"))?;
        let wins = mc.successes.iter().filter(|s| **s).count();
        (
            mc.success_rate,
            wilson_interval(wins, mc.successes.len(), Z95),
        )
    };
    Ok(Fine {
        configs: r.configs.len(),
        reachability: r.reachability,
        manipulability: r.manipulability,
        success_rate: rate,
        ci: [ci.0, ci.1],
        result: r,
    })
}

/// Total order of the coarse stage: best room score first, then fewer configurations, then
/// the higher TOC objective (dexterity: more margin), then the work-list order.
fn coarse_order(c: &Criterion) -> impl Fn(&LayoutRecord, &LayoutRecord) -> std::cmp::Ordering {
    let objective =
        |r: &LayoutRecord| c.combine(&r.coarse.iter().map(|t| t.objective).collect::<Vec<_>>());
    move |a, b| {
        b.coarse_score(c)
            .total_cmp(&a.coarse_score(c))
            .then(a.coarse_configs().cmp(&b.coarse_configs()))
            .then(objective(b).total_cmp(&objective(a)))
            .then(a.index.cmp(&b.index))
    }
}

/// The layouts that get the fine stage among `records`: the shipped one (if present and
/// valid) and the best `n` valid others by the coarse order.
fn finalists(records: &[LayoutRecord], n: usize, c: &Criterion) -> Vec<usize> {
    let mut valid: Vec<&LayoutRecord> = records
        .iter()
        .filter(|r| r.conflict.is_none() && r.index != 0)
        .collect();
    valid.sort_by(|a, b| coarse_order(c)(a, b));
    let mut out: Vec<usize> = valid.iter().take(n).map(|r| r.index).collect();
    if records.iter().any(|r| r.index == 0 && r.conflict.is_none()) {
        out.push(0);
    }
    out
}

/// Runs shard `k` of `n` (1-based): the coarse stage on its layouts, the fine stage on its
/// finalists. `progress(stage, done, total)`.
pub fn run_shard(
    setup: &DesignSetup,
    layouts: &[Vec<Move>],
    k: usize,
    n: usize,
    cancel: &AtomicBool,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<Vec<LayoutRecord>, String> {
    let mine: Vec<usize> = (0..layouts.len()).filter(|i| i % n == k - 1).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let mut records: Vec<LayoutRecord> = mine
        .par_iter()
        .map(|&i| {
            let moves = layouts[i].clone();
            let scene = apply_layout(&setup.scene, &moves);
            let conflict = layout_conflict(&scene, &moves);
            let coarse = if conflict.is_some() {
                Vec::new()
            } else {
                let text = scene.to_ron_string().map_err(|e| e.to_string())?;
                let settings = format!("{:?}", setup.scoring);
                setup
                    .tasks
                    .iter()
                    .map(|t| {
                        cached(
                            setup.cache.as_ref(),
                            &["coarse", &text, &t.name, &settings],
                            || problem(setup, &scene, t).map(|p| coarse(&p)),
                        )
                    })
                    .collect::<Result<Vec<_>, _>>()?
            };
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress("coarse", d, mine.len());
            Ok(LayoutRecord {
                index: i,
                moves,
                conflict,
                coarse,
                fine: None,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let chosen = finalists(&records, setup.finalists, &setup.criterion);
    for (d, i) in chosen.iter().enumerate() {
        progress("fine", d, chosen.len());
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err("cancelled".into());
        }
        let Some(r) = records.iter_mut().find(|r| r.index == *i) else {
            continue;
        };
        let scene = apply_layout(&setup.scene, &r.moves);
        r.fine = Some(fine(setup, &scene, cancel)?);
    }
    progress("fine", chosen.len(), chosen.len());
    Ok(records)
}

/// The design's answer: every layout, the finalists ranked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Design {
    pub criterion: Criterion,
    pub tasks: Vec<String>,
    pub layouts_total: usize,
    pub layouts_valid: usize,
    /// Finalists, best first (the fine stage's room score, then fewer configurations).
    pub ranked: Vec<LayoutRecord>,
    /// The other valid layouts by the coarse order, then the ones in conflict.
    pub others: Vec<LayoutRecord>,
}

impl Design {
    /// The shipped layout (index 0), when valid.
    pub fn shipped(&self) -> Option<&LayoutRecord> {
        self.ranked.iter().find(|r| r.index == 0)
    }

    /// Rank (1-based) of the shipped layout among the finalists.
    pub fn shipped_rank(&self) -> Option<usize> {
        self.ranked.iter().position(|r| r.index == 0).map(|i| i + 1)
    }
}

/// Puts the records of every shard together (in any order) into the design a single run
/// gives: the global finalists keep their fine stage, every other layout loses it.
pub fn assemble(
    mut records: Vec<LayoutRecord>,
    total: usize,
    finalist_count: usize,
    criterion: &Criterion,
    tasks: &[String],
) -> Result<Design, String> {
    records.sort_by_key(|r| r.index);
    if records.len() != total || records.iter().enumerate().any(|(i, r)| r.index != i) {
        return Err(format!(
            "the shards hold {} layout records, expected each of 0..{total} once",
            records.len()
        ));
    }
    let chosen = finalists(&records, finalist_count, criterion);
    let mut ranked = Vec::new();
    let mut others = Vec::new();
    for mut r in records {
        if chosen.contains(&r.index) {
            if r.fine.is_none() {
                return Err(format!(
                    "layout {} is a finalist but no shard evaluated it in full (shards made \
                     with different settings?)",
                    r.index
                ));
            }
            ranked.push(r);
        } else {
            r.fine = None;
            others.push(r);
        }
    }
    let c = criterion.clone();
    ranked.sort_by(|a, b| {
        let (sa, sb) = (
            a.room_score(&c).unwrap_or(0.0),
            b.room_score(&c).unwrap_or(0.0),
        );
        let (na, nb) = (a.fine_configs().unwrap_or(0), b.fine_configs().unwrap_or(0));
        let by_score = sb.total_cmp(&sa).then(na.cmp(&nb));
        let first = if c == Criterion::Configs {
            na.cmp(&nb).then(sb.total_cmp(&sa))
        } else {
            by_score
        };
        first
            .then(b.coarse_score(&c).total_cmp(&a.coarse_score(&c)))
            .then(a.index.cmp(&b.index))
    });
    let (mut valid, conflicted): (Vec<_>, Vec<_>) =
        others.into_iter().partition(|r| r.conflict.is_none());
    valid.sort_by(|a, b| coarse_order(&c)(a, b));
    let layouts_valid = valid.len() + ranked.len();
    valid.extend(conflicted);
    Ok(Design {
        criterion: criterion.clone(),
        tasks: tasks.to_vec(),
        layouts_total: total,
        layouts_valid,
        ranked,
        others: valid,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moves(index: usize, score: f64, configs: usize) -> LayoutRecord {
        LayoutRecord {
            index,
            moves: Vec::new(),
            conflict: None,
            coarse: vec![Coarse {
                configs,
                reachability: score,
                manipulability: 0.0,
                objective: score,
            }],
            fine: None,
        }
    }

    #[test]
    fn criteria_combine_as_documented() {
        let v = [0.5, 1.0];
        assert_eq!(Criterion::Mean.combine(&v), 0.75);
        assert_eq!(Criterion::Worst.combine(&v), 0.5);
        let tasks = ["a".to_string(), "b".to_string()];
        let w = Criterion::parse("weighted:b=3,a=1", &tasks).unwrap();
        assert!((w.combine(&v) - 0.875).abs() < 1e-12);
        assert!(Criterion::parse("weighted:c=1", &tasks).is_err());
        assert!(Criterion::parse("best", &tasks).is_err());
    }

    /// The finalists of any split into shards contain the global finalists, so assembling
    /// the shards' records gives the single run's answer.
    #[test]
    fn shard_finalists_contain_the_global_ones() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let c = Criterion::Mean;
        for _ in 0..200 {
            let total = rng.random_range(1..40);
            let recs: Vec<LayoutRecord> = (0..total)
                .map(|i| {
                    let mut r = moves(
                        i,
                        (rng.random_range(0..5) as f64) / 4.0,
                        rng.random_range(1..3),
                    );
                    if rng.random_bool(0.2) {
                        r.conflict = Some("overlap".into());
                        r.coarse.clear();
                    }
                    r
                })
                .collect();
            let m = rng.random_range(0..6);
            let global = finalists(&recs, m, &c);
            let n = rng.random_range(1..6);
            let mut union = Vec::new();
            for k in 1..=n {
                let part: Vec<LayoutRecord> = recs
                    .iter()
                    .filter(|r| r.index % n == k - 1)
                    .cloned()
                    .collect();
                union.extend(finalists(&part, m, &c));
            }
            for g in &global {
                assert!(
                    union.contains(g),
                    "global finalist {g} missing from the shards'"
                );
            }
        }
    }
}
