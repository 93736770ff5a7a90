//! Robust TOC and the error models: the draws, where they move the person and the robot, and
//! the robust search's answer against TOC's under the evaluation's own trials.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::DVec2;
use toc_studio::eval::monte_carlo::{McParams, monte_carlo};
use toc_studio::task::Task;
use toc_studio::toc::robust::{
    ErrorModel, ErrorModelName, ErrorSample, ROBUST_STREAM, RobustParams, optimize_robust,
};
use toc_studio::toc::{Config, Problem, ScoringParams, SearchParams, optimize};
use toc_studio::world::Engine;
use toc_studio::world::{BodyFrame, Scene};

fn engine() -> Arc<Engine> {
    static ENGINE: std::sync::OnceLock<Arc<Engine>> = std::sync::OnceLock::new();
    ENGINE
        .get_or_init(|| Arc::new(Engine::pr2().expect("the shipped PR2 loads")))
        .clone()
}

fn problem(scene: &str, task: &str) -> Problem {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("scenes").join(scene)).expect("scene loads");
    let task = Task::builtin(task).expect("task exists");
    Problem::new(engine(), scene, task, DVec2::ZERO, ScoringParams::default()).expect("problem")
}

#[test]
fn named_error_models_hold_the_published_sigmas() {
    let paper = ErrorModel::named(ErrorModelName::Paper, true);
    assert_eq!((paper.person_sigma_x, paper.person_sigma_y), (0.025, 0.05));
    assert_eq!(paper.head_yaw_sigma_deg, 5.0);
    assert_eq!((paper.base_sigma_xy, paper.base_sigma_yaw_deg), (0.01, 5.0));
    assert_eq!(paper.body_yaw_sigma_deg, 0.0);
    assert_eq!(
        ErrorModel::named(ErrorModelName::Paper, false).head_yaw_sigma_deg,
        0.0
    );
    let code = ErrorModel::named(ErrorModelName::AuthorsCode, true);
    assert_eq!((code.base_sigma_xy, code.base_sigma_yaw_deg), (0.0, 0.0));
    assert_eq!(
        (code.head_yaw_sigma_deg, code.body_yaw_sigma_deg),
        (0.0, 2.5)
    );
    assert_eq!(
        ErrorModel::named(ErrorModelName::AuthorsCode, false).body_yaw_sigma_deg,
        0.0
    );
    let bad = ErrorModel {
        base_sigma_xy: f64::NAN,
        ..paper
    };
    assert!(bad.validate().is_err());
}

#[test]
fn draws_are_reproducible_and_the_robust_stream_is_not_the_trials() {
    let e = ErrorModel::named(ErrorModelName::Paper, true);
    let a = ErrorSample::draw(&e, 100, 7);
    assert_eq!(a, ErrorSample::draw(&e, 100, 7));
    assert_ne!(a, ErrorSample::draw(&e, 100, 8));
    // The robust objective's stream (seed 1 mixed with its offset) never equals trial t.
    for t in 0..200 {
        assert_ne!(
            ErrorSample::draw(&e, ROBUST_STREAM ^ 1, t).person,
            ErrorSample::draw(&e, 100, t).person
        );
    }
    // Without a σ the draw is exactly zero.
    let z = ErrorSample::draw(&ErrorModel::NONE, 5, 3);
    assert_eq!(z.person, DVec2::ZERO);
    assert!(z.base.iter().flatten().all(|v| *v == 0.0));
}

#[test]
fn the_base_error_is_in_the_robots_own_frame() {
    let mut s = ErrorSample::draw(&ErrorModel::NONE, 1, 0);
    s.base[0] = [0.1, 0.0, 0.0];
    let c = Config {
        x: 1.0,
        y: 2.0,
        yaw: std::f64::consts::FRAC_PI_2,
        torso: 0.1,
        dofs: vec![],
    };
    let m = s.moved(&c, 0);
    // Facing +y, a step forward moves +y.
    assert!((m.x - 1.0).abs() < 1e-12 && (m.y - 2.1).abs() < 1e-12);
}

#[test]
fn a_body_yaw_turns_the_seated_person_about_the_pelvis() {
    let p = problem("wheelchair.ron", "shaving");
    let turned = p
        .variant_turned(p.person_offset, 0.0, 0.0, 10f64.to_radians())
        .unwrap();
    let w0 = p.world_instance(&[]).unwrap();
    let w1 = turned.world_instance(&[]).unwrap();
    let (h0, h1) = (
        w0.person.frame(BodyFrame::Head).translation,
        w1.person.frame(BodyFrame::Head).translation,
    );
    let pelvis = w0.person.frame(BodyFrame::Hips).translation;
    assert!((w1.person.frame(BodyFrame::Hips).translation - pelvis).length() < 1e-9);
    // Same height, same distance from the vertical through the pelvis, turned by 10°.
    let (a, b) = ((h0 - pelvis).truncate(), (h1 - pelvis).truncate());
    assert!((h0.z - h1.z).abs() < 1e-9);
    assert!((a.length() - b.length()).abs() < 1e-9);
    let angle = a.angle_to(b).to_degrees();
    assert!((angle - 10.0).abs() < 1e-6, "turned {angle}°");
}

fn quick(errors: ErrorModel) -> RobustParams {
    RobustParams {
        search_samples: 16,
        final_samples: 100,
        max_iter: 25,
        runs: 2,
        ..RobustParams::new(errors)
    }
}

#[test]
fn robust_toc_beats_toc_in_bed_feeding_under_the_papers_errors() {
    // TOC's feeding configuration sits at the edge of its success region (the paper's error
    // model, on the evaluation's own trials); robust TOC moves into it.
    let p = problem("bed_wall.ron", "feeding");
    let search = SearchParams {
        max_configs: 1,
        ..SearchParams::default()
    };
    let cancel = AtomicBool::new(false);
    let toc = optimize(&p, &search, &cancel, &mut |_| {}).unwrap();
    let errors = ErrorModel::for_problem(ErrorModelName::Paper, &p);
    let rp = quick(errors);
    let (rob, summary) =
        optimize_robust(&p, &search, &rp, Some(&toc), &cancel, &mut |_| {}).expect("robust search");
    // On its own final samples it is at least TOC's set (which it started from).
    assert!(summary.score.success >= summary.toc.success);
    let trials = McParams::with_errors(120, 100, &errors);
    let as_configs = |r: &toc_studio::toc::OptimizeResult| -> Vec<Config> {
        r.configs.iter().map(|c| c.to_config(&p)).collect()
    };
    let m_toc = monte_carlo(&p, &as_configs(&toc), &trials).unwrap();
    let m_rob = monte_carlo(&p, &as_configs(&rob), &trials).unwrap();
    assert!(
        m_rob.success_rate >= m_toc.success_rate + 0.1,
        "robust {:.3} vs TOC {:.3}",
        m_rob.success_rate,
        m_toc.success_rate
    );
    // Same seed, same answer.
    let (again, _) = optimize_robust(&p, &search, &rp, Some(&toc), &cancel, &mut |_| {}).unwrap();
    assert_eq!(again.configs, rob.configs);
}
