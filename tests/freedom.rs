//! Goals with freedom and clearance-aware dexterity: a goal out of reach only in its roll is
//! reached when the roll is free, a zero cone is the 6-DoF goal to the bit, and clearance
//! weighting only ever lowers dexterity.

use std::path::Path;
use std::sync::Arc;

use glam::{DQuat, DVec2};
use toc_studio::task::{Freedom, Task};
use toc_studio::toc::search::initial_configs;
use toc_studio::toc::{Config, Problem, ScoringParams};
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

fn problem(scene_name: &str, task: Task, params: ScoringParams) -> Problem {
    Problem::new(engine(), scene(scene_name), task, DVec2::ZERO, params).expect("problem")
}

/// The Panda on its base beside the bed: its last joint stops short of a full turn (±166°), so
/// some rolls of a goal are out of its reach where others are not.
fn panda_problem(task: Task) -> Problem {
    let robot = toc_studio::robot::Robot::load("panda_base", None).expect("the Panda loads");
    let mut s = scene("bed_wall.ron");
    toc_studio::cli::toc_cmds::use_robot(&mut s, "panda_base").expect("robot goes in the scene");
    let e = Arc::new(Engine::from_robot(robot).expect("engine"));
    Problem::new(e, s, task, DVec2::ZERO, ScoringParams::default()).expect("problem")
}

/// A copy of `task` with every goal given `freedom`.
fn with_freedom(task: &Task, freedom: Freedom) -> Task {
    let mut t = task.clone();
    for g in &mut t.goals {
        g.freedom = freedom;
    }
    t
}

/// Candidate configurations: TOC's own starts for the task, and small moves around them.
fn configs(p: &Problem) -> Vec<Config> {
    let starts = initial_configs(p).expect("starts");
    let mut out = Vec::new();
    for c in &starts {
        for (i, (dx, dyaw)) in [(0.0, 0.0), (0.08, 0.0), (-0.08, 0.3), (0.0, -0.4)]
            .iter()
            .enumerate()
        {
            let mut c = c.clone();
            c.x += dx;
            c.y -= dx * (i as f64 - 1.5);
            c.yaw += dyaw;
            out.push(c);
        }
    }
    out
}

#[test]
fn a_goal_out_of_reach_only_in_its_roll_is_reached_with_a_free_roll() {
    // Seeded search: a configuration that reaches a shipped goal, and a roll of that goal
    // (a multiple of the 15° sampling step) that the same configuration cannot reach. The
    // rolled goal with `AboutToolAxis` samples the original roll, so it must be reached.
    let base = Task::builtin("feeding").expect("task");
    let nominal = panda_problem(base.clone());
    let mut found = None;
    'search: for c in configs(&nominal) {
        let s = nominal.score_config(&c);
        for k in 0..base.goals.len() {
            if !s.reached[k] {
                continue;
            }
            for step in 1..24 {
                let roll = (15.0 * step as f64).to_radians();
                let mut t = base.clone();
                t.goals = vec![base.goals[k]];
                t.order = vec![0];
                t.goals[0].pose.rotation =
                    (t.goals[0].pose.rotation * DQuat::from_rotation_x(roll)).normalize();
                let fixed = panda_problem(t.clone());
                if !fixed.score_config(&c).reached[0] {
                    found = Some((c.clone(), t, step));
                    break 'search;
                }
            }
        }
    }
    let (c, rolled, step) = found.expect("some goal is out of reach in some roll only");
    let fixed = panda_problem(rolled.clone());
    assert!(!fixed.score_config(&c).reached[0]);
    let mut reach = [false];
    fixed.reached_goals(&c, false, &mut reach);
    assert!(!reach[0], "W agrees with F for the fixed goal");

    let free = panda_problem(with_freedom(&rolled, Freedom::AboutToolAxis));
    let s = free.score_config(&c);
    assert!(
        s.reached[0],
        "rolled by {}°: not reached with a free roll",
        15 * step
    );
    assert!(s.jlwki[0] > 0.0);
    assert_ne!(s.turns[0], 0, "the nominal roll is not the one used");
    free.reached_goals(&c, false, &mut reach);
    assert!(reach[0], "the robust objective's W sees the free roll too");
    let used = free.goal_turns(0).nth(s.turns[0]).expect("sample");
    assert_eq!(used.tilt_deg, 0.0);
    let d = free.diagnose(&c);
    assert!(
        d.goals[0].collision_free > 0 && d.goals[0].turn.is_some(),
        "{d:?}"
    );
}

#[test]
fn a_zero_cone_scores_exactly_as_the_six_dof_goal() {
    for (scene_name, task) in [
        ("bed_wall.ron", "shaving"),
        ("wheelchair.ron", "cleaning-arms"),
    ] {
        let t = Task::builtin(task).expect("task");
        let cone = Freedom::Cone(toc_studio::task::ConeDeg::new(0.0).expect("0 is a cone"));
        let a = problem(scene_name, t.clone(), ScoringParams::default());
        let b = problem(scene_name, with_freedom(&t, cone), ScoringParams::default());
        for c in configs(&a) {
            let v = a.encode(std::slice::from_ref(&c));
            assert_eq!(
                a.objective(&v).to_bits(),
                b.objective(&v).to_bits(),
                "{scene_name} {task} {c:?}"
            );
            assert_eq!(a.score_config(&c), b.score_config(&c));
        }
    }
}

