//! Robots beyond the PR2: every shipped profile's IK round trip, and TOC planning shaving and
//! feeding with Stretch 3, the Panda on its lifting base and the wheelchair-mounted JACO2,
//! each result checked by forward kinematics of the returned joint values and a collision
//! check of its own.
//!
//! Stretch, Panda and JACO2 need their files in the robot cache (`scripts/fetch-robots.sh`,
//! which `scripts/setup.sh` runs); without them these tests fail and say so.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::DVec2;
use toc_studio::robot::{ArmSolver, Robot};
use toc_studio::task::Task;
use toc_studio::toc::ik_check::round_trip;
use toc_studio::toc::{Config, Problem, ScoringParams, SearchParams, optimize};
use toc_studio::world::Engine;
use toc_studio::world::Scene;

fn engine(name: &str) -> Arc<Engine> {
    let robot = Robot::load(name, None).unwrap_or_else(|e| {
        panic!(
            "robot '{name}' does not load: {e}\n(run scripts/fetch-robots.sh to fetch its files)"
        )
    });
    Arc::new(Engine::from_robot(robot).expect("engine"))
}

fn scene_with(name: &str, robot: &str) -> Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = Scene::load(&root.join("scenes").join(name)).expect("scene loads");
    toc_studio::cli::toc_cmds::use_robot(&mut s, robot).expect("robot goes in the scene");
    s
}

/// Round trip over 10,000 seeded in-limit configurations; returns (original back, solved).
fn check_round_trip(
    name: &str,
    min_original: f64,
    min_within_step: f64,
    tolerance: f64,
) -> (f64, f64) {
    let e = engine(name);
    let r = round_trip(&e, 10_000, 42, 0.1);
    let original = r.original_found as f64 / r.poses as f64;
    let within_step = r.original_within_step as f64 / r.poses as f64;
    let solved = r.solved as f64 / r.poses as f64;
    eprintln!("{name}: {r:?}");
    assert!(
        r.all_within_limits,
        "{name}: a solution outside the joint limits"
    );
    assert!(
        r.worst_position <= tolerance && r.worst_rotation <= tolerance,
        "{name}: pose error {} m / {} rad above {tolerance}",
        r.worst_position,
        r.worst_rotation
    );
    assert!(
        original >= min_original,
        "{name}: original back for {:.2} %",
        100.0 * original
    );
    // Sampled joints: the original, moved along its self-motion by at most one sampling step,
    // is one of the returned solutions.
    assert!(
        within_step >= min_within_step,
        "{name}: original back within the sampling step for {:.2} %",
        100.0 * within_step
    );
    (original, solved)
}

#[test]
fn pr2_analytic_round_trip() {
    check_round_trip("pr2", 0.99, 0.99, 1e-9);
}

#[test]
fn jaco2_closed_form_round_trip() {
    assert!(matches!(
        engine("jaco2_wheelchair").spec.solver,
        ArmSolver::ClosedForm(_)
    ));
    check_round_trip("jaco2_wheelchair", 0.99, 0.99, 1e-9);
}

/// Stretch: the base's travel, the lift and the telescoping arm are three translations, then
/// a 3R wrist: closed form.
#[test]
fn stretch_closed_form_round_trip_with_the_base_travel() {
    assert!(matches!(
        engine("stretch3").spec.solver,
        ArmSolver::CartesianWrist(_)
    ));
    check_round_trip("stretch3", 0.99, 0.99, 1e-9);
}

/// The Panda's last joint is sampled and the other six solved in closed form: at the
/// original's own sample the original comes back. On the 0.1 rad grid alone, the original's
/// self-motion reaches a returned solution within one step for 96.5 % of poses; the rest lie on
/// in-limit stretches of the self-motion shorter than a step (between a joint limit and a fold
/// at q5 ≈ ±π/2, or two folds), which the complete sets hold by the solutions at the folds
/// found between samples.
#[test]
fn panda_sampled_round_trip() {
    assert!(matches!(
        engine("panda_base").spec.solver,
        ArmSolver::Sampled7(_)
    ));
    check_round_trip("panda_base", 0.99, 0.99, 1e-9);
}

