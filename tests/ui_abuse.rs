//! The app under abuse, driven headless through egui_kittest: a few hundred random UI actions
//! from a fixed seed (add, delete, drag, undo/redo, run, cancel, open B, compare, heatmap),
//! checked after every one; and a process killed mid-edit whose work is recovered.
#![cfg(feature = "gui")]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use toc_studio::app::autosave::{AutosaveConfig, autosave_path_for};
use toc_studio::app::edits::NewObject;
use toc_studio::app::engine::SearchParams;
use toc_studio::app::state::check_document;
use toc_studio::app::{NoDialogs, Selection, StudioApp};
use toc_studio::world::Scene;

const SIZE: [f32; 2] = [1400.0, 900.0];

fn harness(app: StudioApp) -> Harness<'static, StudioApp> {
    let mut h = Harness::builder()
        .with_size(SIZE)
        .build_ui_state(|ui, app: &mut StudioApp| app.ui(ui), app);
    h.run();
    h
}

fn copy_scene(dir: &Path, name: &str) -> PathBuf {
    let to = dir.join(name);
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name),
        &to,
    )
    .unwrap();
    to
}

/// Clicks the first widget with this label, if there is one (a disabled one does nothing).
fn click(h: &mut Harness<'static, StudioApp>, label: &str) -> bool {
    match h.query_all_by_label(label).next() {
        Some(n) => {
            n.click();
            true
        }
        None => false,
    }
}

/// One frame, timed (ms).
fn frame(h: &mut Harness<'static, StudioApp>, times: &mut Vec<f64>) {
    let t = Instant::now();
    h.step();
    times.push(t.elapsed().as_secs_f64() * 1e3);
}

/// Frames until the UI settles (menus open), or a few if a background job keeps it busy.
fn settle(h: &mut Harness<'static, StudioApp>, times: &mut Vec<f64>) {
    for _ in 0..3 {
        frame(h, times);
    }
}

/// Every layout is a valid, instantiable scene, its selection points at something, and the
/// active layout exists.
fn assert_consistent(app: &StudioApp, step: usize, what: &str) {
    let s = &app.state;
    assert!(s.active < s.layouts.len(), "step {step} ({what})");
    for l in &s.layouts {
        l.doc
            .scene
            .validate()
            .unwrap_or_else(|e| panic!("step {step} ({what}): layout {}: {e}", l.label));
        check_document(&l.doc)
            .unwrap_or_else(|e| panic!("step {step} ({what}): layout {}: {e}", l.label));
        if let Some(Selection::Object(i)) = l.selection {
            assert!(
                i < l.doc.scene.objects.len(),
                "step {step} ({what}): selection {i} of {}",
                l.doc.scene.objects.len()
            );
        }
    }
}

