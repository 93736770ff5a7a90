//! Robustness: every loader under generated bad input, and scoring on numerically awkward
//! configurations.
//!
//! Fuzzing (a few thousand cases per loader; `toc-studio bench fuzz` runs 100,000): every
//! input loads and validates, or its error names the file; nothing panics or hangs; accepted
//! inputs instantiate and score to finite numbers. Inputs that once failed live in
//! tests/data/fuzz/regressions/<loader>/ and must keep passing.
//!
//! Numeric robustness: scoring returns finite numbers everywhere: configurations at and past
//! the bounds, yaw near ±π and beyond, the bed at its limits, coincident goals, singular arm
//! poses (a degenerate Jacobian). Random configurations come from a fixed seed.

use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use toc_studio::cli::fuzz::{self, Context, Limits, Loader};
use toc_studio::task::Task;
use toc_studio::toc::{Config, FormulaParams, Problem, ScoringParams};
use toc_studio::world::Engine;
use toc_studio::world::Scene;

/// Cases per loader; `TOC_FUZZ_CASES` overrides (the default keeps `cargo test` quick).
fn cases() -> u64 {
    std::env::var("TOC_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000)
}

#[test]
fn every_loader_survives_generated_and_regression_input() {
    let dir = tempfile::tempdir().unwrap();
    let ctx = Context::new(dir.path()).unwrap();
    let limits = Limits {
        case_time: Duration::from_secs(10),
        hang_time: Duration::from_secs(60),
        hang_dir: dir.path().to_path_buf(),
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/regressions");
    let reports: Vec<_> = Loader::ALL
        .iter()
        .map(|&l| fuzz::run(l, 20261216, cases(), &limits, &ctx))
        .collect();
    let regressions: Vec<_> = Loader::ALL
        .iter()
        .flat_map(|&l| fuzz::check_dir(l, &root.join(l.name()), &ctx))
        .collect();
    for r in &reports {
        eprintln!(
            "{:<8} {} cases: {} accepted, {} rejected, {} violations, {:.1} s (slowest {:.0} ms)",
            r.loader.name(),
            r.cases,
            r.accepted,
            r.rejected,
            r.failures.len(),
            r.seconds,
            r.slowest_case_seconds * 1e3
        );
    }
    for r in &reports {
        let first: Vec<String> = r
            .failures
            .iter()
            .take(3)
            .map(|f| {
                format!(
                    "case {}: {}\n  input: {:?}",
                    f.case,
                    f.what,
                    String::from_utf8_lossy(&f.input[..f.input.len().min(400)])
                )
            })
            .collect();
        assert!(
            r.failures.is_empty(),
            "{}: {} violations, e.g.\n{}",
            r.loader.name(),
            r.failures.len(),
            first.join("\n")
        );
        // The mutations keep some inputs valid and break most: both sides are exercised.
        assert!(
            r.accepted > 0 && r.rejected > r.cases / 4,
            "{}: {} accepted, {} rejected",
            r.loader.name(),
            r.accepted,
            r.rejected
        );
    }
    assert!(regressions.is_empty(), "{regressions:?}");
}

#[test]
fn cases_depend_only_on_loader_seed_and_index() {
    for l in Loader::ALL {
        assert_eq!(fuzz::generate(l, 5, 17), fuzz::generate(l, 5, 17));
        assert_ne!(fuzz::generate(l, 5, 17), fuzz::generate(l, 6, 17));
    }
}

fn scene(name: &str) -> Scene {
    Scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name),
    )
    .unwrap()
}

