//! The app's logic, free of any UI: the edited layouts (scene, undo history, selection), the
//! file operations, the background runs and heatmaps, and the message shown to the user.
//!
//! The UI reads this state and calls its methods; tests drive it directly.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use super::edits::{self, NewObject};
use super::engine::{
    HeatmapData, HeatmapEvent, HeatmapJob, HeatmapRequest, OptimizeResult, Progress, RunEvent,
    RunJob, RunRequest, SearchParams,
};
use super::history::History;
use crate::world::{Scene, SceneError};

/// The scene shipped as the default (also used when the file cannot be found).
pub const DEFAULT_SCENE_TEXT: &str = include_str!("../../scenes/bed_wall.ron");
/// Where the default scene lives in a checkout.
pub const DEFAULT_SCENE_PATH: &str = "scenes/bed_wall.ron";
/// The app's default heatmap cell size (m): coarse, so it is ready in seconds.
pub const DEFAULT_HEATMAP_RESOLUTION: f64 = 0.10;
/// Cell size (m) of the heatmap refreshed while the layout is dragged.
pub const LIVE_HEATMAP_RESOLUTION: f64 = 0.15;
/// Recent files kept.
pub const MAX_RECENT: usize = 8;

/// Search budgets offered in the run panel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Budget {
    /// Seconds: a first look while editing.
    Quick,
    /// The app's default: usually converges on the shipped scenes.
    Standard,
    /// The paper's settings (population 40, up to 1000 generations, 2 restarts).
    Paper,
}

impl Budget {
    pub const ALL: [Budget; 3] = [Budget::Quick, Budget::Standard, Budget::Paper];

    pub fn label(self) -> &'static str {
        match self {
            Budget::Quick => "Quick",
            Budget::Standard => "Standard",
            Budget::Paper => "Paper",
        }
    }

    pub fn params(self) -> SearchParams {
        let (population, max_iter, max_restarts) = match self {
            Budget::Quick => (12, 40, 0),
            Budget::Standard => (24, 150, 1),
            Budget::Paper => (40, 1000, 2),
        };
        SearchParams {
            population,
            max_iter,
            max_restarts,
            ..SearchParams::default()
        }
    }

    /// The budget whose settings `p` has (ignoring the seed and cardinality), if any.
    pub fn of(p: &SearchParams) -> Option<Budget> {
        Budget::ALL.into_iter().find(|b| {
            let q = b.params();
            q.population == p.population
                && q.max_iter == p.max_iter
                && q.max_restarts == p.max_restarts
                && q.tolfun == p.tolfun
                && q.tolx == p.tolx
        })
    }
}

pub use super::document::Document;

/// What is selected in the tree / viewport.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    Object(usize),
    Person,
    Room,
    Robot,
}

/// How important a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

/// The last thing the app told the user (status bar).
#[derive(Debug, Clone)]
pub struct Message {
    pub level: Level,
    pub text: String,
    pub at: Instant,
}

/// A finished run and what it was computed for.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub result: Box<OptimizeResult>,
    /// The document the run used; the result is stale once the document differs.
    pub document: Document,
    pub task: String,
}

/// A run in progress.
pub struct ActiveRun {
    pub job: RunJob,
    pub progress: Option<Progress>,
    pub started: Instant,
    pub document: Document,
    pub task: String,
    pub params: SearchParams,
    /// Started by live re-scoring after an edit (warm from the previous result); a newer
    /// edit cancels it.
    pub warm: bool,
}

/// The result re-scored in the edited layout, and which document that was.
#[derive(Debug, Clone)]
pub struct LiveOutcome {
    pub score: super::engine::LiveScore,
    pub document: Document,
}

/// A heatmap in progress.
pub struct ActiveHeatmap {
    pub job: HeatmapJob,
    pub done: usize,
    pub total: usize,
    pub document: Document,
    pub task: String,
}

/// A computed heatmap and what it was computed for.
#[derive(Debug, Clone)]
pub struct HeatmapOutcome {
    pub data: HeatmapData,
    pub document: Document,
    pub task: String,
}

/// One layout being edited (the app keeps up to two, A and B, to compare).
pub struct Layout {
    /// Unique for the process's lifetime (caches key on it).
    pub id: u64,
    pub label: String,
    pub doc: Document,
    pub path: Option<PathBuf>,
    /// The scene as last opened or saved (None: never saved).
    saved: Option<Scene>,
    pub history: History<Document>,
    pub selection: Option<Selection>,
    /// Increases with every change of `doc` (caches key on it).
    pub revision: u64,
    /// Increases whenever the result or the heatmap changes.
    pub output_revision: u64,
    pub run: Option<ActiveRun>,
    pub outcome: Option<RunOutcome>,
    pub heatmap_job: Option<ActiveHeatmap>,
    pub heatmap: Option<HeatmapOutcome>,
    /// Which result configuration the views focus on (0 = the first).
    pub shown_config: usize,
    /// Which goal's arm solution is drawn (None = the first goal each configuration reaches).
    pub shown_goal: Option<usize>,
    /// The revision last written to the recovery file (None: no recovery file).
    pub(crate) autosaved_revision: Option<u64>,
    /// The result re-scored in the current layout while it is edited.
    pub live: Option<LiveOutcome>,
    /// The re-scoring in progress (dropping it cancels it).
    pub live_job: Option<super::engine::RescoreJob>,
    /// The revision the full heatmap and the warm re-optimisation were last started for.
    released_revision: Option<u64>,
    /// Playing the shown configuration's arm motion.
    pub playback: Playback,
}

