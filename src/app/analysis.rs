//! The room survey (every task of the layout: configurations, P_R, P_M, Monte-Carlo success,
//! the goals that fail and why) and the layout design (the best placement of the objects the
//! scene lets move), each computed on a background thread and shown in its own window.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, sync_channel};

use egui::RichText;

use super::state::{AppState, Document};
use crate::eval::design::{Criterion, Design, DesignSetup, apply_layout, assemble};
use crate::eval::monte_carlo::McParams;
use crate::eval::survey::{SurveyRow, survey_task};
use crate::task::Task;
use crate::toc::robust::{ErrorModel, ErrorModelName};
use crate::toc::{Problem, ScoringParams, SearchParams};
use crate::world::Scene;

/// Monte-Carlo trials of the app's survey and design (the CLI defaults to 200).
pub const APP_TRIALS: usize = 100;
/// Seed of those trials: the evaluation's, so the app and the CLI agree.
pub const APP_MC_SEED: u64 = 100;

/// Which window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnalysisKind {
    Survey,
    Design,
}

impl AnalysisKind {
    pub fn title(self) -> &'static str {
        match self {
            AnalysisKind::Survey => "Room survey",
            AnalysisKind::Design => "Layout design",
        }
    }
}

enum Event {
    Progress(String, usize, usize),
    Survey(Box<SurveyRow>),
    Design(Box<Design>),
    Failed(String),
    Done,
}

/// A survey or design in progress. Dropping it cancels it.
pub struct AnalysisJob {
    rx: Receiver<Event>,
    cancel: Arc<AtomicBool>,
}

impl Drop for AnalysisJob {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

fn paper_mc(p: &Problem) -> McParams {
    McParams::with_errors(
        APP_TRIALS,
        APP_MC_SEED,
        &ErrorModel::for_problem(ErrorModelName::Paper, p),
    )
}

impl AnalysisJob {
    fn spawn(
        f: impl FnOnce(&(dyn Fn(Event) + Sync), &AtomicBool) + Send + 'static,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> Result<AnalysisJob, String> {
        let (tx, rx) = sync_channel(256);
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        std::thread::Builder::new()
            .name("toc-analysis".into())
            .spawn(move || {
                let send = |e: Event| {
                    let _ = tx.try_send(e);
                    wake();
                };
                f(&send, &flag);
                send(Event::Done);
            })
            .map_err(|e| format!("cannot start a thread: {e}"))?;
        Ok(AnalysisJob { rx, cancel })
    }

