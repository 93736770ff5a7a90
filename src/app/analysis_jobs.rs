//! The survey's and the layout design's background jobs and what they found, apart from the
//! windows that show them (`analysis`), so the app state can hold them.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, sync_channel};

use super::document::Document;
use crate::eval::design::{Criterion, Design, DesignSetup, assemble};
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