/// The ▶ Play state of a result's arm motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    pub playing: bool,
    /// Time along the shown configuration's motion (s); `None`: the arm at its goal pose.
    pub t: Option<f64>,
    /// Playback speed (1 = the motion's own timing).
    pub speed: f64,
    pub looping: bool,
}

impl Default for Playback {
    fn default() -> Self {
        Playback {
            playing: false,
            t: None,
            speed: 1.0,
            looping: true,
        }
    }
}

impl Layout {
    pub fn new(label: &str, scene: Scene, path: Option<PathBuf>) -> Layout {
        let saved = path.as_ref().map(|_| scene.clone());
        static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        Layout {
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            label: label.to_string(),
            doc: Document::new(scene),
            path,
            saved,
            history: History::default(),
            selection: None,
            revision: 0,
            output_revision: 0,
            run: None,
            outcome: None,
            heatmap_job: None,
            heatmap: None,
            shown_config: 0,
            shown_goal: None,
            autosaved_revision: None,
            live: None,
            live_job: None,
            released_revision: None,
            playback: Playback::default(),
        }
    }

    /// The shown configuration's arm motion, when the (fresh) result has one.
    pub fn shown_motion(&self) -> Option<&crate::motion::ConfigMotion> {
        if self.result_is_stale() {
            return None;
        }
        let o = self.outcome.as_ref()?;
        let shown = self
            .shown_config
            .min(o.result.configs.len().saturating_sub(1));
        o.result.motions.iter().find(|m| m.config == shown)
    }

    /// Advances the playback by `dt` seconds of wall time; true while it moves.
    pub fn tick_playback(&mut self, dt: f64) -> bool {
        let Some(duration) = self.shown_motion().map(|m| m.duration) else {
            self.playback.playing = false;
            return false;
        };
        let p = &mut self.playback;
        if !p.playing {
            return false;
        }
        let mut t = p.t.unwrap_or(0.0) + dt * p.speed;
        if t >= duration {
            if p.looping && duration > 0.0 {
                t %= duration;
            } else {
                t = duration;
                p.playing = false;
            }
        }
        p.t = Some(t);
        true
    }

    /// The live re-score of the result for the current layout, if it has arrived.
    pub fn live_score(&self) -> Option<&super::engine::LiveScore> {
        self.live
            .as_ref()
            .filter(|l| l.document == self.doc && self.result_is_stale())
            .map(|l| &l.score)
    }

    /// True when the scene differs from the file (or was never saved).
    pub fn is_dirty(&self) -> bool {
        self.saved.as_ref() != Some(&self.doc.file_scene())
    }

    /// "bed_wall.ron" or "untitled".
    pub fn file_name(&self) -> String {
        self.path
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "untitled".into())
    }

    /// The result exists but the layout was edited since the run.
    pub fn result_is_stale(&self) -> bool {
        self.outcome
            .as_ref()
            .is_some_and(|o| o.document != self.doc)
    }

    pub fn heatmap_is_stale(&self) -> bool {
        self.heatmap
            .as_ref()
            .is_some_and(|h| h.document != self.doc)
    }

    pub fn is_running(&self) -> bool {
        self.run.is_some()
    }

    fn replace_doc(&mut self, doc: Document) {
        self.doc = doc;
        self.revision += 1;
        if let Some(Selection::Object(i)) = self.selection
            && i >= self.doc.scene.objects.len()
        {
            self.selection = None;
        }
    }
}

/// Everything the app knows, minus the UI.
pub struct AppState {
    pub layouts: Vec<Layout>,
    pub active: usize,
    /// The task to optimise for (a shipped task name).
    pub task: String,
    pub params: SearchParams,
    pub heatmap_resolution: f64,
    pub message: Option<Message>,
    pub recent: Vec<PathBuf>,
    /// Layouts waiting to run after the current run ("Run A and B").
    run_queue: VecDeque<usize>,
    wake: Arc<dyn Fn() + Send + Sync>,
    /// The last "check for other sizes" of the shown result: one line per preset body.
    pub size_check: Option<Result<String, String>>,
    /// Recovery files (off unless enabled: see [`AppState::enable_autosave`]).
    pub autosave: Option<super::recovery::Autosave>,
    /// Live re-scoring: while the layout is edited, the result's configurations are scored
    /// again at once and a coarse heatmap follows; on release, the full heatmap and a warm
    /// re-optimisation.
    pub live: bool,
    /// Unsaved changes found at start-up, waiting for "Recover" or "Discard".
    pub recovery: Option<super::recovery::Recovery>,
    /// The survey and design windows and their background jobs.
    pub analysis: super::analysis_jobs::Analysis,
    /// Runs are path-aware: a goal counts only with an arm motion, and results carry motions.
    pub plan_paths: bool,
    /// A robot picked in the Robot panel, being loaded on a thread: its name and the scene's
    /// robot entry it gives (or why it cannot be used).
    pub robot_pick: Option<(
        String,
        std::sync::mpsc::Receiver<Result<crate::world::RobotPlacement, String>>,
    )>,
}

