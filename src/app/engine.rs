//! The app's window onto the TOC engine: task goals, background optimisation runs
//! (`toc::job::spawn`) and background heatmaps (`eval::heatmap::base_heatmap`).
//!
//! The GUI thread never waits here: building the scoring problem (robot model, collision
//! worlds) happens on a setup thread too, and every result comes back over a channel that
//! the UI drains with `try_recv` once per frame.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, OnceLock};

use glam::DVec2;

use crate::eval::heatmap::{HeatmapSpec, base_heatmap};
use crate::task::Task;
use crate::toc::job::{JobEvent, JobHandle, spawn_job};
use crate::toc::{Problem, ScoringParams};
use crate::world::Engine;
use crate::world::Scene;

pub use crate::toc::search::{ConfigResult, OptimizeResult, Progress, SearchParams};

/// Work for the live worker.
type Work = Box<dyn FnOnce() + Send>;

/// The one background worker of live editing: a thread that lives as long as the app, with a
/// latest-request slot per kind of work and layout (re-scoring first, then heatmaps). A new
/// request replaces the one waiting in its slot (its handle was dropped: nobody waits for it);
/// the running one stops at its next check of its cancel flag, which dropping its handle sets.
/// So a drag starts no thread per edit, and the worker always works on the newest layout.
struct LiveWorker {
    /// (kind, layout key, work), oldest first.
    slots: Mutex<Vec<(usize, u64, Work)>>,
    ready: std::sync::Condvar,
}

/// Kinds of live work, in the order the worker takes them.
const RESCORE: usize = 0;
const HEATMAP: usize = 1;

impl LiveWorker {
    fn get() -> Result<&'static LiveWorker, String> {
        static WORKER: OnceLock<Result<&'static LiveWorker, String>> = OnceLock::new();
        WORKER
            .get_or_init(|| {
                let w: &'static LiveWorker = Box::leak(Box::new(LiveWorker {
                    slots: Mutex::new(Vec::new()),
                    ready: std::sync::Condvar::new(),
                }));
                std::thread::Builder::new()
                    .name("toc-live".into())
                    .spawn(move || w.run())
                    .map(|_| w)
                    .map_err(|e| format!("cannot start the live worker: {e}"))
            })
            .clone()
    }

    /// Puts `work` in the slot of (`kind`, `key`), replacing what waits there.
    fn submit(&self, kind: usize, key: u64, work: Work) {
        if let Ok(mut s) = self.slots.lock() {
            match s.iter_mut().find(|(k, l, _)| *k == kind && *l == key) {
                Some(slot) => slot.2 = work,
                None => s.push((kind, key, work)),
            }
            self.ready.notify_one();
        }
    }

    fn run(&self) {
        loop {
            let work = {
                let Ok(mut s) = self.slots.lock() else {
                    return;
                };
                loop {
                    let next = (RESCORE..=HEATMAP)
                        .find_map(|kind| s.iter().position(|(k, _, _)| *k == kind));
                    if let Some(i) = next {
                        break s.remove(i).2;
                    }
                    s = match self.ready.wait(s) {
                        Ok(s) => s,
                        Err(_) => return,
                    };
                }
            };
            // A panic in one request must not end live editing for the session.
            let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
        }
    }
}

/// The names of the shipped tasks.
pub fn task_names() -> Vec<String> {
    crate::task::builtin_names()
        .into_iter()
        .map(str::to_string)
        .collect()
}

/// The shipped tasks the app offers: the paper's nine, then those beyond it (goals with
/// freedom, strokes).
pub fn all_task_names() -> Vec<String> {
    crate::task::builtin_names()
        .into_iter()
        .chain(crate::task::extra_names())
        .map(str::to_string)
        .collect()
}

/// A shipped task, for drawing its goals and strokes.
pub fn task_model(task: &str) -> Result<Arc<Task>, String> {
    Task::builtin(task).map(Arc::new).map_err(|e| e.to_string())
}

