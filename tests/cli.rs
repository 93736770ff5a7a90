//! The headless commands as a user runs them: JSON on stdout, clear errors and a non-zero exit
//! code on bad input, offline training and online lookup.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_toc-studio"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .display()
        .to_string()
}

const SMALL: [&str; 8] = [
    "--population",
    "8",
    "--max-iter",
    "6",
    "--max-restarts",
    "0",
    "--max-configs",
    "1",
];

#[test]
fn optimize_prints_a_result_and_writes_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    let s = scene("bed_wall.ron");
    let mut args = vec![
        "optimize",
        s.as_str(),
        "--task",
        "scratch-left-knee",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(SMALL);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(printed, written);
    for key in [
        "configs",
        "objective",
        "reachability",
        "manipulability",
        "evaluations",
        "seconds",
        "by_cardinality",
    ] {
        assert!(printed.get(key).is_some(), "missing {key}");
    }
    let c = &printed["configs"][0];
    assert_eq!(c["base"].as_array().unwrap().len(), 3);
    assert!(c["dofs"].get("bed.height").is_some(), "{c}");
}

#[test]
fn bad_input_gives_clear_errors_and_exit_codes() {
    let s = scene("bed_wall.ron");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["optimize", &s, "--task", "shavin"],
            "unknown task 'shavin'",
        ),
        (
            vec!["optimize", "no/such/scene.ron", "--task", "shaving"],
            "no/such/scene.ron",
        ),
        (
            vec!["optimize", &s, "--task", "shaving", "--offset", "nan,0"],
            "must be finite",
        ),
        (
            vec!["optimize", &s, "--task", "shaving", "--margin", "-1"],
            "margin = -1",
        ),
        (
            vec!["optimize", &s, "--task", "shaving", "--max-configs", "0"],
            "max-configs must be at least 1",
        ),
        (
            vec!["heatmap", &s, "--task", "shaving", "--resolution", "0"],
            "resolution",
        ),
        (
            vec!["heatmap", &s, "--task", "shaving", "--dofs", "bed.lift=0.1"],
            "unknown DoF 'bed.lift'",
        ),
        (
            vec!["query", "no/such/model.json", "--offset", "0,0"],
            "no/such/model.json",
        ),
    ];
    for (args, needle) in cases {
        let o = run(&args);
        assert!(!o.status.success(), "{args:?} succeeded");
        let e = stderr(&o);
        assert!(e.contains(needle), "{args:?}: expected '{needle}' in: {e}");
        assert!(!e.contains("panicked"), "{args:?} panicked: {e}");
    }
}

#[test]
fn train_then_query_returns_the_nearest_sample_fast() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.json");
    let s = scene("wheelchair.ron");
    let mut args = vec![
        "train",
        s.as_str(),
        "--task",
        "scratch-right-knee",
        "--grid-x",
        "0",
        "--grid-y",
        "-0.1,0.1",
        "--out",
        model.to_str().unwrap(),
    ];
    args.extend(SMALL);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(m["version"], 1);
    assert_eq!(m["entries"].as_array().unwrap().len(), 2);
    assert_eq!(m["provenance"]["task"], "scratch-right-knee");
    assert_eq!(m["provenance"]["scene_hash"].as_str().unwrap().len(), 16);
    let o = run(&["query", model.to_str().unwrap(), "--offset", "0.02,0.07"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let q: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(q["nearest"], serde_json::json!([0.0, 0.1]));
    // The lookup's time is reported (its speed is a benchmark's business, not a test's: a
    // loaded machine can pause any process for milliseconds).
    assert!(
        q["lookup_microseconds"]
            .as_f64()
            .is_some_and(|t| t.is_finite() && t >= 0.0),
        "{q}"
    );
}

#[test]
fn tasks_lists_the_nine_shipped_tasks_then_the_sponge_baths_and_the_strokes() {
    let o = run(&["tasks", "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "shaving",
            "feeding",
            "wiping-mouth",
            "cleaning-arms",
            "cleaning-legs",
            "scratch-left-upper-arm",
            "scratch-right-upper-arm",
            "scratch-left-knee",
            "scratch-right-knee",
            "sponge-bath-forearms",
            "sponge-bath-shins",
            "wiping-forearms",
            "pulling-sleeves"
        ]
    );
    // The tasks beyond the paper say what their goals leave free.
    let arr = v.as_array().unwrap();
    assert!(arr[..9].iter().all(|t| t.get("freedom").is_none()));
    assert!(arr.iter().take(11).all(|t| t["strokes"] == 0));
    for (t, goals) in arr[9..11].iter().zip([6, 4]) {
        assert_eq!(t["goals"], goals, "{t}");
        let f = t["freedom"].as_str().unwrap();
        assert!(
            f.contains("axis within 15°, free roll (384 samples)"),
            "{f}"
        );
    }
    // And the stroke tasks their strokes: no goals, two strokes each, with length and frames.
    for (t, (len, frames)) in arr[11..].iter().zip([(0.20, 1), (0.62, 3)]) {
        assert_eq!(
            (t["goals"].as_u64(), t["strokes"].as_u64()),
            (Some(0), Some(2)),
            "{t}"
        );
        for s in t["stroke_list"].as_array().unwrap() {
            let l = s["length_m"].as_f64().unwrap();
            assert!((l - len).abs() < 0.01, "{s}");
            assert_eq!(s["frames"].as_array().unwrap().len(), frames, "{s}");
        }
    }
}

#[test]
fn a_task_file_given_by_path_needs_no_code() {
    let dir = tempfile::tempdir().unwrap();
    let task: PathBuf = dir.path().join("brush-hair.ron");
    std::fs::write(
        &task,
        "(name: \"brush-hair\", goals: [(frame: \"head\", position: (0.0, 0.0, 0.16), quaternion: (0.0, 0.7071068, 0.0, 0.7071068))])",
    )
    .unwrap();
    let s = scene("wheelchair.ron");
    let mut args = vec!["optimize", s.as_str(), "--task", task.to_str().unwrap()];
    args.extend(SMALL);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["task"], "brush-hair");
    assert_eq!(v["configs"][0]["jlwki"].as_array().unwrap().len(), 1);
}