impl AppState {
    /// A state editing `scene` (from `path`, if it came from a file). `wake` is called from
    /// background threads when they have news (the UI passes its repaint request).
    pub fn new(scene: Scene, path: Option<PathBuf>, wake: Arc<dyn Fn() + Send + Sync>) -> Self {
        AppState {
            layouts: vec![Layout::new("A", scene, path)],
            active: 0,
            task: "shaving".into(),
            params: Budget::Standard.params(),
            heatmap_resolution: DEFAULT_HEATMAP_RESOLUTION,
            message: None,
            recent: Vec::new(),
            run_queue: VecDeque::new(),
            wake,
            size_check: None,
            autosave: None,
            recovery: None,
            live: true,
            analysis: Default::default(),
            plan_paths: false,
            robot_pick: None,
        }
    }

    /// Loads the robot of profile `name` on a thread; [`AppState::poll`] puts it in the
    /// scene (one undoable edit) when it is ready, so the UI never waits for its meshes.
    pub fn pick_robot(&mut self, name: &str) {
        let mut scene = self.scene().clone();
        let (tx, rx) = std::sync::mpsc::channel();
        let wake = self.wake.clone();
        let n = name.to_string();
        std::thread::spawn(move || {
            let r = crate::world::engine::put_robot(&mut scene, &n)
                .map(|_| scene.robot)
                .map_err(|e| e.to_string());
            let _ = tx.send(r);
            wake();
        });
        self.robot_pick = Some((name.to_string(), rx));
    }

