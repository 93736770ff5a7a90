//! `check`, `bench collision`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};

use super::robot_cmds::RobotSelect;
use crate::geometry::Pose;
use crate::robot::RobotModel;
use crate::world::{BodyFrame, CollisionWorld, Control, DEFAULT_MARGIN, RobotCollision, Scene};

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    /// Print a readable summary instead of JSON.
    #[arg(long)]
    pub text: bool,
}

/// Validates a scene and prints its objects, DoF, body frames (default state) and robot box.
pub fn check(a: &CheckArgs) -> Result<()> {
    let scene = Scene::load(&a.scene)?;
    let summary = scene_summary(&scene, &a.scene)?;
    if a.text {
        print!("{}", summary_text(&summary));
    } else {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    }
    Ok(())
}

/// The `check` summary as JSON.
pub fn scene_summary(scene: &Scene, path: &Path) -> Result<Value> {
    let state = scene.default_state();
    let inst = scene
        .instantiate(&state)
        .with_context(|| format!("{}: default state", path.display()))?;
    let dofs = scene.controllable_dofs();
    let objects: Vec<Value> = scene
        .objects
        .iter()
        .zip(&inst.obstacles)
        .map(|(o, obs)| {
            let prefix = format!("{}.", o.name);
            let (control, variants) = match &o.control {
                Control::Fixed => ("Fixed", 1),
                Control::Controllable { .. } => ("Controllable", 1),
                Control::Uncontrollable { poses } => ("Uncontrollable", poses.len() + 1),
            };
            let mesh = obs.mesh.as_ref().map(|m| {
                let m = &m.0;
                json!({
                    "file": m.file,
                    "triangles_read": m.stats.triangles_read,
                    "triangles_kept": m.stats.triangles_kept,
                    "voxel_m": m.voxel(),
                    "voxels": m.stats.voxels,
                    "interior_voxels": m.stats.interior_voxels,
                    "sealed_hole_width_m": crate::world::room::sealed_hole_width(m.voxel()),
                    "floor": m.floor.map(|f| json!({
                        "tilt_deg": f.tilt_deg, "height_m": f.height, "area_m2": f.area,
                    })),
                    "bounds": [m.min.to_array(), m.max.to_array()],
                    "build_seconds": m.stats.build_seconds,
                })
            });
            json!({
                "mesh": mesh,
                "name": o.name,
                "kind": o.kind.kind_name(),
                "pose": { "x": o.pose.x, "y": o.pose.y, "yaw_deg": o.pose.yaw_deg },
                "control": control,
                "dofs": dofs.iter().filter(|d| d.name.starts_with(&prefix)).map(|d| &d.name).collect::<Vec<_>>(),
                "variants": variants,
                "parts": obs.parts.len(),
            })
        })
        .collect();
    let frames: Vec<Value> = BodyFrame::ALL
        .iter()
        .map(|&f| {
            let p = inst.person.frame(f);
            let r = |v: f64| (v * 1e4).round() / 1e4;
            let t = p.translation;
            let q = p.rotation;
            json!({
                "frame": f.name(),
                "position": [r(t.x), r(t.y), r(t.z)],
                "quaternion": [r(q.x), r(q.y), r(q.z), r(q.w)],
            })
        })
        .collect();
    let p = &scene.person;
    Ok(json!({
        "scene": path.display().to_string(),
        "name": scene.name,
        "description": scene.description,
        "version": scene.version,
        "room": { "floor_x": scene.room.floor_x, "floor_y": scene.room.floor_y },
        "objects": objects,
        "dofs": dofs,
        "default_state": {
            "dofs": state.dofs,
            "person_offset": [state.person_offset.x, state.person_offset.y],
            "neck_yaw": state.neck_yaw,
        },
        "person": {
            "on": p.on,
            "posture": scene.posture_kind(),
            "model": format!("{:?}", p.model),
            "offset_x": p.offset_x,
            "offset_y": p.offset_y,
            "neck_yaw_deg": p.neck_yaw_deg,
            "parts": inst.person.parts.len(),
            "frames": frames,
        },
        "robot": {
            "profile": scene.robot.profile.as_deref().unwrap_or("pr2"),
            "mount": scene.robot.mount,
            "urdf": scene.robot.urdf,
            "urdf_path": scene.urdf_path(path).map(|u| u.display().to_string()),
            "base_x": scene.robot.base_x,
            "base_y": scene.robot.base_y,
            "torso": scene.robot.torso,
        },
        "free_neck_yaw_deg": scene.free_neck_yaw.iter().map(|b| b.to_degrees()).collect::<Vec<_>>(),
    }))
}