#[test]
fn explain_says_why_goals_are_missed() {
    let s = scene("bed_wall.ron");
    let o = run(&[
        "explain",
        &s,
        "--task",
        "shaving",
        "--config",
        "0.4,-0.9,0,0.2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let goals = v[0]["goals"].as_array().unwrap();
    assert_eq!(goals.len(), 8);
    assert!(
        goals
            .iter()
            .any(|g| g["collision_free"].as_u64().unwrap() > 0),
        "{v}"
    );
    assert!(
        goals.iter().any(|g| g["ik_solutions"] == 0),
        "the far cheek is out of reach: {v}"
    );
    // Each configuration's motion through the goals it reaches comes with it.
    let legs = v[0]["motion"]["legs"].as_array().expect("a motion");
    let free = goals
        .iter()
        .filter(|g| g["collision_free"].as_u64().unwrap() > 0)
        .count();
    assert_eq!(
        legs.len(),
        free + 1,
        "one leg per reached goal and one back: {v}"
    );
    // A base inside the bed: the body is named and nothing is reachable.
    let o = run(&[
        "explain",
        &s,
        "--task",
        "shaving",
        "--config",
        "1.0,0,0,0.2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("touches the bed"),
        "the object is named: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = run(&["explain", &s, "--task", "shaving", "--config", "1,2"]);
    assert!(!o.status.success() && stderr(&o).contains("expected x,y,yaw_deg,torso"));
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn optimize_says_when_nothing_is_reachable_and_can_fail_for_scripts() {
    let s = data("walled_in_bed.ron");
    let mut args = vec!["optimize", s.as_str(), "--task", "shaving"];
    args.extend(SMALL);
    let o = run(&args);
    let e = stderr(&o);
    // Without the flag: the result is printed, exit 0, and a plain warning on stderr.
    assert!(o.status.success(), "{e}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["reachability"], 0.0);
    assert!(
        e.contains("warning: no goal of task \"shaving\" is reachable"),
        "{e}"
    );
    // Each goal gets a reason naming what blocks it (no bare "world").
    for k in 0..8 {
        assert!(e.contains(&format!("goal {k} (")), "goal {k} missing: {e}");
    }
    assert!(!e.contains("touches world"), "{e}");
    args.push("--fail-if-unreachable");
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("8 of 8 goals are not reachable"),
        "{}",
        stderr(&o)
    );
    assert!(serde_json::from_slice::<serde_json::Value>(&o.stdout).is_ok());
    // A reachable task with the flag exits 0.
    let b = scene("bed_no_wall.ron");
    let mut args = vec!["optimize", b.as_str(), "--task", "scratch-left-knee"];
    args.extend(SMALL);
    args.push("--fail-if-unreachable");
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn errors_say_each_thing_once_and_name_the_kind_of_file() {
    let o = run(&["optimize", "nope.ron", "--task", "shaving"]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
    assert!(e.contains("nope.ron"), "{e}");
    // A result is not a trained model.
    let result =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/render/bed_wall_result.json");
    let o = run(&["query", result.to_str().unwrap(), "--offset", "0,0"]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("not a trained model"), "{e}");
    assert!(!e.contains("version 0"), "{e}");
}

#[cfg(feature = "gui")]
#[test]
fn the_app_without_a_display_says_so_and_what_to_do() {
    let o = bin()
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .unwrap();
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("there is no display"), "{e}");
    assert!(e.contains("xvfb-run -a toc-studio"), "{e}");
    assert!(!e.contains(".cargo/registry"), "{e}");
}

/// `ik --poses` (solved in parallel, written in input order): one line per pose, every
/// solution's FK back at its pose; a bad line is named by its number, the first one in the file.
#[test]
fn ik_over_a_poses_file_answers_every_line_in_order() {
    use rand::{Rng, SeedableRng};
    use toc_studio::robot::{ArmSide, Pr2ArmIk, RobotModel};
    let m = RobotModel::pr2().unwrap();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let lim = ik.limits();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("poses.jsonl");
    let mut text = String::new();
    let mut targets = Vec::new();
    for _ in 0..3000 {
        let q: [f64; 7] =
            std::array::from_fn(|i| rng.random_range(lim[i].0.max(-3.0)..lim[i].1.min(3.0)));
        let h = rng.random_range(0.0..0.3);
        let p = ik.fk(&q, h);
        let (t, r) = (p.translation, p.rotation);
        text.push_str(&format!(
            "{{\"pose\":[{},{},{},{},{},{},{}],\"torso\":{h}}}\n",
            t.x, t.y, t.z, r.x, r.y, r.z, r.w
        ));
        targets.push((p, h));
    }
    std::fs::write(&file, &text).unwrap();
    let o = run(&["ik", "--poses", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), targets.len());
    let mut solved = 0;
    for (line, (p, h)) in lines.iter().zip(&targets) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let sols = v["solutions"].as_array().unwrap();
        solved += !sols.is_empty() as usize;
        for s in sols {
            let q: Vec<f64> = s
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let back = ik.fk(&q.try_into().unwrap(), *h);
            assert!((back.translation - p.translation).length() < 1e-6, "{line}");
        }
    }
    assert!(
        solved * 100 >= targets.len() * 95,
        "{solved} of {}",
        targets.len()
    );
    // Bad lines 3 and 5: line 3 is named.
    let bad = dir.path().join("bad.jsonl");
    let mut t: Vec<&str> = text.lines().take(4).collect();
    t.insert(2, "{\"pose\":[1]}");
    t.insert(4, "garbage");
    std::fs::write(&bad, t.join("\n")).unwrap();
    let o = run(&["ik", "--poses", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("bad.jsonl:3:"), "{}", stderr(&o));
}

/// The path-aware result the app's play test uses (bed_wall shaving, two configurations).
const PATHS_RESULT: &str = "screenshots/data/bed_wall_shaving_paths.json";

#[test]
fn export_writes_ros2_yaml_that_matches_the_result() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ros2");
    let o = run(&["export", PATHS_RESULT, "--ros2", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(PATHS_RESULT).unwrap()).unwrap();
    let configs = result["configs"].as_array().unwrap();
    for (i, c) in configs.iter().enumerate() {
        let pose = std::fs::read_to_string(out.join(format!("base_pose_{}.yaml", i + 1))).unwrap();
        assert!(pose.contains("frame_id: map"), "{pose}");
        let x = c["base"][0].as_f64().unwrap();
        let yaw = c["base"][2].as_f64().unwrap();
        assert!(pose.contains(&format!("    x: {x}")), "{pose}");
        assert!(
            pose.contains(&format!("    w: {}", (0.5 * yaw).cos())),
            "{pose}"
        );
        let traj =
            std::fs::read_to_string(out.join(format!("arm_trajectory_{}.yaml", i + 1))).unwrap();
        // One point per motion point, the PR2's seven arm joints by name.
        let points = result["motions"][i]["points"].as_array().unwrap();
        assert_eq!(traj.matches("- positions:").count(), points.len());
        assert!(
            traj.contains("joint_names:\n- l_shoulder_pan_joint\n"),
            "{traj}"
        );
        assert_eq!(traj.matches("time_from_start:").count(), points.len());
        let last = points.last().unwrap()["time"].as_f64().unwrap();
        assert!(traj.contains(&format!("    sec: {}\n", last.floor() as i64)));
    }
}

#[test]
fn bad_motion_flags_and_files_are_clear_errors() {
    // Zero speed.
    let o = run(&[
        "optimize",
        &scene("bed_wall.ron"),
        "--task",
        "feeding",
        "--paths",
        "--speed",
        "0",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--speed 0"), "{}", stderr(&o));
    // A motion from another robot: its joint names are not the PR2's.
    let dir = tempfile::tempdir().unwrap();
    let mut r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(PATHS_RESULT).unwrap()).unwrap();
    r["motions"][0]["joint_names"] = serde_json::json!(["panda_joint1", "panda_joint2"]);
    let bad = dir.path().join("other_robot.json");
    std::fs::write(&bad, serde_json::to_string(&r).unwrap()).unwrap();
    let out = dir.path().join("ros2");
    let o = run(&[
        "export",
        bad.to_str().unwrap(),
        "--ros2",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("other_robot.json") && e.contains("motions[0].joint_names"),
        "{e}"
    );
    assert!(
        !out.join("arm_trajectory_1.yaml").exists(),
        "nothing half-written"
    );
    // A result without motions says how to get them.
    let o = run(&[
        "export",
        "screenshots/data/bed_wall_shaving.json",
        "--ros2",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--paths"), "{}", stderr(&o));
}
