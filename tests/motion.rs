//! Arm motions: edges checked with their stated bound, motions re-checked finer, goal states
//! on the goals, detours around planted obstacles, "no motion" naming what blocks, seeds and
//! threads, turned rooms, and bad input.

use std::path::Path;
use std::sync::Arc;

use glam::DVec2;
use toc_studio::geometry::Pose;
use toc_studio::motion::{ArmSpace, ConfigMotion, MotionParams};
use toc_studio::task::Task;
use toc_studio::toc::paths::{plan_config, plan_set};
use toc_studio::toc::{Config, Problem, ScoringParams};
use toc_studio::world::{Engine, Scene, SceneObject};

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

fn problem_in(scene: Scene, task: &str) -> Problem {
    let task = Task::builtin(task).expect("task exists");
    Problem::new(engine(), scene, task, DVec2::ZERO, ScoringParams::default()).expect("problem")
}

/// Shaving's first configuration on bed_wall (a configuration TOC finds there): it reaches
/// the chin and the person's right side.
fn shaving_config(p: &Problem) -> Config {
    let mut dofs = Vec::new();
    for d in &p.dofs {
        dofs.push(match d.name.as_str() {
            "bed.headrest" => 0.06,
            "bed.height" => 0.0,
            _ => d.default,
        });
    }
    Config {
        x: 0.30,
        y: -0.866,
        yaw: 0.033,
        torso: 0.30,
        dofs,
    }
}

/// The arm at shaving's first configuration on bed_wall, in its first world (1 cm resolution),
/// with the IK solutions TOC found for its goals there that are free in that world: what the
/// planner tests move in.
fn in_shaving_space(f: impl FnOnce(&Engine, &ArmSpace, Vec<[f64; 7]>)) {
    let p = problem_in(scene("bed_wall.ron"), "shaving");
    let e = &*p.engine;
    let c = shaving_config(&p);
    let score = p.score_config(&c);
    let solutions: Vec<[f64; 7]> = score.solutions.iter().flatten().map(|s| s.0).collect();
    let base = e.root_pose(c.x, c.y, c.yaw, c.torso);
    let torso = e.torso_joint_value(c.torso);
    p.with_worlds(&c.dofs, |worlds| {
        let space = ArmSpace::new(e, worlds[0].0, base, torso, 0.01);
        let free = solutions
            .into_iter()
            .filter(|q| space.state_free(q))
            .collect();
        f(e, &space, free)
    });
}

fn reached(p: &Problem, c: &Config) -> Vec<usize> {
    let s = p.score_config(c);
    (0..s.reached.len()).filter(|&k| s.reached[k]).collect()
}

fn arm(m: &ConfigMotion, i: usize) -> [f64; 7] {
    let mut q = [0.0; 7];
    q[..m.points[i].positions.len()].copy_from_slice(&m.points[i].positions);
    q
}

/// Re-checks a motion: every straight piece at 4× finer resolution, joint limits, and each
/// reached goal's state on its goal pose (1e-9).
fn recheck(p: &Problem, c: &Config, m: &ConfigMotion, params: &MotionParams) {
    let e = &*p.engine;
    let base = e.root_pose(c.x, c.y, c.yaw, c.torso);
    let torso = e.torso_joint_value(c.torso);
    let to_solver = e.ik_frame_pose(c.x, c.y, c.yaw, c.torso).inverse();
    let score = p.score_config(c);
    p.with_worlds(&c.dofs, |worlds| {
        for (i, leg) in m.legs.iter().enumerate().filter(|(_, l)| l.ok) {
            // The leg runs in its goal's world (the person's head pose of that goal).
            let world = leg
                .to_goal
                .or(leg.from_goal)
                .and_then(|g| score.solutions[g].map(|s| s.1))
                .unwrap_or(0);
            let fine = ArmSpace::new(e, worlds[world].0, base, torso, params.resolution / 4.0);
            for w in leg.start..leg.end {
                let (a, b) = (arm(m, w), arm(m, w + 1));
                assert!(
                    e.within_limits(&a) && e.within_limits(&b),
                    "leg {i}: limits"
                );
                if let Some(h) = fine.edge_hit(&a, &b) {
                    // The retreat from the previous goal runs in that goal's world.
                    let prev = leg
                        .from_goal
                        .and_then(|g| score.solutions[g].map(|s| s.1))
                        .unwrap_or(world);
                    let other =
                        ArmSpace::new(e, worlds[prev].0, base, torso, params.resolution / 4.0);
                    assert!(
                        other.edge_hit(&a, &b).is_none(),
                        "leg {i} waypoint {w}: {h:?}"
                    );
                }
            }
            if let Some(g) = leg.to_goal {
                let q = arm(m, leg.end);
                let want = to_solver.mul_pose(&worlds[world].1[g]);
                let got = e.fk(&q, torso);
                assert!(
                    (got.translation - want.translation).length() < 1e-9
                        && got.angle_to(&want) < 1e-9,
                    "goal {g}: the motion's goal state is {:?}, the goal {:?}",
                    got,
                    want
                );
            }
        }
    });
}

