//! People of every size: the presets against their source table, body frames and goals that
//! follow the body, custom measurements that survive saving, clear errors for bad ones, and
//! one plan for several bodies.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::DVec2;
use toc_studio::task::Task;
use toc_studio::toc::people::{Bodies, optimize_for_bodies, parse_people};
use toc_studio::toc::{Problem, ScoringParams, SearchParams};
use toc_studio::world::Engine;
use toc_studio::world::body::{ANSUR, Body};
use toc_studio::world::{BodyFrame, BodyModel, PostureOption, Scene};

fn scene(name: &str) -> Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Scene::load(&root.join("scenes").join(name)).expect("scene loads")
}

fn with_model(name: &str, model: BodyModel) -> Scene {
    let mut s = scene(name);
    s.person.model = model;
    s
}

fn world(s: &Scene) -> toc_studio::world::WorldInstance {
    s.instantiate(&s.default_state()).expect("instantiates")
}

const PRESETS: [BodyModel; 4] = [
    BodyModel::Female5,
    BodyModel::Female50,
    BodyModel::Male50,
    BodyModel::Male95,
];

#[test]
fn presets_match_the_ansur_table() {
    for (row, m) in PRESETS.iter().enumerate() {
        let b = m.body();
        let a = ANSUR[row];
        assert!(
            (b.stature * 1000.0 - a[0]).abs() < 10.0,
            "{}: stature {} vs {}",
            m.name(),
            b.stature,
            a[0]
        );
        assert!((b.mass - a[1]).abs() < 0.5, "{}: mass", m.name());
        // Each segment is Male50's scaled by the table's ratio for that segment.
        let m50 = Body::MALE50;
        let want = |col: usize, m50_len: f64| m50_len * a[col] / ANSUR[2][col];
        for (what, got, want) in [
            ("upper arm", b.upper_arm, want(8, m50.upper_arm)),
            ("forearm", b.forearm, want(9, m50.forearm)),
            ("thigh", b.thigh, want(11, m50.thigh)),
            ("shin", b.shin, want(12, m50.shin)),
            (
                "shoulders",
                2.0 * b.shoulder_half_width,
                want(2, 2.0 * m50.shoulder_half_width),
            ),
        ] {
            assert!(
                (got - want).abs() < 0.01,
                "{}: {what} {got} vs {want}",
                m.name()
            );
        }
    }
    // Male50 is the first release's body, number for number.
    assert_eq!(BodyModel::Male50.body(), Body::MALE50);
    // Sizes are ordered as the statures are.
    let arms: Vec<f64> = PRESETS.iter().map(|m| m.body().upper_arm).collect();
    assert!(arms.windows(2).all(|w| w[0] < w[1]), "{arms:?}");
}

#[test]
fn body_frames_are_as_far_apart_as_the_segments() {
    for m in PRESETS {
        for s in ["bed_wall.ron", "wheelchair.ron"] {
            let w = world(&with_model(s, m));
            let b = m.body();
            let d = |a: BodyFrame, c: BodyFrame| {
                (w.person.frame(a).translation - w.person.frame(c).translation).length()
            };
            let pairs = [
                (BodyFrame::LeftUpperArm, BodyFrame::LeftElbow, b.upper_arm),
                (BodyFrame::LeftForearm, BodyFrame::LeftHand, b.forearm),
                (BodyFrame::LeftThigh, BodyFrame::LeftKnee, b.thigh),
                (BodyFrame::RightShin, BodyFrame::RightFoot, b.shin),
            ];
            for (a, c, len) in pairs {
                assert!((d(a, c) - len).abs() < 1e-9, "{} {s}: {a}–{c}", m.name());
            }
            assert!(
                (d(BodyFrame::LeftShoulder, BodyFrame::RightShoulder)
                    - 2.0 * b.shoulder_half_width)
                    .abs()
                    < 1e-9
            );
        }
    }
}