    /// Surveys every shipped task in `scene`.
    pub fn survey(
        scene: Scene,
        scene_path: Option<PathBuf>,
        person_offset: glam::DVec2,
        search: SearchParams,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> Result<AnalysisJob, String> {
        AnalysisJob::spawn(
            move |send, cancel| {
                let tasks = super::engine::task_names();
                for (k, t) in tasks.iter().enumerate() {
                    if cancel.load(Ordering::Relaxed) {
                        return;
                    }
                    send(Event::Progress(t.clone(), k, tasks.len()));
                    let row = super::engine::problem(&scene, scene_path.as_ref(), t, person_offset)
                        .and_then(|p| {
                            survey_task(
                                &p,
                                &search,
                                &paper_mc(&p),
                                &scene.name,
                                cancel,
                                &mut |_| {},
                            )
                        });
                    match row {
                        Ok(r) => send(Event::Survey(Box::new(r))),
                        Err(_) if cancel.load(Ordering::Relaxed) => return,
                        Err(e) => {
                            send(Event::Failed(format!("{t}: {e}")));
                            return;
                        }
                    }
                }
            },
            wake,
        )
    }

    /// Searches the layouts `scene`'s placements allow for `tasks`.
    pub fn design(
        scene: Scene,
        scene_path: Option<PathBuf>,
        tasks: Vec<String>,
        search: SearchParams,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> Result<AnalysisJob, String> {
        AnalysisJob::spawn(
            move |send, cancel| {
                let run = || -> Result<Design, String> {
                    let layouts = crate::eval::design::enumerate_layouts(&scene)?;
                    let engine = super::engine::engine_for(&scene, scene_path.as_ref())?;
                    let loaded: Vec<Task> = tasks
                        .iter()
                        .map(|t| Task::builtin(t).map_err(|e| e.to_string()))
                        .collect::<Result<_, _>>()?;
                    let setup = DesignSetup {
                        engine,
                        scene: scene.clone(),
                        tasks: loaded,
                        scoring: ScoringParams::default(),
                        search,
                        mc: &paper_mc,
                        criterion: Criterion::Mean,
                        finalists: 4,
                        cache: None,
                    };
                    let records = crate::eval::design::run_shard(
                        &setup,
                        &layouts,
                        1,
                        1,
                        cancel,
                        &|stage, done, total| {
                            send(Event::Progress(format!("{stage} stage"), done, total))
                        },
                    )?;
                    assemble(records, layouts.len(), 4, &Criterion::Mean, &tasks)
                };
                match run() {
                    Ok(d) => send(Event::Design(Box::new(d))),
                    Err(_) if cancel.load(Ordering::Relaxed) => {}
                    Err(e) => send(Event::Failed(e)),
                }
            },
            wake,
        )
    }
}

/// The window's state: the job, and what it found for which document.
#[derive(Default)]
pub struct Analysis {
    pub open: Option<AnalysisKind>,
    pub job: Option<AnalysisJob>,
    pub progress: Option<(String, usize, usize)>,
    pub survey: Vec<SurveyRow>,
    pub design: Option<Design>,
    /// The document the results were computed for (stale once it differs).
    pub document: Option<Document>,
    pub error: Option<String>,
}

impl Analysis {
    /// Drains the job's events; true when something changed.
    pub fn poll(&mut self) -> bool {
        let Some(job) = &self.job else {
            return false;
        };
        let mut changed = false;
        let mut done = false;
        loop {
            match job.rx.try_recv() {
                Ok(Event::Progress(what, k, n)) => self.progress = Some((what, k, n)),
                Ok(Event::Survey(r)) => self.survey.push(*r),
                Ok(Event::Design(d)) => self.design = Some(*d),
                Ok(Event::Failed(e)) => self.error = Some(e),
                Ok(Event::Done) | Err(TryRecvError::Disconnected) => done = true,
                Err(TryRecvError::Empty) => break,
            }
            changed = true;
            if done {
                break;
            }
        }
        if done {
            self.job = None;
            self.progress = None;
        }
        changed
    }
}

impl AppState {
    /// Starts the survey of the active layout (every shipped task) and opens its window.
    pub fn start_survey(&mut self) -> bool {
        let l = self.layout();
        let job = AnalysisJob::survey(
            l.doc.scene.clone(),
            l.path.clone(),
            l.doc.person_offset,
            self.params.clone(),
            self.wake_handle(),
        );
        self.start_analysis(AnalysisKind::Survey, job)
    }

    /// Starts the layout design of the active layout for `tasks` and opens its window.
    pub fn start_design(&mut self, tasks: Vec<String>) -> bool {
        let l = self.layout();
        if let Err(e) = crate::eval::design::enumerate_layouts(&l.doc.scene) {
            self.analysis.open = Some(AnalysisKind::Design);
            self.analysis.error = Some(e);
            return false;
        }
        let job = AnalysisJob::design(
            l.doc.scene.clone(),
            l.path.clone(),
            tasks,
            self.params.clone(),
            self.wake_handle(),
        );
        self.start_analysis(AnalysisKind::Design, job)
    }

    fn start_analysis(&mut self, kind: AnalysisKind, job: Result<AnalysisJob, String>) -> bool {
        let doc = self.doc().clone();
        let a = &mut self.analysis;
        a.open = Some(kind);
        a.error = None;
        a.survey.clear();
        a.design = None;
        match job {
            Ok(j) => {
                a.job = Some(j);
                a.document = Some(doc);
                a.progress = Some(("starting".into(), 0, 1));
                true
            }
            Err(e) => {
                a.error = Some(e);
                false
            }
        }
    }

    /// Opens a layout of the design as layout B, to compare it with A.
    pub fn open_design_layout_as_b(&mut self, rank: usize) {
        let Some(d) = &self.analysis.design else {
            return;
        };
        let Some(r) = d.ranked.get(rank) else {
            return;
        };
        let scene = apply_layout(&self.doc().scene, &r.moves);
        let index = r.index;
        self.set_active(0);
        self.duplicate_as_b();
        let doc = Document::new(scene);
        let b = self.layout_mut();
        b.doc = doc;
        self.info(format!(
            "Layout B is design layout {index} (rank {}): compare it with A",
            rank + 1
        ));
    }
}

/// Draws the survey or design window (when open).
pub fn window(ctx: &egui::Context, state: &mut AppState) {
    let Some(kind) = state.analysis.open else {
        return;
    };
    let mut open = true;
    let mut action: Option<usize> = None;
    let mut cancel = false;
    let stale = state
        .analysis
        .document
        .as_ref()
        .is_some_and(|d| state.layouts.iter().all(|l| l.doc != *d));
    egui::Window::new(kind.title())
        .open(&mut open)
        .default_width(720.0)
        .show(ctx, |ui| {
            let a = &state.analysis;
            if let Some((what, k, n)) = &a.progress {
                ui.horizontal(|ui| {
                    ui.add(
                        egui::ProgressBar::new(*k as f32 / (*n).max(1) as f32)
                            .text(format!("{what} {k}/{n}"))
                            .desired_width(360.0),
                    );
                    if ui.button("Cancel").clicked() {
                        cancel = true;
                    }
                });
            }
            if let Some(e) = &a.error {
                ui.colored_label(egui::Color32::from_rgb(200, 50, 40), e);
            }
            if stale {
                ui.colored_label(
                    egui::Color32::from_rgb(200, 50, 40),
                    "⚠ the layout changed since this was computed",
                );
            }
            ui.label(
                RichText::new(format!(
                    "Monte-Carlo: paper error model, {APP_TRIALS} trials (seed {APP_MC_SEED})"
                ))
                .small(),
            );
            match kind {
                AnalysisKind::Survey => survey_table(ui, &a.survey),
                AnalysisKind::Design => {
                    if let Some(d) = &a.design {
                        action = design_table(ui, d);
                    }
                }
            }
        });
    if cancel {
        state.analysis.job = None;
        state.analysis.progress = None;
        state.analysis.error = Some("cancelled".into());
    }
    if let Some(rank) = action {
        state.open_design_layout_as_b(rank);
    }
    if !open {
        state.analysis.open = None;
        state.analysis.job = None;
    }
}

fn survey_table(ui: &mut egui::Ui, rows: &[SurveyRow]) {
    egui::ScrollArea::vertical()
        .max_height(420.0)
        .show(ui, |ui| {
            egui::Grid::new("survey")
                .striped(true)
                .num_columns(6)
                .show(ui, |ui| {
                    for h in [
                        "task",
                        "configs",
                        "P_R",
                        "P_M",
                        "success (95 % CI)",
                        "goals not reached, and why",
                    ] {
                        ui.label(RichText::new(h).strong());
                    }
                    ui.end_row();
                    for r in rows {
                        ui.label(&r.task);
                        ui.label(r.configs.to_string());
                        ui.label(format!("{:.2}", r.reachability));
                        ui.label(format!("{:.3}", r.manipulability));
                        ui.label(format!(
                            "{:.0} % ({:.0}–{:.0} %)",
                            100.0 * r.success_rate,
                            100.0 * r.ci.0,
                            100.0 * r.ci.1
                        ));
                        ui.label(if r.why.is_empty() {
                            "–".to_string()
                        } else {
                            r.why.join("\n")
                        });
                        ui.end_row();
                    }
                });
        });
}

/// The ranked layouts; returns the rank whose "Open as B" was clicked.
fn design_table(ui: &mut egui::Ui, d: &Design) -> Option<usize> {
    let mut clicked = None;
    ui.label(format!(
        "{} layouts, {} buildable; tasks: {}",
        d.layouts_total,
        d.layouts_valid,
        d.tasks.join(", ")
    ));
    egui::Grid::new("design")
        .striped(true)
        .num_columns(5)
        .show(ui, |ui| {
            for h in ["rank", "what moves", "room score", "configurations", ""] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (i, r) in d.ranked.iter().enumerate() {
                ui.label((i + 1).to_string());
                ui.label(if r.moves.is_empty() {
                    "as it is now".to_string()
                } else {
                    crate::eval::design::describe_moves(&r.moves, false)
                });
                ui.label(format!("{:.3}", r.room_score(&d.criterion).unwrap_or(0.0)));
                ui.label(r.fine_configs().unwrap_or(0).to_string());
                if ui.button("Open as B").clicked() {
                    clicked = Some(i);
                }
                ui.end_row();
            }
        });
    clicked
}
