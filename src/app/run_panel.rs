//! The bottom panel: task and search settings, Run / Cancel with progress, the heatmap, the
//! results table and, with two layouts, the A/B score table.

use egui::{Color32, RichText};

use super::draw::HeatLayer;
use super::engine::{OptimizeResult, task_names};
use super::state::{AppState, Budget, Layout};

/// What the panel asks the app to do (things that need the viewport or dialogs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunAction {
    /// Look from configuration `config` of layout `layout`.
    ViewFrom {
        layout: usize,
        config: usize,
    },
    ExportJson,
    LoadJson,
}

pub const ACCENT: Color32 = Color32::from_rgb(37, 99, 235);
const GOOD: Color32 = Color32::from_rgb(22, 140, 64);
const BAD: Color32 = Color32::from_rgb(200, 50, 40);

fn section(ui: &mut egui::Ui, title: &str) {
    ui.label(
        RichText::new(title)
            .small()
            .strong()
            .color(Color32::from_gray(110)),
    );
}

/// Run controls (left part of the bottom panel).
pub fn run_controls(
    ui: &mut egui::Ui,
    state: &mut AppState,
    show_heatmap: &mut bool,
    layer: &mut HeatLayer,
) {
    section(ui, "OPTIMISE");
    egui::Grid::new("run_grid")
        .num_columns(2)
        .spacing([10.0, 6.0])
        .show(ui, |ui| {
            let l = ui.label("Task");
            egui::ComboBox::from_id_salt("task")
                .width(190.0)
                .selected_text(&state.task)
                .show_ui(ui, |ui| {
                    for t in task_names() {
                        let label = t.clone();
                        ui.selectable_value(&mut state.task, t, label);
                    }
                    ui.separator();
                    ui.label(egui::RichText::new("beyond the paper").small().weak());
                    for t in crate::task::extra_names() {
                        ui.selectable_value(&mut state.task, t.to_string(), t);
                    }
                })
                .response
                .labelled_by(l.id);
            ui.end_row();

            ui.label("Configurations");
            ui.horizontal(|ui| {
                ui.radio_value(&mut state.params.max_configs, 1, "at most 1");
                ui.radio_value(&mut state.params.max_configs, 2, "at most 2");
            });
            ui.end_row();

            let l = ui.label("Budget");
            let current = Budget::of(&state.params);
            ui.horizontal(|ui| {
                egui::ComboBox::from_id_salt("budget")
                    .width(100.0)
                    .selected_text(current.map(|b| b.label()).unwrap_or("Custom"))
                    .show_ui(ui, |ui| {
                        for b in Budget::ALL {
                            if ui.selectable_label(current == Some(b), b.label()).clicked() {
                                let p = b.params();
                                state.params.population = p.population;
                                state.params.max_iter = p.max_iter;
                                state.params.max_restarts = p.max_restarts;
                                state.params.tolfun = p.tolfun;
                                state.params.tolx = p.tolx;
                            }
                        }
                    })
                    .response
                    .labelled_by(l.id);
                ui.label(
                    RichText::new(format!(
                        "pop {} · ≤{} gen · {} restart{}",
                        state.params.population,
                        state.params.max_iter,
                        state.params.max_restarts,
                        if state.params.max_restarts == 1 {
                            ""
                        } else {
                            "s"
                        }
                    ))
                    .small()
                    .weak(),
                );
            });
            ui.end_row();

            let l = ui.label("Seed");
            ui.add(egui::DragValue::new(&mut state.params.seed).speed(1.0))
                .labelled_by(l.id);
            ui.end_row();

            ui.label("Arm motions");
            ui.checkbox(&mut state.plan_paths, "Plan arm motions")
                .on_hover_text(
                    "Path-aware TOC: a goal counts only if the arm can move to it without \
                     collision (ready → goals → ready); the result can then be played",
                );
            ui.end_row();
        });

    ui.add_space(6.0);
    let running = state.any_running();
    ui.horizontal(|ui| {
        let run = egui::Button::new(RichText::new("▶ Run").strong().color(Color32::WHITE))
            .fill(ACCENT)
            .min_size(egui::vec2(84.0, 28.0));
        if ui
            .add_enabled(!running, run)
            .on_hover_text("Optimise the robot's configurations for the task (background)")
            .clicked()
        {
            state.start_run();
        }
        if state.layouts.len() > 1
            && ui
                .add_enabled(
                    !running,
                    egui::Button::new("▶ Run A and B").min_size(egui::vec2(0.0, 28.0)),
                )
                .clicked()
        {
            state.start_run_all();
        }
        if ui
            .add_enabled(
                running,
                egui::Button::new("⏹ Cancel").min_size(egui::vec2(0.0, 28.0)),
            )
            .clicked()
        {
            state.cancel_run();
        }
    });
    for l in &state.layouts {
        if let Some(run) = &l.run {
            let (frac, text) = match &run.progress {
                Some(p) => {
                    let stage = (p.stage_index as f32
                        + (p.generation as f32 / run.params.max_iter.max(1) as f32).min(1.0))
                        / p.stages.max(1) as f32;
                    (
                        stage.clamp(0.0, 1.0),
                        format!(
                            "{} · {} evaluations · best {:.3}",
                            p.stage, p.evaluations, p.best_objective
                        ),
                    )
                }
                None => (0.0, "starting…".to_string()),
            };
            ui.add(
                egui::ProgressBar::new(frac)
                    .text(format!(
                        "{}: {text} · {:.0} s",
                        l.label,
                        run.started.elapsed().as_secs_f64()
                    ))
                    .animate(true),
            );
        }
    }

    ui.horizontal(|ui| {
        let busy = state.analysis.job.is_some();
        if ui
            .add_enabled(!busy, egui::Button::new("Survey all tasks"))
            .on_hover_text(
                "Every task in this layout: configurations, P_R, P_M, Monte-Carlo success and \
                 the goals that fail and why (background)",
            )
            .clicked()
        {
            state.start_survey();
        }
        if ui
            .add_enabled(!busy, egui::Button::new("Design layout"))
            .on_hover_text(
                "Where should the objects with a `placement` go for this task? Ranks the \
                 layouts by Monte-Carlo success (background)",
            )
            .clicked()
        {
            let task = state.task.clone();
            state.start_design(vec![task]);
        }
    });
    ui.checkbox(&mut state.live, "Live re-scoring while editing")
        .on_hover_text(
            "While you drag an object or a slider, the result's configurations are scored \
             again in the new layout (goals turn green or red) and a coarse heatmap follows; \
             on release, the full heatmap and a re-optimisation from the last result",
        );
    ui.add_space(8.0);
    section(ui, "HEATMAP OF BASE POSITIONS");
    ui.horizontal(|ui| {
        ui.checkbox(show_heatmap, "Show");
        let busy = state.layout().heatmap_job.is_some();
        if ui
            .add_enabled(!busy, egui::Button::new("Compute"))
            .on_hover_text("Best TOC score over 8 yaws at each floor cell (background)")
            .clicked()
        {
            *show_heatmap = true;
            state.start_heatmap();
        }
        let l = ui.label("cell");
        let mut cm = state.heatmap_resolution * 100.0;
        if ui
            .add(
                egui::DragValue::new(&mut cm)
                    .range(2.0..=50.0)
                    .speed(1.0)
                    .suffix(" cm"),
            )
            .labelled_by(l.id)
            .changed()
        {
            state.heatmap_resolution = cm / 100.0;
        }
        if state.layout().heatmap.is_some() && ui.small_button("Clear").clicked() {
            state.clear_heatmap();
        }
    });
    ui.horizontal(|ui| {
        ui.radio_value(layer, HeatLayer::Reach, "goals reached")
            .on_hover_text(
                "Fraction of the task's goals the arm reaches from each spot (best yaw)",
            );
        ui.radio_value(layer, HeatLayer::Score, "TOC score")
            .on_hover_text("The objective of one configuration at each spot (≥ 1: all goals)");
    });
    if let Some(h) = &state.layout().heatmap_job {
        let frac = if h.total > 0 {
            h.done as f32 / h.total as f32
        } else {
            0.0
        };
        ui.add(
            egui::ProgressBar::new(frac)
                .text(format!("heatmap rows {}/{}", h.done, h.total))
                .animate(true),
        );
    } else if state.layout().heatmap_is_stale() {
        ui.label(
            RichText::new("⚠ heatmap is from before the last edit")
                .small()
                .color(BAD),
        );
    } else if let Some(h) = &state.layout().heatmap
        && h.task != state.task
    {
        ui.label(
            RichText::new(format!("⚠ heatmap is for the task {}", h.task))
                .small()
                .color(BAD),
        );
    }
}

