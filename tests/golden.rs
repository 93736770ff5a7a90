//! Golden images of the shipped scenes (and one with a result and a heatmap) at 320×240,
//! iso camera, compared with screenshots/golden/*.png under the tolerance documented in
//! `toc_studio::render::golden`. `UPDATE_SNAPSHOTS=1` rewrites them (on lavapipe:
//! `WGPU_BACKEND=vulkan`). A perturbation test proves a moved bed fails the comparison.

use std::path::{Path, PathBuf};
use toc_studio::cli::render_cmds::{SceneInputs, scene_camera, scene_drawing, scene_drawing_of};
use toc_studio::render::golden::{self, GoldenTolerance};
use toc_studio::render::{CameraPreset, OffscreenRenderer};
use toc_studio::world::Scene;

const W: u32 = 320;
const H: u32 = 240;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixture(name: &str) -> PathBuf {
    root().join("tests").join("data").join("render").join(name)
}

/// The software renderer goldens are made with, or `None` (skipped loudly) when there is
/// no adapter at all or only a hardware one, unless `REQUIRE_GPU=1` makes that a failure.
fn renderer() -> Option<OffscreenRenderer> {
    match OffscreenRenderer::new() {
        Ok(r) if r.is_canonical() => {
            eprintln!(
                "adapter: {} ({:?})",
                r.adapter_name(),
                r.adapter_info().backend
            );
            Some(r)
        }
        Ok(r) => {
            let msg = format!(
                "goldens are made on Mesa lavapipe (WGPU_BACKEND=vulkan); this adapter is {} ({:?}, {:?})",
                r.adapter_name(),
                r.adapter_info().backend,
                r.adapter_info().device_type
            );
            assert!(!golden::gpu_required(), "REQUIRE_GPU=1 but {msg}");
            eprintln!("SKIPPED golden comparison: {msg}");
            None
        }
        Err(e) if !golden::gpu_required() => {
            eprintln!("SKIPPED (no adapter; set REQUIRE_GPU=1 to fail instead): {e}");
            None
        }
        Err(e) => panic!("REQUIRE_GPU=1 but {e}"),
    }
}

fn shipped_scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .expect("scenes/")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("ron"))
        .collect();
    v.sort();
    v
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