#[test]
fn straight_edges_move_no_point_more_than_the_resolution_between_checks() {
    use rand::{Rng, SeedableRng};
    let p = problem_in(scene("bed_wall.ron"), "shaving");
    let e = &*p.engine;
    let c = shaving_config(&p);
    p.with_worlds(&c.dofs, |worlds| {
        let base = e.root_pose(c.x, c.y, c.yaw, c.torso);
        let space = ArmSpace::new(e, worlds[0].0, base, 0.2, 0.01);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let limits = *e.limits();
        // Points on the arm: the tool frame's origin and points 10 cm out along its axes.
        let probes = [
            glam::DVec3::ZERO,
            glam::DVec3::X * 0.1,
            glam::DVec3::Y * 0.1,
            glam::DVec3::Z * 0.1,
        ];
        let mut worst = 0.0f64;
        for _ in 0..300 {
            let mut a = [0.0; 7];
            let mut b = [0.0; 7];
            for k in 0..7 {
                let (lo, hi) = if e.continuous()[k] {
                    (-3.0, 3.0)
                } else {
                    limits[k]
                };
                a[k] = rng.random_range(lo..=hi);
                b[k] = rng.random_range(lo..=hi);
            }
            let n = space.steps(&a, &b);
            let at = |s: f64| {
                let mut q = a;
                for k in 0..7 {
                    q[k] = a[k] + s * (b[k] - a[k]);
                }
                e.fk(&q, 0.2)
            };
            // Between two checked states, sampled 20 times finer.
            for i in 0..n.min(40) {
                let p0 = at(i as f64 / n as f64);
                for j in 1..=20 {
                    let s = (i as f64 + j as f64 / 20.0) / n as f64;
                    let p1 = at(s);
                    for probe in probes {
                        let d = (p1.transform_point(probe) - p0.transform_point(probe)).length();
                        worst = worst.max(d);
                    }
                }
            }
        }
        assert!(
            worst <= 0.01 + 1e-9,
            "a point moved {worst} m between two checked states (bound 0.01)"
        );
        assert!(worst > 0.003, "the bound is far from tight: {worst}");
    });
}