/// The scoring engine for a scene's robot: the shipped PR2 (built once) or its URDF.
pub(crate) fn engine_for(
    scene: &Scene,
    scene_path: Option<&PathBuf>,
) -> Result<Arc<Engine>, String> {
    static PR2: OnceLock<Result<Arc<Engine>, String>> = OnceLock::new();
    if scene.robot.profile.is_none() && scene.robot.urdf.is_none() {
        return PR2
            .get_or_init(|| Engine::pr2().map(Arc::new).map_err(|e| e.to_string()))
            .clone();
    }
    Engine::for_scene(scene, scene_path.map(PathBuf::as_path))
        .map(Arc::new)
        .map_err(|e| e.to_string())
}

pub(crate) fn problem(
    scene: &Scene,
    scene_path: Option<&PathBuf>,
    task: &str,
    person_offset: DVec2,
) -> Result<Problem, String> {
    let engine = engine_for(scene, scene_path)?;
    let task = Task::builtin(task).map_err(|e| e.to_string())?;
    Problem::new(
        engine,
        scene.clone(),
        task,
        person_offset,
        ScoringParams::default(),
    )
    .map_err(|e| e.to_string())
}

/// What to optimise.
#[derive(Debug, Clone)]
pub struct RunRequest {
    pub scene: Scene,
    /// The scene file (resolves a relative robot URDF path); None for an unsaved scene.
    pub scene_path: Option<PathBuf>,
    pub task: String,
    pub person_offset: DVec2,
    pub params: SearchParams,
    /// Start from these configurations (a previous result) instead of the full search.
    pub warm: Vec<ConfigResult>,
    /// Path-aware: goals count only with an arm motion, and the result carries the motions.
    pub paths: bool,
}

/// What a run reports.
#[derive(Debug, Clone)]
pub enum RunEvent {
    Progress(Progress),
    Finished(Result<Box<OptimizeResult>, String>),
}

/// A background optimisation. Dropping it cancels the run.
pub struct RunJob {
    /// The job, once the setup thread has built the problem and started it.
    setup: Receiver<Result<JobHandle, String>>,
    job: Option<JobHandle>,
    cancelled: Arc<AtomicBool>,
    done: bool,
}

impl RunJob {
    /// Starts the run: a setup thread builds the scoring problem, then `toc::job::spawn`
    /// runs the search on its own thread. `wake` is called after every event.
    pub fn spawn(request: RunRequest, wake: Box<dyn Fn() + Send + Sync>) -> Result<RunJob, String> {
        let (tx, rx) = sync_channel(1);
        let cancelled = Arc::new(AtomicBool::new(false));
        let flag = cancelled.clone();
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::from(wake);
        std::thread::Builder::new()
            .name("toc-setup".into())
            .spawn(move || {
                let handle = problem(
                    &request.scene,
                    request.scene_path.as_ref(),
                    &request.task,
                    request.person_offset,
                )
                .and_then(|p| {
                    let w = wake.clone();
                    let warm = request.warm.iter().map(|c| c.to_config(&p)).collect();
                    let paths = request.paths.then(|| crate::motion::MotionParams {
                        seed: request.params.seed,
                        ..Default::default()
                    });
                    spawn_job(
                        Arc::new(p),
                        request.params,
                        warm,
                        paths,
                        Box::new(move || w()),
                    )
                    .map_err(|e| format!("cannot start the search thread: {e}"))
                });
                if let Ok(h) = &handle
                    && flag.load(Ordering::Relaxed)
                {
                    h.cancel();
                }
                let _ = tx.send(handle);
                wake();
            })
            .map_err(|e| format!("cannot start a thread: {e}"))?;
        Ok(RunJob {
            setup: rx,
            job: None,
            cancelled,
            done: false,
        })
    }

    /// Every event that has arrived, without waiting.
    pub fn poll(&mut self) -> Vec<RunEvent> {
        if self.done {
            return Vec::new();
        }
        if self.job.is_none() {
            match self.setup.try_recv() {
                Ok(Ok(h)) => self.job = Some(h),
                Ok(Err(e)) => {
                    self.done = true;
                    return vec![RunEvent::Finished(Err(e))];
                }
                Err(TryRecvError::Empty) => return Vec::new(),
                Err(TryRecvError::Disconnected) => {
                    self.done = true;
                    return vec![RunEvent::Finished(
                        Err("the run's setup thread died".into()),
                    )];
                }
            }
        }
        let Some(job) = &self.job else {
            return Vec::new();
        };
        let mut out = Vec::new();
        loop {
            match job.events.try_recv() {
                Ok(JobEvent::Progress(p)) => out.push(RunEvent::Progress(p)),
                Ok(JobEvent::Finished(r)) => {
                    self.done = true;
                    out.push(RunEvent::Finished(r));
                    break;
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    self.done = true;
                    out.push(RunEvent::Finished(Err("the search thread died".into())));
                    break;
                }
            }
        }
        out
    }

