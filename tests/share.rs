//! Sharing a placement: the GLB (read back with the `gltf` crate, checked by the Khronos
//! validator), the placement instructions (measured back from the scene's geometry), the
//! page in a real browser (headless Chromium through playwright-core, from file:// with the
//! network blocked), and bad input.
//!
//! The browser tests need Debian's `chromium`, node and the web components in the cache
//! (`scripts/fetch-web.sh`, run by `scripts/setup.sh`); without them they print why and
//! skip, unless `REQUIRE_BROWSER=1` (CI), where they fail.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use toc_studio::share::{self, Edge, ShareScene};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_toc-studio"));
    c.current_dir(root());
    c
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const BED_WALL: &str = "scenes/bed_wall.ron";
/// bed_wall shaving, two configurations with their motions.
const PATHS_RESULT: &str = "screenshots/data/bed_wall_shaving_paths.json";
const HEATMAP: &str = "screenshots/data/bed_wall_shaving_heatmap.json";

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// A result of bed_wall shaving with no configuration: the empty room.
fn empty_result(dir: &Path) -> PathBuf {
    let mut r = json(&root().join("screenshots/data/bed_wall_shaving.json"));
    r["configs"] = serde_json::json!([]);
    r["by_cardinality"] = serde_json::json!([]);
    let p = dir.join("empty.json");
    std::fs::write(&p, r.to_string()).unwrap();
    p
}

// ---------------------------------------------------------------------------------------
// The GLB read back.

