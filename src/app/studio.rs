//! The app's UI: menus and toolbar, scene tree, inspector, viewport(s), run and results
//! panel, status bar; keyboard shortcuts, the unsaved-changes guard and persistence.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use egui::{Color32, Key, KeyboardShortcut, Modifiers, RichText};

use super::draw::{self, DrawOptions, SceneView};
use super::edits::NewObject;
use super::engine;
use super::export;
use super::gpu::GpuContext;
use super::panels;
use super::run_panel::{self, RunAction};
use super::state::{AppState, Level, Selection};
use super::viewport::{self, ViewportState};
use crate::render::{CameraPreset, DrawList, OffscreenRenderer};
use crate::robot::{Robot, RobotModel};

/// Native file dialogs, behind a trait so tests never open one.
pub trait Dialogs {
    fn open_scene(&mut self) -> Option<PathBuf>;
    fn save_scene(&mut self, suggested: &str) -> Option<PathBuf>;
    fn save_png(&mut self, suggested: &str) -> Option<PathBuf>;
    fn save_json(&mut self, suggested: &str) -> Option<PathBuf>;
    fn open_json(&mut self) -> Option<PathBuf>;
    /// Where File → Share… writes the page (cancelled unless a desktop dialog answers).
    fn save_html(&mut self, _suggested: &str) -> Option<PathBuf> {
        None
    }
    /// File → Import room mesh… (cancelled unless a desktop dialog answers).
    fn open_mesh(&mut self) -> Option<PathBuf> {
        None
    }
}

/// No dialogs: every request is cancelled (tests, headless runs).
pub struct NoDialogs;

impl Dialogs for NoDialogs {
    fn open_scene(&mut self) -> Option<PathBuf> {
        None
    }
    fn save_scene(&mut self, _: &str) -> Option<PathBuf> {
        None
    }
    fn save_png(&mut self, _: &str) -> Option<PathBuf> {
        None
    }
    fn save_json(&mut self, _: &str) -> Option<PathBuf> {
        None
    }
    fn open_json(&mut self) -> Option<PathBuf> {
        None
    }
}

/// The desktop's dialogs (xdg portal or zenity on Linux).
pub struct NativeDialogs;

/// A native dialog with a title and one file-type filter.
fn dialog(title: &str, kind: &str, ext: &str) -> rfd::FileDialog {
    rfd::FileDialog::new()
        .set_title(title)
        .add_filter(kind, &[ext])
}

/// A native save dialog; the chosen path gets the extension if it lacks it.
fn save_dialog(title: &str, kind: &str, ext: &str, suggested: &str) -> Option<PathBuf> {
    dialog(title, kind, ext)
        .set_file_name(suggested)
        .save_file()
        .map(|p| export::with_extension(p, ext))
}

impl Dialogs for NativeDialogs {
    fn open_scene(&mut self) -> Option<PathBuf> {
        dialog("Open scene", "TOC scene", "ron").pick_file()
    }
    fn save_scene(&mut self, suggested: &str) -> Option<PathBuf> {
        save_dialog("Save scene as", "TOC scene", "ron", suggested)
    }
    fn save_png(&mut self, suggested: &str) -> Option<PathBuf> {
        save_dialog("Export view as PNG", "PNG image", "png", suggested)
    }
    fn save_json(&mut self, suggested: &str) -> Option<PathBuf> {
        save_dialog("Export result JSON", "JSON", "json", suggested)
    }
    fn open_json(&mut self) -> Option<PathBuf> {
        dialog("Load result JSON", "JSON", "json").pick_file()
    }
    fn open_mesh(&mut self) -> Option<PathBuf> {
        rfd::FileDialog::new()
            .set_title("Import room mesh")
            .add_filter("Room mesh", &["glb", "gltf", "obj", "ply", "stl"])
            .pick_file()
    }
    fn save_html(&mut self, suggested: &str) -> Option<PathBuf> {
        save_dialog(
            "Share placement as a web page",
            "Web page",
            "html",
            suggested,
        )
    }
}

/// An action that would discard unsaved changes, waiting for the user's answer.
#[derive(Debug, Clone, PartialEq)]
enum Guarded {
    New,
    Open,
    OpenPath(PathBuf),
    Quit,
}

/// UI-only state (what is not part of the documents).
pub struct UiState {
    pub viewports: [ViewportState; 2],
    /// Show layouts A and B side by side.
    pub compare: bool,
    pub options: DrawOptions,
    pending: Option<Guarded>,
    allow_close: bool,
    rename: Option<(usize, String, String)>,
    show_help: bool,
    /// Show the frame time in the status bar (off for reproducible snapshots).
    pub show_timing: bool,
    /// Where each layout's viewport was drawn last frame.
    pub viewport_rects: [Option<egui::Rect>; 2],
}

impl Default for UiState {
    fn default() -> Self {
        UiState {
            viewports: [ViewportState::default(), ViewportState::default()],
            compare: false,
            options: DrawOptions::default(),
            pending: None,
            allow_close: false,
            rename: None,
            show_help: false,
            show_timing: true,
            viewport_rects: [None, None],
        }
    }
}

/// A layout's draw list and picking data, rebuilt only when its inputs change.
struct CachedView {
    key: ViewKey,
    view: Arc<SceneView>,
    list: Arc<DrawList>,
    revision: u64,
}

#[derive(Debug, Clone, PartialEq)]
struct ViewKey {
    layout: u64,
    revision: u64,
    output_revision: u64,
    options: DrawOptions,
    task: String,
    /// Bumped when a robot finishes loading, so views drawn without it are drawn again.
    robots_loaded: u64,
}

/// A robot for drawing: loading on a thread (a mesh-heavy URDF takes a moment), or loaded
/// (None when it cannot be loaded; the run that needs it reports why).
enum RobotSlot {
    Loading(std::sync::mpsc::Receiver<Option<Arc<Robot>>>),
    Ready(Option<Arc<Robot>>),
}

/// Frame-time statistics, printed to stderr when TOC_STUDIO_FRAME_LOG is set.
struct FrameLog {
    frame_ms: Vec<f64>,
    last: Option<Instant>,
    window_start: Option<Instant>,
    ui_ms: Vec<f64>,
    interval_ms: Vec<f64>,
}

