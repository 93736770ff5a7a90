//! The paper's qualitative results on the shipped scenes, as integration tests.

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

fn problem(scene: &str, task: &str) -> Problem {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("scenes").join(scene)).expect("scene loads");
    let task = Task::builtin(task).expect("task exists");
    Problem::new(engine(), scene, task, DVec2::ZERO, ScoringParams::default()).expect("problem")
}

fn run(scene: &str, task: &str) -> OptimizeResult {
    let p = problem(scene, task);
    let params = SearchParams {
        max_iter: 300,
        ..SearchParams::default()
    };
    optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).expect("optimize")
}

fn single(r: &OptimizeResult) -> &toc_studio::toc::search::SetResult {
    r.by_cardinality
        .iter()
        .find(|s| s.cardinality == 1)
        .expect("cardinality 1 searched")
}

#[test]
fn shaving_with_the_wall_needs_two_configurations() {
    let r = run("bed_wall.ron", "shaving");
    assert!(
        single(&r).reachability < 1.0,
        "one configuration reached every goal: {:?}",
        single(&r)
    );
    assert_eq!(r.configs.len(), 2, "{r:?}");
    assert_eq!(r.reachability, 1.0, "{r:?}");
}

#[test]
fn shaving_without_the_wall_needs_one_configuration() {
    let r = run("bed_no_wall.ron", "shaving");
    assert_eq!(r.configs.len(), 1, "{r:?}");
    assert_eq!(r.reachability, 1.0, "{r:?}");
}

#[test]
fn cleaning_arms_needs_two_configurations_in_bed_and_in_the_wheelchair() {
    for scene in ["bed_wall.ron", "wheelchair.ron"] {
        let r = run(scene, "cleaning-arms");
        assert!(single(&r).reachability < 1.0, "{scene}: {:?}", single(&r));
        assert_eq!(r.configs.len(), 2, "{scene}: {r:?}");
        assert!(r.reachability > single(&r).reachability, "{scene}: {r:?}");
    }
}

#[test]
fn shaving_in_the_wheelchair_needs_one_configuration_using_the_neck() {
    let p = problem("wheelchair.ron", "shaving");
    assert!(
        p.neck_yaws.len() > 1,
        "the wheelchair scene frees the neck yaw"
    );
    let r = run("wheelchair.ron", "shaving");
    assert_eq!(r.configs.len(), 1, "{r:?}");
    assert_eq!(r.reachability, 1.0, "{r:?}");
    // The chosen arm solutions turn the head for some goals (b ≠ 0 is the better pose).
    let s = p.score_config(&r.configs[0].to_config(&p));
    let straight = p
        .neck_yaws
        .iter()
        .position(|b| *b == 0.0)
        .expect("0 is a sample");
    let turned = s
        .solutions
        .iter()
        .flatten()
        .filter(|(_, b)| *b != straight)
        .count();
    assert!(
        turned > 0,
        "no goal uses the neck rotation: {:?}",
        s.solutions
    );
}

#[test]
fn face_tasks_need_one_configuration() {
    for (scene, task) in [
        ("bed_wall.ron", "wiping-mouth"),
        ("bed_wall.ron", "feeding"),
        ("wheelchair.ron", "wiping-mouth"),
        ("wheelchair.ron", "feeding"),
    ] {
        let r = run(scene, task);
        assert_eq!(r.configs.len(), 1, "{scene} {task}: {r:?}");
        assert_eq!(r.reachability, 1.0, "{scene} {task}: {r:?}");
    }
}

#[test]
fn cleaning_legs_in_the_wheelchair_cannot_reach_every_goal() {
    let r = run("wheelchair.ron", "cleaning-legs");
    assert!(r.reachability < 1.0, "{r:?}");
}

#[test]
fn same_seed_same_result() {
    let p = problem("bed_wall.ron", "scratch-left-knee");
    let params = SearchParams {
        max_configs: 1,
        population: 12,
        max_iter: 15,
        max_restarts: 0,
        ..SearchParams::default()
    };
    let a = optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).unwrap();
    let b = optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).unwrap();
    assert_eq!(a.configs, b.configs);
    assert_eq!(a.objective.to_bits(), b.objective.to_bits());
    let other = SearchParams { seed: 99, ..params };
    let c = optimize(&p, &other, &AtomicBool::new(false), &mut |_| {}).unwrap();
    assert_ne!(a.configs, c.configs);
}

