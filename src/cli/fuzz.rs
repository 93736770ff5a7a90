//! Fuzzing every loader (`bench fuzz`, and a few thousand cases in `tests/fuzz.rs`).
//!
//! Inputs are structure-aware mutations of the shipped files (numbers replaced by NaN, inf,
//! huge or negative values; fields dropped or duplicated; identifiers and strings swapped;
//! truncation; stray bytes; deep nesting), splices of two files, and random bytes or tokens.
//! The property, per input: it loads and passes validation, or the error names the file;
//! nothing panics; every case ends within a time bound; an accepted scene instantiates and
//! scores, and an accepted task, robot or result scores on a shipped scene, all to finite
//! numbers. Every case is derived from the seed and its index alone, so a failure is
//! reproduced by its (loader, seed, case) and its input is kept as a regression file.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::robot::RobotModel;
use crate::task::Task;
use crate::toc::offline::TocModel;
use crate::toc::{Config, OptimizeResult, Problem, ScoringParams};
use crate::world::Engine;
use crate::world::{CollisionWorld, Scene};

/// The loaders under test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Loader {
    Scene,
    Task,
    Urdf,
    Result,
    Model,
    Heatmap,
    Profile,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Syntax {
    Ron,
    Json,
    Xml,
}

impl Loader {
    pub const ALL: [Loader; 7] = [
        Loader::Scene,
        Loader::Task,
        Loader::Urdf,
        Loader::Result,
        Loader::Model,
        Loader::Heatmap,
        Loader::Profile,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Loader::Scene => "scene",
            Loader::Task => "task",
            Loader::Urdf => "urdf",
            Loader::Result => "result",
            Loader::Model => "model",
            Loader::Heatmap => "heatmap",
            Loader::Profile => "profile",
        }
    }

    fn ext(self) -> &'static str {
        match self {
            Loader::Scene | Loader::Task | Loader::Profile => "ron",
            Loader::Urdf => "urdf",
            _ => "json",
        }
    }

    fn syntax(self) -> Syntax {
        match self {
            Loader::Scene | Loader::Task | Loader::Profile => Syntax::Ron,
            Loader::Urdf => Syntax::Xml,
            _ => Syntax::Json,
        }
    }

    /// The shipped files (and small committed samples) the mutations start from.
    pub fn corpus(self) -> Vec<&'static str> {
        match self {
            Loader::Scene => vec![
                include_str!("../../scenes/bed_wall.ron"),
                include_str!("../../scenes/bed_no_wall.ron"),
                include_str!("../../scenes/wheelchair.ron"),
                include_str!("../../scenes/bedroom.ron"),
                include_str!("../../scenes/bed_away_from_wall.ron"),
                include_str!("../../tests/data/walled_in_bed.ron"),
            ],
            Loader::Task => vec![
                include_str!("../../assets/tasks/shaving.ron"),
                include_str!("../../assets/tasks/feeding.ron"),
                include_str!("../../assets/tasks/cleaning-legs.ron"),
                include_str!("../../assets/tasks/scratch-left-knee.ron"),
                include_str!("../../assets/tasks/sponge-bath-shins.ron"),
                include_str!("../../assets/tasks/wiping-forearms.ron"),
                include_str!("../../assets/tasks/pulling-sleeves.ron"),
                include_str!("../../tests/data/render/goals.ron"),
            ],
            Loader::Urdf => vec![
                RobotModel::pr2_urdf_text(),
                include_str!("../../tests/data/bad_urdf/limits_inverted.urdf"),
                include_str!("../../tests/data/bad_urdf/cycle.urdf"),
            ],
            Loader::Result => vec![include_str!("../../tests/data/fuzz/result.json")],
            Loader::Model => vec![include_str!("../../tests/data/fuzz/model.json")],
            Loader::Heatmap => vec![include_str!("../../tests/data/fuzz/heatmap.json")],
            Loader::Profile => vec![
                include_str!("../../assets/robots/pr2/robot.ron"),
                include_str!("../../assets/robots/stretch3/robot.ron"),
                include_str!("../../assets/robots/panda_base/robot.ron"),
                include_str!("../../assets/robots/jaco2_wheelchair/robot.ron"),
            ],
        }
    }
}

/// Shared, read-only things the checks score against.
pub struct Context {
    engine: Arc<Engine>,
    /// bed_wall with the scratch-left-knee task (two goals: scoring stays cheap).
    problem: Problem,
    dir: PathBuf,
}

impl Context {
    /// `dir`: where file-path cases write their input (one file per case, then removed).
    pub fn new(dir: &Path) -> anyhow::Result<Context> {
        let engine = Arc::new(Engine::pr2()?);
        let scene = Scene::from_ron_str(Loader::Scene.corpus()[0], "scenes/bed_wall.ron")?;
        let task = Task::builtin("scratch-left-knee")?;
        let problem = Problem::new(
            engine.clone(),
            scene,
            task,
            DVec2::ZERO,
            ScoringParams::default(),
        )?;
        Ok(Context {
            engine,
            problem,
            dir: dir.to_path_buf(),
        })
    }
}

