//! The desktop app driven headless through egui_kittest: widgets are found by their
//! accessible labels, the logic is checked on the app's state.
#![cfg(feature = "gui")]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::DVec3;
use toc_studio::app::edits::NewObject;
use toc_studio::app::engine::SearchParams;
use toc_studio::app::gpu::GpuContext;
use toc_studio::app::{Dialogs, NoDialogs, Selection, StudioApp};
use toc_studio::world::{ObjectKind, Scene};

const SIZE: [f32; 2] = [1400.0, 900.0];

fn default_scene() -> PathBuf {
    // Relative, so messages (and the snapshot) do not depend on the checkout's location.
    PathBuf::from("scenes/bed_wall.ron")
}

fn app() -> StudioApp {
    StudioApp::new(Some(&default_scene()), None, Box::new(NoDialogs))
}

fn harness(app: StudioApp) -> Harness<'static, StudioApp> {
    let mut h = Harness::builder()
        .with_size(SIZE)
        .build_ui_state(|ui, app: &mut StudioApp| app.ui(ui), app);
    h.run();
    h
}

#[test]
fn add_a_wall_and_undo_it() {
    let mut h = harness(app());
    assert_eq!(h.state().state.scene().objects.len(), 2);
    h.get_by_label("➕ Add").click();
    h.run();
    h.get_by_label("Wall").click();
    h.run();
    let scene = h.state().state.scene();
    assert_eq!(scene.objects.len(), 3);
    assert_eq!(scene.objects[2].name, "wall 2");
    assert!(matches!(scene.objects[2].kind, ObjectKind::Wall { .. }));
    assert_eq!(h.state().state.selection(), Some(Selection::Object(2)));
    // The tree shows it, and the layout is modified.
    h.get_by_role_and_label(Role::Button, "wall 2");
    assert!(h.state().state.layout().is_dirty());

    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().state.scene().objects.len(), 2);
    assert!(h.query_by_role_and_label(Role::Button, "wall 2").is_none());
    assert!(!h.state().state.layout().is_dirty());

    // Redo brings it back; the toolbar's Undo removes it again.
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(h.state().state.scene().objects.len(), 3);
    h.get_by_label("⟲ Undo").click();
    h.run();
    assert_eq!(h.state().state.scene().objects.len(), 2);
}

#[test]
fn move_the_bed_by_its_numeric_field() {
    let mut h = harness(app());
    h.get_by_role_and_label(Role::Button, "bed").click();
    h.run();
    assert_eq!(h.state().state.selection(), Some(Selection::Object(1)));
    h.get_by_label("x (m)").set_value_accesskit(0.75);
    h.run();
    let bed = &h.state().state.scene().objects[1];
    assert_eq!(bed.name, "bed");
    assert!((bed.pose.x - 0.75).abs() < 1e-12, "{}", bed.pose.x);
    assert_eq!(
        h.state().state.layout().history.undo_label(),
        Some("Set x (m)")
    );
    // The bed's height slider.
    h.get_by_role_and_label(Role::Slider, "Bed height")
        .set_value_accesskit(0.2);
    h.run();
    let ObjectKind::Bed { height, .. } = h.state().state.scene().objects[1].kind else {
        panic!("not a bed");
    };
    assert!((height - 0.2).abs() < 1e-12);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().state.scene().objects[1].pose.x, 0.0);
}

#[test]
fn an_invalid_edit_is_refused_with_a_message() {
    let mut h = harness(app());
    h.get_by_role_and_label(Role::Button, "bed").click();
    h.run();
    // The person lies on the bed: deleting it is refused, nothing changes.
    h.key_press(Key::Delete);
    h.run();
    assert_eq!(h.state().state.scene().objects.len(), 2);
    let msg = h.state().state.message.clone().expect("a message");
    assert_eq!(msg.level, toc_studio::app::state::Level::Error);
    assert!(msg.text.contains("the person is on"), "{}", msg.text);
    h.get_by_label_contains("Delete refused");
    // A duplicate name is refused by the scene's validation.
    let ok = h.state_mut().state.edit("Rename", None, |d| {
        d.scene.objects[1].name = "wall".into();
    });
    assert!(!ok);
    assert_eq!(h.state().state.scene().objects[1].name, "bed");
    assert!(!h.state().state.layout().history.can_undo());
}

#[test]
fn open_and_save_a_scene_in_a_temp_dir() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("bedroom.ron");
    std::fs::copy("scenes/bedroom.ron", &src).unwrap();
    let mut h = harness(app());
    let state = &mut h.state_mut().state;
    state.open(&src).expect("opens");
    assert_eq!(state.scene().name, "bedroom");
    assert_eq!(state.layout().path.as_deref(), Some(src.as_path()));
    assert!(!state.layout().is_dirty());
    assert_eq!(
        state.recent.first().map(|p| p.file_name()),
        Some(src.file_name())
    );

    // Edit, save as a new file, read it back.
    state.add_object(toc_studio::app::edits::NewObject::Table);
    assert!(state.layout().is_dirty());
    let out = dir.path().join("bedroom_table.ron");
    state.save_as(&out).expect("saves");
    assert!(!state.layout().is_dirty());
    let back = Scene::load(&out).expect("reloads");
    assert_eq!(&back, state.scene());
    assert!(back.objects.iter().any(|o| o.name == "table"));
    // No temporary file left behind.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");

    // Save goes to the same file.
    state.edit("Move", None, |d| d.scene.objects[0].pose.x += 0.1);
    state.save().expect("saves");
    assert_eq!(&Scene::load(&out).unwrap(), state.scene());

    // A broken file is refused with a message naming it; the open scene stays.
    let bad = dir.path().join("bad.ron");
    std::fs::write(&bad, "(version: 1, name: \"x\", room: oops)").unwrap();
    assert!(state.open(&bad).is_err());
    assert_eq!(state.scene().name, "bedroom");
    let msg = state.message.as_ref().unwrap().text.clone();
    assert!(msg.contains("bad.ron"), "{msg}");
}