/// Swept edge checks against dense states, over seeded random edges near the person and the
/// bed (PR2 primitives, Panda hulls): a blocked answer names a state that truly collides, and
/// a free answer has every state 40 times finer than the resolution free.
#[test]
fn swept_edge_checks_agree_with_dense_states() {
    use rand::{Rng, SeedableRng};
    let p = problem_in(scene("bed_wall.ron"), "shaving");
    let e = &*p.engine;
    let c = shaving_config(&p);
    assert!(e.sweep_mask().is_some(), "the PR2 takes swept checks");
    let score = p.score_config(&c);
    // Edges from the goal solutions (beside the face) and the ready pose.
    let mut starts: Vec<[f64; 7]> = score.solutions.iter().flatten().map(|s| s.0).collect();
    starts.push(e.ready());
    assert!(starts.len() > 2);
    let base = e.root_pose(c.x, c.y, c.yaw, c.torso);
    let torso = e.torso_joint_value(c.torso);
    p.with_worlds(&c.dofs, |worlds| {
        let space = ArmSpace::new(e, worlds[0].0, base, torso, 0.01);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let limits = *e.limits();
        let (mut free, mut blocked) = (0, 0);
        let lerp = |a: &[f64; 7], b: &[f64; 7], s: f64| {
            let mut q = *a;
            for k in 0..7 {
                q[k] = a[k] + s * (b[k] - a[k]);
            }
            q
        };
        for _ in 0..300 {
            let a = starts[rng.random_range(0..starts.len())];
            let mut b = a;
            for k in 0..7 {
                let (lo, hi) = if e.continuous()[k] {
                    (a[k] - 1.0, a[k] + 1.0)
                } else {
                    limits[k]
                };
                b[k] = (a[k] + rng.random_range(-0.6..=0.6)).clamp(lo, hi);
            }
            if !space.state_free(&a) {
                continue;
            }
            match space.first_blocked(&a, &b) {
                Some(s) => {
                    blocked += 1;
                    let q = if s == 1.0 { b } else { lerp(&a, &b, s) };
                    assert!(!space.state_free(&q), "the blocked state at {s} is free");
                }
                None => {
                    free += 1;
                    let (run, n) = longest_contact_run(&space, &a, &b);
                    assert!(run < 10, "a swept-free edge collides over {run}/{n} of it");
                }
            }
        }
        assert!(free > 20 && blocked > 20, "free {free}, blocked {blocked}");
    });
}

/// The longest run of colliding states along a → b at a tenth of the space's resolution, and
/// the number of states: a shape not cleared by a sweep is checked at states at most δ apart,
/// so only a graze shorter than δ (a run of under ten fine states) can lie between them.
fn longest_contact_run(space: &ArmSpace, a: &[f64; 7], b: &[f64; 7]) -> (usize, usize) {
    let n = space.steps(a, b) * 10;
    let (mut run, mut longest) = (0, 0);
    for i in 1..=n {
        let s = i as f64 / n as f64;
        let mut q = *a;
        for k in 0..7 {
            q[k] = a[k] + s * (b[k] - a[k]);
        }
        run = if space.state_free(&q) { 0 } else { run + 1 };
        longest = longest.max(run);
    }
    (longest, n)
}

/// A polyline checked as one ([`ArmSpace::first_blocked_along`], runs of states cleared by
/// one sweep) agrees with its edges checked one by one at every state: a blocked answer names
/// a colliding state, a free one has no run of ten colliding states at a tenth of the
/// resolution along any edge, and no state of a free one collides. It fails when the runs'
/// growth is left out (a shape near something cleared over a whole run).
#[test]
fn polylines_checked_as_one_agree_with_dense_states() {
    use rand::{Rng, SeedableRng};
    in_shaving_space(|e, space, mut starts| {
        starts.push(e.ready());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let limits = *e.limits();
        let lerp = |a: &[f64; 7], b: &[f64; 7], s: f64| {
            let mut q = *a;
            for k in 0..7 {
                q[k] = a[k] + s * (b[k] - a[k]);
            }
            q
        };
        let (mut free, mut blocked) = (0, 0);
        for _ in 0..200 {
            let a = starts[rng.random_range(0..starts.len())];
            if !space.state_free(&a) {
                continue;
            }
            // 2 to 12 short steps of a random walk, as an approach or a stroke is.
            let mut path = vec![a];
            let step = rng.random_range(0.01..0.12);
            for _ in 0..rng.random_range(2..=12) {
                let mut q = *path.last().unwrap();
                for k in 0..7 {
                    q[k] = (q[k] + rng.random_range(-step..=step)).clamp(limits[k].0, limits[k].1);
                }
                path.push(q);
            }
            match space.first_blocked_along(&path) {
                Some((i, s)) => {
                    blocked += 1;
                    let q = lerp(&path[i], &path[i + 1], s);
                    assert!(!space.state_free(&q), "the blocked state {i} + {s} is free");
                }
                None => {
                    free += 1;
                    assert!(
                        path.iter().all(|q| space.state_free(q)),
                        "a free polyline passes through a colliding state"
                    );
                    for w in path.windows(2) {
                        let (run, n) = longest_contact_run(space, &w[0], &w[1]);
                        assert!(
                            run < 10,
                            "a polyline found free collides over {run}/{n} of an edge"
                        );
                    }
                }
            }
        }
        assert!(free > 20 && blocked > 20, "free {free}, blocked {blocked}");
    });
}