    /// Asks the search to stop after its current generation.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
        if let Some(j) = &self.job {
            j.cancel();
        }
    }
}

/// The current result's configurations scored again in an edited layout (live re-scoring).
#[derive(Debug, Clone, PartialEq)]
pub struct LiveScore {
    /// Per configuration, the goals it reaches collision-free in the edited layout.
    pub reached: Vec<Vec<usize>>,
    pub reachability: f64,
    pub manipulability: f64,
    /// From the request to the answer (s).
    pub seconds: f64,
}

/// A background re-scoring of a result in an edited layout, on the live worker (`key`: the
/// layout's id). Dropping it cancels it: a newer edit supersedes it.
pub struct RescoreJob {
    rx: Receiver<Result<LiveScore, String>>,
    cancel: Arc<AtomicBool>,
}

impl LiveScore {
    pub fn score_ms(&self) -> f64 {
        self.seconds * 1e3
    }
}

impl RescoreJob {
    pub fn spawn(
        scene: Scene,
        scene_path: Option<PathBuf>,
        task: String,
        person_offset: DVec2,
        configs: Vec<ConfigResult>,
        key: u64,
        wake: Box<dyn Fn() + Send + Sync>,
    ) -> Result<RescoreJob, String> {
        let (tx, rx) = sync_channel(1);
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        let started = std::time::Instant::now();
        let worker = LiveWorker::get()?;
        worker.submit(
            RESCORE,
            key,
            Box::new(move || {
                if flag.load(Ordering::Relaxed) {
                    return;
                }
                let result = (|| {
                    let p = problem(&scene, scene_path.as_ref(), &task, person_offset)?;
                    let mut scores = Vec::new();
                    for c in &configs {
                        if flag.load(Ordering::Relaxed) {
                            return Err("superseded".to_string());
                        }
                        scores.push(p.score_config(&c.to_config(&p)));
                    }
                    let set = p.score_set(&scores);
                    Ok(LiveScore {
                        reached: scores
                            .iter()
                            .map(|s| (0..s.reached.len()).filter(|&k| s.reached[k]).collect())
                            .collect(),
                        reachability: set.reachability,
                        manipulability: set.manipulability,
                        seconds: started.elapsed().as_secs_f64(),
                    })
                })();
                if !flag.load(Ordering::Relaxed) {
                    let _ = tx.send(result);
                    wake();
                }
            }),
        );
        Ok(RescoreJob { rx, cancel })
    }

    /// The answer, once it has arrived.
    pub fn poll(&mut self) -> Option<Result<LiveScore, String>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err("the re-scoring thread died".into())),
        }
    }
}

impl Drop for RescoreJob {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

/// What a heatmap covers.
#[derive(Debug, Clone)]
pub struct HeatmapRequest {
    pub scene: Scene,
    pub scene_path: Option<PathBuf>,
    pub task: String,
    pub person_offset: DVec2,
    /// Cell size (m).
    pub resolution: f64,
    pub torso: f64,
    /// Controllable DoF values, in `scene.controllable_dofs()` order and units.
    pub dofs: Vec<f64>,
}

/// A finished heatmap over floor cells (`[j * nx + i]`, x fastest), best over 8 yaws: the
/// TOC score and the fraction of goals reached. NaN where the base collides at every yaw.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapData {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    /// TOC score of the single configuration (≥ 1: every goal reached).
    pub score: Vec<f64>,
    /// Largest TOC score the map can show (the colour scale's top).
    pub score_max: f64,
    /// Fraction of goals with a collision-free IK solution.
    pub reach: Vec<f64>,
    /// The base collides at every yaw (drawn apart from cells that reach nothing).
    pub blocked: Vec<bool>,
}