#[test]
fn reported_scores_match_direct_scoring() {
    let p = problem("bed_wall.ron", "scratch-right-knee");
    let params = SearchParams {
        max_configs: 1,
        population: 16,
        max_iter: 40,
        max_restarts: 0,
        ..SearchParams::default()
    };
    let r = optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).unwrap();
    let cs: Vec<_> = r.configs.iter().map(|c| c.to_config(&p)).collect();
    let scores: Vec<_> = cs.iter().map(|c| p.score_config(c)).collect();
    let set = p.score_set(&scores);
    assert!((set.objective - r.objective).abs() < 1e-12);
    assert!((set.reachability - r.reachability).abs() < 1e-12);
    // P_R ∈ [0, 1], P_M ∈ [0, 1], objective = P_R + β·P_M when anything is reached.
    assert!((0.0..=1.0).contains(&r.reachability) && (0.0..=1.0).contains(&r.manipulability));
    if r.reachability > 0.0 {
        let beta = p.params.formulas.beta(r.configs.len());
        assert!((r.objective - (r.reachability + beta * r.manipulability)).abs() < 1e-12);
    }
}

#[test]
fn preferences_narrow_the_search_space() {
    // Feeding asks for the head-rest between 30° and 75°.
    let p = problem("bed_wall.ron", "feeding");
    let i = p
        .dofs
        .iter()
        .position(|d| d.name == "bed.headrest")
        .expect("head-rest DoF");
    assert!((p.dofs[i].min - 30f64.to_radians()).abs() < 1e-12);
    assert!((p.dofs[i].max - 75f64.to_radians()).abs() < 1e-12);
    let b = p.config_bounds();
    assert_eq!(b.lower[4 + i], p.dofs[i].min);
    // A keep-out zone around a base pose makes it unusable.
    let mut task = Task::builtin("scratch-left-knee").unwrap();
    let free = problem("bed_wall.ron", "scratch-left-knee");
    let c = toc_studio::toc::Config {
        x: 1.4,
        y: -0.86,
        yaw: 0.0,
        torso: 0.2,
        dofs: free.dofs.iter().map(|d| d.default).collect(),
    };
    assert!(!free.score_config(&c).body_collides);
    task.preferences
        .push(toc_studio::task::Preference::KeepOut {
            x: [1.0, 2.0],
            y: [-1.2, -0.5],
            frame: None,
        });
    let kept = Problem::new(
        engine(),
        free.scene.clone(),
        task,
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .unwrap();
    let s = kept.score_config(&c);
    assert!(s.body_collides && s.reached.iter().all(|r| !r));
    assert!(kept.score_set(&[s]).objective < 0.0);
}

#[test]
fn background_job_reports_progress_and_cancels() {
    use toc_studio::toc::job::{JobEvent, spawn};
    let p = Arc::new(problem("bed_wall.ron", "shaving"));
    let job = spawn(p, SearchParams::default(), Box::new(|| {})).unwrap();
    let mut progressed = false;
    let finished = loop {
        match job
            .events
            .recv_timeout(std::time::Duration::from_secs(60))
            .expect("the job reports")
        {
            JobEvent::Progress(_) => {
                if !progressed {
                    progressed = true;
                    job.cancel();
                }
            }
            JobEvent::Finished(r) => break r,
        }
    };
    assert!(progressed);
    // Cancelled early: a (partial) result or a clear message, never a hang.
    if let Err(e) = finished {
        assert!(e.contains("cancelled"), "{e}");
    }
}

#[test]
fn same_result_whatever_the_thread_count() {
    let p = problem("wheelchair.ron", "wiping-mouth");
    let params = SearchParams {
        population: 12,
        max_iter: 20,
        max_restarts: 0,
        ..SearchParams::default()
    };
    let run_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).unwrap())
    };
    let one = run_with(1);
    let two = run_with(2);
    assert_eq!(one.configs, two.configs);
    assert_eq!(one.objective.to_bits(), two.objective.to_bits());
    assert_eq!(one.evaluations, two.evaluations);
}

