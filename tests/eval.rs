//! Evaluation: heatmaps equal direct scoring, Monte-Carlo and reports are reproducible, the
//! capability map survives its file format.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::{DVec2, DVec3};
use toc_studio::eval::baselines::Method;
use toc_studio::eval::capmap::{CapMap, CapMapSpec};
use toc_studio::eval::experiment::{CSV_HEADER, evaluate_pair};
use toc_studio::eval::heatmap::{HeatmapSpec, base_heatmap};
use toc_studio::eval::monte_carlo::{McParams, monte_carlo, robustness_map};
use toc_studio::task::Task;
use toc_studio::toc::{Config, Problem, ScoringParams, SearchParams};
use toc_studio::world::Engine;
use toc_studio::world::Scene;

fn engine() -> Arc<Engine> {
    static ENGINE: std::sync::OnceLock<Arc<Engine>> = std::sync::OnceLock::new();
    ENGINE
        .get_or_init(|| Arc::new(Engine::pr2().expect("PR2")))
        .clone()
}

fn problem(scene: &str, task: &str) -> Problem {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("scenes").join(scene)).expect("scene");
    Problem::new(
        engine(),
        scene,
        Task::builtin(task).expect("task"),
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .expect("problem")
}

fn beside_bed(p: &Problem) -> Config {
    Config {
        x: 0.45,
        y: -0.86,
        yaw: 0.0,
        torso: 0.25,
        dofs: p.dofs.iter().map(|d| d.default).collect(),
    }
}

#[test]
fn heatmap_cells_equal_direct_scoring() {
    let p = problem("bed_wall.ron", "wiping-mouth");
    let dofs: Vec<f64> = p.dofs.iter().map(|d| d.default).collect();
    let spec = HeatmapSpec {
        resolution: 0.1,
        yaw_step_deg: 90.0,
        torso: 0.2,
        dofs: dofs.clone(),
        x: Some([0.0, 1.2]),
        y: Some([-1.3, -0.5]),
    };
    let h = base_heatmap(&p, &spec, &AtomicBool::new(false), &|_, _| {}).unwrap();
    assert_eq!((h.nx, h.ny), (12, 8));
    assert_eq!(h.yaw_samples_deg, vec![0.0, 90.0, 180.0, 270.0]);
    let mut reached_somewhere = false;
    for j in 0..h.ny {
        for i in 0..h.nx {
            let (x, y) = h.cell_centre(i, j);
            let mut best_reach: f64 = 0.0;
            let mut best_toc: f64 = 0.0;
            for yaw_deg in [0.0f64, 90.0, 180.0, 270.0] {
                let c = Config {
                    x,
                    y,
                    yaw: yaw_deg.to_radians(),
                    torso: 0.2,
                    dofs: dofs.clone(),
                };
                let s = p.score_config(&c);
                let reach = s.reached.iter().filter(|r| **r).count() as f64 / 3.0;
                best_reach = best_reach.max(reach);
                best_toc = best_toc.max(p.score_set(&[s]).objective.max(0.0));
            }
            let k = j * h.nx + i;
            assert_eq!(h.reach[k], best_reach, "reach at cell ({i}, {j})");
            assert_eq!(h.values[k], best_toc, "TOC score at cell ({i}, {j})");
            reached_somewhere |= best_reach > 0.0;
        }
    }
    assert!(
        reached_somewhere,
        "the region beside the bed reaches some goal"
    );
    // Cells at ≥ 1 reach every goal; the TOC score exceeds 1 by β·P_M there.
    for k in 0..h.values.len() {
        assert_eq!(h.values[k] >= 1.0, h.reach[k] == 1.0);
    }
}