#[test]
fn clearance_only_lowers_dexterity_and_keeps_reachability() {
    let t = Task::builtin("cleaning-arms").expect("task");
    let off = problem("wheelchair.ron", t.clone(), ScoringParams::default());
    let on = problem(
        "wheelchair.ron",
        t,
        ScoringParams {
            clearance: Some(0.10),
            ..ScoringParams::default()
        },
    );
    let mut lowered = 0;
    for c in configs(&off) {
        let (a, b) = (off.score_config(&c), on.score_config(&c));
        assert_eq!(a.reached, b.reached, "{c:?}");
        for k in 0..a.jlwki.len() {
            assert!(
                b.jlwki[k] <= a.jlwki[k],
                "goal {k}: {} > {}",
                b.jlwki[k],
                a.jlwki[k]
            );
            if b.jlwki[k] < a.jlwki[k] {
                lowered += 1;
            }
        }
    }
    assert!(
        lowered > 0,
        "limb goals lie on the body: some arm comes within 10 cm"
    );
}

#[test]
fn a_bad_clearance_is_refused() {
    for d0 in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let params = ScoringParams {
            clearance: Some(d0),
            ..ScoringParams::default()
        };
        let e = Problem::new(
            engine(),
            scene("bed_wall.ron"),
            Task::builtin("shaving").expect("task"),
            DVec2::ZERO,
            params,
        )
        .err()
        .expect("refused")
        .to_string();
        assert!(e.contains("clearance"), "{e}");
    }
}

#[test]
fn turning_the_wrist_roll_scores_as_solving_every_roll() {
    // The PR2's wrist roll turns the tool about its axis: scoring a free roll by turning that
    // joint must find what solving IK for each of the 24 rolls finds.
    for (scene_name, task) in [
        ("bed_wall.ron", "cleaning-arms"),
        ("wheelchair.ron", "shaving"),
    ] {
        let t = with_freedom(&Task::builtin(task).expect("task"), Freedom::AboutToolAxis);
        let fast = problem(scene_name, t.clone(), ScoringParams::default());
        assert!(fast.rolls_by_joint(), "the PR2's wrist roll is found");
        let slow = problem(scene_name, t, ScoringParams::default()).without_roll_shortcut();
        for c in configs(&fast) {
            let (a, b) = (fast.score_config(&c), slow.score_config(&c));
            assert_eq!(a.reached, b.reached, "{scene_name} {task} {c:?}");
            for k in 0..a.jlwki.len() {
                assert!(
                    (a.jlwki[k] - b.jlwki[k]).abs() < 1e-6,
                    "goal {k}: {a:?} {b:?}"
                );
            }
            let (mut ra, mut rb) = (vec![false; a.reached.len()], vec![false; a.reached.len()]);
            fast.reached_goals(&c, false, &mut ra);
            slow.reached_goals(&c, false, &mut rb);
            assert_eq!(ra, rb);
            assert_eq!(ra, a.reached);
        }
    }
}

/// Without `--clearance` the objective is the paper's, to the bit: the results kept in
/// `screenshots/data` (made by earlier versions, seed 1234) come out of the search today
/// exactly as they were saved, every field but the time taken (and those added since).
#[test]
fn shipped_results_are_found_again_to_the_bit_without_clearance() {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.remove("seconds");
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // Written before goal freedom, clearance and strokes existed (the wheelchair's result
    // there is older than the search's present starts, so it is not compared).
    {
        let name = "bed_wall_shaving.json";
        let text =
            std::fs::read_to_string(root.join("screenshots/data").join(name)).expect("result");
        let mut saved: serde_json::Value = serde_json::from_str(&text).expect(name);
        let scene_name = format!("{}.ron", saved["scene"].as_str().expect("scene"));
        let task = saved["task"].as_str().expect("task").to_string();
        let p = problem(
            &scene_name,
            Task::builtin(&task).expect("task"),
            ScoringParams::default(),
        );
        assert!(p.params.clearance.is_none());
        let params = toc_studio::toc::SearchParams {
            seed: saved["seed"].as_u64().expect("seed"),
            ..Default::default()
        };
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let r = toc_studio::toc::optimize(&p, &params, &cancel, &mut |_| {}).expect("optimizes");
        let mut fresh = serde_json::to_value(&r).expect("json");
        strip(&mut fresh);
        strip(&mut saved);
        // Fields added to results since the file was written (the robot, its joint names).
        if let (Some(f), Some(s)) = (fresh.as_object_mut(), saved.as_object()) {
            f.retain(|k, _| s.contains_key(k));
        }
        assert_eq!(fresh, saved, "{name}");
    }
}