/// What became of one input.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Accepted,
    /// Refused with an error that names the file.
    Rejected,
    /// The property does not hold: a panic, an error without the file's name, an accepted
    /// input that fails to instantiate or scores to NaN, or a case over the time bound.
    Violation(String),
}

/// One input and its verdict.
pub fn check(loader: Loader, input: &[u8], via_file: bool, ctx: &Context) -> Outcome {
    let name = format!("fuzz-case.{}", loader.ext());
    let run = || -> Result<Result<(), Option<String>>, String> {
        if via_file {
            let path = ctx
                .dir
                .join(format!("{:?}-{name}", std::thread::current().id()).replace(['(', ')'], ""));
            std::fs::write(&path, input).map_err(|e| format!("cannot write the case: {e}"))?;
            let name = path.display().to_string();
            let r = load_file(loader, &path, ctx);
            let _ = std::fs::remove_file(&path);
            return Ok(r.map_err(|e| named(e, &name)));
        }
        let text = String::from_utf8_lossy(input);
        match load_text(loader, &text, &name, ctx) {
            Ok(Ok(())) => Ok(Ok(())),
            Ok(Err(e)) => Ok(Err(named(e, &name))),
            Err(violation) => Err(violation),
        }
    };
    install_quiet_hook();
    IN_CASE.with(|c| c.set(true));
    let caught = catch_unwind(AssertUnwindSafe(run));
    IN_CASE.with(|c| c.set(false));
    match caught {
        Err(panic) => Outcome::Violation(format!("panicked: {}", panic_text(&panic))),
        Ok(Err(violation)) => Outcome::Violation(violation),
        Ok(Ok(Ok(()))) => Outcome::Accepted,
        Ok(Ok(Err(None))) => Outcome::Rejected,
        Ok(Ok(Err(Some(message)))) => Outcome::Violation(message),
    }
}

/// None when the error names the file; otherwise the violation.
fn named(error: String, name: &str) -> Option<String> {
    if error.contains(name) {
        None
    } else {
        Some(format!("the error does not name the file: {error}"))
    }
}

fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// Outer Err: a violation found after loading. Inner Err: the loader's error text.
fn load_text(
    loader: Loader,
    text: &str,
    name: &str,
    ctx: &Context,
) -> Result<Result<(), String>, String> {
    match loader {
        Loader::Scene => match Scene::from_ron_str(text, name) {
            Ok(s) => accepted_scene(s, ctx).map(Ok),
            Err(e) => Ok(Err(e.to_string())),
        },
        Loader::Task => match Task::from_ron_str(text, name) {
            Ok(t) => accepted_task(t, ctx).map(Ok),
            Err(e) => Ok(Err(e.to_string())),
        },
        Loader::Urdf => match RobotModel::from_urdf_str(text, name) {
            Ok(m) => accepted_robot(m, ctx).map(Ok),
            Err(e) => Ok(Err(e.to_string())),
        },
        Loader::Result => match OptimizeResult::from_json_str(text, name) {
            Ok(r) => accepted_result(&r, ctx).map(Ok),
            Err(e) => Ok(Err(e.to_string())),
        },
        Loader::Model => match TocModel::from_json_str(text, name) {
            Ok(m) => {
                // Lookups on any accepted model are safe.
                let _ = m.query(DVec2::ZERO);
                let _ = m.query_in(DVec2::new(0.1, -0.1), &[1, 0]);
                Ok(Ok(()))
            }
            Err(e) => Ok(Err(e.to_string())),
        },
        Loader::Heatmap => match super::render_cmds::parse_heatmap(text, name) {
            Ok(h) => {
                // What the renderer does with an accepted heatmap: a colour per cell.
                let span = (h.vmax - h.vmin).max(1e-12);
                for v in &h.values {
                    let _ = crate::colormap::viridis(((v - h.vmin) / span).clamp(0.0, 1.0));
                }
                Ok(Ok(()))
            }
            Err(e) => Ok(Err(super::error_text(&e))),
        },
        Loader::Profile => match crate::robot::RobotProfile::parse(text, name) {
            Ok(p) => accepted_profile(p, name).map(Ok),
            Err(e) => Ok(Err(e.to_string())),
        },
    }
}