/// A small filled (or hollow) circle.
fn dot(ui: &mut egui::Ui, filled: bool, color: Color32) -> egui::Response {
    let (rect, r) = ui.allocate_exact_size(egui::vec2(12.0, 14.0), egui::Sense::hover());
    let c = rect.center();
    if filled {
        ui.painter().circle_filled(c, 4.5, color);
    } else {
        ui.painter()
            .circle_stroke(c, 4.0, egui::Stroke::new(1.3, color));
    }
    r
}

fn fmt_deg(rad: f64) -> String {
    format!("{:.0}°", rad.to_degrees())
}

/// Mean JLWKI over the goals a configuration reaches.
fn mean_jlwki(c: &super::engine::ConfigResult) -> f64 {
    let v: Vec<f64> = c
        .goals_reached
        .iter()
        .filter_map(|&k| c.jlwki.get(k).copied())
        .collect();
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Number of goals of a result (the length of the per-goal vectors).
fn goal_count(r: &OptimizeResult) -> usize {
    r.configs
        .iter()
        .map(|c| c.arm.len().max(c.jlwki.len()))
        .max()
        .unwrap_or(0)
}

/// The results of the active layout (right part of the bottom panel).
pub fn results(ui: &mut egui::Ui, state: &mut AppState) -> Option<RunAction> {
    let mut action = None;
    let active = state.active;
    let layout = state.layout();
    let stale = layout.result_is_stale();
    ui.horizontal(|ui| {
        section(ui, "RESULTS");
        if let Some(o) = &layout.outcome {
            ui.label(RichText::new(format!("{} · layout {}", o.task, layout.label)).small());
            if stale {
                match layout.live_score() {
                    Some(live) => {
                        let n: usize = live
                            .reached
                            .iter()
                            .flatten()
                            .collect::<std::collections::BTreeSet<_>>()
                            .len();
                        let color = if live.reachability >= 1.0 - 1e-9 {
                            GOOD
                        } else {
                            BAD
                        };
                        ui.label(
                            RichText::new(format!(
                                "live: P_R {:.2} ({n} goals) in this layout, re-scored in {:.0} ms",
                                live.reachability,
                                live.score_ms()
                            ))
                            .small()
                            .color(color),
                        )
                        .on_hover_text(
                            "The result's configurations scored again in the edited layout; \
                             on release a re-optimisation from them follows",
                        );
                    }
                    None => {
                        ui.label(
                            RichText::new("⚠ stale: the layout changed since this run")
                                .small()
                                .color(BAD),
                        )
                        .on_hover_text("Press Run again to update");
                    }
                }
                if layout.run.as_ref().is_some_and(|r| r.warm) {
                    ui.label(RichText::new("re-optimising…").small());
                }
            }
        }
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            if ui
                .add_enabled(
                    layout.outcome.is_some(),
                    egui::Button::new("Export JSON…").small(),
                )
                .clicked()
            {
                action = Some(RunAction::ExportJson);
            }
            if ui.small_button("Load JSON…").clicked() {
                action = Some(RunAction::LoadJson);
            }
        });
    });
    let Some(o) = layout.outcome.as_ref() else {
        ui.add_space(12.0);
        ui.label(
            RichText::new("No result yet. Pick a task and press ▶ Run: the best robot configurations appear here and in the 3-D view.")
                .weak(),
        );
        return action;
    };
    let r = &o.result;
    let n_goals = goal_count(r);
    let reached_any = (0..n_goals)
        .filter(|k| r.configs.iter().any(|c| c.goals_reached.contains(k)))
        .count();

    // Set summary.
    ui.horizontal_wrapped(|ui| {
        let chip = |ui: &mut egui::Ui, name: &str, value: String, color: Color32| {
            egui::Frame::new()
                .fill(Color32::from_rgb(241, 244, 249))
                .corner_radius(4.0)
                .inner_margin(egui::Margin::symmetric(8, 3))
                .show(ui, |ui| {
                    ui.label(RichText::new(name).small().weak());
                    ui.label(RichText::new(value).strong().color(color));
                });
        };
        chip(
            ui,
            "Objective",
            format!("{:.3}", r.objective),
            Color32::from_gray(30),
        );
        chip(
            ui,
            "P_R",
            format!("{:.2}", r.reachability),
            if r.reachability >= 1.0 - 1e-9 {
                GOOD
            } else {
                BAD
            },
        );
        chip(
            ui,
            "P_M",
            format!("{:.3}", r.manipulability),
            Color32::from_gray(30),
        );
        chip(
            ui,
            "Goals",
            format!("{reached_any}/{n_goals}"),
            if reached_any == n_goals { GOOD } else { BAD },
        );
        chip(
            ui,
            "Evaluations",
            format!("{}", r.evaluations),
            Color32::from_gray(30),
        );
        chip(
            ui,
            "Time",
            format!("{:.1} s", r.seconds),
            Color32::from_gray(30),
        );
    });
    ui.add_space(4.0);

    let dof_names: Vec<String> = r
        .configs
        .iter()
        .flat_map(|c| c.dofs.keys().cloned())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let shown = layout.shown_config;
    let mut select = None;
    egui::ScrollArea::horizontal().show(ui, |ui| {
        egui::Grid::new("results_table")
            .striped(true)
            .spacing([14.0, 5.0])
            .show(ui, |ui| {
                for h in ["", "Configuration", "x (m)", "y (m)", "yaw", "torso (m)"] {
                    ui.label(RichText::new(h).small().strong());
                }
                for d in &dof_names {
                    ui.label(RichText::new(d).small().strong());
                }
                for h in ["P_R", "mean JLWKI", "goals reached", ""] {
                    ui.label(RichText::new(h).small().strong());
                }
                ui.end_row();
                for (i, c) in r.configs.iter().enumerate() {
                    dot(
                        ui,
                        i == shown,
                        if i == shown {
                            ACCENT
                        } else {
                            Color32::from_gray(150)
                        },
                    )
                    .on_hover_text(if i == shown {
                        "drawn solid in the view"
                    } else {
                        "drawn as a ghost in the view"
                    });
                    let label = ui
                        .selectable_label(shown == i, format!("Configuration {}", i + 1))
                        .on_hover_text("Click: draw it solid · double-click: view from it");
                    if label.clicked() {
                        select = Some(i);
                    }
                    if label.double_clicked() {
                        action = Some(RunAction::ViewFrom {
                            layout: active,
                            config: i,
                        });
                    }
                    ui.label(format!("{:.3}", c.base[0]));
                    ui.label(format!("{:.3}", c.base[1]));
                    ui.label(fmt_deg(c.base[2]));
                    ui.label(format!("{:.3}", c.torso));
                    for d in &dof_names {
                        ui.label(match c.dofs.get(d) {
                            Some(v) if d.ends_with("headrest") => fmt_deg(*v),
                            Some(v) => format!("{v:.3}"),
                            None => "–".into(),
                        });
                    }
                    let pr = if n_goals > 0 {
                        c.goals_reached.len() as f64 / n_goals as f64
                    } else {
                        0.0
                    };
                    ui.label(format!("{pr:.2}"));
                    ui.label(format!("{:.3}", mean_jlwki(c)));
                    ui.horizontal(|ui| {
                        ui.spacing_mut().item_spacing.x = 2.0;
                        for k in 0..n_goals {
                            let hit = c.goals_reached.contains(&k);
                            dot(ui, hit, if hit { GOOD } else { Color32::from_gray(170) })
                                .on_hover_text(format!(
                                    "goal {}: {}",
                                    k + 1,
                                    if hit { "reached" } else { "not reached" }
                                ));
                        }
                        ui.label(
                            RichText::new(format!("{}/{}", c.goals_reached.len(), n_goals)).small(),
                        );
                    });
                    if ui
                        .small_button("👁 View from")
                        .on_hover_text("Look from this configuration's head toward the goals")
                        .clicked()
                    {
                        select = Some(i);
                        action = Some(RunAction::ViewFrom {
                            layout: active,
                            config: i,
                        });
                    }
                    ui.end_row();
                }
            });
    });
    // Which goal the arm is drawn at.
    let mut goal = layout.shown_goal;
    ui.horizontal(|ui| {
        let l = ui.label(RichText::new("Arm shown at").small());
        egui::ComboBox::from_id_salt("arm_goal")
            .width(150.0)
            .selected_text(match goal {
                None => "first reached goal".to_string(),
                Some(k) => format!("goal {}", k + 1),
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut goal, None, "first reached goal");
                for k in 0..n_goals {
                    ui.selectable_value(&mut goal, Some(k), format!("goal {}", k + 1));
                }
            })
            .response
            .labelled_by(l.id);
    });
    let play = motion_controls(ui, layout);
    let l = state.layout_mut();
    if let Some(p) = play
        && p != l.playback
    {
        l.playback = p;
        l.output_revision += 1;
    }
    if goal != l.shown_goal {
        l.shown_goal = goal;
        l.output_revision += 1;
    }
    if let Some(i) = select
        && i != l.shown_config
    {
        l.shown_config = i;
        l.output_revision += 1;
    }
    action
}