    /// The picked robot once loaded: applied to the scene, or the reason it cannot be.
    fn poll_robot_pick(&mut self) -> bool {
        let Some((name, rx)) = &self.robot_pick else {
            return false;
        };
        let result = match rx.try_recv() {
            Ok(r) => r,
            Err(std::sync::mpsc::TryRecvError::Empty) => return false,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                Err("the loading thread stopped".to_string())
            }
        };
        let name = name.clone();
        self.robot_pick = None;
        match result {
            Ok(robot) => {
                self.edit(
                    &format!("Pick the robot {name}"),
                    Some("robot.profile"),
                    move |d| d.scene.robot = robot,
                );
            }
            Err(e) => self.error(format!("Cannot use the robot {name}: {e}")),
        }
        true
    }

    /// The repaint request background jobs call.
    pub(crate) fn wake_handle(&self) -> Arc<dyn Fn() + Send + Sync> {
        self.wake.clone()
    }

    /// Opens `path`, or the default scene (the built-in copy if the file is missing).
    pub fn startup(path: Option<&Path>, wake: Arc<dyn Fn() + Send + Sync>) -> Self {
        match path {
            Some(p) => match Scene::load(p) {
                Ok(scene) => {
                    let mut s = AppState::new(scene, Some(p.to_path_buf()), wake);
                    s.push_recent(p);
                    s.info(format!("Opened {}", p.display()));
                    s
                }
                Err(e) => {
                    let mut s = AppState::new(builtin_default_scene(), None, wake);
                    s.error(format!("Could not open the scene: {e}"));
                    s
                }
            },
            None => {
                let p = Path::new(DEFAULT_SCENE_PATH);
                if p.is_file() {
                    AppState::startup(Some(p), wake)
                } else {
                    let mut s = AppState::new(builtin_default_scene(), None, wake);
                    s.info(format!(
                        "{DEFAULT_SCENE_PATH} not found here; showing the built-in bed-and-wall scene"
                    ));
                    s
                }
            }
        }
    }

    // ----- layouts -----

    pub fn layout(&self) -> &Layout {
        &self.layouts[self.active]
    }

    pub fn layout_mut(&mut self) -> &mut Layout {
        &mut self.layouts[self.active]
    }

    pub fn doc(&self) -> &Document {
        &self.layout().doc
    }

    pub fn scene(&self) -> &Scene {
        &self.layout().doc.scene
    }

    pub fn set_active(&mut self, i: usize) {
        if i < self.layouts.len() {
            self.active = i;
        }
    }

    /// Makes layout B a copy of the active layout (unsaved) and switches to it.
    pub fn duplicate_as_b(&mut self) {
        let src = self.layout();
        let mut b = Layout::new("B", src.doc.scene.clone(), None);
        b.doc = src.doc.clone();
        if self.layouts.len() > 1 {
            self.layouts[1] = b;
        } else {
            self.layouts.push(b);
        }
        self.layouts[0].label = "A".into();
        self.active = 1;
        self.info("Layout B is a copy of A: edit it, then compare".to_string());
    }

    /// Opens a scene file as layout B (replacing any B) and switches to it.
    pub fn open_as_b(&mut self, path: &Path) -> Result<(), SceneError> {
        let scene = Scene::load(path).inspect_err(|e| self.error(format!("Open failed: {e}")))?;
        let b = Layout::new("B", scene, Some(path.to_path_buf()));
        if self.layouts.len() > 1 {
            self.remove_autosave(1);
            self.layouts[1] = b;
        } else {
            self.layouts.push(b);
        }
        self.active = 1;
        self.run_queue.retain(|&i| i == 0);
        self.push_recent(path);
        self.info(format!("Opened {} as layout B", path.display()));
        Ok(())
    }

    /// Removes layout B (its run is cancelled).
    pub fn close_b(&mut self) {
        if self.layouts.len() > 1 {
            self.remove_autosave(1);
            self.layouts.truncate(1);
            self.active = 0;
            self.run_queue.retain(|&i| i == 0);
        }
    }

    // ----- messages -----

    pub fn info(&mut self, text: String) {
        self.message = Some(Message {
            level: Level::Info,
            text,
            at: Instant::now(),
        });
    }

    pub fn warn(&mut self, text: String) {
        self.message = Some(Message {
            level: Level::Warning,
            text,
            at: Instant::now(),
        });
    }

    pub fn error(&mut self, text: String) {
        self.message = Some(Message {
            level: Level::Error,
            text,
            at: Instant::now(),
        });
    }

    // ----- editing -----

    /// File → Import room mesh…: a Mesh object reading `path` (relative to the scene's folder
    /// when the scene has been saved next to it), at the origin, its floor fitted. The room
    /// is made solid at once (a large scan takes a second or two); errors name the file.
    pub fn import_room_mesh(&mut self, path: &Path) -> bool {
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let file = match self.layout().path.as_ref().and_then(|p| {
            let dir = std::path::absolute(p).ok()?.parent()?.to_path_buf();
            abs.strip_prefix(&dir).ok().map(|r| r.display().to_string())
        }) {
            Some(rel) => rel,
            None => abs.display().to_string(),
        };
        let label = abs
            .file_name()
            .map_or("room".to_string(), |f| f.to_string_lossy().into_owned());
        let ok = self.edit(&format!("Import room mesh {label}"), None, |d| {
            let mut name = "room".to_string();
            while d.scene.objects.iter().any(|o| o.name == name) {
                name.push('_');
            }
            d.scene.objects.insert(
                0,
                crate::world::SceneObject {
                    name,
                    kind: crate::world::ObjectKind::Mesh {
                        file,
                        units: Default::default(),
                        up: Default::default(),
                        scale: 1.0,
                        floor: Default::default(),
                        exclude: Vec::new(),
                        seed: None,
                        voxel: crate::world::room::DEFAULT_VOXEL,
                        simplify: 0.0,
                        resolved: Some(abs.clone()),
                    },
                    pose: crate::world::FloorPose {
                        x: 0.0,
                        y: 0.0,
                        yaw_deg: 0.0,
                    },
                    control: crate::world::Control::Fixed,
                    placement: Default::default(),
                },
            );
        });
        if ok {
            self.info(format!(
                "Imported {label}: the room mesh is solid (hollow furniture and holes under 4 cm closed)"
            ));
        }
        ok
    }

    /// Applies an edit to a copy of the document; keeps it only if the scene still validates
    /// and instantiates, otherwise refuses with a message. `merge` groups continuous edits
    /// (a drag, a slider) into one undo step. Returns whether the edit was applied.
    pub fn edit(
        &mut self,
        label: &str,
        merge: Option<&str>,
        f: impl FnOnce(&mut Document),
    ) -> bool {
        let mut next = self.doc().clone();
        f(&mut next);
        if next == *self.doc() {
            return true;
        }
        if let Err(e) = check_document(&next) {
            self.error(format!("{label} refused: {e}"));
            return false;
        }
        let layout = self.layout_mut();
        let before = layout.doc.clone();
        layout.history.record(label, before, merge);
        layout.replace_doc(next);
        self.after_change(merge.is_some());
        true
    }

    /// Ends a continuous edit (pointer released).
    pub fn end_edit_group(&mut self) {
        for l in &mut self.layouts {
            l.history.end_group();
        }
        self.after_release(self.active);
    }

    /// Live re-scoring after the active layout changed: the result's configurations are
    /// scored in the new layout in the background (superseding any older re-scoring or warm
    /// run), and a coarse heatmap of the new layout follows. A one-off edit (not a drag or a
    /// slider) is released at once.
    fn after_change(&mut self, continuous: bool) {
        let i = self.active;
        if !self.live {
            return;
        }
        let wake = self.wake.clone();
        let l = &mut self.layouts[i];
        let Some(o) = &l.outcome else {
            return;
        };
        if o.document == l.doc {
            // Back where the run was made (an undo): the result is current again.
            l.live = None;
            l.live_job = None;
            return;
        }
        if l.run.as_ref().is_some_and(|r| r.warm) {
            l.run = None; // superseded: dropping cancels it
        }
        match super::engine::RescoreJob::spawn(
            l.doc.scene.clone(),
            l.path.clone(),
            o.task.clone(),
            l.doc.person_offset,
            o.result.configs.clone(),
            l.id,
            Box::new(move || wake()),
        ) {
            Ok(job) => l.live_job = Some(job),
            Err(e) => {
                self.error(format!("Live re-scoring failed: {e}"));
                return;
            }
        }
        // The heatmap of the edited layout, coarse while dragging (drawn when "Show" is on).
        let coarse = LIVE_HEATMAP_RESOLUTION.max(self.heatmap_resolution);
        self.restart_heatmap(i, coarse);
        if !continuous {
            self.after_release(i);
        }
    }

    /// After a drag or a slider is released: the full-resolution heatmap and a re-optimisation
    /// warm-started from the previous result.
    fn after_release(&mut self, i: usize) {
        if !self.live || i >= self.layouts.len() {
            return;
        }
        let l = &self.layouts[i];
        if !l.result_is_stale() || l.released_revision == Some(l.revision) {
            return;
        }
        self.layouts[i].released_revision = Some(self.layouts[i].revision);
        self.restart_heatmap(i, self.heatmap_resolution);
        if !self
            .layouts
            .iter()
            .any(|l| l.run.as_ref().is_some_and(|r| !r.warm))
        {
            for l in &mut self.layouts {
                if l.run.as_ref().is_some_and(|r| r.warm) {
                    l.run = None;
                }
            }
            self.start_warm_run(i);
        }
    }

    /// Replaces the layout's heatmap job by one at `resolution` (the old one is cancelled).
    fn restart_heatmap(&mut self, i: usize, resolution: f64) {
        if let Some(h) = self.layouts[i].heatmap_job.take() {
            h.job.cancel();
        }
        self.heatmap_for(i, resolution, true);
    }

    pub fn undo(&mut self) {
        let layout = self.layout_mut();
        let current = layout.doc.clone();
        match layout.history.undo(current) {
            Some((doc, label)) => {
                layout.replace_doc(doc);
                self.info(format!("Undid: {label}"));
                self.after_change(false);
            }
            None => self.info("Nothing to undo".into()),
        }
    }

    pub fn redo(&mut self) {
        let layout = self.layout_mut();
        let current = layout.doc.clone();
        match layout.history.redo(current) {
            Some((doc, label)) => {
                layout.replace_doc(doc);
                self.info(format!("Redid: {label}"));
                self.after_change(false);
            }
            None => self.info("Nothing to redo".into()),
        }
    }

    pub fn select(&mut self, s: Option<Selection>) {
        self.layout_mut().selection = s;
    }

    pub fn selection(&self) -> Option<Selection> {
        self.layout().selection
    }

    /// Adds a new object of the given kind at a free spot and selects it.
    pub fn add_object(&mut self, what: NewObject) -> bool {
        let obj = edits::new_object(self.scene(), what);
        let name = obj.name.clone();
        let ok = self.edit(&format!("Add {name}"), None, |d| d.scene.objects.push(obj));
        if ok {
            let i = self.scene().objects.len() - 1;
            self.select(Some(Selection::Object(i)));
            self.info(format!("Added {name}"));
        }
        ok
    }

    /// Deletes the selected object (refused if the person is on it).
    pub fn delete_selected(&mut self) -> bool {
        let Some(Selection::Object(i)) = self.selection() else {
            self.info("Select an object to delete".into());
            return false;
        };
        let name = self.scene().objects[i].name.clone();
        if self.scene().person.on == name {
            self.error(format!(
                "Delete refused: the person is on \"{name}\"; put them on another bed or wheelchair first"
            ));
            return false;
        }
        let ok = self.edit(&format!("Delete {name}"), None, |d| {
            d.scene.objects.remove(i);
        });
        if ok {
            self.select(None);
            self.info(format!("Deleted {name}"));
        }
        ok
    }

    // ----- files -----

    /// Starts a new, empty-room scene (a bed and a person) in the active layout.
    pub fn new_scene(&mut self) {
        let label = self.layout().label.clone();
        self.replace_layout(Layout::new(&label, edits::empty_scene(), None));
        self.info("New scene".into());
    }

    /// Opens a scene file into the active layout (the history starts afresh).
    pub fn open(&mut self, path: &Path) -> Result<(), SceneError> {
        match Scene::load(path) {
            Ok(scene) => {
                let label = self.layout().label.clone();
                self.replace_layout(Layout::new(&label, scene, Some(path.to_path_buf())));
                self.push_recent(path);
                self.info(format!("Opened {}", path.display()));
                Ok(())
            }
            Err(e) => {
                self.error(format!("Open failed: {e}"));
                Err(e)
            }
        }
    }

    fn replace_layout(&mut self, layout: Layout) {
        let i = self.active;
        // The user chose to leave these changes (the app asks first when there are any).
        self.remove_autosave(i);
        self.run_queue.retain(|&q| q != i);
        self.layouts[i] = layout;
    }

    /// Saves the active layout to its file; an error if it has none (use `save_as`).
    pub fn save(&mut self) -> Result<(), String> {
        match self.layout().path.clone() {
            Some(p) => self.save_as(&p),
            None => Err("this scene has no file yet; use Save As".into()),
        }
    }

    /// Saves atomically to `path` and makes it the layout's file.
    pub fn save_as(&mut self, path: &Path) -> Result<(), String> {
        let scene = self.doc().file_scene();
        match scene.save(path) {
            Ok(()) => {
                let i = self.active;
                self.remove_autosave(i);
                let layout = self.layout_mut();
                layout.path = Some(path.to_path_buf());
                layout.saved = Some(scene);
                self.remove_autosave(i);
                self.push_recent(path);
                self.info(format!("Saved {}", path.display()));
                Ok(())
            }
            Err(e) => {
                let msg = format!("Save failed: {e}");
                self.error(msg.clone());
                Err(msg)
            }
        }
    }

    pub fn any_dirty(&self) -> bool {
        self.layouts.iter().any(|l| l.is_dirty())
    }

    pub fn push_recent(&mut self, path: &Path) {
        let p = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.recent.retain(|r| r != &p);
        self.recent.insert(0, p);
        self.recent.truncate(MAX_RECENT);
    }

    // ----- runs -----

    /// Starts TOC on the active layout in the background.
    pub fn start_run(&mut self) -> bool {
        let i = self.active;
        self.start_run_for(i)
    }

    /// Runs every layout, one after another.
    pub fn start_run_all(&mut self) {
        self.run_queue = (0..self.layouts.len()).collect();
        self.run_next_queued();
    }

    fn run_next_queued(&mut self) {
        if self.layouts.iter().any(|l| l.is_running()) {
            return;
        }
        while let Some(i) = self.run_queue.pop_front() {
            if i < self.layouts.len() && self.start_run_for(i) {
                return;
            }
        }
    }

    fn start_run_for(&mut self, i: usize) -> bool {
        if self.layouts.iter().any(|l| l.is_running()) {
            self.warn("A run is already in progress; cancel it or wait".into());
            return false;
        }
        let task = self.task.clone();
        self.spawn_run(i, task, Vec::new())
    }

    /// Re-optimises layout `i` from its (stale) result's configurations, for the result's
    /// task; quietly (live re-scoring).
    fn start_warm_run(&mut self, i: usize) -> bool {
        let Some(o) = &self.layouts[i].outcome else {
            return false;
        };
        let warm = o.result.configs.clone();
        if warm.is_empty() {
            return false;
        }
        let task = o.task.clone();
        self.spawn_run(i, task, warm)
    }

    /// Starts TOC for `task` on layout `i`: the full search, or warm from `warm`.
    fn spawn_run(
        &mut self,
        i: usize,
        task: String,
        warm: Vec<super::engine::ConfigResult>,
    ) -> bool {
        let is_warm = !warm.is_empty();
        let layout = &self.layouts[i];
        let request = RunRequest {
            scene: layout.doc.scene.clone(),
            scene_path: layout.path.clone(),
            task: task.clone(),
            person_offset: layout.doc.person_offset,
            params: self.params.clone(),
            warm,
            paths: self.plan_paths,
        };
        let wake = self.wake.clone();
        match RunJob::spawn(request, Box::new(move || wake())) {
            Ok(job) => {
                let label = layout.label.clone();
                let layout = &mut self.layouts[i];
                layout.run = Some(ActiveRun {
                    job,
                    progress: None,
                    started: Instant::now(),
                    document: layout.doc.clone(),
                    task: task.clone(),
                    params: self.params.clone(),
                    warm: is_warm,
                });
                if !is_warm {
                    self.info(format!("Running {task} on layout {label}…"));
                }
                true
            }
            Err(e) => {
                self.error(format!("Could not start the run: {e}"));
                false
            }
        }
    }

    /// Cancels every run (the job stops after its current generation).
    pub fn cancel_run(&mut self) {
        self.run_queue.clear();
        for l in &mut self.layouts {
            if let Some(r) = l.run.take() {
                r.job.cancel();
            }
        }
        self.info("Run cancelled".into());
    }

    pub fn any_running(&self) -> bool {
        self.layouts.iter().any(|l| l.is_running())
    }

    /// Drains the background jobs' channels without waiting (call once per frame).
    /// Returns true when something changed.
    pub fn poll(&mut self) -> bool {
        let mut changed = self.poll_robot_pick();
        let mut finished_any = false;
        let mut notes: Vec<(Level, String)> = Vec::new();
        for l in &mut self.layouts {
            if let Some(job) = &mut l.live_job
                && let Some(r) = job.poll()
            {
                l.live_job = None;
                changed = true;
                match r {
                    Ok(score) => {
                        l.live = Some(LiveOutcome {
                            score,
                            document: l.doc.clone(),
                        });
                        l.output_revision += 1;
                    }
                    Err(e) => notes.push((Level::Error, format!("Live re-scoring failed: {e}"))),
                }
            }
            if let Some(run) = &mut l.run {
                let mut finished = None;
                for e in run.job.poll() {
                    changed = true;
                    match e {
                        RunEvent::Progress(p) => run.progress = Some(p),
                        RunEvent::Finished(r) => finished = Some(r),
                    }
                }
                if let Some(r) = finished {
                    let run = l.run.take().expect("run is active");
                    finished_any = true;
                    match r {
                        Ok(result) => {
                            notes.push((
                                Level::Info,
                                format!(
                                    "Layout {}: {}{} done in {:.1} s: objective {:.3}, P_R {:.2}, {} configuration(s)",
                                    l.label,
                                    run.task,
                                    if run.warm { " (re-optimised from the last result)" } else { "" },
                                    result.seconds,
                                    result.objective,
                                    result.reachability,
                                    result.configs.len()
                                ),
                            ));
                            l.outcome = Some(RunOutcome {
                                result,
                                document: run.document,
                                task: run.task,
                            });
                            l.shown_config = 0;
                            l.shown_goal = None;
                            l.playback = Playback::default();
                            l.live = None;
                            l.output_revision += 1;
                        }
                        Err(e) => notes.push((Level::Error, format!("Run failed: {e}"))),
                    }
                }
            }
            if let Some(h) = &mut l.heatmap_job {
                let mut finished = None;
                for e in h.job.poll() {
                    changed = true;
                    match e {
                        HeatmapEvent::Progress(d, t) => {
                            h.done = d;
                            h.total = t;
                        }
                        HeatmapEvent::Finished(r) => finished = Some(r),
                    }
                }
                if let Some(r) = finished {
                    let job = l.heatmap_job.take().expect("heatmap is active");
                    match r {
                        Ok(data) => {
                            notes.push((Level::Info, format!("Layout {}: heatmap ready", l.label)));
                            l.heatmap = Some(HeatmapOutcome {
                                data,
                                document: job.document,
                                task: job.task,
                            });
                            l.output_revision += 1;
                        }
                        Err(e) => notes.push((Level::Error, format!("Heatmap failed: {e}"))),
                    }
                }
            }
        }
        for (level, text) in notes {
            match level {
                Level::Error => self.error(text),
                Level::Warning => self.warn(text),
                Level::Info => self.info(text),
            }
        }
        if finished_any {
            self.run_next_queued();
        }
        changed |= self.analysis.poll();
        changed
    }

    /// Shows a result (e.g. from `toc-studio optimize`) on the active layout, as if it had
    /// just been computed for the current document.
    pub fn show_result(&mut self, result: OptimizeResult) {
        let task = result.task.clone();
        if super::engine::all_task_names().contains(&task) {
            self.task = task.clone();
        }
        let l = self.layout_mut();
        l.outcome = Some(RunOutcome {
            result: Box::new(result),
            document: l.doc.clone(),
            task,
        });
        l.shown_config = 0;
        l.shown_goal = None;
        l.playback = Playback::default();
        l.output_revision += 1;
    }

    /// Reads a result JSON file (what `optimize` prints and "Export result" writes).
    pub fn load_result_json(&mut self, path: &Path) -> Result<(), String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let result = OptimizeResult::from_json_str(&text, &path.display().to_string())
            .map_err(|e| e.to_string())?;
        self.show_result(result);
        self.info(format!("Loaded the result {}", path.display()));
        Ok(())
    }

    // ----- heatmaps -----

    /// Computes the base-pose heatmap of the active layout in the background, at the best
    /// configuration's torso and DoF values when a fresh result exists, else at the defaults.
    pub fn start_heatmap(&mut self) -> bool {
        self.heatmap_for(self.active, self.heatmap_resolution, false)
    }

    /// [`AppState::start_heatmap`] for layout `i` at `resolution`; `live` = for live
    /// re-scoring: no message, and the torso and DoF of the result even when the layout was
    /// edited since.
    fn heatmap_for(&mut self, i: usize, resolution: f64, live: bool) -> bool {
        let layout = &self.layouts[i];
        if layout.heatmap_job.is_some() {
            return false;
        }
        let scene = &layout.doc.scene;
        let specs = scene.controllable_dofs();
        let (torso, dofs) = match layout
            .outcome
            .as_ref()
            .filter(|_| live || !layout.result_is_stale())
        {
            Some(o) if !o.result.configs.is_empty() => {
                let c = &o.result.configs[layout.shown_config.min(o.result.configs.len() - 1)];
                (
                    c.torso,
                    specs
                        .iter()
                        .map(|d| c.dofs.get(&d.name).copied().unwrap_or(d.default))
                        .collect(),
                )
            }
            _ => (
                0.5 * (scene.robot.torso[0] + scene.robot.torso[1]),
                specs.iter().map(|d| d.default).collect(),
            ),
        };
        let request = HeatmapRequest {
            scene: scene.clone(),
            scene_path: layout.path.clone(),
            task: self.task.clone(),
            person_offset: layout.doc.person_offset,
            resolution,
            torso,
            dofs,
        };
        let wake = self.wake.clone();
        match HeatmapJob::spawn(request, layout.id, Box::new(move || wake())) {
            Ok(job) => {
                let layout = &mut self.layouts[i];
                layout.heatmap_job = Some(ActiveHeatmap {
                    job,
                    done: 0,
                    total: 0,
                    document: layout.doc.clone(),
                    task: self.task.clone(),
                });
                if !live {
                    self.info(format!(
                        "Computing the heatmap ({:.0} cm cells)…",
                        resolution * 100.0
                    ));
                }
                true
            }
            Err(e) => {
                self.error(format!("Could not start the heatmap: {e}"));
                false
            }
        }
    }

    pub fn clear_heatmap(&mut self) {
        let l = self.layout_mut();
        if let Some(h) = l.heatmap_job.take() {
            h.job.cancel();
        }
        l.heatmap = None;
        l.output_revision += 1;
    }
}