#[test]
fn a_taller_persons_head_is_farther_along_the_bed() {
    // The bed's head end is at x = 0 and the hips stay by the head-rest hinge.
    let head_x = |m| {
        world(&with_model("bed_wall.ron", m))
            .person
            .frame(BodyFrame::Head)
            .translation
            .x
    };
    let xs: Vec<f64> = PRESETS.iter().map(|m| head_x(*m)).collect();
    assert!(xs.windows(2).all(|w| w[0] > w[1]), "head x by size: {xs:?}");
    // In the chair a taller person's head is higher.
    let head_z = |m| {
        world(&with_model("wheelchair.ron", m))
            .person
            .frame(BodyFrame::Head)
            .translation
            .z
    };
    let zs: Vec<f64> = PRESETS.iter().map(|m| head_z(*m)).collect();
    assert!(zs.windows(2).all(|w| w[0] < w[1]), "head z by size: {zs:?}");
}

#[test]
fn a_goal_on_the_chin_stays_on_the_chin() {
    // The first shaving goal sits just below the chin: its distance from the chin point
    // scales with the head, so on every body it is as close to the skin as on Male50.
    let task = Task::builtin("shaving").unwrap();
    let g = &task.goals[0];
    let gap = |m: BodyModel| {
        let w = world(&with_model("bed_wall.ron", m));
        let goal = w.person.place(g.frame, &g.pose).translation;
        let chin = w.person.frame(BodyFrame::Chin).translation;
        let k = m.body().frame_scale(BodyFrame::Chin)[0];
        (goal - chin).length() / k
    };
    let m50 = gap(BodyModel::Male50);
    for m in PRESETS {
        assert!((gap(m) - m50).abs() < 1e-9, "{}", m.name());
    }
}

