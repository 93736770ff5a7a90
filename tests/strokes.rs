//! Strokes: a stroke is followed by a chain of IK solutions on one branch, an obstacle planted
//! on its way stops it there (and is named), a moved and turned room follows it alike, and bad
//! stroke files are refused with the file, the field and the line.

use std::path::Path;
use std::process::Command;
use std::sync::Arc;

use glam::DVec2;
use toc_studio::motion::MAX_JOINT_STEP;
use toc_studio::task::Task;
use toc_studio::toc::search::initial_configs;
use toc_studio::toc::{Config, Problem, ScoringParams};
use toc_studio::world::furniture::ObjectKind;
use toc_studio::world::scene::{Control, FloorPose, Placement, SceneObject};
use toc_studio::world::{Engine, Scene};

fn engine() -> Arc<Engine> {
    static ENGINE: std::sync::OnceLock<Arc<Engine>> = std::sync::OnceLock::new();
    ENGINE
        .get_or_init(|| Arc::new(Engine::pr2().expect("the shipped PR2 loads")))
        .clone()
}

fn scene(name: &str) -> Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Scene::load(&root.join("scenes").join(name)).expect("scene loads")
}

fn problem(s: Scene, task: &str) -> Problem {
    Problem::new(
        engine(),
        s,
        Task::builtin(task).expect("task"),
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .expect("problem")
}

/// The first of TOC's starts from which stroke goal `k` is followed to its end.
fn following_config(p: &Problem, k: usize) -> Config {
    initial_configs(p)
        .expect("starts")
        .into_iter()
        .find(|c| p.score_config(c).reached[k])
        .expect("a start follows the stroke")
}

#[test]
fn a_followed_stroke_is_a_chain_of_ik_solutions_on_one_branch() {
    let p = problem(scene("bed_wall.ron"), "wiping-forearms");
    assert_eq!(p.goal_count(), 2, "two strokes, one goal each");
    let c = following_config(&p, 0);
    let (follow, _) = p.stroke_follow(&c, 0).expect("followed");
    assert!(follow.complete() && follow.lost.is_none());
    assert_eq!(follow.fraction(), 1.0);
    let waypoints = p.stroke_waypoints(&c.dofs, 0).expect("waypoints");
    assert_eq!(follow.path.len(), waypoints.len());
    // 0.20 m at most 1 cm apart.
    assert!(waypoints.len() >= 21, "{} waypoints", waypoints.len());
    for w in waypoints.windows(2) {
        assert!(w[0].translation.distance(w[1].translation) <= 0.01 + 1e-9);
    }
    let e = &p.engine;
    let to_base = e.ik_frame_pose(c.x, c.y, c.yaw, c.torso).inverse();
    let torso = e.torso_joint_value(c.torso);
    for (q, w) in follow.path.iter().zip(&waypoints) {
        let tool = e.fk(q, torso);
        let want = to_base.mul_pose(w);
        assert!(
            tool.translation.distance(want.translation) < 1e-6 && tool.angle_to(&want) < 1e-6,
            "a chain state is an IK solution of its waypoint"
        );
    }
    for s in follow.path.windows(2) {
        let big = (0..7)
            .map(|k| (s[1][k] - s[0][k]).abs())
            .fold(0.0, f64::max);
        assert!(big <= MAX_JOINT_STEP + 1e-12, "no jump: {big} rad");
    }
    // The score's F is the stroke's worst JLWKI along the chain, and the diagnosis agrees.
    let score = p.score_config(&c);
    let d = p.diagnose(&c);
    let st = d.goals[0].stroke.as_ref().expect("stroke diagnosis");
    assert_eq!(
        (st.followed, st.waypoints),
        (follow.path.len(), waypoints.len())
    );
    assert!(score.jlwki[0] > 0.0);
    assert!((score.jlwki[0] - d.goals[0].best_jlwki).abs() < 1e-9);
    let f = &p.params.formulas;
    let worst = follow
        .path
        .iter()
        .map(|q| f.arm_jlwki(e, q, torso))
        .fold(f64::INFINITY, f64::min);
    assert!((score.jlwki[0] - worst).abs() < 1e-9);
    assert_eq!(score.solutions[0].map(|(q, _)| q), Some(follow.path[0]));
}

#[test]
fn a_stroke_through_a_planted_obstacle_is_followed_only_up_to_it() {
    let s = scene("bed_wall.ron");
    let p = problem(s.clone(), "wiping-forearms");
    let c = following_config(&p, 0);
    let waypoints = p.stroke_waypoints(&c.dofs, 0).expect("waypoints");
    // A thin post from the floor up to 1 cm above the tool point, 60 % of the way along.
    let at = waypoints[waypoints.len() * 6 / 10].translation;
    let mut blocked = s.clone();
    blocked.objects.push(SceneObject {
        name: "planted post".into(),
        kind: ObjectKind::Box {
            size: [0.02, 0.02, at.z + 0.01],
        },
        pose: FloorPose {
            x: at.x,
            y: at.y,
            yaw_deg: 0.0,
        },
        control: Control::Fixed,
        placement: Placement::Fixed,
    });
    let q = problem(blocked, "wiping-forearms");
    let score = q.score_config(&c);
    assert!(!score.reached[0], "a stroke cut short is not reached");
    // The reach test of robust TOC and the Monte-Carlo trials agrees.
    let mut reached = vec![false; 2];
    q.reached_goals(&c, false, &mut reached);
    assert_eq!(reached, score.reached);
    p.reached_goals(&c, false, &mut reached);
    assert!(reached[0], "without the post it is followed");
    let d = q.diagnose(&c);
    let st = d.goals[0].stroke.as_ref().expect("stroke diagnosis");
    assert!(
        st.followed > 0 && st.followed < st.waypoints,
        "followed {} of {}",
        st.followed,
        st.waypoints
    );
    assert!(st.fraction > 0.2 && st.fraction < 0.65, "{}", st.fraction);
    let why = st.why.as_deref().unwrap_or("");
    assert!(why.contains("planted post"), "{why}");
    assert!(
        toc_studio::eval::reasons::goal_reason(&d.goals[0]).contains("planted post"),
        "the explanation names the obstacle"
    );
    // The other arm's stroke does not pass the post: what it reached before it still reaches.
    assert_eq!(score.reached[1], p.score_config(&c).reached[1]);
}

#[test]
fn a_moved_and_turned_room_follows_its_strokes_alike() {
    let s = scene("bed_wall.ron");
    let p = problem(s.clone(), "wiping-forearms");
    let (dx, dy, deg) = (0.9, -1.3, 127.0);
    let q = problem(s.transformed(dx, dy, deg), "wiping-forearms");
    let (sn, cs) = deg.to_radians().sin_cos();
    for c in initial_configs(&p).expect("starts") {
        let moved = Config {
            x: cs * c.x - sn * c.y + dx,
            y: sn * c.x + cs * c.y + dy,
            yaw: c.yaw + deg.to_radians(),
            ..c.clone()
        };
        let (a, b) = (p.score_config(&c), q.score_config(&moved));
        assert_eq!(a.reached, b.reached);
        for k in 0..2 {
            assert!((a.jlwki[k] - b.jlwki[k]).abs() < 1e-6, "{a:?} {b:?}");
        }
    }
}

/// A task file with one stroke piece (and a goal so only the stroke can be at fault).
fn stroke_task(piece: &str) -> String {
    format!(
        "(name: \"t\", goals: [\n  (frame: \"head\", position: (0.1, 0, 0), quaternion: (0, 0, 0, 1)),\n], strokes: [\n  (name: \"s\", path: [\n    {piece},\n  ]),\n])"
    )
}

#[test]
fn bad_strokes_name_the_field_and_the_line() {
    let q = "quaternion: (0.5, -0.5, -0.5, 0.5)";
    for (piece, needle) in [
        (
            format!(
                "Line(frame: \"left_forearm\", from: (0.2, 0.11, 0), to: (0.45, 0.11, 0), {q})"
            ),
            "leaves the left_forearm",
        ),
        (
            format!("Line(frame: \"left_forearm\", from: (0.2, 0.11, 0), to: (0.2, 0.11, 0), {q})"),
            "zero length",
        ),
        (
            "Waypoints(frame: \"left_forearm\", poses: [((0.2, 0.11, 0), (0.5, -0.5, -0.5, 0.5)), ((0.05, 0.11, 0), (0.5, -0.5, -0.5, 0.5)), ((0.1, 0.11, 0), (0.5, -0.5, -0.5, 0.5))])".to_string(),
            "poses[2] goes back along the stroke",
        ),
        (
            format!("Line(frame: \"left_forarm\", from: (0.2, 0.11, 0), to: (0.1, 0.11, 0), {q})"),
            "unknown body frame 'left_forarm'",
        ),
        (
            format!("Line(frame: \"left_forearm\", from: (0.2, NaN, 0), to: (0.1, 0.11, 0), {q})"),
            "from must be finite",
        ),
        (
            format!(
                "Arc(frame: \"left_forearm\", centre: (0.1, 0, 0), axis: (0, 0, 0), from: (0.1, 0.11, 0), {q}, angle_deg: 90)"
            ),
            "axis must be non-zero",
        ),
    ] {
        let text = stroke_task(&piece);
        let e = Task::from_ron_str(&text, "t.ron")
            .expect_err(needle)
            .to_string();
        // The piece is on line 5 (the zero-length stroke ends on line 6).
        assert!(
            e.starts_with("t.ron:5:") || e.starts_with("t.ron:6:"),
            "{needle}: {e}"
        );
        assert!(e.contains(needle), "{needle}: {e}");
    }
    // A stroke that stays on its segment loads, with an arc around the forearm.
    let ok = stroke_task(&format!(
        "Arc(frame: \"left_forearm\", centre: (0.1, 0, 0), axis: (1, 0, 0), from: (0.1, 0.11, 0), {q}, angle_deg: 60)"
    ));
    let t = Task::from_ron_str(&ok, "t.ron").expect("an arc loads");
    assert_eq!((t.goals.len(), t.strokes.len()), (2, 1));
    assert_eq!(t.goals[1].stroke, Some(0));
    // 60° in 5° steps: 13 poses, all 0.11 m from the forearm's axis.
    assert_eq!(t.strokes[0].waypoints.len(), 13);
    for (_, p) in &t.strokes[0].waypoints {
        assert!((p.translation.y.hypot(p.translation.z) - 0.11).abs() < 1e-12);
    }
}

#[test]
fn the_command_line_refuses_a_bad_stroke_file_with_its_name_and_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bad-stroke.ron");
    std::fs::write(
        &path,
        stroke_task(
            "Line(frame: \"left_shin\", from: (0.1, 0.11, 0), to: (0.1, 0.11, 0), quaternion: (0, 0, 0, 1))",
        ),
    )
    .expect("write");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .args(["optimize"])
        .arg(root.join("scenes/bed_wall.ron"))
        .arg("--task")
        .arg(&path)
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad-stroke.ron:6:") && err.contains("zero length"),
        "{err}"
    );
}