/// The desktop app.
pub struct StudioApp {
    pub state: AppState,
    pub ui_state: UiState,
    gpu: Option<GpuContext>,
    /// Robots for drawing, by profile name or URDF path (None: the shipped PR2).
    robots: HashMap<Option<String>, RobotSlot>,
    robots_loaded: u64,
    tasks: HashMap<String, Option<Arc<crate::task::Task>>>,
    views: [Option<CachedView>; 2],
    next_list_revision: u64,
    dialogs: Box<dyn Dialogs>,
    offscreen: Option<OffscreenRenderer>,
    repaint: Arc<OnceLock<egui::Context>>,
    frame_log: Option<FrameLog>,
    style_done: bool,
    /// Duration of the last `ui` call (ms), for tests and the status bar.
    pub last_ui_ms: f64,
    /// File → Share… writing its page in the background: the message it ends with.
    share_job: Option<std::sync::mpsc::Receiver<Result<String, String>>>,
}

const RECENT_KEY: &str = "toc_studio_recent_files";
const TASK_KEY: &str = "toc_studio_task";

impl StudioApp {
    /// An app on `scene` (None: scenes/bed_wall.ron); `gpu` from [`GpuContext::install`].
    pub fn new(scene: Option<&Path>, gpu: Option<GpuContext>, dialogs: Box<dyn Dialogs>) -> Self {
        let repaint: Arc<OnceLock<egui::Context>> = Arc::new(OnceLock::new());
        let r = repaint.clone();
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(move || {
            if let Some(ctx) = r.get() {
                ctx.request_repaint();
            }
        });
        let state = AppState::startup(scene, wake);
        StudioApp {
            state,
            ui_state: UiState::default(),
            gpu,
            robots: HashMap::new(),
            robots_loaded: 0,
            tasks: HashMap::new(),
            views: [None, None],
            next_list_revision: 1,
            dialogs,
            offscreen: None,
            repaint,
            frame_log: std::env::var_os("TOC_STUDIO_FRAME_LOG").map(|_| FrameLog {
                frame_ms: Vec::new(),
                last: None,
                window_start: None,
                ui_ms: Vec::new(),
                interval_ms: Vec::new(),
            }),
            style_done: false,
            last_ui_ms: 0.0,
            share_job: None,
        }
    }

    /// The app inside eframe: GPU resources, persisted recent files and task.
    pub fn from_creation_context(cc: &eframe::CreationContext<'_>, scene: Option<&Path>) -> Self {
        let gpu = cc.wgpu_render_state.as_ref().map(GpuContext::install);
        let mut app = StudioApp::new(scene, gpu, Box::new(NativeDialogs));
        let _ = app.repaint.set(cc.egui_ctx.clone());
        app.state
            .enable_autosave(super::autosave::AutosaveConfig::standard());
        if let Some(storage) = cc.storage {
            let recent: Vec<PathBuf> = eframe::get_value(storage, RECENT_KEY).unwrap_or_default();
            let current = app.state.recent.clone();
            app.state.recent = current;
            for p in recent.into_iter().rev() {
                if p.is_file() && !app.state.recent.contains(&p) {
                    app.state.recent.push(p);
                }
            }
            app.state.recent.truncate(super::state::MAX_RECENT);
            if let Some(task) = eframe::get_value::<String>(storage, TASK_KEY)
                && engine::all_task_names().contains(&task)
            {
                app.state.task = task;
            }
        }
        app
    }

    /// The geometry layout `i` is drawn with (for tests and tools).
    pub fn scene_view(&mut self, i: usize) -> Option<Arc<SceneView>> {
        self.view(i).map(|v| v.0)
    }

    /// The GPU adapter's name, if the 3-D view has one.
    pub fn adapter_name(&self) -> Option<&str> {
        self.gpu.as_ref().map(|g| g.adapter_name.as_str())
    }