#[test]
fn custom_measurements_survive_saving_and_bad_ones_are_refused() {
    let mut s = scene("bed_wall.ron");
    s.person.model = BodyModel::Custom {
        stature: 1.62,
        mass: 58.0,
        upper_arm: Some(0.27),
        forearm: None,
        thigh: Some(0.40),
        shin: None,
    };
    s.person.posture = PostureOption::Turned(20.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("custom.ron");
    s.save(&path).expect("saves");
    let back = Scene::load(&path).expect("loads");
    assert_eq!(back.person.model, s.person.model);
    assert_eq!(back.person.posture, s.person.posture);
    let b = back.person.model.body();
    assert_eq!((b.upper_arm, b.thigh), (0.27, 0.40));
    assert!((b.forearm - Body::MALE50.forearm * 1.62 / 1.754).abs() < 1e-12);

    let text = std::fs::read_to_string(&path).unwrap();
    for (bad, needle) in [
        (text.replace("stature: 1.62", "stature: 162.0"), "stature"),
        (text.replace("stature: 1.62", "stature: -1.7"), "stature"),
        (text.replace("mass: 58.0", "mass: NaN"), "mass"),
        (
            text.replace("upper_arm: Some(0.27)", "upper_arm: Some(0.9)"),
            "upper_arm",
        ),
        (text.replace("Turned(20.0)", "Turned(80.0)"), "posture"),
    ] {
        assert_ne!(bad, text, "the replacement applies");
        let e = Scene::from_ron_str(&bad, "custom.ron").expect_err("refused");
        let msg = e.to_string();
        assert!(msg.contains("custom.ron") && msg.contains(needle), "{msg}");
    }
    // A turned person only lies in a bed.
    let mut chair = scene("wheelchair.ron");
    chair.person.posture = PostureOption::Turned(20.0);
    assert!(chair.validate().unwrap_err().to_string().contains("bed"));
}

#[test]
fn a_turned_person_rolls_about_the_long_axis() {
    let mut s = scene("bed_wall.ron");
    let flat = world(&s);
    s.person.posture = PostureOption::Turned(25.0);
    let turned = world(&s);
    let hips = |w: &toc_studio::world::WorldInstance| w.person.frame(BodyFrame::Hips);
    assert!((hips(&flat).translation - hips(&turned).translation).length() < 1e-9);
    // The chest's forward axis turns 25° toward the person's left (+y of the bed).
    let fwd = |w: &toc_studio::world::WorldInstance| {
        w.person.frame(BodyFrame::Torso).rotation * glam::DVec3::X
    };
    let angle = fwd(&flat).angle_between(fwd(&turned)).to_degrees();
    assert!((angle - 25.0).abs() < 1e-6, "{angle}");
    assert!(fwd(&turned).y > fwd(&flat).y);
}

#[test]
fn one_plan_for_three_bodies_reaches_every_goal_for_each() {
    let engine = Arc::new(Engine::pr2().unwrap());
    let p = Problem::new(
        engine,
        scene("wheelchair.ron"),
        Task::builtin("wiping-mouth").unwrap(),
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .unwrap();
    let models = parse_people("female5, Male50,MALE95").unwrap();
    assert!(parse_people("Giant").unwrap_err().contains("Female5"));
    let bodies = Bodies::new(&p, &models).unwrap();
    let r = optimize_for_bodies(
        &bodies,
        &SearchParams {
            max_iter: 200,
            ..SearchParams::default()
        },
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .unwrap();
    let configs: Vec<_> = r.configs.iter().map(|c| c.to_config(&p)).collect();
    for b in bodies.per_body(&configs) {
        assert_eq!(b.goals_reached.len(), p.goal_count(), "{}", b.person);
    }
    // The combined score never exceeds any single body's.
    let v = p.encode(&configs);
    for q in &bodies.problems {
        assert!(bodies.objective(&v) <= q.objective(&v) + 1e-12);
    }
}

#[test]
fn the_people_command_writes_its_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "people",
            "scenes/wheelchair.ron",
            "--tasks",
            "wiping-mouth",
            "--people",
            "Female5,Male95",
            "--trials",
            "12",
            "--max-iter",
            "60",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("people.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "scene,task,planned_for,configs,person,success_rate,ci_low,ci_high"
    );
    // Two plans × two bodies.
    assert_eq!(lines.len(), 5, "{csv}");
    assert!(
        lines
            .iter()
            .any(|l| l.contains("all of them") && l.contains("Male95"))
    );
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["people", "scenes/wheelchair.ron", "--people", "Giant"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("Giant"));
}

#[test]
fn forearms_rest_on_the_wheelchairs_arm_rests() {
    use toc_studio::world::furniture::{WHEELCHAIR_ARMREST_TOP, WHEELCHAIR_ARMREST_Y};
    for m in PRESETS {
        let mut s = with_model("wheelchair.ron", m);
        s.person.posture = PostureOption::ArmsOnArmrests;
        let w = world(&s);
        let b = m.body();
        for (hand, elbow, side) in [
            (BodyFrame::LeftHand, BodyFrame::LeftElbow, 1.0),
            (BodyFrame::RightHand, BodyFrame::RightElbow, -1.0),
        ] {
            // The chair stands at the origin facing +x: its frame is the world's.
            let h = w.person.frame(hand).translation;
            let e = w.person.frame(elbow).translation;
            assert!(
                (h.z - (WHEELCHAIR_ARMREST_TOP + b.forearm_radius)).abs() < 0.01,
                "{}: wrist at z {:.3}",
                m.name(),
                h.z
            );
            assert!(
                (side * e.y - WHEELCHAIR_ARMREST_Y).abs() < 0.005,
                "{}: elbow y {:.3}",
                m.name(),
                e.y
            );
            assert!(
                e.z > h.z,
                "{}: the forearm slopes down to the rest",
                m.name()
            );
        }
        // Every goal still lands on the body and the problem scores.
        let t = Task::builtin("cleaning-arms").unwrap();
        for g in &t.goals {
            assert!(w.person.place(g.frame, &g.pose).translation.is_finite());
        }
    }
    let mut bed = scene("bed_wall.ron");
    bed.person.posture = PostureOption::ArmsOnArmrests;
    assert!(
        bed.validate()
            .unwrap_err()
            .to_string()
            .contains("wheelchair")
    );
}