/// ▶ Play for the shown configuration's arm motion: play/pause, the timeline, speed and
/// loop, and each leg without a motion in red with the reason. Returns the new playback.
fn motion_controls(ui: &mut egui::Ui, layout: &Layout) -> Option<super::state::Playback> {
    let o = layout.outcome.as_ref()?;
    let Some(m) = layout.shown_motion() else {
        if !o.result.motions.is_empty() && layout.result_is_stale() {
            ui.label(
                RichText::new("The motions are stale: run again")
                    .small()
                    .color(BAD),
            );
        } else if o.result.motions.is_empty() {
            ui.label(
                RichText::new("No arm motion: tick \"Plan arm motions\" and run to play the task")
                    .small()
                    .weak(),
            );
        }
        return None;
    };
    let mut p = layout.playback.clone();
    ui.horizontal(|ui| {
        let label = if p.playing { "⏸ Pause" } else { "▶ Play" };
        if ui
            .button(label)
            .on_hover_text("Move the arm through the task: ready → goals → ready")
            .clicked()
        {
            p.playing = !p.playing;
            if p.playing && p.t.is_none_or(|t| t >= m.duration) {
                p.t = Some(0.0);
            }
        }
        let mut t = p.t.unwrap_or(0.0);
        let l = ui.label(RichText::new("Time (s)").small());
        if ui
            .add(egui::Slider::new(&mut t, 0.0..=m.duration.max(1e-3)).max_decimals(1))
            .labelled_by(l.id)
            .changed()
        {
            p.t = Some(t);
        }
        let l = ui.label(RichText::new("Speed").small());
        egui::ComboBox::from_id_salt("play_speed")
            .width(60.0)
            .selected_text(format!("{}×", p.speed))
            .show_ui(ui, |ui| {
                for s in [0.25, 0.5, 1.0, 2.0, 4.0] {
                    ui.selectable_value(&mut p.speed, s, format!("{s}×"));
                }
            })
            .response
            .labelled_by(l.id);
        ui.checkbox(&mut p.looping, "Loop");
        if p.t.is_some()
            && ui
                .small_button("⏹ Goal poses")
                .on_hover_text("Show the arm at its goal pose again")
                .clicked()
        {
            p = super::state::Playback::default();
        }
        let ok = m.legs.iter().filter(|l| l.ok).count();
        ui.label(
            RichText::new(format!(
                "configuration {}: {:.1} s, {:.1} rad of joint travel, {ok}/{} legs with a motion",
                m.config + 1,
                m.duration,
                m.travel,
                m.legs.len()
            ))
            .small()
            .color(if m.complete { GOOD } else { BAD }),
        );
    });
    for leg in m.legs.iter().filter(|l| !l.ok) {
        let to = match leg.to_goal {
            Some(g) => format!("goal {}", g + 1),
            None => "the ready pose".into(),
        };
        ui.label(
            RichText::new(format!(
                "✖ no motion to {to}: {}",
                leg.reason.as_deref().unwrap_or("unknown")
            ))
            .small()
            .color(BAD),
        );
    }
    Some(p)
}