    /// Moves robots that finished loading into place (and marks the views to redraw).
    fn poll_robots(&mut self) {
        for slot in self.robots.values_mut() {
            if let RobotSlot::Loading(rx) = slot {
                match rx.try_recv() {
                    Ok(r) => *slot = RobotSlot::Ready(r),
                    Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                        *slot = RobotSlot::Ready(None)
                    }
                    Err(std::sync::mpsc::TryRecvError::Empty) => continue,
                }
                self.robots_loaded += 1;
            }
        }
    }

    /// The robot layout `i` draws: the PR2 at once; another profile or URDF is loaded on a
    /// thread (the UI never waits for its meshes) and drawn from the frame it arrives.
    fn robot_for(&mut self, i: usize) -> Option<Arc<Robot>> {
        let layout = &self.state.layouts[i];
        let scene = &layout.doc.scene;
        let dir = layout
            .path
            .as_ref()
            .and_then(|p| p.parent().map(PathBuf::from));
        let urdf = layout
            .path
            .as_ref()
            .and_then(|p| scene.urdf_path(p))
            .filter(|_| scene.robot.urdf.is_some());
        let key = match (&scene.robot.profile, &urdf) {
            (Some(p), _) => Some(format!("profile:{p}")),
            (None, Some(u)) => Some(format!("urdf:{}", u.display())),
            (None, None) => None,
        };
        let profile = scene.robot.profile.clone();
        let load = move || {
            match (&profile, &urdf) {
                (Some(p), _) => Robot::load(p, dir.as_deref()),
                (None, Some(u)) => RobotModel::from_urdf_file(u).and_then(Robot::pr2_like),
                (None, None) => Robot::pr2(),
            }
            .ok()
            .map(Arc::new)
        };
        let slot = self.robots.entry(key.clone()).or_insert_with(|| {
            if key.is_none() {
                RobotSlot::Ready(load())
            } else {
                let (tx, rx) = std::sync::mpsc::channel();
                let repaint = self.repaint.clone();
                std::thread::spawn(move || {
                    let _ = tx.send(load());
                    if let Some(ctx) = repaint.get() {
                        ctx.request_repaint();
                    }
                });
                RobotSlot::Loading(rx)
            }
        });
        match slot {
            RobotSlot::Ready(r) => r.clone(),
            RobotSlot::Loading(_) => None,
        }
    }

    fn task_model(&mut self) -> Option<Arc<crate::task::Task>> {
        let task = self.state.task.clone();
        self.tasks
            .entry(task.clone())
            .or_insert_with(|| engine::task_model(&task).ok())
            .clone()
    }

    /// The (cached) scene view of layout `i`.
    fn view(&mut self, i: usize) -> Option<(Arc<SceneView>, Arc<DrawList>, u64)> {
        self.poll_robots();
        let mut options = self.ui_state.options.clone();
        options.highlight = if i == self.state.active {
            self.state.layouts[i].selection
        } else {
            None
        };
        let key = ViewKey {
            layout: self.state.layouts[i].id,
            revision: self.state.layouts[i].revision,
            output_revision: self.state.layouts[i].output_revision,
            options: options.clone(),
            task: self.state.task.clone(),
            robots_loaded: self.robots_loaded,
        };
        if let Some(c) = &self.views[i]
            && c.key == key
        {
            return Some((c.view.clone(), c.list.clone(), c.revision));
        }
        let robot = self.robot_for(i);
        let task = self.task_model();
        match draw::build(
            &self.state.layouts[i],
            robot.as_deref(),
            task.as_deref(),
            &options,
        ) {
            Ok(v) => {
                let list = Arc::new(v.list.clone());
                let view = Arc::new(v);
                let revision = self.next_list_revision;
                self.next_list_revision += 1;
                self.views[i] = Some(CachedView {
                    key,
                    view: view.clone(),
                    list: list.clone(),
                    revision,
                });
                Some((view, list, revision))
            }
            Err(e) => {
                self.state.error(format!(
                    "Cannot draw layout {}: {e}",
                    self.state.layouts[i].label
                ));
                self.views[i]
                    .as_ref()
                    .map(|c| (c.view.clone(), c.list.clone(), c.revision))
            }
        }
    }

    /// Draws one frame. eframe calls this through [`eframe::App::ui`]; tests call it from a
    /// kittest harness.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let t0 = Instant::now();
        let ctx = ui.ctx().clone();
        let _ = self.repaint.set(ctx.clone());
        if !self.style_done {
            apply_style(&ctx);
            self.style_done = true;
        }
        self.state.poll();
        self.state.autosave_tick();
        // ▶ Play: the arm moves with wall time (the frame's own delta, at most 0.1 s).
        let dt = ctx.input(|i| i.stable_dt).clamp(0.0, 0.1) as f64;
        let l = self.state.layout_mut();
        if l.tick_playback(dt) {
            l.output_revision += 1;
            ctx.request_repaint();
        }
        if self.state.any_running() || self.state.layouts.iter().any(|l| l.heatmap_job.is_some()) {
            // Keep the elapsed-time counter moving even between progress events.
            ctx.request_repaint_after(std::time::Duration::from_millis(250));
        }
        self.shortcuts(&ctx);
        self.handle_close_request(&ctx);

        self.menu_bar(ui);
        self.toolbar(ui);
        self.status_bar(ui);
        self.bottom_panel(ui);
        egui::Panel::left("scene_tree")
            .default_size(230.0)
            .size_range(180.0..=400.0)
            .show(ui, |ui| panels::scene_tree(ui, &mut self.state));
        egui::Panel::right("inspector")
            .default_size(300.0)
            .size_range(240.0..=480.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    panels::inspector(ui, &mut self.state, &mut self.ui_state.rename)
                });
            });
        egui::CentralPanel::no_frame().show(ui, |ui| self.central(ui));

        self.modals(&ctx);
        if !ctx.input(|i| i.pointer.any_down()) {
            self.state.end_edit_group();
        }
        self.last_ui_ms = t0.elapsed().as_secs_f64() * 1e3;
        self.log_frame(t0);
    }

    fn log_frame(&mut self, t0: Instant) {
        let running = self.state.any_running();
        let Some(log) = &mut self.frame_log else {
            return;
        };
        log.ui_ms.push(self.last_ui_ms);
        if let Some(last) = log.last {
            log.interval_ms.push((t0 - last).as_secs_f64() * 1e3);
        }
        log.last = Some(t0);
        let since = *log.window_start.get_or_insert(t0);
        // One line per second of frames (or per 120 frames).
        if (t0 - since).as_secs_f64() >= 1.0 || log.ui_ms.len() >= 120 {
            let stats = |v: &mut Vec<f64>| {
                v.sort_by(|a, b| a.total_cmp(b));
                let n = v.len().max(1);
                (
                    v.get(n / 2).copied().unwrap_or(0.0),
                    v.get(n * 95 / 100).copied().unwrap_or(0.0),
                    v.last().copied().unwrap_or(0.0),
                )
            };
            let frames = log.ui_ms.len();
            let (um, u95, umax) = stats(&mut log.ui_ms);
            let (im, _, imax) = stats(&mut log.interval_ms);
            let (fm, f95, fmax) = stats(&mut log.frame_ms);
            eprintln!(
                "frame-log: {frames} frames | whole frame median {fm:.1} ms p95 {f95:.1} max {fmax:.1} | ui median {um:.2} ms p95 {u95:.2} max {umax:.2} | between frames median {im:.1} ms max {imax:.1} | run active: {running}"
            );
            log.frame_ms.clear();
            log.ui_ms.clear();
            log.interval_ms.clear();
            log.window_start = None;
        }
    }

    // ----- actions -----

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let cmd = Modifiers::COMMAND;
        let shift_cmd = Modifiers::COMMAND | Modifiers::SHIFT;
        let pressed = |m: Modifiers, k: Key| {
            ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(m, k)))
        };
        if pressed(shift_cmd, Key::Z) || pressed(cmd, Key::Y) {
            self.state.redo();
        } else if pressed(cmd, Key::Z) {
            self.state.undo();
        }
        if pressed(shift_cmd, Key::S) {
            self.save_as();
        } else if pressed(cmd, Key::S) {
            self.save();
        }
        if pressed(cmd, Key::O) {
            self.guarded(Guarded::Open);
        }
        if pressed(cmd, Key::N) {
            self.guarded(Guarded::New);
        }
        if pressed(Modifiers::NONE, Key::Delete) || pressed(Modifiers::NONE, Key::Backspace) {
            self.state.delete_selected();
        }
        if pressed(Modifiers::NONE, Key::Escape) {
            self.state.select(None);
        }
        if pressed(Modifiers::NONE, Key::F5) && !self.state.any_running() {
            self.state.start_run();
        }
    }

    fn handle_close_request(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && !self.ui_state.allow_close
            && self.state.any_dirty()
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.ui_state.pending = Some(Guarded::Quit);
        }
    }

    /// Runs `action` now, or asks first when there are unsaved changes.
    fn guarded(&mut self, action: Guarded) {
        let dirty = match action {
            Guarded::Quit => self.state.any_dirty(),
            _ => self.state.layout().is_dirty(),
        };
        if dirty {
            self.ui_state.pending = Some(action);
        } else {
            self.perform(action);
        }
    }

    fn perform(&mut self, action: Guarded) {
        match action {
            Guarded::New => self.state.new_scene(),
            Guarded::Open => {
                if let Some(p) = self.dialogs.open_scene() {
                    let _ = self.state.open(&p);
                }
            }
            Guarded::OpenPath(p) => {
                let _ = self.state.open(&p);
            }
            Guarded::Quit => {
                // Saved or deliberately dropped: no recovery file should outlive the session.
                self.state.discard_autosaves();
                self.ui_state.allow_close = true;
                if let Some(ctx) = self.repaint.get() {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
        }
        self.ui_state.viewports[self.state.active].camera = None;
    }

    fn save(&mut self) -> bool {
        if self.state.layout().path.is_some() {
            self.state.save().is_ok()
        } else {
            self.save_as()
        }
    }

    fn save_as(&mut self) -> bool {
        let suggested = format!("{}.ron", sanitize(&self.state.scene().name));
        match self.dialogs.save_scene(&suggested) {
            Some(p) => self.state.save_as(&p).is_ok(),
            None => false,
        }
    }

    fn export_png(&mut self) {
        let i = self.state.active;
        let Some((view, _, _)) = self.view(i) else {
            return;
        };
        let suggested = format!("{}.png", sanitize(&self.state.scene().name));
        let Some(path) = self.dialogs.save_png(&suggested) else {
            return;
        };
        // The view as on screen, at the viewport's aspect ratio, 1600 px on its long side.
        let (w, h) = match self.ui_state.viewport_rects[i] {
            Some(r) if r.width() > 10.0 && r.height() > 10.0 => {
                let k = 1600.0 / r.width().max(r.height());
                ((r.width() * k) as u32, (r.height() * k) as u32)
            }
            _ => (1600, 1000),
        };
        let camera = self.ui_state.viewports[i].current_camera(&view, w as f64 / h as f64);
        if self.offscreen.is_none() {
            match OffscreenRenderer::new() {
                Ok(r) => self.offscreen = Some(r),
                Err(e) => {
                    self.state.error(format!("Export failed: {e}"));
                    return;
                }
            }
        }
        let r = self.offscreen.as_mut().expect("created above");
        match export::export_png(r, &view.list, &camera, w, h, &path) {
            Ok(()) => self.state.info(format!("Exported {}", path.display())),
            Err(e) => self.state.error(format!("Export failed: {e:#}")),
        }
    }

    fn export_json(&mut self) {
        let Some(o) = &self.state.layout().outcome else {
            self.state
                .info("Run TOC first: there is no result to export".into());
            return;
        };
        let json = engine::result_json(&o.result);
        let suggested = format!("{}-{}.json", sanitize(&self.state.scene().name), o.task);
        let Some(path) = self.dialogs.save_json(&suggested) else {
            return;
        };
        match json
            .map_err(anyhow::Error::msg)
            .and_then(|j| export::write_atomic(&path, j.as_bytes()))
        {
            Ok(()) => self.state.info(format!("Exported {}", path.display())),
            Err(e) => self.state.error(format!("Export failed: {e:#}")),
        }
    }

    /// File → Share…: the result's page (3D view, table, placement instructions) written by
    /// a background thread, as `toc-studio share` writes it; the GUI never waits for it.
    fn share_page(&mut self) {
        if self.share_job.is_some() {
            self.state.info("A page is already being written".into());
            return;
        }
        let Some(o) = &self.state.layout().outcome else {
            self.state
                .info("Run TOC first: there is no result to share".into());
            return;
        };
        let suggested = format!("{}-{}.html", sanitize(&self.state.scene().name), o.task);
        let (result, document, task) = ((*o.result).clone(), o.document.clone(), o.task.clone());
        let scene_path = self.state.layout().path.clone();
        let Some(path) = self.dialogs.save_html(&suggested) else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let repaint = self.repaint.clone();
        std::thread::spawn(move || {
            let write = || -> Result<String, String> {
                let problem = engine::problem(
                    &document.scene,
                    scene_path.as_ref(),
                    &task,
                    document.person_offset,
                )?;
                let name = format!("{} ({task})", document.scene.name);
                let mut shared = crate::share::ShareScene::new(&problem, &result, &name)
                    .map_err(|e| e.to_string())?;
                // A robot whose mesh licence forbids handing the meshes on is drawn from
                // its collision primitives.
                let opts = crate::share::GlbOptions {
                    boxes_only: !shared.robot.profile.redistribute_meshes,
                };
                let parts = crate::share::page::build_page(
                    &problem,
                    &result,
                    &mut shared,
                    &name,
                    &opts,
                    0.1,
                    None,
                    None,
                )
                .map_err(|e| e.to_string())?;
                export::write_atomic(&path, parts.html.as_bytes()).map_err(|e| format!("{e:#}"))?;
                Ok(format!("Shared as {}", path.display()))
            };
            let _ = tx.send(write());
            if let Some(ctx) = repaint.get() {
                ctx.request_repaint();
            }
        });
        self.share_job = Some(rx);
        self.state.info("Writing the shared page…".into());
    }

    /// Reports a finished File → Share….
    fn poll_share(&mut self) {
        let Some(rx) = &self.share_job else { return };
        match rx.try_recv() {
            Ok(Ok(msg)) => {
                self.share_job = None;
                self.state.info(msg);
            }
            Ok(Err(e)) => {
                self.share_job = None;
                self.state.error(format!("Share failed: {e}"));
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {}
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                self.share_job = None;
                self.state
                    .error("Share failed: the page writer stopped".into());
            }
        }
    }

    fn load_json(&mut self) {
        if let Some(p) = self.dialogs.open_json()
            && let Err(e) = self.state.load_result_json(&p)
        {
            self.state.error(e);
        }
    }

    // ----- panels -----

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        self.poll_share();
        egui::Panel::top("menu").show(ui, |ui| {
            egui::MenuBar::new().ui(ui, |ui| {
                ui.menu_button("File", |ui| {
                    if ui.button("New scene").clicked() {
                        self.guarded(Guarded::New);
                    }
                    if ui.button("Open…").clicked() {
                        self.guarded(Guarded::Open);
                    }
                    ui.menu_button("Open recent", |ui| {
                        if self.state.recent.is_empty() {
                            ui.label(RichText::new("no recent files").weak());
                        }
                        for p in self.state.recent.clone() {
                            if ui.button(p.display().to_string()).clicked() {
                                self.guarded(Guarded::OpenPath(p));
                            }
                        }
                    });
                    ui.separator();
                    if ui.button("Save").clicked() {
                        self.save();
                    }
                    if ui.button("Save as…").clicked() {
                        self.save_as();
                    }
                    if ui
                        .button("Import room mesh…")
                        .on_hover_text("A scanned or CAD room (GLB, glTF, OBJ, PLY, STL) as the world the robot is placed in")
                        .clicked()
                        && let Some(p) = self.dialogs.open_mesh()
                    {
                        self.state.import_room_mesh(&p);
                    }
                    ui.separator();
                    if ui.button("Export view as PNG…").clicked() {
                        self.export_png();
                    }
                    if ui.button("Export result JSON…").clicked() {
                        self.export_json();
                    }
                    if ui.button("Load result JSON…").clicked() {
                        self.load_json();
                    }
                    if ui
                        .button("Share…")
                        .on_hover_text("One web page with the 3D scene, the task's table and placement instructions, for people who install nothing")
                        .clicked()
                    {
                        self.share_page();
                    }
                    ui.separator();
                    if ui.button("Quit").clicked() {
                        self.guarded(Guarded::Quit);
                    }
                });
                ui.menu_button("Edit", |ui| {
                    let undo = self
                        .state
                        .layout()
                        .history
                        .undo_label()
                        .map(|l| format!("Undo {l}"))
                        .unwrap_or_else(|| "Undo".into());
                    if ui
                        .add_enabled(
                            self.state.layout().history.can_undo(),
                            egui::Button::new(undo),
                        )
                        .clicked()
                    {
                        self.state.undo();
                    }
                    let redo = self
                        .state
                        .layout()
                        .history
                        .redo_label()
                        .map(|l| format!("Redo {l}"))
                        .unwrap_or_else(|| "Redo".into());
                    if ui
                        .add_enabled(
                            self.state.layout().history.can_redo(),
                            egui::Button::new(redo),
                        )
                        .clicked()
                    {
                        self.state.redo();
                    }
                    ui.separator();
                    if ui.button("Delete selected").clicked() {
                        self.state.delete_selected();
                    }
                });
                ui.menu_button("View", |ui| {
                    ui.checkbox(&mut self.ui_state.options.goals, "Goal arrows");
                    ui.checkbox(&mut self.ui_state.options.search_box, "Robot search region");
                    ui.checkbox(&mut self.ui_state.options.robots, "Robot configurations");
                    ui.checkbox(&mut self.ui_state.options.heatmap, "Heatmap");
                    ui.separator();
                    let vp = &mut self.ui_state.viewports[self.state.active];
                    ui.checkbox(&mut vp.drag_moves_objects, "Dragging moves objects");
                    let mut grid = vp.snap.grid > 0.0;
                    if ui.checkbox(&mut grid, "Snap to a 5 cm grid").changed() {
                        vp.snap.grid = if grid { 0.05 } else { 0.0 };
                    }
                    let mut wall = vp.snap.wall > 0.0;
                    if ui.checkbox(&mut wall, "Snap against walls").changed() {
                        vp.snap.wall = if wall { 0.10 } else { 0.0 };
                    }
                });
                ui.menu_button("Layouts", |ui| {
                    if ui.button("Duplicate as layout B").clicked() {
                        self.state.duplicate_as_b();
                        self.ui_state.compare = true;
                        self.ui_state.viewports[1] = self.ui_state.viewports[0].clone();
                    }
                    if ui
                        .add_enabled(
                            self.state.layouts.len() > 1,
                            egui::Button::new("Close layout B"),
                        )
                        .clicked()
                    {
                        self.state.close_b();
                        self.ui_state.compare = false;
                    }
                    ui.add_enabled(
                        self.state.layouts.len() > 1,
                        egui::Checkbox::new(&mut self.ui_state.compare, "Side by side"),
                    );
                });
                ui.menu_button("Help", |ui| {
                    if ui.button("Controls").clicked() {
                        self.ui_state.show_help = true;
                    }
                });
            });
        });
    }

    fn toolbar(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("toolbar")
            .frame(
                egui::Frame::side_top_panel(ui.style()).inner_margin(egui::Margin::symmetric(8, 5)),
            )
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.label(
                        RichText::new("TOC Studio")
                            .strong()
                            .size(15.0)
                            .color(run_panel::ACCENT),
                    );
                    ui.separator();
                    if ui
                        .button("🗋 New")
                        .on_hover_text("New scene (Ctrl+N)")
                        .clicked()
                    {
                        self.guarded(Guarded::New);
                    }
                    if ui
                        .button("🗁 Open")
                        .on_hover_text("Open a scene (Ctrl+O)")
                        .clicked()
                    {
                        self.guarded(Guarded::Open);
                    }
                    if ui
                        .button("💾 Save")
                        .on_hover_text("Save (Ctrl+S)")
                        .clicked()
                    {
                        self.save();
                    }
                    ui.separator();
                    let h = &self.state.layout().history;
                    let (can_undo, can_redo) = (h.can_undo(), h.can_redo());
                    if ui
                        .add_enabled(can_undo, egui::Button::new("⟲ Undo"))
                        .on_hover_text("Undo (Ctrl+Z)")
                        .clicked()
                    {
                        self.state.undo();
                    }
                    if ui
                        .add_enabled(can_redo, egui::Button::new("⟳ Redo"))
                        .on_hover_text("Redo (Ctrl+Shift+Z)")
                        .clicked()
                    {
                        self.state.redo();
                    }
                    ui.separator();
                    ui.menu_button("➕ Add", |ui| {
                        for what in NewObject::ALL {
                            if ui.button(what.label()).clicked() {
                                self.state.add_object(what);
                            }
                        }
                    });
                    let can_delete = matches!(self.state.selection(), Some(Selection::Object(_)));
                    if ui
                        .add_enabled(can_delete, egui::Button::new("🗑 Delete"))
                        .on_hover_text("Delete the selected object (Del)")
                        .clicked()
                    {
                        self.state.delete_selected();
                    }
                    ui.separator();
                    ui.label(RichText::new("View").weak());
                    let i = self.state.active;
                    for (preset, label) in [
                        (CameraPreset::Top, "Top"),
                        (CameraPreset::Iso, "3-D"),
                        (CameraPreset::Side, "Side"),
                        (CameraPreset::PersonView, "Person"),
                    ] {
                        let on = self.ui_state.viewports[i].preset == Some(preset);
                        if ui.selectable_label(on, label).clicked() {
                            for vp in &mut self.ui_state.viewports {
                                vp.apply_preset(preset);
                            }
                        }
                    }
                    ui.separator();
                    if self.state.layouts.len() < 2 {
                        if ui
                            .button("⊞ Compare A/B")
                            .on_hover_text(
                                "Copy this layout as B to compare two layouts side by side",
                            )
                            .clicked()
                        {
                            self.state.duplicate_as_b();
                            self.ui_state.compare = true;
                            self.ui_state.viewports[1] = self.ui_state.viewports[0].clone();
                        }
                    } else {
                        ui.toggle_value(&mut self.ui_state.compare, "⊞ Side by side");
                        for k in 0..self.state.layouts.len() {
                            let label = format!("Edit {}", self.state.layouts[k].label);
                            if ui.selectable_label(self.state.active == k, label).clicked() {
                                self.state.set_active(k);
                            }
                        }
                    }
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        if ui
                            .button("📷 Export PNG")
                            .on_hover_text("Render the current view to a PNG file")
                            .clicked()
                        {
                            self.export_png();
                        }
                    });
                });
            });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        egui::Panel::bottom("status")
            .frame(
                egui::Frame::side_top_panel(ui.style())
                    .fill(Color32::from_rgb(236, 239, 243))
                    .inner_margin(egui::Margin::symmetric(8, 3)),
            )
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    if let Some(m) = &self.state.message {
                        let (icon, color) = match m.level {
                            Level::Info => ("ℹ", Color32::from_gray(70)),
                            Level::Warning => ("⚠", Color32::from_rgb(180, 110, 0)),
                            Level::Error => ("⛔", Color32::from_rgb(190, 30, 30)),
                        };
                        ui.label(RichText::new(format!("{icon} {}", m.text)).color(color));
                    } else {
                        ui.label(RichText::new("Ready").weak());
                    }
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        if self.ui_state.show_timing {
                            ui.label(
                                RichText::new(format!("{:.1} ms", self.last_ui_ms))
                                    .small()
                                    .weak(),
                            )
                            .on_hover_text("time to build the last frame's UI");
                        }
                        let gpu = match (&self.gpu, self.gpu.as_ref().and_then(|g| g.last_error()))
                        {
                            (_, Some(e)) => RichText::new(format!("3-D error: {e}"))
                                .small()
                                .color(Color32::RED),
                            (Some(g), None) => RichText::new(g.adapter_name.clone()).small().weak(),
                            (None, None) => RichText::new("no GPU").small().weak(),
                        };
                        ui.label(gpu);
                        ui.separator();
                        for l in self.state.layouts.iter().rev() {
                            let dirty = if l.is_dirty() { " • modified" } else { "" };
                            let text = format!("{}: {}{dirty}", l.label, l.file_name());
                            ui.label(RichText::new(text).small()).on_hover_text(
                                l.path
                                    .as_ref()
                                    .map(|p| p.display().to_string())
                                    .unwrap_or_else(|| "not saved yet".into()),
                            );
                        }
                    });
                });
            });
    }

    fn bottom_panel(&mut self, ui: &mut egui::Ui) {
        let mut action = None;
        egui::Panel::bottom("run_results")
            .resizable(true)
            .default_size(250.0)
            .size_range(150.0..=520.0)
            .show(ui, |ui| {
                ui.add_space(4.0);
                ui.horizontal_top(|ui| {
                    ui.vertical(|ui| {
                        ui.set_width(360.0);
                        let o = &mut self.ui_state.options;
                        run_panel::run_controls(
                            ui,
                            &mut self.state,
                            &mut o.heatmap,
                            &mut o.heat_layer,
                        );
                    });
                    ui.separator();
                    ui.vertical(|ui| {
                        egui::ScrollArea::vertical()
                            .id_salt("results_scroll")
                            .show(ui, |ui| {
                                action = run_panel::results(ui, &mut self.state);
                                if self.state.layouts.len() > 1 {
                                    ui.add_space(8.0);
                                    run_panel::compare_table(ui, &self.state);
                                }
                            });
                    });
                });
            });
        match action {
            Some(RunAction::ViewFrom { layout, config }) => {
                if let Some((view, _, _)) = self.view(layout) {
                    self.ui_state.viewports[layout].view_from_config(config, &view);
                }
            }
            Some(RunAction::ExportJson) => self.export_json(),
            Some(RunAction::LoadJson) => self.load_json(),
            None => {}
        }
    }

    fn central(&mut self, ui: &mut egui::Ui) {
        let n = if self.ui_state.compare && self.state.layouts.len() > 1 {
            2
        } else {
            1
        };
        let full = ui.available_rect_before_wrap();
        self.ui_state.viewport_rects = [None, None];
        let gap = 4.0;
        let w = (full.width() - gap * (n as f32 - 1.0)) / n as f32;
        for k in 0..n {
            let i = if n == 1 { self.state.active } else { k };
            let rect = egui::Rect::from_min_size(
                full.min + egui::vec2(k as f32 * (w + gap), 0.0),
                egui::vec2(w, full.height()),
            );
            let Some((view, list, rev)) = self.view(i) else {
                continue;
            };
            self.ui_state.viewport_rects[i] = Some(rect);
            let mut child = ui.new_child(
                egui::UiBuilder::new()
                    .max_rect(rect)
                    .id_salt(("viewport", i)),
            );
            let editable = i == self.state.active;
            let mut vp = std::mem::take(&mut self.ui_state.viewports[i]);
            let resp = if editable {
                viewport::show(
                    &mut child,
                    i as u64,
                    &mut self.state,
                    &mut vp,
                    &view,
                    &list,
                    rev,
                    self.gpu.as_ref(),
                    true,
                )
            } else {
                // A click makes the other layout active; its view still orbits and zooms.
                let r = viewport::show(
                    &mut child,
                    i as u64,
                    &mut self.state,
                    &mut vp,
                    &view,
                    &list,
                    rev,
                    self.gpu.as_ref(),
                    false,
                );
                if r.clicked() {
                    self.state.set_active(i);
                }
                r
            };
            self.ui_state.viewports[i] = vp;
            self.viewport_overlay(ui, rect, i, &view, n > 1);
            let _ = resp;
        }
    }

    fn viewport_overlay(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        i: usize,
        view: &SceneView,
        labelled: bool,
    ) {
        let painter = ui.painter_at(rect);
        let layout = &self.state.layouts[i];
        // Layout badge.
        if labelled {
            let active = i == self.state.active;
            let text = format!("Layout {} · {}", layout.label, layout.file_name());
            let pos = rect.left_top() + egui::vec2(10.0, 10.0);
            let galley =
                painter.layout_no_wrap(text, egui::FontId::proportional(13.0), Color32::WHITE);
            let bg = egui::Rect::from_min_size(pos, galley.size() + egui::vec2(14.0, 8.0));
            painter.rect_filled(
                bg,
                4.0,
                if active {
                    run_panel::ACCENT
                } else {
                    Color32::from_gray(110)
                },
            );
            painter.galley(pos + egui::vec2(7.0, 4.0), galley, Color32::WHITE);
            if active {
                painter.rect_stroke(
                    rect.shrink(1.0),
                    0.0,
                    egui::Stroke::new(2.0, run_panel::ACCENT),
                    egui::StrokeKind::Inside,
                );
            }
        }
        // Camera hint.
        let vp = &self.ui_state.viewports[i];
        let cam_text = match (vp.from_config, vp.preset) {
            (Some(c), _) => format!("view from configuration {}", c + 1),
            (None, Some(p)) => format!(
                "{} view",
                match p {
                    CameraPreset::Top => "top",
                    CameraPreset::Iso => "3-D",
                    CameraPreset::Side => "side",
                    CameraPreset::PersonView => "person",
                }
            ),
            _ => "free camera".into(),
        };
        painter.text(
            rect.right_top() + egui::vec2(-10.0, 10.0),
            egui::Align2::RIGHT_TOP,
            cam_text,
            egui::FontId::proportional(12.0),
            Color32::from_gray(80),
        );
        painter.text(
            rect.left_bottom() + egui::vec2(10.0, -8.0),
            egui::Align2::LEFT_BOTTOM,
            "click: select · drag the selected object: move · drag: orbit · right-drag: pan · wheel: zoom",
            egui::FontId::proportional(11.0),
            Color32::from_gray(105),
        );
        if layout.result_is_stale() {
            let pos = rect.center_top() + egui::vec2(0.0, 12.0);
            let text = match layout.live_score() {
                Some(live) => format!(
                    "Live: the result's configurations reach {:.0} % of the goals in this layout{}",
                    100.0 * live.reachability,
                    if layout.run.as_ref().is_some_and(|r| r.warm) {
                        " · re-optimising…"
                    } else {
                        " · release to re-optimise"
                    }
                ),
                None => "Result is stale: the layout changed since the run".into(),
            };
            let galley =
                painter.layout_no_wrap(text, egui::FontId::proportional(13.0), Color32::WHITE);
            let bg = egui::Rect::from_center_size(
                pos + egui::vec2(0.0, galley.size().y / 2.0 + 4.0),
                galley.size() + egui::vec2(16.0, 8.0),
            );
            painter.rect_filled(bg, 4.0, Color32::from_rgb(200, 120, 20));
            painter.galley(bg.min + egui::vec2(8.0, 4.0), galley, Color32::WHITE);
        }
        // Heatmap legend.
        if let Some(h) = &view.list.floor_heatmap {
            let w = 180.0;
            let origin = rect.right_bottom() + egui::vec2(-w - 16.0, -62.0);
            let bar = egui::Rect::from_min_size(origin, egui::vec2(w, 12.0));
            let steps = 48;
            for s in 0..steps {
                let t = s as f64 / (steps - 1) as f64;
                let c = crate::colormap::viridis(t);
                let x0 = bar.left() + bar.width() * s as f32 / steps as f32;
                let x1 = bar.left() + bar.width() * (s + 1) as f32 / steps as f32 + 0.5;
                painter.rect_filled(
                    egui::Rect::from_min_max(
                        egui::pos2(x0, bar.top()),
                        egui::pos2(x1, bar.bottom()),
                    ),
                    0.0,
                    Color32::from_rgb(c[0], c[1], c[2]),
                );
            }
            painter.rect_stroke(
                bar,
                0.0,
                egui::Stroke::new(1.0, Color32::from_gray(80)),
                egui::StrokeKind::Outside,
            );
            let font = egui::FontId::proportional(11.0);
            painter.text(
                bar.left_top() + egui::vec2(0.0, -3.0),
                egui::Align2::LEFT_BOTTOM,
                &h.label,
                font.clone(),
                Color32::from_gray(40),
            );
            painter.text(
                bar.left_bottom() + egui::vec2(0.0, 3.0),
                egui::Align2::LEFT_TOP,
                format!("{:.2}", h.vmin),
                font.clone(),
                Color32::from_gray(40),
            );
            painter.text(
                bar.right_bottom() + egui::vec2(0.0, 3.0),
                egui::Align2::RIGHT_TOP,
                format!("{:.2}", h.vmax),
                font,
                Color32::from_gray(40),
            );
            let note = painter.text(
                bar.center_bottom() + egui::vec2(0.0, 3.0),
                egui::Align2::CENTER_TOP,
                "blank: nothing reached",
                egui::FontId::proportional(10.0),
                Color32::from_gray(90),
            );
            if h.blocked.iter().any(|b| *b) {
                let c = crate::render::BLOCKED_COLOR;
                let swatch = egui::Rect::from_min_size(
                    egui::pos2(bar.left(), note.bottom() + 3.0),
                    egui::vec2(10.0, 10.0),
                );
                painter.rect_filled(swatch, 0.0, Color32::from_rgb(c[0], c[1], c[2]));
                painter.text(
                    swatch.right_center() + egui::vec2(4.0, 0.0),
                    egui::Align2::LEFT_CENTER,
                    "the robot's base collides",
                    egui::FontId::proportional(10.0),
                    Color32::from_gray(90),
                );
            }
        }
    }

    fn modals(&mut self, ctx: &egui::Context) {
        if let Some(r) = &self.state.recovery {
            let file = self.state.layouts[r.layout].file_name();
            let age = r
                .modified
                .and_then(|m| m.elapsed().ok())
                .map(|d| format!(" ({} ago)", super::autosave::human_age(d)))
                .unwrap_or_default();
            let mut choice = None;
            egui::Modal::new(egui::Id::unique("recover")).show(ctx, |ui| {
                ui.set_width(400.0);
                ui.heading("Recover unsaved changes?");
                ui.label(format!(
                    "{file} has changes that were never saved{age}; the app probably did not close normally. Recover them (then save), or discard them?"
                ));
                ui.add_space(10.0);
                ui.horizontal(|ui| {
                    if ui.button(RichText::new("Recover").strong()).clicked() {
                        choice = Some(true);
                    }
                    if ui.button("Discard").clicked() {
                        choice = Some(false);
                    }
                });
            });
            match choice {
                Some(true) => {
                    self.state.recover();
                }
                Some(false) => self.state.discard_recovery(),
                None => {}
            }
            return;
        }
        if let Some(action) = self.ui_state.pending.clone() {
            let what = match &action {
                Guarded::New => "starting a new scene",
                Guarded::Open | Guarded::OpenPath(_) => "opening another scene",
                Guarded::Quit => "quitting",
            };
            let names: Vec<String> = self
                .state
                .layouts
                .iter()
                .filter(|l| {
                    l.is_dirty()
                        && (matches!(action, Guarded::Quit) || l.label == self.state.layout().label)
                })
                .map(|l| format!("{} ({})", l.file_name(), l.label))
                .collect();
            let mut choice = None;
            egui::Modal::new(egui::Id::unique("unsaved")).show(ctx, |ui| {
                ui.set_width(380.0);
                ui.heading("Unsaved changes");
                ui.label(format!(
                    "{} has changes that are not saved. Save them before {what}?",
                    names.join(" and ")
                ));
                ui.add_space(10.0);
                ui.horizontal(|ui| {
                    if ui.button(RichText::new("Save").strong()).clicked() {
                        choice = Some(0);
                    }
                    if ui.button("Don't save").clicked() {
                        choice = Some(1);
                    }
                    if ui.button("Cancel").clicked() {
                        choice = Some(2);
                    }
                });
            });
            match choice {
                Some(0) => {
                    let ok = if matches!(action, Guarded::Quit) {
                        let mut ok = true;
                        for k in 0..self.state.layouts.len() {
                            if self.state.layouts[k].is_dirty() {
                                self.state.set_active(k);
                                ok &= self.save();
                            }
                        }
                        ok
                    } else {
                        self.save()
                    };
                    self.ui_state.pending = None;
                    if ok {
                        self.perform(action);
                    }
                }
                Some(1) => {
                    self.ui_state.pending = None;
                    self.perform(action);
                }
                Some(_) => self.ui_state.pending = None,
                None => {}
            }
        }
        super::analysis::window(ctx, &mut self.state);
        if self.ui_state.show_help {
            egui::Window::new("Controls")
                .open(&mut self.ui_state.show_help)
                .resizable(false)
                .collapsible(false)
                .show(ctx, |ui| {
                    egui::Grid::new("help")
                        .num_columns(2)
                        .spacing([16.0, 4.0])
                        .show(ui, |ui| {
                            for (k, v) in [
                                (
                                    "Left-drag an object",
                                    "move it on the floor (grid + wall snapping)",
                                ),
                                ("Alt + drag", "move without snapping"),
                                ("Left-drag empty space", "orbit"),
                                ("Right / middle drag, Shift+drag", "pan"),
                                ("Mouse wheel", "zoom"),
                                ("Ctrl+Z / Ctrl+Shift+Z", "undo / redo"),
                                ("Del", "delete the selected object"),
                                ("Ctrl+S, Ctrl+O, Ctrl+N", "save, open, new"),
                                ("F5", "run TOC"),
                            ] {
                                ui.label(RichText::new(k).strong());
                                ui.label(v);
                                ui.end_row();
                            }
                        });
                });
        }
    }
}