#[test]
fn every_shipped_scene_matches_its_golden() {
    let Some(mut r) = renderer() else { return };
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 3, "expected the shipped scenes in scenes/");
    let mut failures = Vec::new();
    for path in &scenes {
        let d = scene_drawing(path, &SceneInputs::default())
            .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        let cam = scene_camera(&d, CameraPreset::Iso, W, H).unwrap();
        let img = r.render(&d.list, &cam, W, H).unwrap();
        let name = format!("{}__iso", stem(path));
        match golden::check_golden(&name, &img) {
            Ok(outcome) => eprintln!("{name}: {outcome:?}"),
            Err(e) => failures.push(e.to_string()),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn result_inputs() -> (PathBuf, PathBuf, PathBuf) {
    (
        fixture("bed_wall_result.json"),
        fixture("bed_wall_heatmap.json"),
        fixture("goals.ron"),
    )
}

#[test]
fn bed_wall_with_result_and_heatmap_matches_its_golden() {
    let Some(mut r) = renderer() else { return };
    let (result, heatmap, goals) = result_inputs();
    let d = scene_drawing(
        &root().join("scenes/bed_wall.ron"),
        &SceneInputs {
            result: Some(&result),
            heatmap: Some(&heatmap),
            task: Some(goals.to_str().unwrap()),
            no_robot: false,
        },
    )
    .unwrap();
    assert_eq!((d.configs, d.goals), (2, 5));
    // Goal 4 is reached by neither configuration: exactly one red arrow.
    let red = d
        .list
        .arrows
        .iter()
        .filter(|a| a.color == toc_studio::render::scene::NOT_REACHED)
        .count();
    assert_eq!(red, 1);
    let cam = scene_camera(&d, CameraPreset::Iso, W, H).unwrap();
    let img = r.render(&d.list, &cam, W, H).unwrap();
    if let Err(e) = golden::check_golden("bed_wall__result_heatmap__iso", &img) {
        panic!("{e}");
    }
}

/// Moving the bed (and so the person on it) by 0.2 m must fail the golden comparison, and
/// the unmoved scene, rendered again, must pass it: the tolerance separates the two.
#[test]
fn moving_the_bed_by_20_cm_fails_the_golden() {
    let Some(mut r) = renderer() else { return };
    let path = root().join("scenes/bed_wall.ron");
    let golden_path = golden::golden_dir().join("bed_wall__iso.png");
    if !golden_path.exists() {
        // every_shipped_scene_matches_its_golden reports the missing file.
        eprintln!("SKIPPED: {} missing", golden_path.display());
        return;
    }
    let expected = image::open(&golden_path).unwrap().to_rgba8();
    let scene = Scene::load(&path).unwrap();
    let d = scene_drawing_of(&scene, &path, &SceneInputs::default()).unwrap();
    // The golden's camera, for both renders.
    let cam = scene_camera(&d, CameraPreset::Iso, W, H).unwrap();
    let same = r.render(&d.list, &cam, W, H).unwrap();
    let d0 = golden::compare(&same, &expected, GoldenTolerance::default());
    assert!(d0.passed, "unperturbed render fails its own golden: {d0:?}");

    let mut moved = scene.clone();
    let bed = moved
        .objects
        .iter_mut()
        .find(|o| o.name == "bed")
        .expect("bed_wall has a bed");
    bed.pose.x += 0.2;
    let dm = scene_drawing_of(&moved, &path, &SceneInputs::default()).unwrap();
    let img = r.render(&dm.list, &cam, W, H).unwrap();
    let diff = golden::compare(&img, &expected, GoldenTolerance::default());
    eprintln!("bed moved 0.2 m: {diff:?}");
    assert!(!diff.passed, "a bed moved by 0.2 m still matches: {diff:?}");
    assert!(diff.fraction > 10.0 * GoldenTolerance::default().max_fraction);
}

/// Renders of one scene are identical run to run (and so within any tolerance).
#[test]
fn scene_renders_are_deterministic() {
    let Some(mut r) = renderer() else { return };
    let d = scene_drawing(&root().join("scenes/bed_wall.ron"), &SceneInputs::default()).unwrap();
    let cam = scene_camera(&d, CameraPreset::Iso, W, H).unwrap();
    let a = r.render(&d.list, &cam, W, H).unwrap();
    let Some(mut r2) = renderer() else { return };
    let b = r2.render(&d.list, &cam, W, H).unwrap();
    assert!(a == b, "two renders of bed_wall differ");
}

#[test]
fn every_camera_preset_renders_every_scene() {
    let Some(mut r) = renderer() else { return };
    for path in shipped_scenes() {
        let d = scene_drawing(&path, &SceneInputs::default()).unwrap();
        for preset in CameraPreset::ALL {
            let cam = scene_camera(&d, preset, 160, 120).unwrap();
            let img = r.render(&d.list, &cam, 160, 120).unwrap();
            // Not a blank frame: the scene covers a good part of the image.
            let bg = img.get_pixel(0, 0).0;
            let differing = img
                .pixels()
                .filter(|p| (0..3).any(|k| p.0[k].abs_diff(bg[k]) > 12))
                .count();
            assert!(
                differing > 160 * 120 / 10,
                "{} {preset}: only {differing} pixels differ from the corner",
                path.display()
            );
        }
    }
}

/// `toc-studio render` end to end, in process: a PNG of the requested size appears.
#[test]
fn render_command_writes_the_png() {
    use toc_studio::cli::render_cmds::{RenderArgs, render_cmd};
    if renderer().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sub").join("bed_wall.png");
    let (result, heatmap, goals) = result_inputs();
    render_cmd(&RenderArgs {
        scene: root().join("scenes/bed_wall.ron"),
        result: Some(result),
        heatmap: Some(heatmap),
        task: Some(goals.display().to_string()),
        camera: CameraPreset::Top,
        size: (200, 150),
        no_robot: false,
        caption: Some("test".into()),
        close_up: false,
        out: out.clone(),
    })
    .unwrap();
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (200, 150));
    // A broken task file is an error naming it.
    let bad = dir.path().join("bad.ron");
    std::fs::write(&bad, "(goals: [(frame: \"head\", position: (0, 0").unwrap();
    let e = render_cmd(&RenderArgs {
        scene: root().join("scenes/bed_wall.ron"),
        result: None,
        heatmap: None,
        task: Some(bad.display().to_string()),
        camera: CameraPreset::Iso,
        size: (64, 48),
        no_robot: true,
        caption: None,
        close_up: false,
        out: dir.path().join("x.png"),
    })
    .unwrap_err();
    let msg = format!("{e:#}");
    assert!(msg.contains("bad.ron:1:"), "{msg}");
}

#[test]
fn female5_and_male95_in_bed_and_in_the_wheelchair_match_their_goldens() {
    let Some(mut r) = renderer() else { return };
    let mut failures = Vec::new();
    for scene_name in ["bed_wall", "wheelchair"] {
        let path = root().join("scenes").join(format!("{scene_name}.ron"));
        for (label, model) in [
            ("female5", toc_studio::world::BodyModel::Female5),
            ("male95", toc_studio::world::BodyModel::Male95),
        ] {
            let mut scene = Scene::load(&path).unwrap();
            scene.person.model = model;
            let d = scene_drawing_of(&scene, &path, &SceneInputs::default()).unwrap();
            let cam = scene_camera(&d, CameraPreset::Side, W, H).unwrap();
            let img = r.render(&d.list, &cam, W, H).unwrap();
            let name = format!("{scene_name}__{label}__side");
            match golden::check_golden(&name, &img) {
                Ok(outcome) => eprintln!("{name}: {outcome:?}"),
                Err(e) => failures.push(e.to_string()),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Each robot beyond the PR2, drawn from an `optimize` result with its URDF meshes (the
/// result names the robot): the draw list holds mesh items, and the picture matches its
/// golden. Needs the robot cache (`scripts/fetch-robots.sh`).
#[test]
fn every_robot_renders_with_its_meshes() {
    let Some(mut r) = renderer() else { return };
    let mut failures = Vec::new();
    for (scene, robot, task) in [
        ("wheelchair", "stretch3", "feeding"),
        ("wheelchair", "jaco2_wheelchair", "shaving"),
        ("bed_wall", "panda_base", "feeding"),
    ] {
        let result = fixture(&format!("result_{robot}_{scene}_{task}.json"));
        let d = scene_drawing(
            &root().join("scenes").join(format!("{scene}.ron")),
            &SceneInputs {
                result: Some(&result),
                ..SceneInputs::default()
            },
        )
        .unwrap_or_else(|e| panic!("{robot}: {e:#} (run scripts/fetch-robots.sh)"));
        let triangles: usize = d.list.meshes.iter().map(|m| m.mesh.triangles.len()).sum();
        assert!(
            d.list.meshes.len() >= 8 && triangles > 1000,
            "{robot}: {} meshes, {triangles} triangles drawn",
            d.list.meshes.len()
        );
        let cam = scene_camera(&d, CameraPreset::Iso, W, H).unwrap();
        let img = r.render(&d.list, &cam, W, H).unwrap();
        if let Err(e) = golden::check_golden(&format!("{scene}__{robot}__iso"), &img) {
            failures.push(e.to_string());
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