/// A click (press and release without moving) at `p`, then frames until the UI settles.
fn click_at(h: &mut Harness<'static, StudioApp>, p: egui::Pos2) {
    h.hover_at(p);
    h.step();
    h.drag_at(p);
    h.step();
    h.drop_at(p);
    h.run();
}

/// Screen position of a world point in layout 0's viewport.
fn screen_pos(h: &mut Harness<'static, StudioApp>, p: DVec3) -> egui::Pos2 {
    let app = h.state_mut();
    let rect = app.ui_state.viewport_rects[0].expect("viewport drawn");
    let view = app.scene_view(0).expect("view");
    let aspect = (rect.width() / rect.height()) as f64;
    let cam = app.ui_state.viewports[0].current_camera(&view, aspect);
    let bounds = view.bounds;
    let px = cam
        .project(p, rect.width() as u32, rect.height() as u32, &bounds)
        .expect("in front of the camera");
    rect.min + egui::vec2(px[0] as f32, px[1] as f32)
}

#[test]
fn drag_a_nightstand_in_the_top_view_until_it_snaps_to_the_wall() {
    let mut h = harness(app());
    h.state_mut().state.add_object(NewObject::Nightstand);
    let i = h.state().state.scene().objects.len() - 1;
    h.state_mut().state.edit("Place", None, |d| {
        d.scene.objects[i].pose.x = 1.2;
        d.scene.objects[i].pose.y = 1.0;
    });
    h.get_by_label("Top").click();
    h.run();
    h.state_mut().state.select(None);
    let from = screen_pos(&mut h, DVec3::new(1.2, 1.0, 0.0));
    // Dragging an object that is not selected orbits the camera and moves nothing.
    h.hover_at(from);
    h.step();
    h.drag_at(from);
    h.step();
    for k in 1..=4 {
        h.hover_at(from + egui::vec2(10.0 * k as f32, 0.0));
        h.step();
    }
    h.drop_at(from + egui::vec2(40.0, 0.0));
    h.run();
    assert_eq!(
        (
            h.state().state.scene().objects[i].pose.x,
            h.state().state.scene().objects[i].pose.y
        ),
        (1.2, 1.0)
    );
    assert_eq!(
        h.state().ui_state.viewports[0].preset,
        None,
        "the camera orbited"
    );
    h.get_by_label("Top").click();
    h.run();
    // A click selects it; then a drag moves it.
    click_at(&mut h, from);
    assert_eq!(h.state().state.selection(), Some(Selection::Object(i)));
    // Drop 2.7 cm from the wall's face (x = -0.087 + 0.225 + 0.027).
    let to = screen_pos(&mut h, DVec3::new(0.165, 1.012, 0.0));
    h.hover_at(from);
    h.step();
    h.drag_at(from);
    h.step();
    for k in 1..=8 {
        h.hover_at(from + (to - from) * (k as f32 / 8.0));
        h.step();
    }
    h.drop_at(to);
    h.run();
    let o = &h.state().state.scene().objects[i];
    // Flush against the wall in x, on the 5 cm grid in y.
    assert!(
        (o.pose.x - (-0.0925 + 0.0055 + 0.225)).abs() < 1e-6,
        "x = {}",
        o.pose.x
    );
    assert!((o.pose.y - 1.0).abs() < 1e-6, "y = {}", o.pose.y);
    assert_eq!(h.state().state.selection(), Some(Selection::Object(i)));
    // The whole drag is one undo step.
    assert_eq!(
        h.state().state.layout().history.undo_label(),
        Some("Move nightstand")
    );
    h.state_mut().state.undo();
    let o = &h.state().state.scene().objects[i];
    assert_eq!((o.pose.x, o.pose.y), (1.2, 1.0));
    // A click in the view picks the bed.
    let bed = screen_pos(&mut h, DVec3::new(1.8, 0.3, 0.5));
    click_at(&mut h, bed);
    assert_eq!(h.state().state.selection(), Some(Selection::Object(1)));
}

#[test]
fn new_with_unsaved_changes_asks_first() {
    let mut h = harness(app());
    h.state_mut()
        .state
        .add_object(toc_studio::app::edits::NewObject::Nightstand);
    h.run();
    h.get_by_label("🗋 New").click();
    h.run();
    h.get_by_label("Unsaved changes");
    h.get_by_label("Cancel").click();
    h.run();
    assert_eq!(h.state().state.scene().objects.len(), 3);
    h.get_by_label("🗋 New").click();
    h.run();
    h.get_by_label("Don't save").click();
    h.run();
    assert_eq!(h.state().state.scene().objects.len(), 1);
    assert!(h.query_by_label("Unsaved changes").is_none());
}