#[test]
fn a_stroke_s_motion_comes_in_follows_it_and_leaves() {
    let p = problem(scene("bed_wall.ron"), "wiping-forearms");
    let c = following_config(&p, 0);
    let (follow, _) = p.stroke_follow(&c, 0).expect("followed");
    let planned = toc_studio::toc::paths::plan_config(
        &p,
        &c,
        &[0],
        &toc_studio::motion::MotionParams::default(),
        0,
    )
    .expect("plans");
    let m = &planned.motion;
    let into = m.leg_to(0).expect("a leg into the stroke");
    assert!(into.ok, "{:?}", into.reason);
    assert!(m.complete, "back to ready too");
    // The stroke's chain appears in the motion, state after state (continuous joints may
    // be whole turns off).
    let pts: Vec<&[f64]> = m.points.iter().map(|p| &p.positions[..]).collect();
    let same = |a: &[f64], b: &[f64; 7]| {
        a.iter().zip(b).all(|(x, y)| {
            let d = (x - y).rem_euclid(std::f64::consts::TAU);
            d.min(std::f64::consts::TAU - d) < 1e-9
        })
    };
    let start = (0..pts.len())
        .find(|&i| same(pts[i], &follow.path[0]))
        .expect("the stroke's start is in the motion");
    for (j, q) in follow.path.iter().enumerate() {
        assert!(same(pts[start + j], q), "state {j} of the stroke");
    }
    // Times increase along the motion.
    assert!(m.points.windows(2).all(|w| w[1].time >= w[0].time));
}

