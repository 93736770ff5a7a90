//! Background TOC runs for interactive front ends: a named thread runs the search, reports
//! progress over a bounded channel and stops when cancelled. No GUI types here.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use super::scoring::Problem;
use super::search::{OptimizeResult, Progress, SearchParams, optimize};

/// What a running job reports.
#[derive(Debug, Clone)]
pub enum JobEvent {
    Progress(Progress),
    /// The final result, or the error message. Always the last event.
    Finished(Result<Box<OptimizeResult>, String>),
}

/// A running search. Dropping it cancels the search.
pub struct JobHandle {
    pub events: Receiver<JobEvent>,
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl JobHandle {
    /// Asks the search to stop after the current generation.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

impl Drop for JobHandle {
    fn drop(&mut self) {
        self.cancel();
        // The thread exits at the next generation; do not wait for it here.
        self.thread.take();
    }
}

fn send_progress(tx: &SyncSender<JobEvent>, e: JobEvent) {
    // Progress may be dropped when the receiver lags; the final event never is.
    match tx.try_send(e) {
        Ok(()) | Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {}
    }
}

/// Starts the search for `problem` on a background thread. `wake` is called after each event
/// (a GUI passes its repaint request).
pub fn spawn(
    problem: Arc<Problem>,
    params: SearchParams,
    wake: Box<dyn Fn() + Send + Sync>,
) -> std::io::Result<JobHandle> {
    spawn_warm(problem, params, Vec::new(), wake)
}

/// [`spawn`] warm-started from a previous set (`optimize_warm`); an empty set runs the full
/// search.
pub fn spawn_warm(
    problem: Arc<Problem>,
    params: SearchParams,
    warm: Vec<super::Config>,
    wake: Box<dyn Fn() + Send + Sync>,
) -> std::io::Result<JobHandle> {
    spawn_job(problem, params, warm, None, wake)
}

/// [`spawn_warm`], path-aware when `paths` is given: the full search keeps only goals with an
/// arm motion ([`super::paths::optimize_paths`]); a warm run re-plans its answer's motions.
pub fn spawn_job(
    problem: Arc<Problem>,
    params: SearchParams,
    warm: Vec<super::Config>,
    paths: Option<crate::motion::MotionParams>,
    wake: Box<dyn Fn() + Send + Sync>,
) -> std::io::Result<JobHandle> {
    let (tx, rx) = sync_channel(64);
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let thread = std::thread::Builder::new()
        .name("toc-search".into())
        .spawn(move || {
            let mut report = |p: &Progress| {
                send_progress(&tx, JobEvent::Progress(p.clone()));
                wake();
            };
            let result = match (&paths, warm.is_empty()) {
                (Some(m), true) => {
                    super::paths::optimize_paths(&problem, &params, m, &flag, &mut report)
                        .map(|r| r.0)
                }
                (None, true) => optimize(&problem, &params, &flag, &mut report),
                (_, false) => {
                    super::search::optimize_warm(&problem, &params, &warm, &flag, &mut report)
                        .and_then(|mut r| {
                            if let Some(m) = &paths {
                                r.motions = super::paths::result_motions(&problem, &r, m)?
                                    .into_iter()
                                    .map(|p| p.motion)
                                    .collect();
                            }
                            Ok(r)
                        })
                }
            };
            let _ = tx.send(JobEvent::Finished(
                result.map(Box::new).map_err(|e| e.to_string()),
            ));
            wake();
        })?;
    Ok(JobHandle {
        events: rx,
        cancel,
        thread: Some(thread),
    })
}