/// An accepted profile on the shipped PR2 model builds its robot or says why not (other
/// URDFs are files: building those is the path loader's and the robot tests' business).
fn accepted_profile(profile: crate::robot::RobotProfile, name: &str) -> Result<(), String> {
    if profile.urdf != crate::robot::profile::BUILTIN_PR2_URDF {
        return Ok(());
    }
    let loaded = crate::robot::profile::LoadedProfile {
        profile,
        source: name.to_string(),
        dir: None,
    };
    if let Ok(robot) = crate::robot::Robot::from_profile(loaded, None)
        && let Ok(engine) = crate::world::Engine::from_robot(robot)
    {
        // An accepted robot's arm answers FK and IK with finite numbers.
        let q = [0.0; 7];
        let pose = engine.fk(&q, 0.0);
        if !pose.translation.is_finite() {
            return Err(format!("{name}: FK at zero is not finite"));
        }
        let mut out = Vec::new();
        engine.solve(&pose, 0.0, 0.1, &mut out);
    }
    Ok(())
}

/// The same through the path loaders (reading bytes, UTF-8, the file name in errors).
fn load_file(loader: Loader, path: &Path, ctx: &Context) -> Result<(), String> {
    match loader {
        Loader::Scene => Scene::load(path).map(|_| ()).map_err(|e| e.to_string()),
        Loader::Task => Task::load(path).map(|_| ()).map_err(|e| e.to_string()),
        Loader::Urdf => RobotModel::from_urdf_file(path)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Loader::Result => super::toc_cmds::load_result(path)
            .map(|_| ())
            .map_err(|e| super::error_text(&e)),
        Loader::Model => TocModel::load(path).map(|_| ()).map_err(|e| e.to_string()),
        Loader::Profile => crate::robot::RobotProfile::resolve(&path.display().to_string(), None)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Loader::Heatmap => {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
            let _ = ctx;
            super::render_cmds::parse_heatmap(&text, &name)
                .map(|_| ())
                .map_err(|e| super::error_text(&e))
        }
    }
}

/// Scores a configuration and checks every number is finite.
fn score_finite(p: &Problem, c: &Config, what: &str) -> Result<(), String> {
    let s = p.score_config(c);
    if !(s.jlwki.iter().all(|v| v.is_finite()) && s.heuristic.is_finite()) {
        return Err(format!("{what}: scoring gave a non-finite number: {s:?}"));
    }
    let objective = p.objective(&p.encode(std::slice::from_ref(c)));
    if !objective.is_finite() {
        return Err(format!("{what}: objective {objective}"));
    }
    Ok(())
}

/// The middle of the search box.
fn middle(p: &Problem) -> Config {
    let b = p.config_bounds();
    let v: Vec<f64> = b
        .lower
        .iter()
        .zip(&b.upper)
        .map(|(l, u)| 0.5 * (l + u))
        .collect();
    p.decode(&v).remove(0)
}

fn accepted_scene(scene: Scene, ctx: &Context) -> Result<(), String> {
    let state = scene.default_state();
    let world = scene
        .instantiate(&state)
        .map_err(|e| format!("an accepted scene does not instantiate: {e}"))?;
    let _ = CollisionWorld::new(&world, crate::world::DEFAULT_MARGIN);
    for (k, (_, n)) in scene.uncontrollable_objects().iter().enumerate() {
        let mut v = vec![0; k + 1];
        v[k] = n - 1;
        scene
            .instantiate_variant(&state, &v)
            .map_err(|e| format!("an accepted scene's variant does not instantiate: {e}"))?;
    }
    // Its design layouts (a few from each end of the list): a buildable one validates and
    // instantiates.
    if let Ok(layouts) = crate::eval::design::enumerate_layouts(&scene) {
        let n = layouts.len();
        for moves in layouts
            .iter()
            .take(4)
            .chain(layouts.iter().skip(n.saturating_sub(4)))
        {
            let s = crate::eval::design::apply_layout(&scene, moves);
            if crate::eval::design::layout_conflict(&s, moves).is_none() {
                s.validate()
                    .map_err(|e| format!("a buildable design layout does not validate: {e}"))?;
                s.instantiate(&s.default_state())
                    .map_err(|e| format!("a buildable design layout does not instantiate: {e}"))?;
            }
        }
    }
    // A scene with its own URDF is scored with the PR2 (the file is not read here).
    let mut scene = scene;
    scene.robot.urdf = None;
    let p = Problem::new(
        ctx.engine.clone(),
        scene,
        ctx.problem.task.clone(),
        state.person_offset,
        ScoringParams::default(),
    )
    .map_err(|e| format!("an accepted scene cannot be scored: {e}"))?;
    score_finite(&p, &middle(&p), "accepted scene")
}

fn accepted_task(task: Task, ctx: &Context) -> Result<(), String> {
    // A task may ask for what this scene lacks (a DoF preference): that is an error, not a
    // violation; a panic or NaN would be.
    let Ok(p) = Problem::new(
        ctx.engine.clone(),
        ctx.problem.scene.clone(),
        task,
        DVec2::ZERO,
        ScoringParams::default(),
    ) else {
        return Ok(());
    };
    score_finite(&p, &middle(&p), "accepted task")
}