#[test]
fn hundreds_of_random_actions_keep_the_app_consistent_and_undo_restores_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let a_path = copy_scene(dir.path(), "bed_wall.ron");
    let b_paths = [
        copy_scene(dir.path(), "bedroom.ron"),
        copy_scene(dir.path(), "wheelchair.ron"),
    ];
    let mut app = StudioApp::new(Some(&a_path), None, Box::new(NoDialogs));
    app.state.params = SearchParams {
        population: 6,
        max_iter: 4,
        max_restarts: 0,
        max_configs: 1,
        ..SearchParams::default()
    };
    app.state.heatmap_resolution = 0.6;
    let mut h = harness(app);
    // The file as this build writes it: undoing everything must give exactly these bytes.
    let start = dir.path().join("start.ron");
    h.state_mut().state.save_as(&start).unwrap();
    let original = std::fs::read(&start).unwrap();

    let mut rng = ChaCha8Rng::seed_from_u64(1414);
    let mut times = Vec::new();
    let mut counts = std::collections::BTreeMap::<&str, usize>::new();
    let mut added = 0;
    const ACTIONS: usize = 250;
    let mut slowest = (0.0f64, "", 0usize);
    for step in 0..ACTIONS {
        let frames_before = times.len();
        let what: &str = match rng.random_range(0..100) {
            0..14 => {
                click(&mut h, "➕ Add");
                settle(&mut h, &mut times);
                let k = NewObject::ALL[rng.random_range(0..NewObject::ALL.len())];
                let before = h.state().state.scene().objects.len();
                click(&mut h, k.label());
                settle(&mut h, &mut times);
                added += (h.state().state.scene().objects.len() > before) as usize;
                "add"
            }
            14..22 => {
                let names: Vec<String> = h
                    .state()
                    .state
                    .scene()
                    .objects
                    .iter()
                    .map(|o| o.name.clone())
                    .collect();
                let name = &names[rng.random_range(0..names.len())];
                if let Some(n) = h.query_all_by_role_and_label(Role::Button, name).next() {
                    n.click();
                }
                "select"
            }
            22..30 => {
                h.key_press(Key::Delete);
                "delete"
            }
            30..44 => {
                // A drag somewhere in the viewport: moves the selection or orbits.
                if let Some(rect) = h.state().ui_state.viewport_rects[h.state().state.active] {
                    let p = |rng: &mut ChaCha8Rng| {
                        rect.min
                            + egui::vec2(
                                rng.random_range(0.0..rect.width()),
                                rng.random_range(0.0..rect.height()),
                            )
                    };
                    let (from, to) = (p(&mut rng), p(&mut rng));
                    h.hover_at(from);
                    frame(&mut h, &mut times);
                    h.drag_at(from);
                    frame(&mut h, &mut times);
                    for k in 1..=4 {
                        h.hover_at(from + (to - from) * (k as f32 / 4.0));
                        frame(&mut h, &mut times);
                    }
                    h.drop_at(to);
                }
                "drag"
            }
            44..56 => {
                h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
                "undo"
            }
            56..63 => {
                h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
                "redo"
            }
            63..69 => {
                click(&mut h, "▶ Run");
                "run"
            }
            69..73 => {
                click(&mut h, "⏹ Cancel");
                "cancel"
            }
            73..77 => {
                let p = &b_paths[rng.random_range(0..2)];
                let _ = h.state_mut().state.open_as_b(p);
                "open B"
            }
            77..82 => {
                if !click(&mut h, "⊞ Compare A/B") {
                    click(&mut h, "⊞ Side by side");
                }
                "compare"
            }
            82..87 => {
                // Mostly back to A, so both layouts collect edits.
                let k = rng.random_bool(0.3) as usize;
                click(&mut h, ["Edit A", "Edit B"][k]);
                "switch layout"
            }
            87..92 => {
                click(&mut h, "Compute");
                "heatmap"
            }
            92..96 => {
                let v = rng.random_range(-0.3..0.3);
                h.state_mut()
                    .state
                    .edit("Set offset", Some("person.dx"), |d| d.person_offset.x = v);
                "person offset"
            }
            _ => {
                click(
                    &mut h,
                    ["Top", "3-D", "Side", "Person"][rng.random_range(0..4)],
                );
                "camera"
            }
        };
        *counts.entry(what).or_default() += 1;
        let slowest_here = times[frames_before..]
            .iter()
            .copied()
            .fold(0.0f64, f64::max);
        if slowest_here > slowest.0 {
            slowest = (slowest_here, what, step);
        }
        frame(&mut h, &mut times);
        frame(&mut h, &mut times);
        assert_consistent(h.state(), step, what);
    }
    // Let background work end, then undo layout A all the way back.
    h.state_mut().state.cancel_run();
    for l in &mut h.state_mut().state.layouts {
        if let Some(j) = l.heatmap_job.take() {
            j.job.cancel();
        }
    }
    h.state_mut().state.set_active(0);
    frame(&mut h, &mut times);
    let steps_a = h.state().state.layout().history.undo_len();
    let mut undone = 0;
    while h.state().state.layout().history.can_undo() {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        frame(&mut h, &mut times);
        undone += 1;
        assert!(undone < 1000, "undo does not end");
    }
    assert_consistent(h.state(), ACTIONS, "undo all");
    let end = dir.path().join("end.ron");
    h.state_mut().state.save_as(&end).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&std::fs::read(&end).unwrap()),
        String::from_utf8_lossy(&original),
        "undoing every step gives back the original file"
    );

    times.sort_by(|a, b| a.total_cmp(b));
    let (median, p95, max) = (
        times[times.len() / 2],
        times[times.len() * 95 / 100],
        times[times.len() - 1],
    );
    eprintln!(
        "{ACTIONS} random actions ({counts:?}), {added} objects added, {undone} undos on A; {} \
         frames: median {median:.1} ms, p95 {p95:.1} ms, max {max:.1} ms (step {}: {})",
        times.len(),
        slowest.2,
        slowest.1
    );
    // The actions did edit: objects were added, and A had many steps to undo.
    assert!(added >= 15, "{added} objects added");
    assert!(
        steps_a >= 10 && undone == steps_a,
        "{steps_a} steps, {undone} undone"
    );
    assert!(
        counts.len() >= 14,
        "every kind of action was tried: {counts:?}"
    );
    // The GUI thread never waits for a run or a heatmap: frames stay short. (Generous
    // bounds: on two busy cores the background search competes for the CPU.)
    assert!(
        median < 50.0 && p95 < 1000.0 && max < 5000.0,
        "frame times median {median:.0} ms p95 {p95:.0} ms max {max:.0} ms"
    );
}