/// Plans `task` and checks every reached goal: the returned joint values, through forward
/// kinematics from the returned base, land on the goal pose, and they are collision-free.
fn plan_and_check(scene: &str, robot: &str, task: &str, min_reach: f64) {
    plan_and_check_at(scene, robot, task, min_reach, DVec2::ZERO);
}

/// [`plan_and_check`] with the person at `offset` on their support.
fn plan_and_check_at(scene: &str, robot: &str, task: &str, min_reach: f64, offset: DVec2) {
    let s = scene_with(scene, robot);
    let e = engine(robot);
    let task = Task::builtin(task).expect("task");
    let p = Problem::new(e.clone(), s, task, offset, ScoringParams::default()).expect("problem");
    let params = SearchParams {
        population: 16,
        max_iter: 60,
        max_restarts: 0,
        ..SearchParams::default()
    };
    let r = optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).expect("optimize");
    assert_eq!(r.robot, robot);
    assert_eq!(r.arm_joints.len(), e.arm_dof());
    assert!(
        r.reachability >= min_reach,
        "{robot} {scene}: P_R {} below {min_reach}",
        r.reachability
    );
    let dofs_of = |c: &toc_studio::toc::search::ConfigResult| -> Vec<f64> {
        p.dofs.iter().map(|d| c.dofs[&d.name]).collect()
    };
    for c in &r.configs {
        let cfg = Config {
            x: c.base[0],
            y: c.base[1],
            yaw: c.base[2],
            torso: c.torso,
            dofs: dofs_of(c),
        };
        let score = p.score_config(&cfg);
        let frame = e.ik_frame_pose(cfg.x, cfg.y, cfg.yaw, cfg.torso);
        let torso = e.torso_joint_value(cfg.torso);
        for &k in &c.goals_reached {
            let q = c.arm[k].expect("a reached goal has joint values");
            assert!(
                e.spec.arm.within_limits(&q),
                "{robot}: goal {k} outside the limits"
            );
            // The free parameter (neck yaw) the solution used.
            let (_, b) = score.solutions[k].expect("scored solution");
            let goal = p.goal_poses(&cfg.dofs, p.neck_yaws[b]).expect("goals")[k];
            let tool = frame.mul_pose(&e.fk(&q, torso));
            let (dp, dr) = toc_studio::robot::pose_distance(&tool, &goal);
            assert!(
                dp < 1e-6 && dr < 1e-6,
                "{robot}: goal {k} missed by {dp} m, {dr} rad"
            );
        }
    }
    // The arm's motions: from the profile's ready pose, within the limits, ending each leg on
    // its goal, back at ready when complete.
    let configs: Vec<Config> = r.configs.iter().map(|c| c.to_config(&p)).collect();
    let planned = toc_studio::toc::paths::plan_set(
        &p,
        &configs,
        &toc_studio::motion::MotionParams::default(),
    )
    .expect("motions");
    let with_motion: usize = planned
        .iter()
        .map(|m| m.motion.goals_with_motion().len())
        .sum();
    assert!(with_motion >= 1, "{robot} {scene}: no goal has a motion");
    for (cfg, pc) in configs.iter().zip(&planned) {
        let m = &pc.motion;
        let q_of = |i: usize| {
            let mut q = [0.0; 7];
            q[..m.points[i].positions.len()].copy_from_slice(&m.points[i].positions);
            q
        };
        assert_eq!(q_of(0), e.ready(), "{robot}: the motion starts at ready");
        assert_eq!(m.joint_names, e.spec.arm_value_names());
        for i in 0..m.points.len() {
            assert!(
                e.within_limits(&q_of(i)),
                "{robot}: waypoint {i} outside the limits"
            );
        }
        let frame = e.ik_frame_pose(cfg.x, cfg.y, cfg.yaw, cfg.torso);
        let torso = e.torso_joint_value(cfg.torso);
        let score = p.score_config(cfg);
        for leg in m.legs.iter().filter(|l| l.ok) {
            if let Some(k) = leg.to_goal {
                let (_, b) = score.solutions[k].expect("scored solution");
                let goal = p.goal_poses(&cfg.dofs, p.neck_yaws[b]).expect("goals")[k];
                let tool = frame.mul_pose(&e.fk(&q_of(leg.end), torso));
                let (dp, dr) = toc_studio::robot::pose_distance(&tool, &goal);
                assert!(
                    dp < 1e-9 && dr < 1e-9,
                    "{robot}: motion to goal {k} ends {dp} m off"
                );
            }
        }
        if m.complete {
            assert_eq!(q_of(m.points.len() - 1), e.ready());
        }
    }
}