fn accepted_robot(model: RobotModel, ctx: &Context) -> Result<(), String> {
    let mut poses = Vec::new();
    model.link_poses(&model.default_q(), &mut poses);
    // Most mutants are no longer a PR2 arm: the engine refuses them with an error.
    let Ok(engine) = Engine::new(model) else {
        return Ok(());
    };
    // As `--robot` puts a robot in a scene: the torso range becomes the robot's own (a valid
    // URDF may lift less than the shipped PR2).
    let mut scene = ctx.problem.scene.clone();
    scene.robot.torso = engine.spec.torso_range();
    let p = Problem::new(
        Arc::new(engine),
        scene,
        ctx.problem.task.clone(),
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .map_err(|e| format!("an accepted robot cannot be scored: {e}"))?;
    score_finite(&p, &middle(&p), "accepted robot")
}

fn accepted_result(r: &OptimizeResult, ctx: &Context) -> Result<(), String> {
    for c in r.configs.iter().take(2) {
        let config = c.to_config(&ctx.problem);
        score_finite(&ctx.problem, &config, "accepted result")?;
    }
    Ok(())
}

// ----- inputs -----

/// The input of case `case` (the same for the same loader, seed and case on any machine).
pub fn generate(loader: Loader, seed: u64, case: u64) -> Vec<u8> {
    let mut rng = case_rng(loader, seed, case);
    let corpus = loader.corpus();
    let syntax = loader.syntax();
    let pick = |rng: &mut ChaCha8Rng| corpus[rng.random_range(0..corpus.len())];
    match rng.random_range(0..100) {
        0..80 => {
            let mut t = pick(&mut rng).to_string();
            let n = 1 + (rng.random_range(0..16u32)).trailing_zeros().min(5) as usize;
            for _ in 0..n {
                t = mutate(&t, syntax, &mut rng);
            }
            t.into_bytes()
        }
        80..88 => {
            let (a, b) = (pick(&mut rng), pick(&mut rng));
            let i = char_boundary(a, rng.random_range(0..=a.len()));
            let j = char_boundary(b, rng.random_range(0..=b.len()));
            format!("{}{}", &a[..i], &b[j..]).into_bytes()
        }
        88..94 => {
            let n = rng.random_range(0..600);
            (0..n).map(|_| rng.random::<u8>()).collect()
        }
        _ => token_soup(syntax, &mut rng).into_bytes(),
    }
}

fn case_rng(loader: Loader, seed: u64, case: u64) -> ChaCha8Rng {
    let mut r =
        ChaCha8Rng::seed_from_u64(seed ^ (loader as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    r.set_stream(case);
    r
}

fn char_boundary(s: &str, mut i: usize) -> usize {
    while i < s.len() && !s.is_char_boundary(i) {
        i += 1;
    }
    i.min(s.len())
}

/// Inputs stop growing here (deep nesting and duplication could otherwise explode).
const MAX_LEN: usize = 1 << 20;

const NUMBERS: [&str; 24] = [
    "NaN",
    "nan",
    "inf",
    "-inf",
    "Infinity",
    "1e308",
    "-1e308",
    "1e309",
    "1.7976931348623157e308",
    "0",
    "-0",
    "-1",
    "-0.0",
    "1e-320",
    "4294967296",
    "18446744073709551616",
    "-9223372036854775809",
    "99999999999999999999999",
    "1e999999",
    "0.5",
    "-0.5",
    "3.14159",
    "1e-9",
    ".",
];

const WORDS: [&str; 16] = [
    "None",
    "Some",
    "true",
    "false",
    "null",
    "Full",
    "Fixed",
    "Range",
    "Bed",
    "Wall",
    "Wheelchair",
    "Controllable",
    "Uncontrollable",
    "version",
    "revolute",
    "continuous",
];

/// One structure-aware mutation.
fn mutate(t: &str, syntax: Syntax, rng: &mut ChaCha8Rng) -> String {
    if t.len() > MAX_LEN {
        return t[..char_boundary(t, MAX_LEN / 2)].to_string();
    }
    let numbers = number_spans(t);
    match rng.random_range(0..20) {
        // Numbers replaced (the most common shape of a bad hand edit).
        0..6 if !numbers.is_empty() => {
            let (a, b) = numbers[rng.random_range(0..numbers.len())];
            let new = match rng.random_range(0..4) {
                0 => format!(
                    "{}",
                    rng.random::<f64>() * 10f64.powi(rng.random_range(-12..12))
                ),
                1 => format!("-{}", &t[a..b]),
                2 => format!("{}", rng.random::<i64>()),
                _ => NUMBERS[rng.random_range(0..NUMBERS.len())].to_string(),
            };
            splice(t, a, b, &new)
        }
        6..8 => match random_field(t, syntax, rng) {
            Some((a, b)) => splice(t, a, b, ""),
            None => t.to_string(),
        },
        8..10 => {
            let Some((a, b)) = random_field(t, syntax, rng) else {
                return t.to_string();
            };
            let copy = t[a..b].to_string();
            let sep = if syntax == Syntax::Xml || copy.trim_end().ends_with(',') {
                ""
            } else {
                ","
            };
            splice(t, b, b, &format!("{sep}{copy}"))
        }
        10 => {
            let i = char_boundary(t, rng.random_range(0..=t.len()));
            t[..i].to_string()
        }
        11 => {
            // A few stray bytes (as chars: the loaders read text).
            let mut s = t.to_string();
            for _ in 0..rng.random_range(1..4) {
                let i = char_boundary(&s, rng.random_range(0..=s.len()));
                let c = match rng.random_range(0..3) {
                    0 => rng.random_range(0u8..128) as char,
                    1 => char::from_u32(rng.random_range(0x80..0x11_0000)).unwrap_or('\u{fffd}'),
                    _ => [
                        '"', '(', ')', '[', ']', '{', '}', ',', ':', '<', '>', '/', '\\', '\0',
                    ][rng.random_range(0..14)],
                };
                match rng.random_range(0..3) {
                    0 => s.insert(i, c),
                    1 if i < s.len() => {
                        let j = char_boundary(&s, i + 1);
                        s.replace_range(i..j, &c.to_string());
                    }
                    _ if i < s.len() => {
                        let j = char_boundary(&s, i + 1);
                        s.replace_range(i..j, "");
                    }
                    _ => {}
                }
            }
            s
        }
        12..14 => {
            // Deep nesting: wrapped values or unclosed openers.
            let depth = [10, 100, 130, 1000, 10_000, 100_000][rng.random_range(0..6)];
            let (open, close) = match (syntax, rng.random_range(0..2)) {
                (Syntax::Ron, 0) => ("(", ")"),
                (Syntax::Ron, _) => ("[", "]"),
                (Syntax::Json, 0) => ("[", "]"),
                (Syntax::Json, _) => ("{\"a\":", "}"),
                (Syntax::Xml, 0) => ("<a>", "</a>"),
                (Syntax::Xml, _) => ("<link name=\"n\">", "</link>"),
            };
            let i = char_boundary(t, rng.random_range(0..=t.len()));
            let closed = rng.random_bool(0.5);
            let mut s = String::with_capacity(t.len() + depth * (open.len() + close.len()));
            s.push_str(&t[..i]);
            s.push_str(&open.repeat(depth));
            if closed {
                s.push_str(&close.repeat(depth));
            }
            s.push_str(&t[i..]);
            s
        }
        14..16 => {
            // Identifiers swapped with another of the file's or a keyword.
            let idents = ident_spans(t);
            if idents.is_empty() {
                return t.to_string();
            }
            let (a, b) = idents[rng.random_range(0..idents.len())];
            let new = if rng.random_bool(0.5) {
                let (c, d) = idents[rng.random_range(0..idents.len())];
                t[c..d].to_string()
            } else {
                WORDS[rng.random_range(0..WORDS.len())].to_string()
            };
            splice(t, a, b, &new)
        }
        16 => {
            // String contents replaced.
            let strings = string_spans(t);
            if strings.is_empty() {
                return t.to_string();
            }
            let (a, b) = strings[rng.random_range(0..strings.len())];
            let new = match rng.random_range(0..5) {
                0 => String::new(),
                1 => "x".repeat(rng.random_range(1..100_000)),
                2 => "\\u0000\\n\\\"é🙂".to_string(),
                3 => "../../../../etc/passwd".to_string(),
                _ => {
                    let (c, d) = strings[rng.random_range(0..strings.len())];
                    t[c..d].to_string()
                }
            };
            splice(t, a, b, &new)
        }
        17 => {
            // A slice duplicated.
            let i = char_boundary(t, rng.random_range(0..=t.len()));
            let j = char_boundary(t, (i + rng.random_range(0..200)).min(t.len()));
            let k = char_boundary(t, rng.random_range(0..=t.len()));
            splice(t, k, k, &t[i..j])
        }
        _ => {
            // A slice deleted.
            let i = char_boundary(t, rng.random_range(0..=t.len()));
            let j = char_boundary(t, (i + rng.random_range(0..200)).min(t.len()));
            splice(t, i, j, "")
        }
    }
}

fn splice(t: &str, a: usize, b: usize, new: &str) -> String {
    let mut s = String::with_capacity(t.len() + new.len());
    s.push_str(&t[..a]);
    s.push_str(new);
    s.push_str(&t[b..]);
    s
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// Spans of numbers that are not part of an identifier.
fn number_spans(t: &str) -> Vec<(usize, usize)> {
    let b = t.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start_ok = i == 0 || !(is_ident(b[i - 1]) || b[i - 1] == b'.');
        let digit_at = |k: usize| k < b.len() && b[k].is_ascii_digit();
        if start_ok && (digit_at(i) || (b[i] == b'-' && digit_at(i + 1))) {
            let a = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut k = i + 1;
                if k < b.len() && (b[k] == b'+' || b[k] == b'-') {
                    k += 1;
                }
                if digit_at(k) {
                    i = k;
                    while digit_at(i) {
                        i += 1;
                    }
                }
            }
            if i >= b.len() || !is_ident(b[i]) {
                out.push((a, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

/// Spans of identifiers (not starting with a digit).
fn ident_spans(t: &str) -> Vec<(usize, usize)> {
    let b = t.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if (b[i].is_ascii_alphabetic() || b[i] == b'_') && (i == 0 || !is_ident(b[i - 1])) {
            let a = i;
            while i < b.len() && is_ident(b[i]) {
                i += 1;
            }
            out.push((a, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Spans of string contents between double quotes (escapes honoured).
fn string_spans(t: &str) -> Vec<(usize, usize)> {
    let b = t.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'"' {
            let a = i + 1;
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            if i < b.len() {
                out.push((a, i));
            }
        }
        i += 1;
    }
    out
}

/// One whole field, picked at random: `key: value,` (RON, JSON) or `name="…"` or
/// `<element …>…</element>` (XML), so a mutation can drop or duplicate it. Linear in the
/// text's length (inputs can be a megabyte of nesting).
fn random_field(t: &str, syntax: Syntax, rng: &mut ChaCha8Rng) -> Option<(usize, usize)> {
    let b = t.as_bytes();
    if syntax == Syntax::Xml {
        let opens: Vec<usize> = t
            .match_indices('<')
            .map(|(i, _)| i)
            .filter(|&i| b.get(i + 1).is_some_and(|&c| c.is_ascii_alphabetic()))
            .collect();
        let attrs: Vec<usize> = t.match_indices("=\"").map(|(i, _)| i).collect();
        if rng.random_bool(0.5) && !opens.is_empty() {
            let i = opens[rng.random_range(0..opens.len())];
            let rest = &t[i + 1..];
            let name_len = rest
                .bytes()
                .take_while(|&c| is_ident(c) || c == b':')
                .count();
            let name = &rest[..name_len];
            let gt = rest.find('>')?;
            if rest[..gt].ends_with('/') {
                return Some((i, i + 1 + gt + 1));
            }
            let close = format!("</{name}>");
            return rest.find(&close).map(|c| (i, i + 1 + c + close.len()));
        }
        let i = *attrs.get(rng.random_range(0..attrs.len().max(1)))?;
        let key = b[..i].iter().rev().take_while(|&&c| is_ident(c)).count();
        if key == 0 {
            return None;
        }
        return t[i + 2..].find('"').map(|q| (i - key, i + 2 + q + 1));
    }
    let colons: Vec<usize> = t.match_indices(':').map(|(i, _)| i).collect();
    let i = *colons.get(rng.random_range(0..colons.len().max(1)))?;
    // The key before the colon: an identifier (RON) or a quoted string (JSON).
    let mut k = i;
    while k > 0 && b[k - 1] == b' ' {
        k -= 1;
    }
    let start = if k > 0 && b[k - 1] == b'"' {
        t[..k - 1].rfind('"')?
    } else {
        let n = b[..k].iter().rev().take_while(|&&c| is_ident(c)).count();
        if n == 0 {
            return None;
        }
        k - n
    };
    // The value: up to a comma or a closing bracket at depth 0.
    let mut depth = 0i32;
    let mut j = i + 1;
    let mut in_str = false;
    while j < b.len() {
        let c = b[j];
        if in_str {
            if c == b'\\' {
                j += 1;
            } else if c == b'"' {
                in_str = false;
            }
        } else {
            match c {
                b'"' => in_str = true,
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' if depth == 0 => break,
                b')' | b']' | b'}' => depth -= 1,
                b',' if depth == 0 => {
                    j += 1;
                    break;
                }
                _ => {}
            }
        }
        j += 1;
    }
    Some((start, j.min(b.len())))
}

/// Random tokens of the syntax: brackets, separators, words, numbers and strings.
fn token_soup(syntax: Syntax, rng: &mut ChaCha8Rng) -> String {
    let punct: &[&str] = match syntax {
        Syntax::Ron => &[
            "(", ")", "[", "]", ",", ":", " ", "\n", "//", "/*", "*/", "'", "r#\"",
        ],
        Syntax::Json => &["{", "}", "[", "]", ",", ":", " ", "\"", "\\"],
        Syntax::Xml => &[
            "<",
            ">",
            "/",
            "=",
            "\"",
            " ",
            "<?xml",
            "<!--",
            "-->",
            "<![CDATA[",
        ],
    };
    let n = rng.random_range(0..300);
    let mut s = String::new();
    for _ in 0..n {
        match rng.random_range(0..4) {
            0 | 1 => s.push_str(punct[rng.random_range(0..punct.len())]),
            2 => s.push_str(WORDS[rng.random_range(0..WORDS.len())]),
            _ => s.push_str(NUMBERS[rng.random_range(0..NUMBERS.len())]),
        }
    }
    s
}

// ----- runs -----

/// A violated case, reproducible from (loader, seed, case).
#[derive(Debug, Clone)]
pub struct Failure {
    pub case: u64,
    pub what: String,
    pub input: Vec<u8>,
}

/// What a run of one loader found.
#[derive(Debug, Clone)]
pub struct Report {
    pub loader: Loader,
    pub cases: u64,
    pub accepted: u64,
    pub rejected: u64,
    pub panics: u64,
    pub failures: Vec<Failure>,
    pub seconds: f64,
    pub slowest_case_seconds: f64,
    /// Which case that was (to look at its input with [`generate`]).
    pub slowest_case: u64,
}

/// Limits of a run.
#[derive(Debug, Clone)]
pub struct Limits {
    /// A case slower than this is a violation (a near-hang).
    pub case_time: Duration,
    /// A case still running after this aborts the process (a hang), after saving its input.
    pub hang_time: Duration,
    /// Where a hanging case's input is written.
    pub hang_dir: PathBuf,
}

/// Runs `cases` generated cases of `loader` in parallel; every 64th goes through a file.
pub fn run(loader: Loader, seed: u64, cases: u64, limits: &Limits, ctx: &Context) -> Report {
    let started = Instant::now();
    let accepted = AtomicU64::new(0);
    let rejected = AtomicU64::new(0);
    let slowest = Mutex::new((0.0f64, 0u64));
    let failures = Mutex::new(Vec::new());
    let watch = Watchdog::start(loader, limits);
    (0..cases).into_par_iter().for_each(|case| {
        let input = generate(loader, seed, case);
        let token = watch.begin(case, &input);
        let t = Instant::now();
        let outcome = check(loader, &input, case % 64 == 63, ctx);
        let dt = t.elapsed();
        watch.end(token);
        {
            let mut s = slowest.lock().unwrap_or_else(|e| e.into_inner());
            if dt.as_secs_f64() > s.0 {
                *s = (dt.as_secs_f64(), case);
            }
        }
        let outcome = match outcome {
            Outcome::Violation(v) => Outcome::Violation(v),
            _ if dt > limits.case_time => Outcome::Violation(format!(
                "took {:.2} s (limit {:.2} s)",
                dt.as_secs_f64(),
                limits.case_time.as_secs_f64()
            )),
            o => o,
        };
        match outcome {
            Outcome::Accepted => {
                accepted.fetch_add(1, Ordering::Relaxed);
            }
            Outcome::Rejected => {
                rejected.fetch_add(1, Ordering::Relaxed);
            }
            Outcome::Violation(what) => failures
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(Failure { case, what, input }),
        }
    });
    watch.stop();
    let mut failures = failures.into_inner().unwrap_or_else(|e| e.into_inner());
    failures.sort_by_key(|f| f.case);
    let slowest = slowest.into_inner().unwrap_or_else(|e| e.into_inner());
    Report {
        loader,
        cases,
        accepted: accepted.into_inner(),
        rejected: rejected.into_inner(),
        panics: failures
            .iter()
            .filter(|f| f.what.starts_with("panicked"))
            .count() as u64,
        failures,
        seconds: started.elapsed().as_secs_f64(),
        slowest_case_seconds: slowest.0,
        slowest_case: slowest.1,
    }
}

/// Checks every file of a regression directory (inputs that once failed): each must hold.
pub fn check_dir(loader: Loader, dir: &Path, ctx: &Context) -> Vec<(PathBuf, String)> {
    let mut bad = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return bad;
    };
    let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    paths.sort();
    for p in paths {
        let Ok(input) = std::fs::read(&p) else {
            continue;
        };
        for via_file in [false, true] {
            if let Outcome::Violation(v) = check(loader, &input, via_file, ctx) {
                bad.push((p.clone(), v));
            }
        }
    }
    bad
}

/// The cases in flight: (case, start, input) per slot.
type Slots = Arc<Mutex<Vec<Option<(u64, Instant, Arc<Vec<u8>>)>>>>;

/// Watches the cases in flight; one running past the hang time ends the process (a thread
/// cannot be stopped) after writing its input where it can be kept as a regression file.
struct Watchdog {
    slots: Slots,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Watchdog {
    fn start(loader: Loader, limits: &Limits) -> Watchdog {
        let slots: Slots = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (s, st, limit, dir) = (
            slots.clone(),
            stop.clone(),
            limits.hang_time,
            limits.hang_dir.clone(),
        );
        let thread = std::thread::spawn(move || {
            while !st.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(50));
                let slots = s.lock().unwrap_or_else(|e| e.into_inner());
                for (case, t, input) in slots.iter().flatten() {
                    if t.elapsed() > limit {
                        let path =
                            dir.join(format!("hang-{}-{case}.{}", loader.name(), loader.ext()));
                        let _ = std::fs::write(&path, &input[..]);
                        eprintln!(
                            "fuzz: {} case {case} has run for {:.1} s: a hang; input in {}",
                            loader.name(),
                            t.elapsed().as_secs_f64(),
                            path.display()
                        );
                        std::process::abort();
                    }
                }
            }
        });
        Watchdog {
            slots,
            stop,
            thread: Some(thread),
        }
    }

    fn begin(&self, case: u64, input: &[u8]) -> usize {
        let mut slots = self.slots.lock().unwrap_or_else(|e| e.into_inner());
        let entry = Some((case, Instant::now(), Arc::new(input.to_vec())));
        match slots.iter().position(Option::is_none) {
            Some(i) => {
                slots[i] = entry;
                i
            }
            None => {
                slots.push(entry);
                slots.len() - 1
            }
        }
    }

    fn end(&self, slot: usize) {
        let mut slots = self.slots.lock().unwrap_or_else(|e| e.into_inner());
        slots[slot] = None;
    }

    fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

thread_local! {
    /// Set while this thread runs a fuzz case: its panics are the fuzzer's to report.
    static IN_CASE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Silences the panic messages of fuzz cases (the fuzzer reports them itself); panics on
/// other threads, or outside cases, still print. Installed once per process.
fn install_quiet_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_CASE.with(|c| c.get()) {
                previous(info);
            }
        }));
    });
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchFuzzArgs {
    /// Cases per loader (`bench fuzz`).
    #[arg(long, default_value_t = 100_000)]
    pub cases: u64,
    /// Loaders to fuzz (default: all seven).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub loaders: Vec<Loader>,
    /// Seed of the generated cases.
    #[arg(long, default_value_t = 1)]
    pub fuzz_seed: u64,
    /// Run just this case (serially), to reproduce a failure reported by a run.
    #[arg(long)]
    pub only_case: Option<u64>,
    /// Directory for the inputs of failing cases (default: toc-studio-fuzz-failures in the
    /// temporary directory).
    #[arg(long)]
    pub failures_dir: Option<PathBuf>,
}

/// `bench fuzz`: cases, time and violations per loader; exit code 1 if any property fails.
pub fn bench_fuzz(a: &BenchFuzzArgs) -> anyhow::Result<()> {
    let tmp = tempdir_for_cases()?;
    let out_dir = a
        .failures_dir
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join("toc-studio-fuzz-failures"));
    std::fs::create_dir_all(&out_dir)?;
    let ctx = Context::new(&tmp)?;
    let limits = Limits {
        case_time: Duration::from_secs(10),
        hang_time: Duration::from_secs(60),
        hang_dir: out_dir.clone(),
    };
    let loaders = if a.loaders.is_empty() {
        Loader::ALL.to_vec()
    } else {
        a.loaders.clone()
    };
    println!(
        "{:<8} {:>8} {:>9} {:>9} {:>7} {:>10} {:>9} {:>12}",
        "loader",
        "cases",
        "accepted",
        "rejected",
        "panics",
        "violations",
        "seconds",
        "slowest (ms)"
    );
    if let Some(case) = a.only_case {
        for loader in loaders {
            let input = generate(loader, a.fuzz_seed, case);
            let t = Instant::now();
            let outcome = check(loader, &input, case % 64 == 63, &ctx);
            let path = out_dir.join(format!("{}-{case}.{}", loader.name(), loader.ext()));
            std::fs::write(&path, &input)?;
            println!(
                "{} case {case}: {} bytes, {:.1} ms: {outcome:?} (input: {})",
                loader.name(),
                input.len(),
                t.elapsed().as_secs_f64() * 1e3,
                path.display()
            );
        }
        let _ = std::fs::remove_dir_all(&tmp);
        return Ok(());
    }
    let mut total_failures = 0;
    for loader in loaders {
        let r = run(loader, a.fuzz_seed, a.cases, &limits, &ctx);
        println!(
            "{:<8} {:>8} {:>9} {:>9} {:>7} {:>10} {:>9.1} {:>12.1}",
            loader.name(),
            r.cases,
            r.accepted,
            r.rejected,
            r.panics,
            r.failures.len(),
            r.seconds,
            r.slowest_case_seconds * 1e3
        );
        if r.slowest_case_seconds > 0.5 {
            println!("  slowest: case {}", r.slowest_case);
        }
        for f in r.failures.iter().take(5) {
            let path = out_dir.join(format!("{}-{}.{}", loader.name(), f.case, loader.ext()));
            std::fs::write(&path, &f.input)?;
            println!("  case {}: {} (input: {})", f.case, f.what, path.display());
        }
        total_failures += r.failures.len();
    }
    let _ = std::fs::remove_dir_all(&tmp);
    if total_failures > 0 {
        anyhow::bail!("{total_failures} fuzz case(s) violated the property");
    }
    Ok(())
}

fn tempdir_for_cases() -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("toc-studio-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}