/// One planner run from several starts: a start in collision is passed over, the path leaves
/// from a start of the set (as given, or whole turns of a continuous joint away), ends at a
/// goal of the set, and every edge of it is free; the same seed gives the same path.
#[test]
fn a_planner_run_from_several_starts_leaves_from_a_free_one() {
    use rand::{Rng, SeedableRng};
    use toc_studio::motion::{PlannerParams, plan};
    in_shaving_space(|e, space, goals| {
        assert!(!goals.is_empty());
        // A colliding state and a free one (found by seeded sampling).
        let limits = *e.limits();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut draw = |free: bool| loop {
            let mut q = [0.0; 7];
            for k in 0..7 {
                q[k] = rng.random_range(limits[k].0.max(-3.0)..=limits[k].1.min(3.0));
            }
            if space.state_free(&q) == free {
                return q;
            }
        };
        let (bad, good) = (draw(false), draw(true));
        let params = PlannerParams::default();
        let planned = plan(space, &[bad, good], &goals, &params, 7).expect("a path");
        assert_eq!(planned.start, 1, "the colliding start is passed over");
        let first = planned.path[0];
        for k in 0..7 {
            let d = first[k] - good[k];
            let turns = d / std::f64::consts::TAU;
            assert!(
                (turns - turns.round()).abs() < 1e-9 && (e.continuous()[k] || d.abs() < 1e-12),
                "the path leaves from the start (joint {k}: {d})"
            );
        }
        let last = *planned.path.last().unwrap();
        assert!(
            goals.iter().any(|g| (0..7).all(|k| {
                let d = (last[k] - g[k]) / std::f64::consts::TAU;
                (d - d.round()).abs() * std::f64::consts::TAU < 1e-9
            })),
            "the path ends at a goal of the set"
        );
        for w in planned.path.windows(2) {
            assert!(
                space.edge_free(&w[0], &w[1]),
                "an edge of the path is blocked"
            );
        }
        assert_eq!(plan(space, &[bad, good], &goals, &params, 7), Some(planned));
        assert_eq!(
            plan(space, &[bad], &goals, &params, 7),
            None,
            "no free start"
        );
    });
}

/// A failed run's goal tree is remembered: a later run from the same starts to a goal in that
/// region gives up, from other starts the same goal is planned, and a goal elsewhere is
/// planned from the same starts; a run that finds its path leaves nothing behind.
#[test]
fn a_region_no_start_reached_is_given_up_by_later_runs_from_the_same_starts() {
    use toc_studio::motion::{PlannerParams, Unreached, plan, plan_remembering};
    in_shaving_space(|e, space, goals| {
        let ready = e.ready();
        let full = PlannerParams::default();
        // A goal the straight edge from ready does not reach, and one far from it in joint
        // space (more than two extensions away) that the planner reaches from ready.
        let blocked: Vec<[f64; 7]> = goals
            .iter()
            .copied()
            .filter(|g| {
                !space.edge_free(&ready, g) && plan(space, &[ready], &[*g], &full, 3).is_some()
            })
            .collect();
        assert!(!blocked.is_empty(), "a goal the planner goes around to");
        let g = blocked[0];
        let far = goals
            .iter()
            .copied()
            .find(|h| {
                space.point_travel(&g, h) > 4.0 * full.extend
                    && plan(space, &[ready], &[*h], &full, 3).is_some()
            })
            .expect("a second goal far from the first");
        // A run with a one-sample budget fails and leaves its goal tree.
        let mut unreached = Unreached::default();
        let tiny = PlannerParams {
            max_samples: 1,
            ..full
        };
        assert_eq!(
            plan_remembering(space, &[ready], &[g], &tiny, 3, &mut unreached),
            None
        );
        assert_eq!(unreached.len(), 1, "the failed run's region is kept");
        // The same goal from the same start, with the whole budget: given up at once.
        assert_eq!(
            plan_remembering(space, &[ready], &[g], &full, 3, &mut unreached),
            None
        );
        // From another start (a free state of the far goal), the goal is planned.
        assert!(
            plan_remembering(space, &[far], &[g], &full, 3, &mut unreached).is_some(),
            "other starts are not held back by the region"
        );
        // A goal away from the region, from the same start, is planned, and a found path
        // leaves no region behind.
        let before = unreached.len();
        assert!(
            plan_remembering(space, &[ready], &[far], &full, 3, &mut unreached).is_some(),
            "a goal outside the region is planned"
        );
        assert_eq!(unreached.len(), before);
    });
}

