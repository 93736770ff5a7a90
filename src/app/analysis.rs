//! The room survey (every task of the layout: configurations, P_R, P_M, Monte-Carlo success,
//! the goals that fail and why) and the layout design (the best placement of the objects the
//! scene lets move), each computed on a background thread and shown in its own window.

use egui::RichText;

pub use super::analysis_jobs::{APP_MC_SEED, APP_TRIALS, Analysis, AnalysisJob, AnalysisKind};
use super::document::Document;
use super::state::AppState;
use crate::eval::design::{Design, apply_layout};
use crate::eval::survey::SurveyRow;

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