#[test]
fn a_loaded_result_fills_the_table_and_goes_stale_after_an_edit() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("result.json");
    std::fs::write(&p, RESULT_JSON).unwrap();
    let mut h = harness(app());
    h.state_mut().state.load_result_json(&p).expect("loads");
    h.run();
    h.get_by_label("Configuration 1");
    h.get_by_label("Configuration 2");
    assert!(!h.state().state.layout().result_is_stale());
    h.get_by_label("Configuration 2").click();
    h.run();
    assert_eq!(h.state().state.layout().shown_config, 1);
    // "View from" puts the camera at that configuration's head.
    h.get_all_by_label("👁 View from").nth(1).unwrap().click();
    h.run();
    assert_eq!(h.state().ui_state.viewports[0].from_config, Some(1));
    let view = h.state_mut().scene_view(0).unwrap();
    let cam = h.state().ui_state.viewports[0].current_camera(&view, 1.5);
    let (eye, _) = view.robot_eyes[1];
    assert!((cam.eye - eye).length() < 1e-9);
    // The head of the robot at (1.2, 0.8), above the floor.
    assert!(
        (cam.eye.truncate() - glam::DVec2::new(1.2, 0.8)).length() < 0.4,
        "{}",
        cam.eye
    );
    assert!(cam.eye.z > 1.0, "{}", cam.eye);
    // Without live re-scoring an edit leaves the result stale until the next run.
    h.state_mut().state.live = false;
    h.state_mut()
        .state
        .edit("Move", None, |d| d.scene.objects[0].pose.x -= 0.05);
    h.run();
    assert!(h.state().state.layout().result_is_stale());
    h.get_by_label_contains("stale");
    // A file that is not a result names the file, line and column.
    std::fs::write(&p, "{\"task\": 3}").unwrap();
    let e = h.state_mut().state.load_result_json(&p).unwrap_err();
    assert!(e.contains("result.json:1:"), "{e}");
}

/// A two-configuration result in the format `toc-studio optimize` prints.
const RESULT_JSON: &str = r#"{
  "task": "shaving", "scene": "bed_wall", "seed": 1, "person_offset": [0.0, 0.0],
  "configs": [
    {"base": [1.0, -0.7, 1.2], "torso": 0.2, "dofs": {"bed.height": 0.1, "bed.headrest": 0.3},
     "goals_reached": [0, 1], "jlwki": [0.4, 0.5, 0.0],
     "arm": [[0.3, 0.2, 0.0, -1.0, 0.0, -0.5, 0.0], [0.2, 0.1, 0.0, -1.1, 0.0, -0.4, 0.0], null]},
    {"base": [1.2, 0.8, -1.5], "torso": 0.1, "dofs": {"bed.height": 0.1, "bed.headrest": 0.3},
     "goals_reached": [2], "jlwki": [0.0, 0.0, 0.3],
     "arm": [null, null, [0.1, 0.2, 0.0, -0.9, 0.0, -0.6, 0.0]]}
  ],
  "objective": 1.4, "reachability": 1.0, "manipulability": 0.4, "evaluations": 1000, "seconds": 2.5,
  "by_cardinality": []
}"#;

/// Steps the harness until no run is active, at most `max_steps` frames of ~10 ms.
fn step_until_idle(h: &mut Harness<'static, StudioApp>, max_steps: usize) -> usize {
    step_while(h, max_steps, |app| app.state.any_running())
}

