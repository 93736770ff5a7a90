//! The search does not depend on how the room is drawn: a scene turned or moved as a whole gives
//! the same objective and the same number of configurations; and its single-configuration
//! optimum is at least the best of an exhaustive grid of poses.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::DVec2;
use toc_studio::task::Task;
use toc_studio::toc::{OptimizeResult, Problem, ScoringParams, SearchParams, optimize};
use toc_studio::world::Engine;
use toc_studio::world::Scene;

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

fn problem_of(scene: Scene, task: &str) -> Problem {
    let task = Task::builtin(task).expect("task exists");
    Problem::new(engine(), scene, task, DVec2::ZERO, ScoringParams::default()).expect("problem")
}

fn run(scene: Scene, task: &str) -> OptimizeResult {
    let p = problem_of(scene, task);
    optimize(
        &p,
        &SearchParams::default(),
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .expect("optimize")
}

#[test]
fn a_turned_scene_keeps_its_region_and_objects_relative_to_each_other() {
    let s = scene("bedroom.ron");
    let t = s.transformed(1.3, -0.8, 37.0);
    t.validate().expect("the moved scene is valid");
    // Every corner of the base region moves with the room.
    for (a, b) in s
        .robot
        .region_corners()
        .iter()
        .zip(t.robot.region_corners())
    {
        let (c, sn) = (37f64.to_radians().cos(), 37f64.to_radians().sin());
        let want = (c * a.0 - sn * a.1 + 1.3, sn * a.0 + c * a.1 - 0.8);
        assert!((want.0 - b.0).abs() < 1e-9 && (want.1 - b.1).abs() < 1e-9);
    }
    // Distances between objects are kept.
    let d = |s: &Scene, i: usize, j: usize| {
        let (a, b) = (&s.objects[i].pose, &s.objects[j].pose);
        (a.x - b.x).hypot(a.y - b.y)
    };
    for i in 0..s.objects.len() {
        for j in 0..s.objects.len() {
            assert!((d(&s, i, j) - d(&t, i, j)).abs() < 1e-9);
        }
    }
    // Goals move with the person.
    let p0 = problem_of(s, "shaving");
    let p1 = problem_of(t, "shaving");
    let dofs: Vec<f64> = p0.dofs.iter().map(|d| d.default).collect();
    let g0 = p0.goal_poses(&dofs, 0.0).unwrap();
    let g1 = p1.goal_poses(&dofs, 0.0).unwrap();
    for (a, b) in g0.iter().zip(&g1) {
        let (c, sn) = (37f64.to_radians().cos(), 37f64.to_radians().sin());
        let (x, y) = (a.translation.x, a.translation.y);
        assert!((c * x - sn * y + 1.3 - b.translation.x).abs() < 1e-9);
        assert!((sn * x + c * y - 0.8 - b.translation.y).abs() < 1e-9);
        assert!((a.translation.z - b.translation.z).abs() < 1e-9);
    }
}

#[test]
fn a_search_vector_decodes_to_the_world_and_back() {
    let s = scene("bed_wall.ron").transformed(0.5, 0.2, 37.0);
    let p = problem_of(s, "feeding");
    let dofs: Vec<f64> = p.dofs.iter().map(|d| d.default).collect();
    let c = toc_studio::toc::Config {
        x: 1.0,
        y: 1.2,
        yaw: 0.3,
        torso: 0.1,
        dofs,
    };
    let back = p.decode(&p.encode(std::slice::from_ref(&c)));
    assert!((back[0].x - c.x).abs() < 1e-12 && (back[0].y - c.y).abs() < 1e-12);
    assert!((back[0].yaw - c.yaw).abs() < 1e-12);
}

/// The same objective (within 0.01) and cardinality for the scene turned by 90°, 180°, 270°
/// (drawn with a plain world-axis box) and by 37° with a shift (a turned box).
fn check_invariance(scene_name: &str, task: &str) {
    let base = scene(scene_name);
    let r0 = run(base.clone(), task);
    let cases = [
        (0.0, 0.0, 90.0),
        (0.0, 0.0, 180.0),
        (0.0, 0.0, 270.0),
        (1.3, -0.8, 37.0),
    ];
    for (dx, dy, yaw) in cases {
        let mut moved = base.transformed(dx, dy, yaw);
        if yaw % 90.0 == 0.0 {
            // As a user would draw it: a plain world-axis box, not a turned one.
            moved = moved.with_world_axis_region();
        }
        let r = run(moved, task);
        assert!(
            (r.objective - r0.objective).abs() <= 0.01,
            "{scene_name} {task} turned {yaw}° shifted ({dx}, {dy}): objective {:.4} vs {:.4}",
            r.objective,
            r0.objective
        );
        assert_eq!(
            r.configs.len(),
            r0.configs.len(),
            "{scene_name} {task} turned {yaw}°: {} vs {} configurations",
            r.configs.len(),
            r0.configs.len()
        );
    }
}

#[test]
fn bed_wall_is_searched_alike_at_any_angle() {
    check_invariance("bed_wall.ron", "shaving");
    check_invariance("bed_wall.ron", "cleaning-arms");
}

#[test]
fn bed_no_wall_is_searched_alike_at_any_angle() {
    check_invariance("bed_no_wall.ron", "shaving");
    check_invariance("bed_no_wall.ron", "cleaning-arms");
}

#[test]
fn wheelchair_is_searched_alike_at_any_angle() {
    check_invariance("wheelchair.ron", "shaving");
    check_invariance("wheelchair.ron", "cleaning-arms");
}

#[test]
fn bedroom_is_searched_alike_at_any_angle() {
    check_invariance("bedroom.ron", "shaving");
    check_invariance("bedroom.ron", "cleaning-arms");
}

/// The single-configuration optimum of the search against an exhaustive grid of poses: the
/// search must be at least the grid's best minus 0.005.
fn check_against_grid(scene_name: &str, task: &str, spec: &toc_studio::eval::grid::GridSpec) {
    let p = problem_of(scene(scene_name), task);
    let single = SearchParams {
        max_configs: 1,
        ..SearchParams::default()
    };
    let r = optimize(&p, &single, &AtomicBool::new(false), &mut |_| {}).expect("optimize");
    let g = toc_studio::eval::grid::grid_best_above(
        &p,
        spec,
        r.objective - 0.02,
        &AtomicBool::new(false),
        &|_, _| {},
    )
    .expect("grid");
    assert!(
        g.poses > 1000,
        "the grid covers the region ({} poses)",
        g.poses
    );
    if let Some((v, c)) = &g.best {
        assert!(
            r.objective >= v - 0.005,
            "{scene_name} {task}: search {:.4} < grid {v:.4} at {c:?}",
            r.objective
        );
    }
}

#[test]
fn the_single_optimum_is_the_best_of_a_coarse_grid() {
    // A coarse grid here; `toc-studio bench grid` (and the ignored test below) runs the
    // 5 cm / 15° / 5 cm grid on every shipped scene and task.
    let spec = toc_studio::eval::grid::GridSpec {
        resolution: 0.1,
        yaw_step_deg: 30.0,
        torso_step: 0.1,
    };
    check_against_grid("bed_wall.ron", "shaving", &spec);
    check_against_grid("wheelchair.ron", "feeding", &spec);
}

#[test]
#[ignore = "slow (about ten minutes on two cores); `toc-studio bench grid` runs the same check"]
fn the_single_optimum_is_the_best_of_the_full_grid_everywhere() {
    let spec = toc_studio::eval::grid::GridSpec::default();
    for s in [
        "bed_wall.ron",
        "bed_no_wall.ron",
        "wheelchair.ron",
        "bedroom.ron",
    ] {
        for t in toc_studio::task::builtin_names() {
            check_against_grid(s, t, &spec);
        }
    }
}