impl eframe::App for StudioApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        // eframe's measure of the previous frame: UI, tessellation and GPU submission.
        if let (Some(log), Some(cpu)) = (&mut self.frame_log, frame.info().cpu_usage) {
            log.frame_ms.push(cpu as f64 * 1e3);
        }
        StudioApp::ui(self, ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, RECENT_KEY, &self.state.recent);
        eframe::set_value(storage, TASK_KEY, &self.state.task);
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }
}

/// A file-name-safe version of a scene name.
fn sanitize(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "scene".into() } else { s }
}

/// A light, calm theme with one accent colour.
fn apply_style(ctx: &egui::Context) {
    let mut visuals = egui::Visuals::light();
    visuals.panel_fill = Color32::from_rgb(248, 249, 251);
    visuals.window_fill = Color32::from_rgb(252, 252, 253);
    visuals.extreme_bg_color = Color32::WHITE;
    visuals.faint_bg_color = Color32::from_rgb(243, 245, 248);
    visuals.selection.bg_fill = Color32::from_rgb(210, 226, 252);
    visuals.selection.stroke = egui::Stroke::new(1.0, run_panel::ACCENT);
    visuals.hyperlink_color = run_panel::ACCENT;
    visuals.widgets.noninteractive.bg_stroke =
        egui::Stroke::new(1.0, Color32::from_rgb(222, 226, 232));
    visuals.widgets.inactive.corner_radius = egui::CornerRadius::same(4);
    visuals.widgets.hovered.corner_radius = egui::CornerRadius::same(4);
    visuals.widgets.active.corner_radius = egui::CornerRadius::same(4);
    ctx.set_theme(egui::ThemePreference::Light);
    ctx.set_visuals_of(egui::Theme::Light, visuals);
    ctx.all_styles_mut(|s| {
        s.spacing.item_spacing = egui::vec2(8.0, 5.0);
        s.spacing.button_padding = egui::vec2(7.0, 3.0);
        s.spacing.interact_size.y = 22.0;
    });
}