/// Stretch shaves in bed from beside it and feeds a person in the wheelchair. It feeds in bed
/// when the person lies 15 cm off the middle toward it, on either side.
#[test]
fn stretch_plans_shaving_in_bed_and_feeding_in_the_wheelchair() {
    plan_and_check("wheelchair.ron", "stretch3", "feeding", 0.99);
    plan_and_check("bed_wall.ron", "stretch3", "shaving", 0.5);
    for side in [-1.0, 1.0] {
        let offset = DVec2::new(0.0, 0.15 * side);
        plan_and_check_at("bed_wall.ron", "stretch3", "feeding", 0.6, offset);
    }
}

/// Why Stretch does not feed a person in the middle of the bed: its arm does not reach the
/// middle from beside the bed's base. Over the strips beside the bed (2 cm, 5°) at the head
/// rest where the spoon is level (60°), no base pose reaches a feeding goal without a
/// collision; with the person 15 cm off the middle toward it, the same grid does.
#[test]
fn stretch_cannot_reach_the_middle_of_the_bed_to_feed() {
    let count = |offset_y: f64| {
        let p = Problem::new(
            engine("stretch3"),
            scene_with("bed_wall.ron", "stretch3"),
            Task::builtin("feeding").expect("task"),
            DVec2::new(0.0, offset_y),
            ScoringParams::default(),
        )
        .expect("problem");
        let dofs: Vec<f64> = p
            .dofs
            .iter()
            .map(|d| match d.name.as_str() {
                "bed.headrest" => 60f64.to_radians(),
                _ => d.min,
            })
            .collect();
        let mut reached = vec![false; p.goal_count()];
        let mut n = 0;
        for ix in 0..=65 {
            for iy in 0..=15 {
                for side in [-1.0, 1.0] {
                    for k in 0..72 {
                        let c = Config {
                            x: 0.3 + 0.02 * ix as f64,
                            y: side * (0.6 + 0.02 * iy as f64),
                            yaw: (5.0 * k as f64).to_radians(),
                            torso: 0.0,
                            dofs: dofs.clone(),
                        };
                        p.reached_goals(&c, false, &mut reached);
                        n += reached.iter().any(|r| *r) as usize;
                    }
                }
            }
        }
        n
    };
    assert_eq!(count(0.0), 0, "a base pose reaches the middle of the bed");
    assert!(
        count(-0.15) > 0,
        "no base pose reaches the person 15 cm off the middle"
    );
}

#[test]
fn panda_on_its_base_plans_shaving_and_feeding_beside_the_bed() {
    plan_and_check("bed_wall.ron", "panda_base", "feeding", 0.99);
    plan_and_check("bed_wall.ron", "panda_base", "shaving", 0.5);
}