#[test]
fn evaluate_and_survey_take_stroke_tasks() {
    let dir = tempfile::tempdir().expect("temp dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_toc-studio"))
            .args(args)
            .output()
            .expect("runs");
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let scene = root.join("scenes/wheelchair.ron");
    let eval_dir = dir.path().join("eval");
    run(&[
        "evaluate",
        scene.to_str().expect("path"),
        "--tasks",
        "wiping-forearms",
        "--methods",
        "toc,ik",
        "--trials",
        "20",
        "--out",
        eval_dir.to_str().expect("path"),
    ]);
    let csv = std::fs::read_to_string(eval_dir.join("results.csv")).expect("results.csv");
    let rows: Vec<&str> = csv
        .lines()
        .filter(|l| l.contains("wiping-forearms"))
        .collect();
    assert_eq!(rows.len(), 2, "{csv}");
    let survey_dir = dir.path().join("survey");
    run(&[
        "survey",
        scene.to_str().expect("path"),
        "--tasks",
        "wiping-forearms",
        "--trials",
        "20",
        "--out",
        survey_dir.to_str().expect("path"),
    ]);
    let md = std::fs::read_to_string(survey_dir.join("survey.md")).expect("survey.md");
    assert!(md.contains("| wiping-forearms | 2 | 1.000 |"), "{md}");
}

#[test]
fn the_shared_scene_draws_each_stroke_on_the_body() {
    let dir = tempfile::tempdir().expect("temp dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let glb = dir.path().join("wipe.glb");
    let out = Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .arg("export")
        .arg(root.join("scenes/bed_wall.ron"))
        .arg("--result")
        .arg(root.join("screenshots/data/bed_wall_wiping_forearms_motions.json"))
        .arg("--glb")
        .arg(&glb)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let g = gltf::Gltf::from_slice(&std::fs::read(&glb).expect("glb")).expect("a GLB");
    for k in 0..2 {
        let steps = g
            .nodes()
            .filter(|n| {
                n.name().is_some_and(|s| {
                    s.starts_with(&format!("goal {k} (")) && s.contains("stroke step")
                })
            })
            .count();
        // 0.20 m at 1 cm: about twenty steps.
        assert!((18..=22).contains(&steps), "goal {k}: {steps} steps");
    }
}
