//! `design`: the layout optimiser, its sharded form and `merge`.

use std::path::Path;
use std::process::Command;

use toc_studio::eval::design::{apply_layout, enumerate_layouts, layout_conflict};
use toc_studio::world::Scene;

fn scene(name: &str) -> Scene {
    Scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name),
    )
    .unwrap()
}

fn run(args: &[&str], out: &Path, threads: Option<&str>) -> String {
    let mut c = Command::new(env!("CARGO_BIN_EXE_toc-studio"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .arg("--out")
        .arg(out);
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t);
    }
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// `toc-studio merge DIR [extra...]`: (success, stderr).
fn merge(dir: &Path, extra: &[&std::ffi::OsStr]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .arg("merge")
        .arg(dir)
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// Every file of two folders, byte for byte.
fn same_files(a: &Path, b: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .filter(|n| !n.starts_with("shard-"))
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(a), names(b));
    for n in names(a) {
        let (x, y) = (
            std::fs::read(a.join(&n)).unwrap(),
            std::fs::read(b.join(&n)).unwrap(),
        );
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn bedroom_layouts_enumerate_with_the_shipped_one_first_and_conflicts_named() {
    let s = scene("bedroom.ron");
    let layouts = enumerate_layouts(&s).unwrap();
    // 25 bed poses × 6 nightstand poses (its own, its alternative, four more), plus the scene
    // as written (the nightstand still uncontrollable).
    assert_eq!(layouts.len(), 151);
    assert!(layouts[0].is_empty());
    assert_eq!(apply_layout(&s, &layouts[0]), s);
    assert!(layout_conflict(&s, &layouts[0]).is_none());
    let mut conflicts = 0;
    for l in &layouts[1..] {
        let moved = apply_layout(&s, l);
        // A designed layout fixes the nightstand where the designer puts it.
        assert!(moved.uncontrollable_objects().is_empty());
        if let Some(why) = layout_conflict(&moved, l) {
            conflicts += 1;
            assert!(why.starts_with("the "), "{why}");
        }
    }
    // The nightstand by the head on the open side overlaps the bed once the bed moves 0.5 m
    // toward it, among others.
    assert!(conflicts > 10 && conflicts < 100, "{conflicts}");
    let into = layouts
        .iter()
        .position(|l| {
            l.iter()
                .any(|m| m.object == "bed" && m.pose.is_some_and(|p| p.x == 0.0 && p.y == -0.5))
                && l.iter().any(|m| {
                    m.object == "nightstand" && m.pose.is_some_and(|p| p.x == 0.25 && p.y == -0.35)
                })
        })
        .unwrap();
    let why = layout_conflict(&apply_layout(&s, &layouts[into]), &layouts[into]).unwrap();
    assert!(why.contains("nightstand") && why.contains("bed"), "{why}");
}

#[test]
fn bad_placements_are_refused_with_the_field() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bed_away_from_wall.ron"),
    )
    .unwrap();
    for (from, to, want) in [
        ("step: 0.25", "step: 0.0", "placement.step"),
        ("x: (0.0, 1.0)", "x: (1.0, 0.0)", "placement.x"),
        ("step: 0.25", "step: 0.0001", "placement.step"),
        (
            "placement: Region(x: (0.0, 1.0), y: (0.0, 0.0), step: 0.25)",
            "placement: Optional",
            "the person is on it",
        ),
        (
            "placement: Region(x: (0.0, 1.0), y: (0.0, 0.0), step: 0.25)",
            "placement: Region(x: (0.0, 100.0), y: (0.0, 100.0), step: 0.01)",
            "more than",
        ),
    ] {
        assert!(text.contains(from));
        let e = Scene::from_ron_str(&text.replace(from, to), "s.ron").unwrap_err();
        assert!(e.to_string().contains(want), "{to}: {e}");
    }
    // Nothing to move: a clear error.
    assert!(
        enumerate_layouts(&scene("bed_wall.ron"))
            .unwrap_err()
            .contains("placement")
    );
}

/// The paper's design result: with the bed against the wall shaving needs two configurations,
/// pulled a metre away one configuration behind the head reaches every goal. The same room
/// turned by 90° and moved gives the same answer.
#[test]
fn pulling_the_bed_away_from_the_wall_needs_fewer_configurations_for_shaving() {
    let turned = tempfile::tempdir().unwrap();
    let turned_scene = turned.path().join("turned.ron");
    scene("bed_away_from_wall.ron")
        .transformed(2.0, -1.0, 90.0)
        .save(&turned_scene)
        .unwrap();
    for path in [
        "scenes/bed_away_from_wall.ron",
        turned_scene.to_str().unwrap(),
    ] {
        check_wall_design(path);
    }
}

fn check_wall_design(scene_path: &str) {
    let dir = tempfile::tempdir().unwrap();
    run(
        &[
            "design",
            scene_path,
            "--tasks",
            "shaving",
            "--criterion",
            "configs",
            "--finalists",
            "4",
            "--trials",
            "20",
            "--no-pictures",
        ],
        dir.path(),
        None,
    );
    let csv = std::fs::read_to_string(dir.path().join("design.csv")).unwrap();
    let row = |layout: &str| {
        csv.lines()
            .find(|l| l.split(',').nth(1) == Some(layout))
            .unwrap_or_else(|| panic!("layout {layout} in {csv}"))
            .split(',')
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    // Columns: rank, layout, moves, conflict, coarse_score, coarse_configs, room_score,
    // configs, shaving_configs, ...
    // Layout 0 is the scene as written (against the wall); the bed a metre away is the last
    // grid point in the original (x from 0 to 1) and, turned by 90°, in y.
    let against = row("0");
    let away = row("4");
    assert_eq!(against[7], "2", "against the wall: {against:?}");
    assert_eq!(away[7], "1", "1 m away: {away:?}");
    assert_eq!(away[0], "1", "fewest configurations ranks first: {away:?}");
    for f in [
        "layout-1.ron",
        "design.md",
        "design.json",
        "result__layout-1__shaving.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // The best layout's scene file opens and has the bed a metre from the wall.
    let best = Scene::load(&dir.path().join("layout-1.ron")).unwrap();
    let bed = best.objects.iter().find(|o| o.name == "bed").unwrap();
    let wall = best.objects.iter().find(|o| o.name == "wall").unwrap();
    let (dx, dy) = (bed.pose.x - wall.pose.x, bed.pose.y - wall.pose.y);
    assert!(
        ((dx * dx + dy * dy).sqrt() - (1.0 + 0.0925)).abs() < 1e-6,
        "the best bed stands 1 m from the wall ({dx}, {dy})"
    );
}

/// Shards (one of them on one thread) merged give exactly the single run's files.
#[test]
fn sharded_design_and_train_merge_to_the_single_run_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let small = [
        "design",
        "scenes/bed_away_from_wall.ron",
        "--tasks",
        "scratch-left-knee",
        "--finalists",
        "2",
        "--trials",
        "10",
        "--population",
        "12",
        "--max-iter",
        "40",
        "--max-restarts",
        "0",
        "--no-pictures",
    ];
    let single = dir.path().join("single");
    run(&small, &single, None);
    let shards = dir.path().join("shards");
    for (k, threads) in [("1/3", Some("1")), ("2/3", None), ("3/3", None)] {
        let mut a = small.to_vec();
        a.extend(["--shard", k]);
        run(&a, &shards, threads);
    }
    assert!(shards.join("shard-2-of-3.json").is_file());
    let merged = dir.path().join("merged");
    let (ok, err) = merge(
        &shards,
        &[
            "--no-pictures".as_ref(),
            "--out".as_ref(),
            merged.as_os_str(),
        ],
    );
    assert!(ok, "{err}");
    same_files(&single, &merged);

    // A missing shard is named.
    std::fs::remove_file(shards.join("shard-2-of-3.json")).unwrap();
    let (ok, err) = merge(&shards, &[]);
    assert!(!ok);
    assert!(err.contains("shard 2 of 3 is missing"), "{err}");

    // train: 2 shards of a 2 × 2 grid of offsets.
    let t = [
        "train",
        "scenes/bed_wall.ron",
        "--task",
        "scratch-left-knee",
        "--grid-x",
        "0,0.05",
        "--grid-y",
        "0,0.05",
        "--population",
        "12",
        "--max-iter",
        "40",
        "--max-restarts",
        "0",
    ];
    let model = dir.path().join("model.json");
    run(&t, &model, None);
    let tshards = dir.path().join("tshards");
    for k in ["1/2", "2/2"] {
        let mut a = t.to_vec();
        a.extend(["--shard", k]);
        run(&a, &tshards, Some("1"));
    }
    let merged_model = dir.path().join("merged_model.json");
    let (ok, err) = merge(&tshards, &["--out".as_ref(), merged_model.as_os_str()]);
    assert!(ok, "{err}");
    assert!(std::fs::read(&model).unwrap() == std::fs::read(&merged_model).unwrap());
}

/// A design run again with `--cache` reuses the finished results and writes the same files; a
/// damaged cache entry is computed again.
#[test]
fn a_cached_design_gives_the_same_files() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let args = [
        "design",
        "scenes/bed_away_from_wall.ron",
        "--tasks",
        "scratch-left-knee",
        "--finalists",
        "1",
        "--trials",
        "10",
        "--population",
        "12",
        "--max-iter",
        "30",
        "--max-restarts",
        "0",
        "--no-pictures",
        "--cache",
        cache.to_str().unwrap(),
    ];
    let first = dir.path().join("first");
    run(&args, &first, None);
    let entries: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    // 5 coarse entries and 2 fine ones (a finalist and the shipped layout).
    assert_eq!(entries.len(), 7, "{entries:?}");
    let second = dir.path().join("second");
    run(&args, &second, None);
    same_files(&first, &second);
    for e in &entries {
        std::fs::write(e, "not json").unwrap();
    }
    let third = dir.path().join("third");
    run(&args, &third, None);
    same_files(&first, &third);
}