/// The longest straight piece of a goal-to-goal leg of a free motion, and the tool's world
/// position halfway along it.
fn transit_piece(p: &Problem, c: &Config, m: &ConfigMotion) -> ([f64; 7], [f64; 7], glam::DVec3) {
    let e = &*p.engine;
    let torso = e.torso_joint_value(c.torso);
    let leg = m
        .legs
        .iter()
        .find(|l| l.ok && !l.planned && l.from_goal.is_some() && l.to_goal.is_some())
        .expect("a straight goal-to-goal leg");
    let w = (leg.start..leg.end)
        .max_by(|&x, &y| {
            let len = |w: usize| {
                let (a, b) = (arm(m, w), arm(m, w + 1));
                (0..7).map(|k| (a[k] - b[k]).abs()).sum::<f64>()
            };
            len(x).total_cmp(&len(y))
        })
        .expect("the leg has pieces");
    let (a, b) = (arm(m, w), arm(m, w + 1));
    let mut mid = [0.0; 7];
    for k in 0..7 {
        mid[k] = 0.5 * (a[k] + b[k]);
    }
    let tool = e
        .ik_frame_pose(c.x, c.y, c.yaw, c.torso)
        .mul_pose(&e.fk(&mid, torso));
    (a, b, tool.translation)
}

fn pole(at: glam::DVec3, size: f64, height: f64) -> SceneObject {
    ron::from_str(&format!(
        "(name: \"pole\", kind: Box(size: ({size:.4}, {size:.4}, {height:.4})), pose: (x: {:.4}, y: {:.4}, yaw_deg: 0.0))",
        at.x, at.y
    ))
    .expect("pole parses")
}

#[test]
fn a_thin_obstacle_across_an_edge_is_never_missed() {
    // A 1 cm pole stands where the tool passes halfway along a free straight edge, in a world
    // with a 5 mm margin (the pole is 2 cm thick as checked): the edge check finds it at every
    // resolution up to the default 1 cm.
    let base_scene = scene("bed_wall.ron");
    let p = problem_in(base_scene.clone(), "shaving");
    let e = &*p.engine;
    let c = shaving_config(&p);
    let base = e.root_pose(c.x, c.y, c.yaw, c.torso);
    let torso = e.torso_joint_value(c.torso);
    let free = plan_config(&p, &c, &reached(&p, &c), &MotionParams::default(), 0).expect("plans");
    let (a, b, tool) = transit_piece(&p, &c, &free.motion);
    let mut planted = base_scene;
    planted.objects.push(pole(tool, 0.01, tool.z + 0.005));
    let params = ScoringParams {
        margin: 0.005,
        ..ScoringParams::default()
    };
    let thin = Problem::new(
        engine(),
        planted,
        Task::builtin("shaving").expect("task"),
        DVec2::ZERO,
        params,
    )
    .expect("problem");
    p.with_worlds(&c.dofs, |worlds| {
        let space = ArmSpace::new(e, worlds[0].0, base, torso, 0.01);
        assert!(space.edge_free(&a, &b), "the edge is free without the pole");
    });
    thin.with_worlds(&c.dofs, |worlds| {
        for res in [0.002, 0.005, 0.0075, 0.01] {
            let space = ArmSpace::new(e, worlds[0].0, base, torso, res);
            assert!(
                !space.edge_free(&a, &b),
                "the pole across the edge was missed at resolution {res}"
            );
        }
        let space = ArmSpace::new(e, worlds[0].0, base, torso, 0.01);
        let hit = space.edge_hit(&a, &b).expect("the pole is hit");
        assert!(hit.what.contains("pole"), "{hit:?}");
    });
}