/// The `check --text` rendering of a [`scene_summary`].
pub fn summary_text(s: &Value) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let str_of = |v: &Value| v.as_str().unwrap_or("").to_string();
    let _ = writeln!(
        out,
        "scene {} ({}): {}",
        str_of(&s["name"]),
        str_of(&s["scene"]),
        str_of(&s["description"])
    );
    let _ = writeln!(out, "objects:");
    for o in s["objects"].as_array().into_iter().flatten() {
        let _ = writeln!(
            out,
            "  {:<14} {:<11} {:<15} at ({}, {}, {}°) dofs {} variants {}",
            str_of(&o["name"]),
            str_of(&o["kind"]),
            str_of(&o["control"]),
            o["pose"]["x"],
            o["pose"]["y"],
            o["pose"]["yaw_deg"],
            o["dofs"],
            o["variants"]
        );
    }
    let _ = writeln!(out, "controllable DoF:");
    for d in s["dofs"].as_array().into_iter().flatten() {
        let _ = writeln!(
            out,
            "  {:<16} {} … {} {} (default {})",
            str_of(&d["name"]),
            d["min"],
            d["max"],
            str_of(&d["unit"]),
            d["default"]
        );
    }
    let p = &s["person"];
    let _ = writeln!(
        out,
        "person on {} ({}), offset x {} y {}, neck yaw {}°; frames at the default state:",
        str_of(&p["on"]),
        str_of(&p["posture"]),
        p["offset_x"],
        p["offset_y"],
        p["neck_yaw_deg"]
    );
    for f in p["frames"].as_array().into_iter().flatten() {
        let _ = writeln!(out, "  {:<16} {}", str_of(&f["frame"]), f["position"]);
    }
    let r = &s["robot"];
    let _ = writeln!(
        out,
        "robot {}: base x {} y {}, torso {}; free neck yaw samples {}°",
        if r["urdf"].is_null() {
            "PR2 (shipped)".to_string()
        } else {
            str_of(&r["urdf"])
        },
        r["base_x"],
        r["base_y"],
        r["torso"],
        s["free_neck_yaw_deg"]
    );
    out
}

const BENCH_SCENE: &str = include_str!("../../scenes/bed_wall.ron");