fn score_cell(l: &Layout) -> Option<&OptimizeResult> {
    l.outcome.as_ref().map(|o| o.result.as_ref())
}

/// The A/B score table.
pub fn compare_table(ui: &mut egui::Ui, state: &AppState) {
    section(ui, "A / B COMPARISON");
    egui::Grid::new("compare_table")
        .striped(true)
        .spacing([18.0, 5.0])
        .show(ui, |ui| {
            ui.label("");
            for l in &state.layouts {
                ui.label(RichText::new(format!("{} · {}", l.label, l.file_name())).strong());
            }
            ui.end_row();
            type Row = (&'static str, fn(&OptimizeResult) -> String);
            let rows: [Row; 6] = [
                ("Objective", |r| format!("{:.3}", r.objective)),
                ("P_R (reachability)", |r| format!("{:.2}", r.reachability)),
                ("P_M (manipulability)", |r| {
                    format!("{:.3}", r.manipulability)
                }),
                ("Configurations", |r| format!("{}", r.configs.len())),
                ("Goals reached", |r| {
                    let n = goal_count(r);
                    let k = (0..n)
                        .filter(|k| r.configs.iter().any(|c| c.goals_reached.contains(k)))
                        .count();
                    format!("{k}/{n}")
                }),
                ("Time", |r| format!("{:.1} s", r.seconds)),
            ];
            let best = state
                .layouts
                .iter()
                .enumerate()
                .filter_map(|(i, l)| score_cell(l).map(|r| (i, r.objective)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i);
            for (name, f) in rows {
                ui.label(name);
                for (i, l) in state.layouts.iter().enumerate() {
                    match score_cell(l) {
                        Some(r) => {
                            let mut t = RichText::new(f(r));
                            if name == "Objective" && best == Some(i) && state.layouts.len() > 1 {
                                t = t.strong().color(GOOD);
                            }
                            if l.result_is_stale() {
                                t = t.italics();
                            }
                            ui.label(t);
                        }
                        None => {
                            ui.label(RichText::new("not run").weak());
                        }
                    }
                }
                ui.end_row();
            }
        });
}