fn problem(engine: &Arc<Engine>, scene: Scene, task: Task) -> Problem {
    Problem::new(
        engine.clone(),
        scene,
        task,
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .unwrap()
}

/// Values a coordinate with bounds [lo, hi] is tried at: the bounds, just inside and outside
/// them, and random points in and around the box.
fn probe(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let eps = 1e-12 * (1.0 + lo.abs().max(hi.abs()));
    match rng.random_range(0..8) {
        0 => lo,
        1 => hi,
        2 => lo - eps,
        3 => hi + eps,
        4 => lo + (hi - lo) * rng.random::<f64>(),
        5 => lo - (hi - lo + 1.0) * rng.random::<f64>(),
        6 => hi + (hi - lo + 1.0) * rng.random::<f64>(),
        _ => 0.5 * (lo + hi),
    }
}

fn yaw_probe(rng: &mut ChaCha8Rng) -> f64 {
    let near = [PI, -PI, 0.0, 2.0 * PI, -2.0 * PI, 3.0 * PI];
    let base = near[rng.random_range(0..near.len())];
    match rng.random_range(0..3) {
        0 => base,
        1 => base + rng.random_range(-1e-9..1e-9),
        _ => f64::from_bits(base.to_bits().wrapping_add(rng.random_range(0..3))),
    }
}

fn assert_finite(p: &Problem, c: &Config, what: &str) {
    let s = p.score_config(c);
    assert!(
        s.jlwki
            .iter()
            .all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
        "{what}: JLWKI {:?} at {c:?}",
        s.jlwki
    );
    assert!(s.heuristic.is_finite(), "{what}: heuristic at {c:?}");
    for (q, _) in s.solutions.iter().flatten() {
        assert!(
            q.iter().all(|v| v.is_finite()),
            "{what}: arm {q:?} at {c:?}"
        );
    }
    let set = p.score_set(std::slice::from_ref(&s));
    assert!(
        set.objective.is_finite() && set.reachability.is_finite() && set.manipulability.is_finite(),
        "{what}: {set:?} at {c:?}"
    );
}

#[test]
fn random_configurations_at_and_past_the_bounds_score_finite() {
    let engine = Arc::new(Engine::pr2().unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut scored = 0;
    for (name, task) in [
        ("bed_wall.ron", "shaving"),
        ("bed_no_wall.ron", "cleaning-arms"),
        ("wheelchair.ron", "feeding"),
        ("bedroom.ron", "scratch-left-knee"),
    ] {
        let p = problem(&engine, scene(name), Task::builtin(task).unwrap());
        let b = p.config_bounds();
        for _ in 0..60 {
            let mut v: Vec<f64> = b
                .lower
                .iter()
                .zip(&b.upper)
                .map(|(&lo, &hi)| probe(&mut rng, lo, hi))
                .collect();
            v[2] = yaw_probe(&mut rng);
            let c = p.decode(&v).remove(0);
            assert_finite(&p, &c, name);
            // The objective of a two-configuration vector, too.
            let mut two = v.clone();
            two.extend(v.iter().map(|x| x + 0.01));
            assert!(
                p.objective(&two).is_finite(),
                "{name}: objective at {two:?}"
            );
            scored += 1;
        }
        // The bed at its limits, the base beside the person, every DoF at one end.
        for corner in 0..(1usize << p.dofs.len()) {
            let dofs = p
                .dofs
                .iter()
                .enumerate()
                .map(|(i, d)| if corner >> i & 1 == 1 { d.max } else { d.min })
                .collect();
            let c = Config {
                x: 0.9,
                y: -0.85,
                yaw: PI / 2.0,
                torso: b.upper[3],
                dofs,
            };
            assert_finite(&p, &c, name);
            let d = p.diagnose(&c);
            assert!(d.goals.iter().all(|g| g.best_jlwki.is_finite()), "{d:?}");
        }
    }
    assert!(scored >= 240);
}

#[test]
fn coincident_goals_and_far_away_configurations_score_finite() {
    let engine = Arc::new(Engine::pr2().unwrap());
    let text = r#"(name: "same-twice", goals: [
        (frame: "chin", position: (0.05, 0.0, 0.0), quaternion: (0.0, 0.7071068, 0.0, 0.7071068)),
        (frame: "chin", position: (0.05, 0.0, 0.0), quaternion: (0.0, 0.7071068, 0.0, 0.7071068)),
        (frame: "chin", position: (0.05, 0.0, 0.0), quaternion: (0.0, 0.7071068, 0.0, 0.7071068)),
    ])"#;
    let task = Task::from_ron_str(text, "same-twice.ron").unwrap();
    let p = problem(&engine, scene("bed_no_wall.ron"), task);
    let default_dofs: Vec<f64> = p.dofs.iter().map(|d| d.default).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..80 {
        let c = Config {
            x: rng.random_range(-2.0..2.0),
            y: rng.random_range(-1.5..1.5),
            yaw: yaw_probe(&mut rng),
            torso: rng.random_range(0.0..0.3),
            dofs: default_dofs.clone(),
        };
        assert_finite(&p, &c, "coincident goals");
        let s = p.score_config(&c);
        // The same goal three times is reached (or not) three times alike.
        assert!(s.reached.iter().all(|&r| r == s.reached[0]), "{s:?}");
    }
    // Far from everything (kilometres away) and exactly at the goal's position.
    for (x, y) in [(1e3, -1e3), (-1e6, 0.0), (1e-300, -1e-300), (0.05, 0.0)] {
        let c = Config {
            x,
            y,
            yaw: 0.0,
            torso: 0.0,
            dofs: default_dofs.clone(),
        };
        assert_finite(&p, &c, "far away");
    }
}

#[test]
fn singular_arm_poses_give_a_finite_jlwki() {
    let engine = Engine::pr2().unwrap();
    let f = FormulaParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    // Elbow straight (q3 = 0), wrist straight (q5 = 0), shoulder aligned: rank-deficient.
    let mut poses = vec![[0.0; 7], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]];
    for _ in 0..300 {
        let mut q = [0.0; 7];
        for v in &mut q {
            *v = match rng.random_range(0..4) {
                0 => 0.0,
                1 => PI / 2.0,
                2 => -PI / 2.0,
                _ => rng.random_range(-PI..PI),
            };
        }
        q[3] = if rng.random_bool(0.5) { 0.0 } else { q[3] };
        q[5] = if rng.random_bool(0.5) { 0.0 } else { q[5] };
        poses.push(q);
    }
    // Joint values at, beyond and far beyond the limits.
    poses.push([1e6, -1e6, 1e6, -1e6, 1e6, -1e6, 1e6]);
    poses.push([10.0; 7]);
    for q in &poses {
        for torso in [0.0, 0.33, -1.0] {
            let v = f.arm_jlwki(&engine, q, torso);
            assert!(v.is_finite() && (0.0..=1.0).contains(&v), "{q:?}: {v}");
            assert!(f.arm_weights(&engine, q).iter().all(|w| w.is_finite()));
        }
    }
}