#[test]
fn the_glb_reads_back_with_named_nodes_a_y_up_root_shared_meshes_and_animations() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.glb");
    let o = run(&[
        "export",
        BED_WALL,
        "--result",
        PATHS_RESULT,
        "--heatmap",
        HEATMAP,
        "--glb",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).expect("a GLB the gltf crate reads");
    let doc = &g.document;
    let scene = doc.default_scene().expect("a default scene");
    let roots: Vec<_> = scene.nodes().collect();
    assert_eq!(roots.len(), 1, "one root node");
    let (_, r, _) = roots[0].transform().decomposed();
    let s = std::f32::consts::FRAC_1_SQRT_2;
    assert!(
        (r[0] + s).abs() < 1e-6
            && r[1].abs() < 1e-6
            && r[2].abs() < 1e-6
            && (r[3] - s).abs() < 1e-6,
        "the root turns Z-up to Y-up: {r:?}"
    );
    let names: Vec<String> = doc
        .nodes()
        .filter_map(|n| n.name().map(str::to_string))
        .collect();
    assert!(
        doc.nodes().all(|n| n.name().is_some()),
        "every node is named"
    );
    let result = json(&root().join(PATHS_RESULT));
    let configs = result["configs"].as_array().unwrap();
    for (k, c) in configs.iter().enumerate() {
        let name = format!("configuration {}", k + 1);
        let node = doc
            .nodes()
            .find(|n| n.name() == Some(&name))
            .unwrap_or_else(|| panic!("no node {name}: {names:?}"));
        // In the Z-up frame under the root: the result's base pose.
        let (t, q, _) = node.transform().decomposed();
        let (x, y, yaw) = (
            c["base"][0].as_f64().unwrap(),
            c["base"][1].as_f64().unwrap(),
            c["base"][2].as_f64().unwrap(),
        );
        assert!(
            (t[0] as f64 - x).abs() < 1e-5 && (t[1] as f64 - y).abs() < 1e-5,
            "{t:?}"
        );
        let got_yaw = 2.0 * (q[2] as f64).atan2(q[3] as f64);
        let d = (got_yaw - yaw).rem_euclid(std::f64::consts::TAU);
        assert!(
            d.min(std::f64::consts::TAU - d) < 1e-4,
            "{got_yaw} vs {yaw}"
        );
        for g in c["goals_reached"].as_array().unwrap() {
            let g = g.as_u64().unwrap();
            assert!(
                names.iter().any(|n| n.starts_with(&format!("goal {g} ("))
                    && n.ends_with(&format!("reached from configuration {}", k + 1))),
                "goal {g}: {names:?}"
            );
        }
    }
    // Each link visual's mesh is stored once: both configurations use the same meshes.
    let mesh_of = |name: &str| {
        doc.nodes()
            .find(|n| n.name() == Some(name))
            .and_then(|n| n.mesh())
            .map(|m| m.index())
    };
    let a = mesh_of("configuration 1 / base_link / visual 0");
    assert!(a.is_some(), "{names:?}");
    assert_eq!(a, mesh_of("configuration 2 / base_link / visual 0"));
    assert!(
        doc.meshes().count() < doc.nodes().filter(|n| n.mesh().is_some()).count() / 2,
        "meshes are reused: {} meshes for {} drawn nodes",
        doc.meshes().count(),
        doc.nodes().filter(|n| n.mesh().is_some()).count()
    );
    // The heatmap: one quad, PNG texture, nearest sampling, unlit.
    let heat = doc
        .materials()
        .find(|m| m.name().is_some_and(|n| n.starts_with("heatmap")))
        .expect("a heatmap material");
    assert!(heat.unlit());
    let tex = heat
        .pbr_metallic_roughness()
        .base_color_texture()
        .unwrap()
        .texture();
    assert_eq!(
        tex.sampler().mag_filter(),
        Some(gltf::texture::MagFilter::Nearest)
    );
    match tex.source().source() {
        gltf::image::Source::View { mime_type, .. } => assert_eq!(mime_type, "image/png"),
        other => panic!("{other:?}"),
    }
    assert!(doc.extensions_used().any(|e| e == "KHR_materials_unlit"));
    // The motions as animations of the arm joints' nodes.
    let motions = result["motions"].as_array().unwrap();
    assert_eq!(doc.animations().count(), motions.len());
    for (i, a) in doc.animations().enumerate() {
        assert_eq!(
            a.name(),
            Some(
                format!(
                    "configuration {} motion",
                    motions[i]["config"].as_u64().unwrap() + 1
                )
                .as_str()
            )
        );
        let targets: Vec<String> = a
            .channels()
            .filter_map(|c| c.target().node().name().map(str::to_string))
            .collect();
        assert!(
            targets.iter().any(|t| t.ends_with("/ l_shoulder_pan_link")),
            "{targets:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// The placement instructions, measured back.

/// The footprint of `object` in its own frame, from the world's parts (each part's box).
fn measured_footprint(
    world: &toc_studio::world::WorldInstance,
    object: &str,
    frame: &toc_studio::geometry::Pose,
) -> share::instructions::Footprint {
    use toc_studio::geometry::Shape;
    let inv = frame.inverse();
    let (mut x, mut y) = ([f64::MAX, f64::MIN], [f64::MAX, f64::MIN]);
    let parts: Vec<_> = world
        .obstacles
        .iter()
        .filter(|o| o.name == object)
        .flat_map(|o| o.parts.iter())
        .collect();
    assert!(!parts.is_empty(), "{object} has parts");
    for p in parts {
        let h = match p.shape {
            Shape::Cuboid { half_extents } | Shape::Hull { half_extents, .. } => half_extents,
            Shape::Sphere { radius } => glam::DVec3::splat(radius),
            Shape::Cylinder {
                radius,
                half_height,
            } => glam::DVec3::new(radius, radius, half_height),
            Shape::Capsule {
                radius,
                half_height,
            } => glam::DVec3::new(radius, radius, half_height + radius),
        };
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let c = glam::DVec3::new(sx * h.x, sy * h.y, sz * h.z);
                    let w = inv.transform_point(p.pose.transform_point(c));
                    x = [x[0].min(w.x), x[1].max(w.x)];
                    y = [y[0].min(w.y), y[1].max(w.y)];
                }
            }
        }
    }
    share::instructions::Footprint { x, y }
}