/// Measures arm and body collision checks (checks per second) in the bed scene with the
/// default margin, robot bases sampled beside the bed and arm joints sampled in their limits.
pub fn bench_collision(robot: &RobotSelect) -> Result<()> {
    let model = match &robot.urdf {
        None => RobotModel::pr2()?,
        Some(p) => RobotModel::from_urdf_file(p)?,
    };
    let t = Instant::now();
    let rc = RobotCollision::new(&model, &[])?;
    let setup_ms = t.elapsed().as_secs_f64() * 1e3;
    let scene = Scene::from_ron_str(BENCH_SCENE, "scenes/bed_wall.ron")?;
    let state = scene.default_state();
    let inst = scene.instantiate(&state)?;
    let world = CollisionWorld::new(&inst, DEFAULT_MARGIN);

    // Samples (made before timing): bases on either side of the bed, left arm toward it.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let limits = arm_limits(&model)?;
    let n = 4096;
    let mut samples = Vec::with_capacity(n);
    for _ in 0..n {
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let x = rng.random_range(0.3..2.2);
        let y = side * rng.random_range(0.75..1.1);
        let yaw = if side < 0.0 {
            0.0
        } else {
            std::f64::consts::PI
        } + rng.random_range(-0.5..0.5);
        let mut q = [0.0; 7];
        for (k, v) in q.iter_mut().enumerate() {
            *v = rng.random_range(limits[k].0..=limits[k].1);
        }
        samples.push((Pose::planar(x, y, 0.0, yaw), rng.random_range(0.0..0.3), q));
    }

    let arm_iters = 400_000;
    let mut arm_hits = 0usize;
    let t = Instant::now();
    for i in 0..arm_iters {
        let (b, torso, q) = &samples[i % n];
        arm_hits += rc.arm_collides(&world, b, *torso, q) as usize;
    }
    let arm_s = t.elapsed().as_secs_f64();

    // Collision-free arm poses only: every shape and pair is tested (the worst case).
    let free: Vec<_> = samples
        .iter()
        .filter(|(b, torso, q)| !rc.arm_collides(&world, b, *torso, q))
        .collect();
    let free_iters = if free.is_empty() { 0 } else { 200_000 };
    let t = Instant::now();
    let mut free_hits = 0usize;
    for i in 0..free_iters {
        let (b, torso, q) = free[i % free.len()];
        free_hits += rc.arm_collides(&world, b, *torso, q) as usize;
    }
    let free_s = t.elapsed().as_secs_f64();
    debug_assert_eq!(free_hits, 0);

    let body_iters = 400_000;
    let mut body_hits = 0usize;
    let t = Instant::now();
    for i in 0..body_iters {
        let (b, torso, _) = &samples[i % n];
        body_hits += rc.body_collides(&world, b, *torso) as usize;
    }
    let body_s = t.elapsed().as_secs_f64();

    // Rebuilding the world, as a search does when the bed moves.
    let builds = 2000;
    let t = Instant::now();
    let mut items = 0;
    for i in 0..builds {
        let mut s = state.clone();
        s.dofs[0] = 0.25 * (i % 10) as f64 / 10.0;
        s.dofs[1] = 1.2 * (i % 7) as f64 / 7.0;
        let inst = scene.instantiate(&s)?;
        items += CollisionWorld::new(&inst, DEFAULT_MARGIN).len();
    }
    let build_s = t.elapsed().as_secs_f64();

    let out = json!({
        "scene": "scenes/bed_wall.ron (default state)",
        "margin_m": DEFAULT_MARGIN,
        "world_solids": world.len(),
        "self_collision_pairs": rc.self_pair_count(),
        "setup_ms": (setup_ms * 100.0).round() / 100.0,
        "arm": {
            "checks": arm_iters,
            "checks_per_second": (arm_iters as f64 / arm_s).round(),
            "ns_per_check": (arm_s * 1e9 / arm_iters as f64).round(),
            "colliding_fraction": arm_hits as f64 / arm_iters as f64,
        },
        "arm_collision_free_only": {
            "checks": free_iters,
            "checks_per_second": if free_iters > 0 { (free_iters as f64 / free_s).round() } else { 0.0 },
            "ns_per_check": if free_iters > 0 { (free_s * 1e9 / free_iters as f64).round() } else { 0.0 },
        },
        "body": {
            "checks": body_iters,
            "checks_per_second": (body_iters as f64 / body_s).round(),
            "ns_per_check": (body_s * 1e9 / body_iters as f64).round(),
            "colliding_fraction": body_hits as f64 / body_iters as f64,
        },
        "world_rebuild": {
            "builds_per_second": (builds as f64 / build_s).round(),
            "us_per_build": (build_s * 1e6 / builds as f64).round(),
            "solids": items / builds,
        },
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// The left arm's joint ranges (continuous joints: ±π).
fn arm_limits(model: &RobotModel) -> Result<[(f64, f64); 7]> {
    let mut out = [(0.0, 0.0); 7];
    for (k, name) in crate::robot::PR2_ARM_JOINTS.iter().enumerate() {
        let full = format!("l_{name}");
        let j = model
            .joint_index(&full)
            .with_context(|| format!("robot has no joint {full}"))?;
        out[k] = model.joints[j].range();
    }
    Ok(out)
}