#[test]
fn every_motion_is_collision_free_at_four_times_the_resolution_and_ends_on_its_goals() {
    let p = problem_in(scene("bed_wall.ron"), "shaving");
    let c = shaving_config(&p);
    let goals = reached(&p, &c);
    assert!(goals.len() >= 3, "{goals:?}");
    let params = MotionParams::default();
    let planned = plan_config(&p, &c, &goals, &params, 0).expect("plans");
    let m = &planned.motion;
    assert!(m.complete, "{:?}", m.legs);
    assert_eq!(m.legs.len(), goals.len() + 1);
    // Legs in the task's order, starting and ending at ready.
    let order: Vec<usize> = m.legs.iter().filter_map(|l| l.to_goal).collect();
    assert_eq!(order, goals);
    assert_eq!(arm(m, 0), p.engine.ready());
    assert_eq!(arm(m, m.points.len() - 1), p.engine.ready());
    // Times increase; no joint exceeds its velocity limit × speed.
    let v = p.engine.velocity_limits();
    for w in m.points.windows(2) {
        let dt = w[1].time - w[0].time;
        assert!(dt >= 0.0);
        for (k, vk) in v.iter().enumerate().take(w[0].positions.len()) {
            let dq = (w[1].positions[k] - w[0].positions[k]).abs();
            assert!(dq <= vk * params.speed * dt + 1e-9, "joint {k} too fast");
        }
    }
    recheck(&p, &c, m, &params);
}

#[test]
fn a_planted_obstacle_forces_a_detour_and_a_closed_passage_names_what_blocks() {
    let base_scene = scene("bed_wall.ron");
    let p = problem_in(base_scene.clone(), "shaving");
    let c = shaving_config(&p);
    let goals = reached(&p, &c);
    let params = MotionParams::default();
    let free = plan_config(&p, &c, &goals, &params, 0).expect("plans");
    // The longest straight transit between two goals: plant a pole where the tool is halfway.
    let m = &free.motion;
    let leg = m
        .legs
        .iter()
        .find(|l| l.ok && !l.planned && l.from_goal.is_some() && l.to_goal.is_some())
        .expect("a straight goal-to-goal leg")
        .clone();
    let (_, _, tool) = transit_piece(&p, &c, m);
    let mut planted = base_scene.clone();
    planted.objects.push(pole(tool, 0.01, tool.z + 0.01));
    let pp = problem_in(planted, "shaving");
    let detour = plan_config(&pp, &c, &goals, &params, 0).expect("plans");
    let same_leg = detour
        .motion
        .legs
        .iter()
        .find(|l| l.to_goal == leg.to_goal)
        .expect("the leg is there");
    let p_before = m.legs.iter().map(|l| l.travel).sum::<f64>();
    assert!(
        detour.motion.travel > p_before + 1e-6 || same_leg.planned || !same_leg.ok,
        "the pole changed nothing"
    );
    recheck(&pp, &c, &detour.motion, &params);
    // A wall of poles around the goal: no motion reaches it, and the reason names the pole.
    let mut closed = base_scene;
    closed.objects.push(pole(tool, 0.5, 2.4));
    let pc = problem_in(closed, "shaving");
    let blocked = plan_config(&pc, &c, &goals, &params, 0).expect("plans");
    let failed: Vec<_> = blocked.motion.legs.iter().filter(|l| !l.ok).collect();
    assert!(!failed.is_empty(), "a closed passage still has a motion");
    assert!(
        failed
            .iter()
            .any(|l| l.reason.as_deref().is_some_and(|r| r.contains("pole"))),
        "no reason names the pole: {failed:?}"
    );
}

#[test]
fn the_same_seed_gives_the_same_motion_at_one_and_two_threads() {
    let p = problem_in(scene("bed_wall.ron"), "cleaning-arms");
    let configs = [
        Config {
            x: 0.870,
            y: -1.010,
            yaw: 0.017,
            torso: 0.147,
            dofs: p.dofs.iter().map(|d| d.default).collect(),
        },
        Config {
            x: 0.697,
            y: 0.964,
            yaw: -2.72,
            torso: 0.219,
            dofs: p.dofs.iter().map(|d| d.default).collect(),
        },
    ];
    let params = MotionParams::default();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| plan_set(&p, &configs, &params).expect("plans"))
            .into_iter()
            .map(|c| c.motion)
            .collect::<Vec<_>>()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(1));
}