fn shared(scene: &str, result: &str) -> (toc_studio::toc::OptimizeResult, ShareScene) {
    let r = toc_studio::cli::toc_cmds::load_result(&root().join(result)).unwrap();
    let problem = toc_studio::cli::toc_cmds::load_problem(
        &root().join(scene),
        &r.task,
        &toc_studio::cli::toc_cmds::default_scoring(),
    )
    .unwrap();
    let s = ShareScene::new(&problem, &r, result).unwrap();
    (r, s)
}

#[test]
fn the_stated_distances_put_each_base_back_within_a_centimetre_and_a_degree() {
    for (scene, result) in [
        (BED_WALL, PATHS_RESULT),
        (BED_WALL, "screenshots/data/bed_wall_shaving.json"),
        (
            "scenes/wheelchair.ron",
            "screenshots/data/wheelchair_feeding.json",
        ),
    ] {
        let (r, s) = shared(scene, result);
        let ins = share::instructions(&s);
        assert_eq!(ins.len(), r.configs.len(), "{result}");
        // The support's floor pose, from the scene file itself.
        let file = toc_studio::world::Scene::load(&root().join(scene)).unwrap();
        let object = file
            .objects
            .iter()
            .find(|o| o.name == file.person.on)
            .unwrap();
        let frame = object.pose.pose();
        for (i, c) in r.configs.iter().enumerate() {
            let fp = measured_footprint(&s.configs[i].world, &object.name, &frame);
            let [x, y, yaw] = ins[i].base_pose(&frame, &fp);
            let d = ((x - c.base[0]).powi(2) + (y - c.base[1]).powi(2)).sqrt();
            let a = (yaw - c.base[2]).rem_euclid(std::f64::consts::TAU);
            let a = a.min(std::f64::consts::TAU - a).to_degrees();
            assert!(d < 0.01, "{result} config {i}: {d} m off: {:?}", ins[i]);
            assert!(a < 1.0, "{result} config {i}: {a}° off: {:?}", ins[i]);
            // What the page says is what was measured back.
            let text = ins[i].text();
            assert!(
                text.contains(&format!("{:.2} m", ins[i].along.distance))
                    && text.contains(&format!("{:.2} m", ins[i].across.distance))
                    && text.contains(ins[i].along.edge.name(ins[i].kind)),
                "{text}"
            );
            // A wrong edge would put the base elsewhere: the check can fail.
            let mut wrong = ins[i].clone();
            wrong.across.edge = match wrong.across.edge {
                Edge::MinY => Edge::MaxY,
                _ => Edge::MinY,
            };
            let [wx, wy, _] = wrong.base_pose(&frame, &fp);
            assert!(((wx - x).powi(2) + (wy - y).powi(2)).sqrt() > 0.1);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bad input.

#[test]
fn bad_input_gives_clear_errors_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("p.html");
    let pages = page.to_str().unwrap();
    // A result from another scene.
    let o = run(&[
        "share",
        BED_WALL,
        "--result",
        "screenshots/data/wheelchair_feeding.json",
        "--out",
        pages,
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("wheelchair_feeding.json") && stderr(&o).contains("scene"),
        "{}",
        stderr(&o)
    );
    assert!(!page.exists());
    // A result from another robot.
    let mut r = json(&root().join(PATHS_RESULT));
    r["robot"] = serde_json::json!("panda_base");
    let other = dir.path().join("panda.json");
    std::fs::write(&other, r.to_string()).unwrap();
    let o = run(&[
        "share",
        BED_WALL,
        "--result",
        other.to_str().unwrap(),
        "--out",
        pages,
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("panda.json: robot:") && stderr(&o).contains("panda_base"),
        "{}",
        stderr(&o)
    );
    assert!(!page.exists());
    // The same for the GLB export.
    let glb = dir.path().join("a.glb");
    let o = run(&[
        "export",
        BED_WALL,
        "--result",
        other.to_str().unwrap(),
        "--glb",
        glb.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("robot"), "{}", stderr(&o));
    assert!(!glb.exists());
    // An output folder that does not exist.
    let missing = dir.path().join("no/such/folder/p.html");
    let o = run(&[
        "share",
        BED_WALL,
        "--result",
        PATHS_RESULT,
        "--out",
        missing.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("does not exist") && stderr(&o).contains("no/such/folder"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("no").exists());
    let o = run(&[
        "export",
        BED_WALL,
        "--result",
        PATHS_RESULT,
        "--glb",
        dir.path().join("none/a.glb").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    // The viewer not installed: the error names the command that installs it.
    let o = bin()
        .args(["share", BED_WALL, "--result", PATHS_RESULT, "--out", pages])
        .env("TOC_STUDIO_WEB_DIR", dir.path().join("nothing-here"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("scripts/fetch-web.sh") && stderr(&o).contains("model-viewer"),
        "{}",
        stderr(&o)
    );
    assert!(!page.exists());
    // export without a target says what to give.
    let o = run(&["export", PATHS_RESULT]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--ros2") && stderr(&o).contains("--glb"),
        "{}",
        stderr(&o)
    );
    // Help explains both forms.
    let o = run(&["export", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(
        help.contains("--ros2 DIR") && help.contains("--glb OUT.glb"),
        "{help}"
    );
    // Nothing half-written was left in the folder.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

// ---------------------------------------------------------------------------------------
// In a real browser.

fn web_dir() -> PathBuf {
    share::web_dir()
}

fn chromium() -> Option<PathBuf> {
    toc_studio::cli::share_cmds::chromium()
}

/// Why the browser tests cannot run here, if they cannot.
fn browser_missing() -> Option<String> {
    let web = web_dir();
    if Command::new("node").arg("--version").output().is_err() {
        return Some("node is not installed".into());
    }
    if chromium().is_none() {
        return Some(
            "Chromium is not installed (Debian package `chromium`: scripts/setup.sh)".into(),
        );
    }
    for m in ["playwright-core", "@google/model-viewer", "gltf-validator"] {
        if !web.join("node_modules").join(m).is_dir() {
            return Some(format!(
                "{} has no node_modules/{m} (run scripts/fetch-web.sh)",
                web.display()
            ));
        }
    }
    None
}

/// `true` when the browser tests can run; else prints why and returns `false`, or fails
/// under `REQUIRE_BROWSER=1`.
fn browser_ready(test: &str) -> bool {
    match browser_missing() {
        None => true,
        Some(why) => {
            if std::env::var("REQUIRE_BROWSER").is_ok_and(|v| v == "1") {
                panic!("{test}: REQUIRE_BROWSER=1 but {why}");
            }
            eprintln!("skipped {test}: {why}");
            false
        }
    }
}

fn node(script: &str, args: &[&str]) -> serde_json::Value {
    let o = Command::new("node")
        .arg(root().join("tests/browser").join(script))
        .args(args)
        .output()
        .expect("node runs");
    assert!(
        o.status.success(),
        "{script}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{script}: {e}: {}", String::from_utf8_lossy(&o.stdout)))
}

fn make_page(result: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "share",
        BED_WALL,
        "--result",
        result.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A view straight down at a base: the target in glTF's Y-up frame (the base's x, 0.5 m up,
/// −y), from `RADIUS` metres with a `FOV` degree field of view; robot materials painted
/// magenta so that the robot is told apart from everything else by its colour.
const RADIUS: f64 = 4.0;
const FOV: f64 = 30.0;

fn check_page(page: &Path, base: Option<[f64; 3]>, shots: &Path) -> serde_json::Value {
    let mut spec = serde_json::json!({
        "web_dir": web_dir(),
        "chromium": chromium().unwrap(),
        "page": page,
        "screenshot": shots.join("screen.png"),
        "print_screenshot": shots.join("print.png"),
    });
    if let Some(b) = base {
        spec["view"] = serde_json::json!({
            "target": [b[0], 0.5, -b[1]],
            "radius_m": RADIUS,
            "fov_deg": FOV,
            "paint_prefix": "robot",
            "screenshot": shots.join("view.png"),
        });
    }
    let spec_path = shots.join("spec.json");
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    node("page_check.cjs", &[spec_path.to_str().unwrap()])
}

/// Fraction of magenta pixels in the square of half size `half` pixels about the centre of
/// the view, and in the whole view.
fn magenta(view: &Path, half: u32) -> (f64, f64) {
    let img = image::open(view).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    let is = |p: &image::Rgb<u8>| p[0] > 190 && p[2] > 190 && p[1] < 140;
    let (cx, cy) = (w / 2, h / 2);
    let (mut n, mut hit, mut all) = (0u32, 0u32, 0u32);
    for (x, y, p) in img.enumerate_pixels() {
        let m = is(p);
        all += u32::from(m);
        if x.abs_diff(cx) <= half && y.abs_diff(cy) <= half {
            n += 1;
            hit += u32::from(m);
        }
    }
    (hit as f64 / n as f64, all as f64 / (w * h) as f64)
}

#[test]
fn the_page_opens_offline_loads_the_model_and_shows_the_robot_where_the_result_puts_it() {
    if !browser_ready("the_page_opens_offline") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("placement.html");
    make_page(&root().join(PATHS_RESULT), &page, &["--heatmap", HEATMAP]);
    let result = json(&root().join(PATHS_RESULT));
    let base: Vec<f64> = result["configs"][0]["base"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let out = check_page(&page, Some([base[0], base[1], base[2]]), dir.path());
    assert_eq!(out["loaded"], true, "{out}");
    assert_eq!(
        out["blocked"],
        serde_json::json!([]),
        "the page asked the network"
    );
    assert_eq!(out["page_errors"], serde_json::json!([]), "{out}");
    eprintln!("page open → model loaded: {} ms", out["load_ms"]);
    // The robot: magenta in the middle of a view straight down at its base. The base is
    // 0.67 m square; its middle ±0.12 m at the torso's height (about 1 m, so RADIUS − 0.5 m
    // below the camera) covers ±half pixels of the 600-pixel view.
    let view = out["view"].clone();
    let px = view["height"].as_f64().unwrap();
    let half = (0.12 / ((RADIUS - 0.5) * (FOV.to_radians() / 2.0).tan()) * px / 2.0) as u32;
    let (centre, _) = magenta(&dir.path().join("view.png"), half);
    assert!(
        centre > 0.6,
        "only {:.0} % of the base's projected region (±{half} px) is the robot's colour",
        100.0 * centre
    );
    // The numbers in the table are the result's.
    let cells = &out["cells"];
    let num = |v: &serde_json::Value| -> f64 {
        v.as_str()
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    for (field, key) in [
        ("reachability", "reachability"),
        ("manipulability", "manipulability"),
        ("objective", "objective"),
    ] {
        let shown = num(&cells["summary"][field]);
        let want = result[key].as_f64().unwrap();
        assert!(
            (shown - want).abs() <= 0.0005 + 1e-12,
            "{field}: {shown} vs {want}"
        );
    }
    let rows = cells["configs"].as_array().unwrap();
    let configs = result["configs"].as_array().unwrap();
    assert_eq!(rows.len(), configs.len());
    for (row, c) in rows.iter().zip(configs) {
        assert!((num(&row["x"]) - c["base"][0].as_f64().unwrap()).abs() <= 0.0005);
        assert!((num(&row["y"]) - c["base"][1].as_f64().unwrap()).abs() <= 0.0005);
        assert!((num(&row["yaw_deg"]) - c["base"][2].as_f64().unwrap().to_degrees()).abs() <= 0.05);
        assert!((num(&row["torso"]) - c["torso"].as_f64().unwrap()).abs() <= 0.0005);
        let goals: Vec<String> = c["goals_reached"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| format!("{} (", g))
            .collect();
        let shown = row["goals"].as_str().unwrap();
        for g in &goals {
            assert!(shown.contains(g.as_str()), "{shown} lacks {g}");
        }
        assert_eq!(shown.matches(" (").count(), goals.len(), "{shown}");
    }
    assert_eq!(cells["steps"].as_array().unwrap().len(), configs.len());
    // The motions play in the viewer: one animation per configuration's motion.
    for m in result["motions"].as_array().unwrap() {
        let name = format!("configuration {} motion", m["config"].as_u64().unwrap() + 1);
        assert!(
            out["animations"]
                .as_array()
                .unwrap()
                .iter()
                .any(|a| a == &serde_json::json!(name)),
            "{name} not in {}",
            out["animations"]
        );
    }
    // The printed sheet is one A4 page tall (794 × 1123 CSS pixels at 96 dpi).
    let print_height = out["print_height"].as_f64().unwrap();
    assert!(
        print_height <= 1123.0 + 1.0,
        "print layout is {print_height} px tall"
    );
    if std::env::var("TOC_SAVE_SHARE_SCREENSHOTS").is_ok_and(|v| v == "1") {
        for (from, to) in [
            ("screen.png", "share_page.png"),
            ("print.png", "share_print.png"),
        ] {
            std::fs::copy(dir.path().join(from), root().join("screenshots").join(to)).unwrap();
        }
    }

    // The empty room, the same camera: no robot colour anywhere.
    let empty = dir.path().join("empty.html");
    make_page(
        &empty_result(dir.path()),
        &empty,
        &["--heatmap-resolution", "0"],
    );
    let shots = dir.path().join("empty");
    std::fs::create_dir(&shots).unwrap();
    let out = check_page(&empty, Some([base[0], base[1], base[2]]), &shots);
    assert_eq!(out["loaded"], true, "{out}");
    let (centre, all) = magenta(&shots.join("view.png"), half);
    assert!(
        centre == 0.0 && all < 0.001,
        "robot colour in the empty room: {centre} {all}"
    );
}

#[test]
fn names_with_markup_quotes_and_unicode_render_as_text() {
    if !browser_ready("names_render_as_text") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let evil =
        r#"bed <script>window.__xss=1</script><img src=x onerror="window.__xss=2"> 'Zoë' 床 & co"#;
    let ron_name = evil.replace('\\', "\\\\").replace('"', "\\\"");
    let scene_text = std::fs::read_to_string(root().join(BED_WALL))
        .unwrap()
        .replace("name: \"bed\"", &format!("name: \"{ron_name}\""))
        .replace("on: \"bed\"", &format!("on: \"{ron_name}\""))
        .replace("name: \"bed_wall\"", "name: \"room <b>bold</b> \\\"q\\\"\"");
    let scene = dir.path().join("evil.ron");
    std::fs::write(&scene, scene_text).unwrap();
    let mut r = json(&root().join(PATHS_RESULT));
    r["scene"] = serde_json::json!("room <b>bold</b> \"q\"");
    for c in r["configs"].as_array_mut().unwrap() {
        let dofs = c["dofs"].as_object().unwrap().clone();
        let mut renamed = serde_json::Map::new();
        for (k, v) in dofs {
            renamed.insert(k.replacen("bed", evil, 1), v);
        }
        c["dofs"] = serde_json::Value::Object(renamed);
    }
    r["by_cardinality"] = serde_json::json!([]);
    let result = dir.path().join("evil.json");
    std::fs::write(&result, r.to_string()).unwrap();
    let page = dir.path().join("evil.html");
    let o = run(&[
        "share",
        scene.to_str().unwrap(),
        "--result",
        result.to_str().unwrap(),
        "--heatmap",
        HEATMAP,
        "--no-picture",
        "--out",
        page.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !html.contains("<script>window.__xss"),
        "a name became markup"
    );
    assert!(!html.contains("<b>bold</b>"));
    let out = check_page(&page, None, dir.path());
    assert_eq!(out["loaded"], true, "{out}");
    assert_eq!(
        out["xss"],
        serde_json::Value::Null,
        "a script from a name ran"
    );
    assert_eq!(out["dialogs"], serde_json::json!([]));
    let text = out["text"].as_str().unwrap();
    assert!(text.contains(evil), "the name is not shown as text");
    assert!(
        text.contains("room <b>bold</b> \"q\""),
        "{}",
        &text[..300.min(text.len())]
    );
}

#[test]
fn the_glb_passes_the_khronos_validator() {
    if !browser_ready("the_glb_passes_the_khronos_validator") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, result, extra) in [
        ("full", PATHS_RESULT, vec!["--heatmap", HEATMAP]),
        ("boxes", PATHS_RESULT, vec!["--boxes-only"]),
        (
            "strokes",
            "screenshots/data/bed_wall_wiping_forearms_motions.json",
            vec![],
        ),
    ] {
        let glb = dir.path().join(format!("{name}.glb"));
        let mut args = vec![
            "export",
            BED_WALL,
            "--result",
            result,
            "--glb",
            glb.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let report = node(
            "validate_glb.cjs",
            &[web_dir().to_str().unwrap(), glb.to_str().unwrap()],
        );
        assert_eq!(report["errors"], 0, "{name}: {report}");
        assert!(gltf::Gltf::from_slice(&std::fs::read(&glb).unwrap()).is_ok());
    }
}

#[test]
fn the_pdf_is_one_printed_page() {
    if !browser_ready("the_pdf_is_one_printed_page") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("p.html");
    let pdf = dir.path().join("p.pdf");
    make_page(
        &root().join(PATHS_RESULT),
        &page,
        &[
            "--heatmap",
            HEATMAP,
            "--no-picture",
            "--pdf",
            pdf.to_str().unwrap(),
        ],
    );
    let bytes = std::fs::read(&pdf).unwrap();
    assert!(bytes.starts_with(b"%PDF"), "not a PDF");
    let text = String::from_utf8_lossy(&bytes);
    let pages = text.matches("/Type /Page").count() - text.matches("/Type /Pages").count();
    assert_eq!(pages, 1, "the sheet prints on {pages} pages");
}

// ---------------------------------------------------------------------------------------
// The app.

#[cfg(feature = "gui")]
mod app {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use toc_studio::app::{Dialogs, StudioApp};

    /// Dialogs that answer "save the page here".
    struct SaveHere(PathBuf);

    impl Dialogs for SaveHere {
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
        fn save_html(&mut self, _: &str) -> Option<PathBuf> {
            Some(self.0.clone())
        }
    }

    #[test]
    fn file_share_writes_the_page_in_the_background() {
        if browser_missing().is_some_and(|w| w.contains("node_modules/@google")) {
            // The page needs the viewer; that case is `bad_input_…`'s.
            eprintln!("skipped file_share: the viewer is not installed");
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let page = dir.path().join("shared.html");
        let app = StudioApp::new(
            Some(Path::new(BED_WALL)),
            None,
            Box::new(SaveHere(page.clone())),
        );
        let mut h = Harness::builder()
            .with_size([1400.0, 900.0])
            .build_ui_state(|ui, app: &mut StudioApp| app.ui(ui), app);
        h.run();
        h.state_mut()
            .state
            .load_result_json(&root().join(PATHS_RESULT))
            .unwrap();
        h.run();
        h.get_by_label("File").click();
        h.run();
        h.get_by_label("Share…").click();
        // The click returns at once: the page is written by a thread.
        let t = std::time::Instant::now();
        h.step();
        assert!(
            t.elapsed().as_secs_f64() < 2.0,
            "the GUI waited for the page"
        );
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
        loop {
            h.step();
            let msg = h
                .state()
                .state
                .message
                .clone()
                .map(|m| m.text)
                .unwrap_or_default();
            if msg.starts_with("Shared as") || msg.starts_with("Share failed") {
                assert!(msg.starts_with("Shared as"), "{msg}");
                break;
            }
            assert!(std::time::Instant::now() < deadline, "no answer: {msg}");
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let html = std::fs::read_to_string(&page).unwrap();
        assert!(html.contains("<model-viewer id=\"viewer\""));
        assert!(
            html.contains("Configuration 2."),
            "both configurations' instructions"
        );
    }
}