/// The child side of the crash test: edits its scene, autosaving after each edit, and says
/// so on stdout, until it is killed. Does nothing unless started by the parent.
#[test]
fn child_edits_until_killed() {
    let Some(scene) = std::env::var_os("TOC_STUDIO_CRASH_CHILD") else {
        return;
    };
    let mut app = StudioApp::new(Some(Path::new(&scene)), None, Box::new(NoDialogs));
    app.state.enable_autosave(AutosaveConfig {
        interval: Duration::ZERO,
        untitled_dir: None,
    });
    let mut h = harness(app);
    let mut times = Vec::new();
    for k in 1.. {
        click(&mut h, "➕ Add");
        settle(&mut h, &mut times);
        click(&mut h, "Box");
        settle(&mut h, &mut times);
        let n = h.state().state.scene().objects.len();
        assert!(
            h.state().state.layout().autosaved(),
            "edit {k} autosaved: {n} objects, {:?}",
            h.state().state.message
        );
        println!("autosaved {n} objects");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn killed_mid_edit_the_next_start_offers_the_work_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_scene(dir.path(), "bed_wall.ron");
    let on_disk = std::fs::read(&path).unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_edits_until_killed",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("TOC_STUDIO_CRASH_CHILD", &path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut seen = 0;
    let deadline = Instant::now() + Duration::from_secs(120);
    while seen < 5 {
        assert!(Instant::now() < deadline, "the child made no progress");
        let line = lines.next().expect("the child is alive").unwrap();
        if let Some(n) = line.strip_prefix("autosaved ") {
            seen = n.split(' ').next().unwrap().parse::<usize>().unwrap();
        }
    }
    // SIGKILL: no destructor, no exit handler runs, as in a crash.
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        on_disk,
        "the scene file itself is untouched"
    );
    let recovery = autosave_path_for(&path);
    assert!(recovery.is_file(), "{} exists", recovery.display());

    // The next start on that scene offers the changes back.
    let mut app = StudioApp::new(Some(&path), None, Box::new(NoDialogs));
    app.state.enable_autosave(AutosaveConfig {
        interval: Duration::from_secs(3600),
        untitled_dir: None,
    });
    let offered = app.state.recovery.as_ref().expect("recovery offered");
    let recovered_objects = offered.scene.objects.len();
    assert!(recovered_objects >= seen, "{recovered_objects} < {seen}");
    let mut h = harness(app);
    h.get_by_label("Recover unsaved changes?");
    h.get_by_label("Recover").click();
    h.run();
    let s = &h.state().state;
    assert!(s.recovery.is_none());
    assert_eq!(s.scene().objects.len(), recovered_objects);
    assert!(s.scene().objects.iter().any(|o| o.name.starts_with("box")));
    assert!(s.layout().is_dirty(), "recovered, not yet saved");
    // Recovery is one undo step: undo gives back the file as it is on disk.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(
        h.state().state.scene(),
        &Scene::load(&path).unwrap(),
        "undo returns to the file"
    );
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    // Saving writes the recovered scene and removes the recovery file.
    h.state_mut().state.save().unwrap();
    assert!(!recovery.exists());
    assert_eq!(Scene::load(&path).unwrap().objects.len(), recovered_objects);

    // Discarding removes the file too, and a damaged one is left alone with a warning.
    std::fs::write(&recovery, "(version: 1, oops").unwrap();
    let mut app = StudioApp::new(Some(&path), None, Box::new(NoDialogs));
    app.state.enable_autosave(AutosaveConfig {
        interval: Duration::from_secs(3600),
        untitled_dir: None,
    });
    assert!(app.state.recovery.is_none());
    let msg = app.state.message.clone().unwrap().text;
    assert!(
        msg.contains("damaged") && msg.contains(".bed_wall.ron.autosave"),
        "{msg}"
    );
    assert!(recovery.exists());
}