#[test]
fn a_turned_and_moved_room_gives_the_same_motions() {
    let s = scene("bed_wall.ron");
    let p = problem_in(s.clone(), "shaving");
    let c = shaving_config(&p);
    let goals = reached(&p, &c);
    let params = MotionParams::default();
    let here = plan_config(&p, &c, &goals, &params, 0)
        .expect("plans")
        .motion;
    let (dx, dy, deg) = (1.5, -0.7, 90.0f64);
    let pt = problem_in(s.transformed(dx, dy, deg), "shaving");
    let (sn, cs) = deg.to_radians().sin_cos();
    let ct = Config {
        x: cs * c.x - sn * c.y + dx,
        y: sn * c.x + cs * c.y + dy,
        yaw: c.yaw + deg.to_radians(),
        ..c.clone()
    };
    let there = plan_config(&pt, &ct, &goals, &params, 0)
        .expect("plans")
        .motion;
    assert_eq!(
        here.points.len(),
        there.points.len(),
        "{:?}\n{:?}",
        here.legs,
        there.legs
    );
    for (a, b) in here.points.iter().zip(&there.points) {
        for (x, y) in a.positions.iter().zip(&b.positions) {
            assert!((x - y).abs() < 1e-6, "{x} vs {y}");
        }
    }
    assert_eq!(
        here.legs.iter().map(|l| l.ok).collect::<Vec<_>>(),
        there.legs.iter().map(|l| l.ok).collect::<Vec<_>>()
    );
}

#[test]
fn bad_motion_input_is_refused_with_the_file_and_field() {
    // A ready pose in collision.
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/robots/pr2/robot.ron"),
    )
    .expect("profile");
    let start = text.find("ready: [").expect("ready");
    let end = start + text[start..].find("],").expect("end") + 2;
    let bad = format!(
        "{}ready: [(\"l_shoulder_pan_joint\", 0.06), (\"l_shoulder_lift_joint\", 1.2485), (\"l_upper_arm_roll_joint\", 1.789), (\"l_elbow_flex_joint\", -1.683), (\"l_forearm_roll_joint\", -1.734), (\"l_wrist_flex_joint\", -0.096), (\"l_wrist_roll_joint\", -0.086)],{}",
        &text[..start],
        &text[end..]
    );
    let path = dir.path().join("robot.ron");
    std::fs::write(&path, bad).expect("write");
    let err = toc_studio::robot::Robot::load(path.to_str().expect("utf-8"), None)
        .map_err(|e| e.to_string())
        .and_then(|r| Engine::from_robot(r).map(|_| ()).map_err(|e| e.to_string()))
        .expect_err("a colliding ready pose is refused");
    assert!(
        err.contains("robot.ron") && err.contains("ready") && err.contains("collision"),
        "{err}"
    );
    // A ready value that is not an arm value.
    let unknown = text.replacen(
        "(\"l_wrist_roll_joint\", 0.0)",
        "(\"l_wrist_spin\", 0.0)",
        1,
    );
    std::fs::write(&path, unknown).expect("write");
    let err = toc_studio::robot::Robot::load(path.to_str().expect("utf-8"), None)
        .map_err(|e| e.to_string())
        .and_then(|r| Engine::from_robot(r).map(|_| ()).map_err(|e| e.to_string()))
        .expect_err("an unknown ready value is refused");
    assert!(
        err.contains("ready") && err.contains("l_wrist_spin"),
        "{err}"
    );
    // A task order naming a goal that does not exist.
    let task = "(name: \"t\", goals: [(frame: \"head\", position: (0.1, 0.0, 0.0), quaternion: (0.0, 0.0, 1.0, 0.0))],\n order: [0, 3])";
    let err = Task::from_ron_str(task, "t.ron").expect_err("order naming goal 3");
    let msg = err.to_string();
    assert!(
        msg.contains("t.ron") && msg.contains("order[1]") && msg.contains("line 2"),
        "{msg}"
    );
    // Zero speed.
    let params = MotionParams {
        speed: 0.0,
        ..MotionParams::default()
    };
    assert!(params.validate().expect_err("speed 0").contains("--speed"));
    let _ = Pose::IDENTITY;
}