pub enum HeatmapEvent {
    /// Rows done, rows in total.
    Progress(usize, usize),
    Finished(Result<HeatmapData, String>),
}

/// A background heatmap computation. Dropping it cancels it.
pub struct HeatmapJob {
    events: Receiver<HeatmapEvent>,
    cancel: Arc<AtomicBool>,
}

impl HeatmapJob {
    /// Queues the heatmap on the live worker; `key` (the layout's id) names its slot.
    pub fn spawn(
        request: HeatmapRequest,
        key: u64,
        wake: Box<dyn Fn() + Send + Sync>,
    ) -> Result<HeatmapJob, String> {
        let (tx, rx) = sync_channel(64);
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        let worker = LiveWorker::get()?;
        worker.submit(
            HEATMAP,
            key,
            Box::new(move || {
                if flag.load(Ordering::Relaxed) {
                    return;
                }
                let result = problem(
                    &request.scene,
                    request.scene_path.as_ref(),
                    &request.task,
                    request.person_offset,
                )
                .and_then(|p| {
                    // Problem DoF bounds may be narrowed by the task; keep values inside.
                    let dofs: Vec<f64> = p
                        .dofs
                        .iter()
                        .zip(&request.dofs)
                        .map(|(d, v)| v.clamp(d.min, d.max))
                        .collect();
                    let spec = HeatmapSpec {
                        resolution: request.resolution,
                        yaw_step_deg: 45.0,
                        torso: request.torso,
                        dofs,
                        x: None,
                        y: None,
                    };
                    let progress_tx = Mutex::new(tx.clone());
                    let wake_ref = &wake;
                    base_heatmap(&p, &spec, &flag, &move |done, total| {
                        if let Ok(t) = progress_tx.lock() {
                            match t.try_send(HeatmapEvent::Progress(done, total)) {
                                Ok(())
                                | Err(TrySendError::Full(_))
                                | Err(TrySendError::Disconnected(_)) => {}
                            }
                        }
                        wake_ref();
                    })
                })
                .map(|h| {
                    let mask = |v: &[f64]| -> Vec<f64> {
                        v.iter()
                            .zip(&h.blocked)
                            .map(|(v, b)| if *b { f64::NAN } else { *v })
                            .collect()
                    };
                    HeatmapData {
                        x: h.x,
                        y: h.y,
                        nx: h.nx,
                        ny: h.ny,
                        score: mask(&h.values),
                        score_max: h.vmax,
                        reach: mask(&h.reach),
                        blocked: h.blocked.clone(),
                    }
                });
                let _ = tx.send(HeatmapEvent::Finished(result));
                wake();
            }),
        );
        Ok(HeatmapJob { events: rx, cancel })
    }

    pub fn poll(&mut self) -> Vec<HeatmapEvent> {
        self.events.try_iter().collect()
    }

    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

impl Drop for HeatmapJob {
    fn drop(&mut self) {
        self.cancel();
    }
}

/// The result as pretty JSON (what "Export result JSON" writes).
pub fn result_json(result: &OptimizeResult) -> Result<String, String> {
    serde_json::to_string_pretty(result).map_err(|e| e.to_string())
}

/// How a result's configurations fare for every preset body in the same room: goals reached
/// per body (the clinician's "will this work for a smaller or taller resident?"). A few
/// milliseconds for the shipped robot, whose engine is built once.
pub fn check_sizes(
    scene: &Scene,
    scene_path: Option<&PathBuf>,
    task: &str,
    person_offset: DVec2,
    result: &OptimizeResult,
) -> Result<Vec<crate::toc::people::BodyScore>, String> {
    let p = problem(scene, scene_path, task, person_offset)?;
    let models: Vec<crate::world::BodyModel> = crate::world::BodyModel::PRESETS
        .iter()
        .map(|m| m.1)
        .collect();
    let bodies = crate::toc::people::Bodies::new(&p, &models).map_err(|e| e.to_string())?;
    let configs: Vec<_> = result.configs.iter().map(|c| c.to_config(&p)).collect();
    Ok(bodies.per_body(&configs))
}