#[test]
fn discrete_layouts_move_the_uncontrollable_nightstand() {
    let p = problem("bedroom.ron", "scratch-left-knee");
    assert_eq!(p.layouts(), vec![vec![0], vec![1]]);
    // A base right where the nightstand stands by the head of the bed (variant 0).
    let c = toc_studio::toc::Config {
        x: 0.45,
        y: -0.45,
        yaw: 0.0,
        torso: 0.1,
        dofs: p.dofs.iter().map(|d| d.default).collect(),
    };
    assert!(p.body_collides(&c));
    let moved = p.with_layout(&[1]).unwrap();
    assert!(
        !moved.body_collides(&c),
        "with the nightstand at the foot the spot is free"
    );
    assert!(p.with_layout(&[2]).is_err(), "only two poses exist");
    assert!(
        p.with_layout(&[0, 0]).is_err(),
        "only one uncontrollable object exists"
    );
}

/// A keep-out zone belongs to the bed: turned and moved with the room it keeps the robot out
/// of the same place beside the bed, and the answer is the same. Given in world coordinates
/// (`frame: "world"`, the old meaning), the zone stays behind when the room turns and the
/// robot stands where the zone was meant to be.
#[test]
fn keep_out_zones_turn_and_move_with_the_bed() {
    use toc_studio::task::Preference;
    let base_scene = {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        Scene::load(&root.join("scenes/bed_wall.ron")).expect("scene")
    };
    let params = SearchParams {
        max_iter: 300,
        max_configs: 1,
        ..SearchParams::default()
    };
    let solve = |s: Scene, task: Task| {
        let p = Problem::new(engine(), s, task, DVec2::ZERO, ScoringParams::default())
            .expect("problem");
        optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).expect("optimize")
    };
    let free = solve(
        base_scene.clone(),
        Task::builtin("scratch-left-knee").expect("task"),
    );
    let c0 = &free.configs[0];
    // The bed is at the origin of bed_wall: its frame is the world's there.
    let zone = (
        [c0.base[0] - 0.3, c0.base[0] + 0.3],
        [c0.base[1] - 0.3, c0.base[1] + 0.3],
    );
    let inside =
        |x: f64, y: f64| x >= zone.0[0] && x <= zone.0[1] && y >= zone.1[0] && y <= zone.1[1];
    let with_zone = |frame: Option<&str>| {
        let mut t = Task::builtin("scratch-left-knee").expect("task");
        t.preferences.push(Preference::KeepOut {
            x: zone.0,
            y: zone.1,
            frame: frame.map(str::to_string),
        });
        t
    };
    let kept = solve(base_scene.clone(), with_zone(None));
    for c in &kept.configs {
        assert!(!inside(c.base[0], c.base[1]), "{:?} is in the zone", c.base);
    }
    let (dx, dy, deg) = (1.5, -0.7, 90.0f64);
    let (s, co) = deg.to_radians().sin_cos();
    let back = |x: f64, y: f64| {
        let (u, v) = (x - dx, y - dy);
        (co * u + s * v, -s * u + co * v)
    };
    let turned = solve(base_scene.transformed(dx, dy, deg), with_zone(None));
    assert_eq!(turned.configs.len(), kept.configs.len());
    assert!(
        (turned.objective - kept.objective).abs() < 0.01,
        "{} vs {}",
        turned.objective,
        kept.objective
    );
    for c in &turned.configs {
        let (x, y) = back(c.base[0], c.base[1]);
        assert!(!inside(x, y), "({x}, {y}) is in the zone of the turned bed");
    }
    // In world coordinates the zone stays where the bed was: the turned room's answer stands
    // in the place the zone was meant to keep free.
    let world = solve(
        base_scene.transformed(dx, dy, deg),
        with_zone(Some("world")),
    );
    let (x, y) = back(world.configs[0].base[0], world.configs[0].base[1]);
    assert!(
        inside(x, y) || (world.objective - kept.objective).abs() > 0.01,
        "a world-frame zone still protected the turned bed's side"
    );
    // A frame that does not exist is named in the error.
    let mut t = Task::builtin("scratch-left-knee").expect("task");
    t.preferences.push(Preference::KeepOut {
        x: zone.0,
        y: zone.1,
        frame: Some("wardrobe".into()),
    });
    let err = Problem::new(
        engine(),
        base_scene,
        t,
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .err()
    .expect("unknown frame refused")
    .to_string();
    assert!(err.contains("wardrobe"), "{err}");
}