#[test]
fn monte_carlo_is_reproducible_and_errors_matter() {
    let p = problem("bed_wall.ron", "scratch-left-knee");
    let c = beside_bed(&p);
    let c = Config { x: 1.4, ..c };
    let mc = McParams {
        trials: 24,
        ..McParams::default()
    };
    let a = monte_carlo(&p, std::slice::from_ref(&c), &mc).unwrap();
    let b = monte_carlo(&p, std::slice::from_ref(&c), &mc).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.successes.len(), 24);
    assert!((0.0..=1.0).contains(&a.success_rate));
    // No error at all: every trial is the nominal world without margin.
    let none = McParams {
        errors: toc_studio::toc::robust::ErrorModel {
            person_sigma_x: 0.0,
            person_sigma_y: 0.0,
            base_sigma_xy: 0.0,
            base_sigma_yaw_deg: 0.0,
            ..mc.errors
        },
        ..mc
    };
    let n = monte_carlo(&p, std::slice::from_ref(&c), &none).unwrap();
    assert!(n.successes.iter().all(|s| *s == n.successes[0]));
    let bad = McParams {
        errors: toc_studio::toc::robust::ErrorModel {
            person_sigma_x: f64::NAN,
            ..mc.errors
        },
        ..mc
    };
    assert!(monte_carlo(&p, std::slice::from_ref(&c), &bad).is_err());
}

#[test]
fn robustness_map_combines_configurations() {
    let p = problem("bed_wall.ron", "cleaning-arms");
    let a = beside_bed(&p);
    let b = Config {
        y: 0.86,
        yaw: std::f64::consts::PI,
        ..a.clone()
    };
    let m = robustness_map(&p, &[a, b], 0.02, 0.02, 0.02, 0.0).unwrap();
    assert_eq!((m.nx, m.ny), (3, 3));
    for k in 0..9 {
        let best = m.per_config.iter().map(|g| g[k]).fold(0.0, f64::max);
        assert!(
            m.combined[k] >= best,
            "the set reaches at least what each member reaches"
        );
        assert!(m.combined[k] <= m.per_config[0][k] + m.per_config[1][k] + 1e-9);
    }
}

#[test]
fn capability_map_round_trips_and_scores_reach() {
    let e = engine();
    let spec = CapMapSpec {
        resolution: 0.25,
        directions: 6,
        rolls: 1,
        ik_step: 0.2,
    };
    let m = CapMap::build(&e, spec, &|_, _| {});
    let back = CapMap::from_bytes(&m.to_bytes(), "mem").unwrap();
    assert_eq!(back, m);
    assert!(m.scores.iter().all(|s| (0.0..=1.0).contains(s)));
    assert!(
        m.scores.iter().any(|s| *s > 0.0),
        "some points are reachable"
    );
    // 3 m away from the shoulder nothing is reachable.
    assert_eq!(m.score_at(DVec3::new(3.0, 0.0, 0.0)), 0.0);
    assert!(CapMap::from_bytes(b"not a map", "x").is_err());
    let mut bytes = m.to_bytes();
    bytes.truncate(bytes.len() - 3);
    assert!(
        CapMap::from_bytes(&bytes, "x")
            .unwrap_err()
            .contains("expected")
    );
}

#[test]
fn evaluation_rows_are_reproducible_with_p_values_against_toc() {
    let p = problem("wheelchair.ron", "scratch-right-knee");
    let search = SearchParams {
        max_configs: 1,
        population: 10,
        max_iter: 12,
        max_restarts: 0,
        ..SearchParams::default()
    };
    let mc = McParams {
        trials: 16,
        ..McParams::for_scene(&p)
    };
    assert_eq!(mc.errors.head_yaw_sigma_deg, 5.0, "seated: head yaw error");
    let run = || {
        evaluate_pair(
            &p,
            &[Method::Ik, Method::Toc],
            None,
            &search,
            &mc,
            &AtomicBool::new(false),
            &mut |_, _| {},
        )
        .unwrap()
    };
    let a = run();
    let b = run();
    assert_eq!(a.len(), 2);
    assert_eq!(a[0].method, Method::Toc, "TOC is evaluated first");
    assert!(a[0].p_value.is_none() && a[1].p_value.is_some());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.result.configs, y.result.configs);
        assert_eq!(x.mc, y.mc);
        assert_eq!(x.csv(), y.csv());
    }
    assert_eq!(CSV_HEADER.split(',').count(), a[1].csv().split(',').count());
    // A capability-map method without a map is an error, not a silent fallback.
    assert!(
        evaluate_pair(
            &p,
            &[Method::Capmap],
            None,
            &search,
            &mc,
            &AtomicBool::new(false),
            &mut |_, _| {}
        )
        .is_err()
    );
}