/// The default scene from the copy built into the binary.
pub fn builtin_default_scene() -> Scene {
    // The embedded file is part of the build and covered by tests; a failure is a build bug.
    Scene::from_ron_str(DEFAULT_SCENE_TEXT, DEFAULT_SCENE_PATH)
        .unwrap_or_else(|_| edits::empty_scene())
}

/// A document is acceptable when its scene validates and instantiates at the shown state.
pub fn check_document(doc: &Document) -> Result<(), String> {
    doc.scene.validate().map_err(|e| e.to_string())?;
    if !(doc.person_offset.is_finite() && doc.view_neck_yaw.is_finite()) {
        return Err("the person's offset and neck yaw must be finite".into());
    }
    let mut state = doc.scene.default_state();
    state.person_offset = doc.person_offset;
    state.neck_yaw = doc.view_neck_yaw;
    doc.scene.instantiate(&state).map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::edits::NewObject;
    use glam::DVec2;

    fn state() -> AppState {
        AppState::new(builtin_default_scene(), None, Arc::new(|| {}))
    }

    #[test]
    fn invalid_edits_are_refused_and_leave_no_undo_step() {
        let mut s = state();
        let before = s.doc().clone();
        // A negative wall length fails validation.
        assert!(!s.edit("Shrink", None, |d| {
            if let crate::world::ObjectKind::Wall { length, .. } = &mut d.scene.objects[0].kind {
                *length = -1.0;
            }
        }));
        assert_eq!(s.doc(), &before);
        assert!(!s.layout().history.can_undo());
        assert_eq!(s.message.as_ref().map(|m| m.level), Some(Level::Error));
        // The person's support cannot be deleted.
        s.select(Some(Selection::Object(1)));
        assert!(!s.delete_selected());
        assert_eq!(s.scene().objects.len(), 2);
    }

    #[test]
    fn dirty_follows_the_saved_scene_through_undo_and_redo() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.ron");
        let mut s = state();
        assert!(s.layout().is_dirty(), "never saved");
        s.save_as(&p).unwrap();
        assert!(!s.layout().is_dirty());
        assert!(s.add_object(NewObject::Box));
        assert!(s.layout().is_dirty());
        assert_eq!(s.selection(), Some(Selection::Object(2)));
        s.undo();
        assert!(!s.layout().is_dirty());
        // The selection pointed at the removed object: it is cleared.
        assert_eq!(s.selection(), None);
        s.redo();
        assert!(s.layout().is_dirty());
        assert_eq!(s.scene().objects.len(), 3);
    }

    #[test]
    fn person_slider_edits_merge_into_one_undo_step() {
        let mut s = state();
        for k in 1..=10 {
            s.edit("Set offset", Some("person.dx"), |d| {
                d.person_offset.x = 0.01 * k as f64
            });
        }
        s.end_edit_group();
        assert_eq!(s.layout().history.undo_len(), 1);
        s.undo();
        assert_eq!(s.doc().person_offset.x, 0.0);
    }

    #[test]
    fn the_person_offset_survives_save_and_open() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.ron");
        let mut s = state();
        s.save_as(&p).unwrap();
        let untouched = std::fs::read_to_string(&p).unwrap();
        assert!(!untouched.contains("offset: Some"), "{untouched}");
        s.edit("Set offset", None, |d| {
            d.person_offset = DVec2::new(0.04, -0.02)
        });
        assert!(
            s.layout().is_dirty(),
            "an offset change is a change of the file"
        );
        s.save().unwrap();
        assert!(!s.layout().is_dirty());
        let mut t = state();
        t.open(&p).unwrap();
        assert_eq!(t.doc().person_offset, DVec2::new(0.04, -0.02));
        assert!(!t.layout().is_dirty());
        // Back to where the file started: saving writes the original bytes again.
        s.edit("Set offset", None, |d| d.person_offset = DVec2::ZERO);
        s.save().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), untouched);
    }

    #[test]
    fn a_result_goes_stale_on_edit_and_fresh_again_on_undo() {
        let mut s = state();
        let r: OptimizeResult = serde_json::from_str(
            r#"{"task":"shaving","scene":"bed_wall","seed":1,"person_offset":[0.0,0.0],
                "configs":[],"objective":0.0,"reachability":0.0,"manipulability":0.0,
                "evaluations":0,"seconds":0.0,"by_cardinality":[]}"#,
        )
        .unwrap();
        s.show_result(r);
        assert!(!s.layout().result_is_stale());
        s.edit("Move", None, |d| d.scene.objects[1].pose.x = 0.5);
        assert!(s.layout().result_is_stale());
        s.undo();
        assert!(!s.layout().result_is_stale());
    }

    #[test]
    fn layout_b_is_an_independent_copy() {
        let mut s = state();
        s.duplicate_as_b();
        assert_eq!((s.layouts.len(), s.active), (2, 1));
        s.select(Some(Selection::Object(0)));
        assert!(s.delete_selected());
        assert_eq!(s.layouts[1].doc.scene.objects.len(), 1);
        assert_eq!(s.layouts[0].doc.scene.objects.len(), 2);
        assert_ne!(s.layouts[0].id, s.layouts[1].id);
        s.close_b();
        assert_eq!((s.layouts.len(), s.active), (1, 0));
    }
}