/// Steps frames (10 ms apart) while `busy` holds; returns how many it took.
fn step_while(
    h: &mut Harness<'static, StudioApp>,
    max_steps: usize,
    busy: impl Fn(&StudioApp) -> bool,
) -> usize {
    for k in 0..max_steps {
        h.step();
        if !busy(h.state()) {
            return k;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("still busy after {max_steps} frames");
}

#[test]
fn run_toc_with_a_small_budget_and_see_the_result_table() {
    let mut h = harness(app());
    h.state_mut().state.params = quick_params();
    assert!(h.query_by_label("Configuration 1").is_none());
    h.get_by_label("▶ Run").click();
    h.step();
    assert!(
        h.state().state.any_running(),
        "{:?}",
        h.state().state.message
    );
    step_until_idle(&mut h, 6000);
    h.run();
    let layout = h.state().state.layout();
    let outcome = layout.outcome.as_ref().expect("a result");
    assert_eq!(outcome.task, "shaving");
    let r = &outcome.result;
    assert!(r.objective.is_finite() && r.evaluations > 0);
    assert!((1..=1).contains(&r.configs.len()), "{}", r.configs.len());
    assert!(!layout.result_is_stale());
    h.get_by_label("Configuration 1");
    h.get_by_label_contains("Objective");
    // Editing (live re-scoring off) marks it stale.
    h.state_mut().state.live = false;
    h.state_mut()
        .state
        .edit("Move", None, |d| d.scene.objects[1].pose.y += 0.05);
    h.run();
    h.get_by_label_contains("stale");
}

#[test]
fn the_ui_keeps_drawing_frames_while_a_run_is_in_progress() {
    let mut h = harness(app());
    // A budget far larger than the frames below (no convergence test, 1000 generations):
    // the run is still going when they are done.
    h.state_mut().state.params = SearchParams {
        max_configs: 2,
        tolfun: 0.0,
        tolx: 0.0,
        ..SearchParams::default()
    };
    h.get_by_label("▶ Run").click();
    let mut ms = Vec::new();
    let mut saw_progress = false;
    for _ in 0..60 {
        let t = Instant::now();
        h.step();
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        saw_progress |= h
            .state()
            .state
            .layout()
            .run
            .as_ref()
            .is_some_and(|r| r.progress.is_some());
        std::thread::sleep(Duration::from_millis(20));
    }
    // Never waited for the run: 60 frames went by and it is still running, with progress.
    assert!(
        h.state().state.any_running(),
        "{:?}",
        h.state().state.message
    );
    assert!(saw_progress, "no progress arrived while the run was going");
    h.get_by_label_contains("evaluations · best");
    ms.sort_by(|a, b| a.total_cmp(b));
    eprintln!(
        "frame (harness.step) while running: median {:.2} ms, p95 {:.2} ms, max {:.2} ms over {} frames",
        ms[ms.len() / 2],
        ms[ms.len() * 95 / 100],
        ms[ms.len() - 1],
        ms.len()
    );
    h.get_by_label("⏹ Cancel").click();
    h.step();
    assert!(!h.state().state.any_running());
}

/// Dialogs that answer with fixed paths (no window opens).
struct FixedDialogs {
    dir: PathBuf,
}

impl Dialogs for FixedDialogs {
    fn open_scene(&mut self) -> Option<PathBuf> {
        Some(self.dir.join("scene.ron"))
    }
    fn save_scene(&mut self, _: &str) -> Option<PathBuf> {
        Some(self.dir.join("scene.ron"))
    }
    fn save_png(&mut self, _: &str) -> Option<PathBuf> {
        Some(self.dir.join("view.png"))
    }
    fn save_json(&mut self, _: &str) -> Option<PathBuf> {
        Some(self.dir.join("result.json"))
    }
    fn open_json(&mut self) -> Option<PathBuf> {
        Some(self.dir.join("result.json"))
    }
}

fn quick_params() -> SearchParams {
    SearchParams {
        population: 8,
        max_iter: 5,
        max_restarts: 0,
        max_configs: 1,
        ..SearchParams::default()
    }
}

#[test]
fn export_the_view_as_png_and_the_result_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let dialogs = FixedDialogs {
        dir: dir.path().to_path_buf(),
    };
    let mut h = harness(StudioApp::new(
        Some(&default_scene()),
        None,
        Box::new(dialogs),
    ));
    h.state_mut().state.params = quick_params();
    h.get_by_label("▶ Run").click();
    step_until_idle(&mut h, 6000);
    h.run();
    // PNG: rendered offscreen at the viewport's aspect, 1600 px on the long side.
    h.get_by_label("📷 Export PNG").click();
    h.run();
    let png = dir.path().join("view.png");
    let msg = h.state().state.message.clone().unwrap();
    if let Ok(img) = image::open(&png) {
        let img = img.to_rgba8();
        let rect = h.state().ui_state.viewport_rects[0].unwrap();
        assert_eq!(img.width().max(img.height()), 1600);
        let aspect = img.width() as f32 / img.height() as f32;
        assert!((aspect - rect.width() / rect.height()).abs() < 0.01);
        // Not blank: many distinct colours.
        let mut colours: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
        colours.sort();
        colours.dedup();
        assert!(colours.len() > 500, "{} colours", colours.len());
    } else {
        // Only acceptable when the machine has no graphics adapter at all.
        assert!(msg.text.contains("no graphics adapter"), "{}", msg.text);
    }
    // JSON: the same result, readable back.
    h.get_by_label("Export JSON…").click();
    h.run();
    let text = std::fs::read_to_string(dir.path().join("result.json")).unwrap();
    let back: toc_studio::app::engine::OptimizeResult = serde_json::from_str(&text).unwrap();
    let r = h
        .state()
        .state
        .layout()
        .outcome
        .as_ref()
        .unwrap()
        .result
        .clone();
    // (serde_json's default float parsing may differ in the last bit.)
    assert_eq!(
        (back.task.as_str(), back.configs.len()),
        (r.task.as_str(), r.configs.len())
    );
    assert!((back.objective - r.objective).abs() < 1e-12);
    for (a, b) in back.configs.iter().zip(&r.configs) {
        assert_eq!(a.goals_reached, b.goals_reached);
        assert!(
            a.base
                .iter()
                .zip(&b.base)
                .all(|(x, y)| (x - y).abs() < 1e-12)
        );
    }
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

#[test]
fn compare_two_layouts_wall_and_no_wall() {
    let mut h = harness(app());
    h.state_mut().state.params = quick_params();
    h.get_by_label("⊞ Compare A/B").click();
    h.run();
    let st = &h.state().state;
    assert_eq!(st.layouts.len(), 2);
    assert_eq!(st.active, 1);
    assert!(h.state().ui_state.compare);
    // In B, delete the wall.
    h.get_by_role_and_label(Role::Button, "wall").click();
    h.run();
    h.key_press(Key::Delete);
    h.run();
    assert_eq!(h.state().state.layouts[1].doc.scene.objects.len(), 1);
    assert_eq!(h.state().state.layouts[0].doc.scene.objects.len(), 2);
    // Both viewports are drawn side by side.
    let [a, b] = h.state().ui_state.viewport_rects;
    let (a, b) = (a.unwrap(), b.unwrap());
    assert!(a.right() <= b.left() && (a.width() - b.width()).abs() < 1.0);
    h.get_by_label("▶ Run A and B").click();
    step_until_idle(&mut h, 12000);
    h.run();
    for l in &h.state().state.layouts {
        assert!(l.outcome.is_some(), "layout {} has no result", l.label);
    }
    h.get_by_label("A / B COMPARISON");
    h.get_by_label("A · bed_wall.ron");
    h.get_by_label("B · untitled");
    assert!(h.query_by_label("not run").is_none());
}

#[test]
fn the_heatmap_is_computed_in_the_background_and_drawn_on_the_floor() {
    let mut h = harness(app());
    h.state_mut().state.heatmap_resolution = 0.5;
    h.get_by_label("Compute").click();
    h.step();
    assert!(h.state().state.layout().heatmap_job.is_some());
    for _ in 0..6000 {
        h.step();
        if h.state().state.layout().heatmap_job.is_none() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    h.run();
    let hm = &h
        .state()
        .state
        .layout()
        .heatmap
        .as_ref()
        .expect("a heatmap")
        .data;
    assert_eq!(hm.score.len(), hm.nx * hm.ny);
    assert_eq!(hm.reach.len(), hm.nx * hm.ny);
    assert!(hm.reach.iter().any(|v| v.is_finite() && *v > 0.0));
    assert!(
        hm.reach
            .iter()
            .all(|v| v.is_nan() || (0.0..=1.0).contains(v))
    );
    let view = h.state_mut().scene_view(0).unwrap();
    assert!(view.list.floor_heatmap.is_some());
    // Hiding it keeps it but stops drawing it.
    h.get_by_label("Show").click();
    h.run();
    let view = h.state_mut().scene_view(0).unwrap();
    assert!(view.list.floor_heatmap.is_none());
    assert!(h.state().state.layout().heatmap.is_some());
}

/// A harness rendering with wgpu (lavapipe on CI). `None` when the machine has no adapter,
/// unless REQUIRE_GPU=1 (CI), which makes that a failure.
fn gpu_harness(
    app_fn: impl FnOnce(Option<GpuContext>) -> StudioApp,
) -> Option<Harness<'static, StudioApp>> {
    let rs = std::panic::catch_unwind(|| {
        egui_kittest::wgpu::create_render_state(
            egui_kittest::wgpu::default_wgpu_setup(),
            eframe::egui_wgpu::RendererOptions::PREDICTABLE,
        )
    });
    let rs = match rs {
        Ok(rs) => rs,
        Err(_) if std::env::var("REQUIRE_GPU").as_deref() != Ok("1") => {
            eprintln!("SKIPPED: no graphics adapter (install mesa-vulkan-drivers for lavapipe)");
            return None;
        }
        Err(e) => std::panic::resume_unwind(e),
    };
    let gpu = GpuContext::install(&rs);
    let app = app_fn(Some(gpu));
    let mut h = Harness::builder()
        .with_size(SIZE)
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
        .build_ui_state(|ui, app: &mut StudioApp| app.ui(ui), app);
    h.run();
    Some(h)
}

#[test]
fn snapshot_of_the_main_window() {
    let Some(mut h) = gpu_harness(|gpu| {
        let mut a = StudioApp::new(
            Some(Path::new("scenes/bed_wall.ron")),
            gpu,
            Box::new(NoDialogs),
        );
        a.ui_state.show_timing = false;
        a
    }) else {
        return;
    };
    h.run();
    h.snapshot("main_window");
}

#[test]
fn pick_a_smaller_body_and_custom_measurements_in_the_person_inspector() {
    let mut h = harness(app());
    h.state_mut().state.select(Some(Selection::Person));
    h.run();
    h.get_by_label_contains("Male50: 1.75 m");
    // The body combo box lists the presets; choosing one is one undoable edit.
    h.get_by_role_and_label(Role::ComboBox, "Body").click();
    h.run();
    h.get_by_label("Female5").click();
    h.run();
    assert_eq!(
        h.state().state.scene().person.model,
        toc_studio::world::BodyModel::Female5
    );
    h.get_by_label_contains("Female5: 1.53 m");
    assert!(h.state().state.layout().history.can_undo());
    // Custom measurements show their sliders.
    h.get_by_role_and_label(Role::ComboBox, "Body").click();
    h.run();
    h.get_by_label("Custom").click();
    h.run();
    assert!(matches!(
        h.state().state.scene().person.model,
        toc_studio::world::BodyModel::Custom { .. }
    ));
    assert!(h.get_all_by_label("Stature").count() >= 1);
    assert!(h.get_all_by_label("Upper arm").count() >= 1);
}

/// Live re-scoring: while the nightstand is dragged onto the spot where a configuration
/// stands, that configuration's goals turn unreached before the pointer is released; on
/// release a warm re-optimisation makes the result current again. Frame times are printed.
#[test]
fn dragging_the_nightstand_rescores_the_goals_before_release() {
    let mut h = harness(app());
    h.state_mut().state.params = SearchParams {
        max_configs: 2,
        ..quick_params()
    };
    h.state_mut()
        .state
        .load_result_json(Path::new("screenshots/data/bed_wall_shaving.json"))
        .unwrap();
    h.state_mut().state.add_object(NewObject::Nightstand);
    let i = h.state().state.scene().objects.len() - 1;
    h.state_mut().state.edit("Place", None, |d| {
        d.scene.objects[i].pose.x = 1.6;
        d.scene.objects[i].pose.y = 1.5;
    });
    // The edits above re-optimise from the loaded result (live); wait for it.
    step_until_idle(&mut h, 6000);
    h.run();
    let layout = h.state().state.layout();
    assert!(!layout.result_is_stale());
    let before = layout.outcome.as_ref().unwrap().result.clone();
    assert!((before.reachability - 1.0).abs() < 1e-9);
    let side = before
        .configs
        .iter()
        .find(|c| c.base[1] > 0.3)
        .expect("a configuration on the +y side");
    // Onto that configuration's base (its footprint reaches 0.33 m from its centre).
    let target = DVec3::new(side.base[0], side.base[1] + 0.45, 0.0);
    h.get_by_label("Top").click();
    h.run();
    let from = screen_pos(&mut h, DVec3::new(1.6, 1.5, 0.0));
    click_at(&mut h, from);
    assert_eq!(h.state().state.selection(), Some(Selection::Object(i)));
    let to = screen_pos(&mut h, target);
    let mut times = Vec::new();
    let mut frame = |h: &mut Harness<'static, StudioApp>| {
        let t = Instant::now();
        h.step();
        times.push(t.elapsed().as_secs_f64() * 1e3);
    };
    h.hover_at(from);
    frame(&mut h);
    h.drag_at(from);
    frame(&mut h);
    for k in 1..=10 {
        h.hover_at(from + (to - from) * (k as f32 / 10.0));
        frame(&mut h);
    }
    // The pointer is still down: wait for the live score of this very layout.
    let mut live = None;
    for _ in 0..300 {
        frame(&mut h);
        let l = h.state().state.layout();
        if let Some(s) = l.live_score() {
            live = Some(s.clone());
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let live = live.expect("the goals were re-scored before the release");
    assert!(h.state().state.layout().result_is_stale());
    {
        let l = h.state().state.layout();
        assert!(
            l.heatmap_job.is_some() || l.heatmap.as_ref().is_some_and(|m| m.document == l.doc),
            "a coarse heatmap of the dragged layout is on its way"
        );
    }
    assert!(
        live.reachability < before.reachability - 0.1,
        "the configuration under the nightstand reaches nothing: P_R {}",
        live.reachability
    );
    h.get_by_label_contains("live: P_R");
    assert!(
        h.state().state.layout().run.is_none(),
        "nothing is re-optimised before the release"
    );
    h.drop_at(to);
    frame(&mut h);
    assert!(
        h.state()
            .state
            .layout()
            .run
            .as_ref()
            .is_some_and(|r| r.warm),
        "the release starts a warm re-optimisation"
    );
    step_until_idle(&mut h, 6000);
    h.run();
    step_while(&mut h, 6000, |app| app.state.layout().heatmap_job.is_some());
    let layout = h.state().state.layout();
    assert!(!layout.result_is_stale(), "the result is current again");
    assert!(
        layout.heatmap.is_some() && !layout.heatmap_is_stale(),
        "the full heatmap of the final layout"
    );
    let after = &layout.outcome.as_ref().unwrap().result;
    assert!(
        after.reachability >= live.reachability,
        "{}",
        after.reachability
    );
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let p95 = sorted[(sorted.len() * 95 / 100).min(sorted.len() - 1)];
    eprintln!(
        "live drag: {} frames, median {median:.1} ms, p95 {p95:.1} ms, max {:.1} ms; re-scored in {:.1} ms; \
         P_R {:.2} → live {:.2} → re-optimised {:.2}",
        times.len(),
        sorted.last().copied().unwrap_or(f64::NAN),
        live.seconds * 1e3,
        before.reachability,
        live.reachability,
        after.reachability
    );
    assert!(
        p95 < 250.0,
        "frames stay short during the drag: p95 {p95:.1} ms"
    );
}

/// Steps until the survey or design job is done.
fn step_until_analysis_done(h: &mut Harness<'static, StudioApp>) {
    step_while(h, 20000, |app| app.state.analysis.job.is_some());
    h.run();
}

#[test]
fn the_survey_window_lists_every_task_and_the_design_window_opens_a_layout_as_b() {
    let mut h = harness(app());
    h.state_mut().state.params = quick_params();
    h.get_by_label("Survey all tasks").click();
    h.run();
    assert!(h.state().state.analysis.job.is_some());
    step_until_analysis_done(&mut h);
    let a = &h.state().state.analysis;
    assert!(a.error.is_none(), "{:?}", a.error);
    assert_eq!(a.survey.len(), 9, "one row per shipped task");
    assert!(
        a.survey
            .iter()
            .all(|r| (0.0..=1.0).contains(&r.success_rate))
    );
    h.get_by_label("Room survey");
    h.get_by_label("cleaning-legs");

    // Design: a scene with a placement; the ranked layouts; one opens as layout B.
    let mut h = harness(StudioApp::new(
        Some(Path::new("scenes/bed_away_from_wall.ron")),
        None,
        Box::new(NoDialogs),
    ));
    h.state_mut().state.params = quick_params();
    h.state_mut().state.task = "scratch-left-knee".into();
    h.get_by_label("Design layout").click();
    h.run();
    step_until_analysis_done(&mut h);
    let d = h.state().state.analysis.design.clone().expect("a design");
    assert!(d.ranked.len() >= 2 && d.layouts_total == 5, "{d:?}");
    h.get_by_label("Layout design");
    let moved = d.ranked.iter().position(|r| !r.moves.is_empty()).unwrap();
    h.get_all_by_label("Open as B").nth(moved).unwrap().click();
    h.run();
    let s = h.state();
    assert_eq!(s.state.layouts.len(), 2);
    let bed_b = s.state.layouts[1]
        .doc
        .scene
        .objects
        .iter()
        .find(|o| o.name == "bed")
        .unwrap();
    let want = d.ranked[moved].moves[0].pose.unwrap();
    assert!((bed_b.pose.x - want.x).abs() < 1e-9);
    // Nothing to design: a clear message.
    let mut h = harness(app());
    h.get_by_label("Design layout").click();
    h.run();
    let e = h.state().state.analysis.error.clone().unwrap();
    assert!(e.contains("placement"), "{e}");
}

#[test]
fn picking_stretch_in_the_robot_panel_plans_for_it() {
    let mut h = harness(StudioApp::new(
        Some(&PathBuf::from("scenes/wheelchair.ron")),
        None,
        Box::new(NoDialogs),
    ));
    h.get_by_role_and_label(Role::Button, "Robot").click();
    h.run();
    h.get_by_label("profile").click();
    h.run();
    h.get_by_label("stretch3").click();
    // The robot loads on a thread (the panel shows a spinner), then the scene has it.
    h.step();
    for _ in 0..500 {
        if h.state().state.robot_pick.is_none() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
        h.step();
    }
    assert!(
        h.state().state.robot_pick.is_none(),
        "the robot never loaded"
    );
    h.run();
    let r = &h.state().state.scene().robot;
    assert_eq!(r.profile.as_deref(), Some("stretch3"));
    // Stretch's lift is solved per goal: nothing is left for the configuration's torso.
    assert_eq!(r.torso, [0.0, 0.0]);
    h.get_by_label_contains("Hello Robot Stretch 3");
    // Undo gives the PR2 back.
    h.get_by_label("⟲ Undo").click();
    h.run();
    assert_eq!(h.state().state.scene().robot.profile, None);
    assert_eq!(h.state().state.scene().robot.torso, [0.0, 0.3]);
}

/// A path-aware result of `optimize scenes/bed_wall.ron --task shaving --paths` (two
/// configurations, every leg with a motion).
const PATHS_RESULT: &str = "screenshots/data/bed_wall_shaving_paths.json";

fn trace_items(h: &mut Harness<'static, StudioApp>) -> usize {
    let view = h.state_mut().scene_view(0).expect("a view");
    view.list
        .items
        .iter()
        .filter(|i| {
            matches!(i.shape.shape, toc_studio::geometry::Shape::Capsule { radius, .. } if (radius - 0.004).abs() < 1e-9)
        })
        .count()
}

#[test]
fn play_the_task_moves_the_arm_along_its_motion() {
    let mut h = harness(app());
    // Runs can be made path-aware from the run panel.
    h.get_by_label("Plan arm motions").click();
    h.run();
    assert!(h.state().state.plan_paths);
    h.state_mut()
        .state
        .load_result_json(Path::new(PATHS_RESULT))
        .expect("loads");
    h.run();
    let motion = h
        .state()
        .state
        .layout()
        .shown_motion()
        .expect("the result has motions")
        .clone();
    assert!(motion.duration > 1.0 && motion.complete);
    // The tool tip's path is drawn: one piece per 0.1 s of motion.
    let pieces = trace_items(&mut h);
    assert!(
        pieces as f64 >= motion.duration / 0.1 - 1.0,
        "{pieces} pieces"
    );
    h.get_by_label("▶ Play").click();
    h.step();
    for _ in 0..30 {
        h.step();
    }
    let p = h.state().state.layout().playback.clone();
    assert!(p.playing, "{p:?}");
    let t = p.t.expect("time moves");
    assert!(t > 0.0 && t < motion.duration, "{t}");
    // The drawn robot is the motion's state at t, not the goal pose.
    let view = h.state_mut().scene_view(0).expect("a view");
    let layout = h.state().state.layout();
    let c = &layout.outcome.as_ref().expect("outcome").result.configs[0];
    let robot = toc_studio::robot::Robot::pr2().expect("pr2");
    let (q_play, _) = toc_studio::app::draw::motion_q(&robot, c, &motion.positions_at(t));
    let (q_goal, _) = toc_studio::app::draw::robot_q(&robot, c, None);
    assert_ne!(q_play, q_goal);
    assert!(!view.list.items.is_empty());
    // Pause, scrub to the end: the arm is back at ready.
    h.get_by_label("⏸ Pause").click();
    h.run();
    assert!(!h.state().state.layout().playback.playing);
    h.get_by_role_and_label(Role::Slider, "Time (s)")
        .set_value_accesskit(motion.duration);
    h.run();
    let t_end = h.state().state.layout().playback.t.expect("scrubbed");
    assert!((t_end - motion.duration).abs() < 0.06, "{t_end}");
    let end = motion.positions_at(t_end);
    let ready = toc_studio::world::Engine::pr2().expect("pr2").ready();
    for (a, b) in end.iter().zip(ready) {
        assert!((a - b).abs() < 0.05, "{end:?} vs {ready:?}");
    }
}

#[test]
fn a_leg_without_a_motion_is_listed_in_red_with_its_reason() {
    let mut text = std::fs::read_to_string(PATHS_RESULT).expect("result");
    // The first configuration's second leg loses its motion.
    let mut r: serde_json::Value = serde_json::from_str(&text).expect("json");
    r["motions"][0]["legs"][1]["ok"] = false.into();
    r["motions"][0]["legs"][1]["reason"] =
        "the l_forearm_link would pass through the nightstand".into();
    r["motions"][0]["complete"] = false.into();
    text = serde_json::to_string(&r).expect("json");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.json");
    std::fs::write(&p, text).unwrap();
    let mut h = harness(app());
    h.state_mut().state.load_result_json(&p).expect("loads");
    h.run();
    h.get_by_label_contains("no motion to goal");
    h.get_by_label_contains("would pass through the nightstand");
    // A red line runs into that goal.
    let view = h.state_mut().scene_view(0).expect("a view");
    let red = view
        .list
        .items
        .iter()
        .filter(|i| matches!(i.shape.shape, toc_studio::geometry::Shape::Capsule { radius, .. } if (radius - 0.006).abs() < 1e-9))
        .count();
    assert_eq!(red, 1);
}

#[test]
fn screenshot_of_a_task_being_played() {
    let Some(mut h) = gpu_harness(|gpu| {
        let mut a = StudioApp::new(Some(&default_scene()), gpu, Box::new(NoDialogs));
        a.ui_state.show_timing = false;
        a
    }) else {
        return;
    };
    h.state_mut()
        .state
        .load_result_json(Path::new(PATHS_RESULT))
        .expect("loads");
    h.run();
    let m = h
        .state()
        .state
        .layout()
        .shown_motion()
        .expect("motion")
        .clone();
    // Halfway through the first goal-to-goal leg.
    let leg = &m.legs[1];
    let t = 0.5 * (m.time_at(leg.start) + m.time_at(leg.end));
    h.state_mut().state.layout_mut().playback.t = Some(t);
    h.state_mut().state.layout_mut().output_revision += 1;
    h.run();
    let image = h.render().expect("renders");
    // The view is drawn (not blank): many distinct colours.
    let mut colours = std::collections::HashSet::new();
    for p in image.pixels().step_by(97) {
        colours.insert(p.0);
    }
    assert!(colours.len() > 50, "{} colours", colours.len());
    if std::env::var("SAVE_SCREENSHOTS").as_deref() == Ok("1") {
        image
            .save("screenshots/app_play.png")
            .expect("saves the screenshot");
    }
}

const STROKE_RESULT: &str = "screenshots/data/bed_wall_wiping_forearms_motions.json";

/// Capsules of the strokes' polylines (radius 5 mm), green and red.
fn stroke_segments(view: &toc_studio::app::draw::SceneView) -> (usize, usize) {
    let is_stroke = |i: &&toc_studio::render::DrawItem| matches!(i.shape.shape, toc_studio::geometry::Shape::Capsule { radius, .. } if (radius - 0.005).abs() < 1e-9);
    let items: Vec<_> = view.list.items.iter().filter(is_stroke).collect();
    let green = items
        .iter()
        .filter(|i| i.color == toc_studio::render::scene::REACHED)
        .count();
    let red = items
        .iter()
        .filter(|i| i.color == toc_studio::render::scene::NOT_REACHED)
        .count();
    (green, red)
}

#[test]
fn a_stroke_task_is_drawn_on_the_body_and_its_motion_plays() {
    let mut h = harness(app());
    h.state_mut()
        .state
        .load_result_json(Path::new(STROKE_RESULT))
        .expect("loads");
    h.run();
    assert_eq!(h.state().state.task, "wiping-forearms");
    let view = h.state_mut().scene_view(0).expect("a view");
    // Both strokes followed to their ends (one per configuration): green all along.
    let (green, red) = stroke_segments(&view);
    assert!(green >= 40 && red == 0, "{green} green, {red} red");
    // A result whose second stroke is followed only half way: the rest of it turns red.
    let mut r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(STROKE_RESULT).expect("result"))
            .expect("json");
    for c in r["configs"].as_array_mut().expect("configs") {
        c["goals_reached"] = serde_json::json!([0]);
        for s in c["strokes"].as_array_mut().expect("strokes") {
            if s["goal"] == 1 {
                s["followed"] = (s["waypoints"].as_u64().unwrap_or(2) / 2).into();
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("half.json");
    std::fs::write(&p, serde_json::to_string(&r).expect("json")).unwrap();
    h.state_mut().state.load_result_json(&p).expect("loads");
    h.run();
    let view = h.state_mut().scene_view(0).expect("a view");
    let (green2, red2) = stroke_segments(&view);
    assert!(red2 >= 8 && green2 >= 28, "{green2} green, {red2} red");
    // Play: the motion runs through the stroke.
    h.state_mut()
        .state
        .load_result_json(Path::new(STROKE_RESULT))
        .expect("loads");
    h.run();
    let m = h
        .state()
        .state
        .layout()
        .shown_motion()
        .expect("the result carries motions")
        .clone();
    assert!(m.complete);
    h.get_by_label("▶ Play").click();
    h.run_steps(3);
    assert!(h.state().state.layout().playback.playing);
}

#[test]
fn screenshot_of_a_stroke_being_followed() {
    let Some(mut h) = gpu_harness(|gpu| {
        let mut a = StudioApp::new(Some(&default_scene()), gpu, Box::new(NoDialogs));
        a.ui_state.show_timing = false;
        a
    }) else {
        return;
    };
    h.state_mut()
        .state
        .load_result_json(Path::new(STROKE_RESULT))
        .expect("loads");
    h.run();
    let m = h
        .state()
        .state
        .layout()
        .shown_motion()
        .expect("motion")
        .clone();
    // Midway along the stroke: the leg into it ends with the stroke (21 states) and the
    // retreat (11).
    let leg = &m.legs[0];
    let t = m.time_at(leg.end.saturating_sub(21));
    h.state_mut().state.layout_mut().playback.t = Some(t);
    h.state_mut().state.layout_mut().output_revision += 1;
    h.run();
    let image = h.render().expect("renders");
    let mut colours = std::collections::HashSet::new();
    for p in image.pixels().step_by(97) {
        colours.insert(p.0);
    }
    assert!(colours.len() > 50, "{} colours", colours.len());
    if std::env::var("SAVE_SCREENSHOTS").as_deref() == Ok("1") {
        image
            .save("screenshots/app_stroke.png")
            .expect("saves the screenshot");
    }
}