#[test]
fn jaco2_on_the_wheelchair_plans_shaving_and_feeding_from_its_mount() {
    plan_and_check("wheelchair.ron", "jaco2_wheelchair", "shaving", 0.99);
    plan_and_check("wheelchair.ron", "jaco2_wheelchair", "feeding", 0.99);
    // The mount is on the chair: moving and turning the room moves the answer with it.
    let moved = scene_with("wheelchair.ron", "jaco2_wheelchair").transformed(0.7, -0.4, 90.0);
    let e = engine("jaco2_wheelchair");
    let p = Problem::new(
        e,
        moved,
        Task::builtin("feeding").expect("task"),
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .expect("problem");
    let r = optimize(
        &p,
        &SearchParams {
            population: 16,
            max_iter: 60,
            max_restarts: 0,
            ..SearchParams::default()
        },
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .expect("optimize");
    assert!(r.reachability >= 0.99, "moved room: P_R {}", r.reachability);
    // The mount stays in the chair's region: beside the chair, now at x ≈ 0.7 − 0.46.
    let c = &r.configs[0];
    assert!(
        (c.base[0] - 0.7).abs() < 0.55 && (c.base[1] + 0.4).abs() < 0.9,
        "{:?}",
        c.base
    );
}

#[test]
fn bad_robot_files_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("toc-robots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        p
    };
    // A chain that does not connect: the tip is not below the root.
    let urdf = write(
        "two.urdf",
        r#"<robot name="two"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="k" type="fixed"><parent link="a"/><child link="c"/></joint></robot>"#,
    );
    let profile = |tip: &str, joint: &str, mesh_urdf: &str| {
        format!(
            r#"(name: "t", urdf: "{mesh_urdf}", placement: Mobile, root_link: Some("b"), tip_link: "{tip}", arm: [Joint("{joint}")])"#
        )
    };
    let p = write("a.ron", &profile("c", "j", urdf.to_str().expect("utf-8")));
    let e = Robot::load(p.to_str().expect("utf-8"), None)
        .expect_err("no chain")
        .to_string();
    assert!(
        e.contains("a.ron") && e.contains("'b' is not an ancestor of 'c'"),
        "{e}"
    );
    // An arm joint the chain does not have.
    let p = write(
        "b.ron",
        &profile("b", "nope", urdf.to_str().expect("utf-8")).replace("Some(\"b\")", "Some(\"a\")"),
    );
    let e = Robot::load(p.to_str().expect("utf-8"), None)
        .expect_err("no joint")
        .to_string();
    assert!(
        e.contains("b.ron") && e.contains("'nope' does not exist"),
        "{e}"
    );
    // A missing URDF in the cache names the fetch script.
    let p = write("c.ron", &profile("b", "j", "cache:nowhere/robot.urdf"));
    let e = Robot::load(p.to_str().expect("utf-8"), None)
        .expect_err("missing")
        .to_string();
    assert!(e.contains("c.ron") && e.contains("fetch-robots.sh"), "{e}");
    // A mesh that is missing, and a package nobody knows.
    let m = write(
        "m.urdf",
        r#"<robot name="m"><link name="a"><collision><geometry><mesh filename="gone.stl"/></geometry></collision></link>
        <link name="b"><visual><geometry><mesh filename="package://nopkg/x.stl"/></geometry></visual></link>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
    );
    let p = write(
        "d.ron",
        &profile("b", "j", m.to_str().expect("utf-8")).replace("Some(\"b\")", "Some(\"a\")"),
    );
    let e = Robot::load(p.to_str().expect("utf-8"), None)
        .expect_err("mesh")
        .to_string();
    assert!(
        e.contains("m.urdf") && (e.contains("gone.stl") || e.contains("nopkg")),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `fk --robot` then `ik --robot` on its pose gives the joint values back, and a wrong
/// number of values is an error naming the arm values.
#[test]
fn fk_and_ik_work_for_a_profile() {
    let bin = env!("CARGO_BIN_EXE_toc-studio");
    let run = |args: &[&str]| {
        std::process::Command::new(bin)
            .args(args)
            .output()
            .expect("runs")
    };
    let q = [0.3, 3.5, 2.0, 0.4, 2.0, 0.1];
    let joints = q.map(|v| v.to_string()).join(",");
    let fk = run(&["fk", "--robot", "jaco2_wheelchair", "--joints", &joints]);
    assert!(
        fk.status.success(),
        "{}",
        String::from_utf8_lossy(&fk.stderr)
    );
    let pose: serde_json::Value = serde_json::from_slice(&fk.stdout).expect("json");
    let mut p: Vec<f64> = pose["position"]
        .as_array()
        .expect("position")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    p.extend(
        pose["quaternion"]
            .as_array()
            .expect("quaternion")
            .iter()
            .map(|v| v.as_f64().expect("number")),
    );
    let p = p
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let ik = run(&["ik", "--robot", "jaco2_wheelchair", "--pose", &p]);
    assert!(
        ik.status.success(),
        "{}",
        String::from_utf8_lossy(&ik.stderr)
    );
    let sols: serde_json::Value = serde_json::from_slice(&ik.stdout).expect("json");
    let found = sols["solutions"]
        .as_array()
        .expect("solutions")
        .iter()
        .any(|s| {
            s.as_array()
                .expect("values")
                .iter()
                .zip(q)
                .all(|(a, b)| (a.as_f64().expect("number") - b).abs() < 1e-6)
        });
    assert!(found, "{sols}");
    let bad = run(&["fk", "--robot", "stretch3", "--joints", "1,2"]);
    assert!(!bad.status.success());
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(
        e.contains("expected 6 values") && e.contains("base_travel"),
        "{e}"
    );
}

/// A 7R arm that fits no other family gets one joint sampled and the folded 6R chain solved
/// in closed form: the PR2's arm with its profile's solver set to `ClosedForm`.
#[test]
fn a_7r_arm_with_one_joint_locked_is_solved_in_closed_form_per_sample() {
    let mut loaded = toc_studio::robot::RobotProfile::resolve("pr2", None).expect("profile");
    loaded.profile.solver = toc_studio::robot::profile::Solver::ClosedForm;
    let robot = Robot::from_profile(loaded, None).expect("PR2 with ClosedForm");
    let ArmSolver::Sampled7Any(s) = &robot.solver else {
        panic!("expected a sampled 7R solver, got {}", robot.solver.name())
    };
    // The shoulder pan: with it locked, the shoulder lift and the upper-arm roll meet and the
    // wrist is spherical (the pan is what the PR2's analytic solver samples, too).
    assert_eq!(s.locked, 0);
    let e = Engine::from_robot(robot).expect("engine");
    let r = round_trip(&e, 2_000, 9, 0.1);
    assert!(r.all_within_limits);
    assert!(
        r.worst_position <= 1e-9 && r.worst_rotation <= 1e-9,
        "{r:?}"
    );
    assert!(r.original_found as f64 >= 0.99 * r.poses as f64, "{r:?}");
    // A fixed grid of the locked joint misses poses whose feasible interval of it is
    // narrower than the step (the PR2's own solver samples the ends of each interval).
    assert!(r.solved as f64 >= 0.95 * r.poses as f64, "{r:?}");
}

/// `evaluate` with a result that reaches nothing still writes its report (the score-vs-accuracy
/// figure, which needs configurations reaching every goal, is left out with a note).
#[test]
fn evaluate_reports_a_task_the_robot_cannot_do() {
    let dir = tempfile::tempdir().expect("temp dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .arg("evaluate")
        .arg(root.join("scenes/bed_wall.ron"))
        .args([
            "--tasks",
            "feeding",
            "--methods",
            "toc",
            "--robot",
            "stretch3",
        ])
        .args(["--trials", "20", "--out"])
        .arg(dir.path())
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("no score-vs-accuracy figure"), "{stderr}");
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).expect("results.csv");
    assert!(csv.contains("bed_wall,feeding,toc,"), "{csv}");
}
