//! `render` (scene → PNG, headless) and `bench render`.

use crate::geometry::Pose;
use crate::render::scene::{RobotPose, SceneView, build_draw_list, focus_bounds, pr2_display_q};
use crate::render::{
    Bounds, Camera, CameraPreset, DrawList, FloorHeatmap, FloorRect, OffscreenRenderer, overlay,
};
use crate::robot::RobotModel;
use crate::task::Task;
use crate::world::{BodyFrame, Scene, WorldInstance};
use anyhow::{Context, Result, anyhow, bail};
use glam::{DVec2, DVec3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
    /// Result JSON of `optimize`: draws its configurations (the first solid, the others as
    /// ghosts) and sets the bed's DoF to the first configuration's values.
    #[arg(long)]
    pub result: Option<PathBuf>,
    /// Heatmap JSON (`{"x":[min,max],"y":[min,max],"nx","ny","values","vmin","vmax","label"}`).
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// Task name or task file for goal arrows (default: the result's task, if its file is found).
    #[arg(long)]
    pub task: Option<String>,
    /// Camera preset.
    #[arg(long, default_value = "iso")]
    pub camera: CameraPreset,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Draw no robot (without --result the robot stands at a default pose beside the person).
    #[arg(long)]
    pub no_robot: bool,
    /// A caption written in the top-left corner.
    #[arg(long)]
    pub caption: Option<String>,
    /// Frame the task's goals and strokes (with 0.3 m around them) instead of the whole scene.
    #[arg(long)]
    pub close_up: bool,
    /// Output PNG file.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchRenderArgs {
    /// Frames to time per measurement (`bench render`).
    #[arg(long, default_value_t = 60)]
    pub frames: usize,
    /// Image size of `bench render`, WIDTHxHEIGHT.
    #[arg(long = "render-size", default_value = "1280x720", value_parser = parse_size)]
    pub render_size: (u32, u32),
    /// Scene `bench render` draws (with the robot at its default pose).
    #[arg(long = "render-scene", default_value = "scenes/bed_wall.ron")]
    pub render_scene: PathBuf,
}

/// Parses "1280x720".
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X', '×'])
        .ok_or_else(|| format!("size '{s}' must look like 1280x720"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (1..=16384).contains(&n))
            .ok_or_else(|| format!("size '{s}': '{v}' is not a whole number in 1..=16384"))
    };
    Ok((p(w)?, p(h)?))
}

/// One configuration of a result file (the fields `render` uses; others are ignored).
#[derive(Debug, Clone, Deserialize)]
pub struct ResultConfig {
    /// base_footprint x, y (m) and yaw (rad).
    pub base: [f64; 3],
    pub torso: f64,
    /// Controllable DoF by name, in the scene's DoF units (m, rad).
    #[serde(default)]
    pub dofs: BTreeMap<String, f64>,
    #[serde(default)]
    pub goals_reached: Vec<usize>,
    /// The left-arm solution per goal (IK joint order), `null` when unreached.
    #[serde(default)]
    pub arm: Vec<Option<[f64; 7]>>,
    /// How far each stroke is followed (tasks with strokes).
    #[serde(default)]
    pub strokes: Vec<crate::toc::search::StrokeProgress>,
}

/// The parts of an `optimize` result that `render` draws.
#[derive(Debug, Clone, Deserialize)]
pub struct ResultFile {
    #[serde(default)]
    pub task: Option<String>,
    /// The robot's profile name (results before profiles: the PR2).
    #[serde(default)]
    pub robot: Option<String>,
    #[serde(default)]
    pub person_offset: Option<[f64; 2]>,
    pub configs: Vec<ResultConfig>,
}

/// Parses a result JSON, checking that every number is finite; errors name the field.
pub fn parse_result(text: &str, source: &str) -> Result<ResultFile> {
    let r: ResultFile =
        serde_json::from_str(text).with_context(|| format!("{source}: not a result file"))?;
    if r.configs.is_empty() {
        bail!("{source}: configs is empty");
    }
    for (k, c) in r.configs.iter().enumerate() {
        let finite = c.base.iter().all(|v| v.is_finite()) && c.torso.is_finite();
        if !finite {
            bail!(
                "{source}: configs[{k}]: base {:?} / torso {} must be finite",
                c.base,
                c.torso
            );
        }
        if let Some((name, v)) = c.dofs.iter().find(|(_, v)| !v.is_finite()) {
            bail!("{source}: configs[{k}].dofs.{name} = {v} is not finite");
        }
        for (g, a) in c.arm.iter().enumerate() {
            if let Some(a) = a
                && !a.iter().all(|v| v.is_finite())
            {
                bail!("{source}: configs[{k}].arm[{g}] = {a:?} is not finite");
            }
        }
    }
    if let Some(o) = r.person_offset
        && !o.iter().all(|v| v.is_finite())
    {
        bail!("{source}: person_offset {o:?} is not finite");
    }
    Ok(r)
}

/// Parses a heatmap JSON into a floor heatmap; `vmin`/`vmax` default to the data range.
/// `null` values are drawn as no data, cells flagged in an optional `blocked` array in red
/// (the base collides there).
pub fn parse_heatmap(text: &str, source: &str) -> Result<FloorHeatmap> {
    let h: crate::eval::heatmap::HeatmapFile =
        serde_json::from_str(text).with_context(|| format!("{source}: not a heatmap file"))?;
    let mut values: Vec<f64> = h.values.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
    if let Some(blocked) = &h.blocked {
        if blocked.len() != values.len() {
            bail!(
                "{source}: blocked has {} entries but values has {}",
                blocked.len(),
                values.len()
            );
        }
        // Out of the colour range too; drawn from the flags.
        for (v, &b) in values.iter_mut().zip(blocked) {
            if b {
                *v = f64::NAN;
            }
        }
    }
    let finite = || values.iter().copied().filter(|v| v.is_finite());
    let vmin = h
        .vmin
        .unwrap_or_else(|| finite().fold(f64::INFINITY, f64::min));
    let vmax = h
        .vmax
        .unwrap_or_else(|| finite().fold(f64::NEG_INFINITY, f64::max));
    let heat = FloorHeatmap {
        x: h.x,
        y: h.y,
        nx: h.nx,
        ny: h.ny,
        values,
        vmin: if vmin.is_finite() { vmin } else { 0.0 },
        vmax: if vmax.is_finite() { vmax } else { 1.0 },
        label: h.label.unwrap_or_else(|| "score".into()),
        blocked: h.blocked.unwrap_or_default(),
    };
    heat.validate().map_err(|e| anyhow!("{source}: {e}"))?;
    Ok(heat)
}

/// The environment state of a result configuration: its DoF by name (each checked against
/// the scene's range), the result's person offset, the scene's defaults otherwise.
fn state_for(
    scene: &Scene,
    config: &ResultConfig,
    offset: Option<[f64; 2]>,
    source: &str,
    k: usize,
) -> Result<crate::world::EnvState> {
    let specs = scene.controllable_dofs();
    let mut state = scene.default_state();
    for (name, &v) in &config.dofs {
        let Some(i) = specs.iter().position(|d| &d.name == name) else {
            bail!(
                "{source}: configs[{k}].dofs.{name}: the scene has no such DoF (it has: {})",
                specs
                    .iter()
                    .map(|d| d.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        };
        let d = &specs[i];
        let tol = 1e-6 * (1.0 + d.max.abs());
        if v < d.min - tol || v > d.max + tol {
            let hint = if d.unit == "rad" && v.to_radians() >= d.min && v.to_radians() <= d.max {
                format!(
                    " (the value looks like degrees; write {:.4} rad)",
                    v.to_radians()
                )
            } else {
                String::new()
            };
            bail!(
                "{source}: configs[{k}].dofs.{name} = {v} is outside [{}, {}] {}{hint}",
                d.min,
                d.max,
                d.unit
            );
        }
        state.dofs[i] = v.clamp(d.min, d.max);
    }
    if let Some([x, y]) = offset {
        state.person_offset = DVec2::new(x, y);
    }
    Ok(state)
}

/// The robot's joint vector for drawing a configuration: PR2-like models get the torso,
/// the parked right arm and the left arm (first reached goal's solution); others their
/// default joints.
fn display_q(model: &RobotModel, torso: f64, arm: Option<&[f64; 7]>) -> Vec<f64> {
    if model.joint_index("torso_lift_joint").is_some() {
        pr2_display_q(model, torso, arm)
    } else {
        model.default_q()
    }
}

/// Robot half size used to keep the default pose clear of furniture (PR2 base: 0.67 m square).
const ROBOT_CLEARANCE: f64 = 0.4;

/// Without a result: the robot beside the person, facing them, on the first side of the
/// support that is inside the scene's base box and clear of obstacles; `None` if neither is.
fn default_robot_base(scene: &Scene, world: &WorldInstance) -> Option<Pose> {
    let support = scene.support()?.pose.pose();
    let torso = world.person.frame(BodyFrame::Torso).translation;
    let side = support.transform_vector(DVec3::Y);
    let r = &scene.robot;
    let along = support.transform_vector(DVec3::X);
    // The far side (+y of the support) first, so the iso camera sees robot and person;
    // then spots further along the support.
    let spots = [0.0, 0.35, 0.7, -0.35]
        .into_iter()
        .flat_map(|a| [(1.0, a), (-1.0, a)]);
    for (s, a) in spots {
        let p = DVec3::new(torso.x, torso.y, 0.0) + side * (s * 0.95) + along * a;
        let inside = r.region_contains(p.x, p.y);
        let clear = world.obstacles.iter().flat_map(|o| &o.parts).all(|part| {
            let mut b = Bounds::EMPTY;
            b.include_shape(part);
            let dx = (b.min.x - p.x).max(p.x - b.max.x).max(0.0);
            let dy = (b.min.y - p.y).max(p.y - b.max.y).max(0.0);
            dx.hypot(dy) > ROBOT_CLEARANCE
        });
        if inside && clear {
            // Facing the support squarely.
            let facing = side * -s;
            return Some(Pose::planar(p.x, p.y, 0.0, facing.y.atan2(facing.x)));
        }
    }
    None
}

/// Each stroke's waypoints in the world and, with a result, the steps its configurations
/// follow (the best of them, scaled to these waypoints).
fn stroke_lines(
    task: &Task,
    world: &WorldInstance,
    result: Option<&ResultFile>,
) -> Vec<(Vec<Pose>, Option<usize>)> {
    task.goals
        .iter()
        .enumerate()
        .filter_map(|(k, g)| {
            let pts = task.strokes[g.stroke?].place(&world.person);
            let steps = pts.len().saturating_sub(1).max(1);
            let followed = result.map(|r| {
                r.configs
                    .iter()
                    .flat_map(|c| c.strokes.iter().filter(|p| p.goal == k))
                    .map(|p| p.steps_followed_of(steps))
                    .max()
                    .unwrap_or(0)
            });
            Some((pts, followed))
        })
        .collect()
}

/// The task's goal poses in the world (goal pose relative to its body frame).
fn task_goal_poses(task: &Task, world: &WorldInstance) -> Vec<Pose> {
    task.goals
        .iter()
        .map(|g| world.person.place(g.frame, &g.pose))
        .collect()
}

/// A scene made ready to draw.
pub struct SceneDrawing {
    pub list: DrawList,
    /// What the camera frames (the scene without its walls).
    pub focus: Bounds,
    /// The person's head pose (the person-view camera's focus).
    pub head: Pose,
    pub configs: usize,
    pub goals: usize,
    /// The goals and strokes with 0.3 m around them (`--close-up`), when there are any.
    pub task_focus: Option<Bounds>,
}

/// What to draw of a scene (the file options of `render`).
#[derive(Debug, Clone, Default)]
pub struct SceneInputs<'a> {
    pub result: Option<&'a Path>,
    pub heatmap: Option<&'a Path>,
    pub task: Option<&'a str>,
    pub no_robot: bool,
}

/// A 640×400 iso picture of a scene file with a result's configurations and the task's goals
/// (the survey's and the design's pictures), with an optional caption, saved as PNG.
pub fn save_result_picture(
    renderer: &mut crate::render::OffscreenRenderer,
    scene_path: &Path,
    result: &Path,
    task: &str,
    caption: Option<&str>,
    png: &Path,
) -> Result<()> {
    let d = scene_drawing(
        scene_path,
        &SceneInputs {
            result: Some(result),
            heatmap: None,
            task: Some(task),
            no_robot: false,
        },
    )?;
    let cam = scene_camera(&d, CameraPreset::Iso, 640, 400)?;
    let mut img = renderer.render(&d.list, &cam, 640, 400)?;
    if let Some(c) = caption {
        overlay::draw_caption(&mut img, c);
    }
    img.save(png)
        .with_context(|| format!("writing {}", png.display()))
}

/// Loads the scene and the optional files and builds the draw list.
pub fn scene_drawing(scene_path: &Path, inputs: &SceneInputs<'_>) -> Result<SceneDrawing> {
    let scene = Scene::load(scene_path)?;
    scene_drawing_of(&scene, scene_path, inputs)
}

/// [`scene_drawing`] of a scene already in memory (`scene_path` locates its URDF).
pub fn scene_drawing_of(
    scene: &Scene,
    scene_path: &Path,
    inputs: &SceneInputs<'_>,
) -> Result<SceneDrawing> {
    let scene_name = scene_path.display().to_string();
    let result = match inputs.result {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Some(parse_result(&text, &p.display().to_string())?)
        }
        None => None,
    };
    let heatmap = match inputs.heatmap {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Some(parse_heatmap(&text, &p.display().to_string())?)
        }
        None => None,
    };
    let state = match &result {
        Some(r) => state_for(
            scene,
            &r.configs[0],
            r.person_offset,
            &inputs
                .result
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            0,
        )?,
        None => scene.default_state(),
    };
    let world = scene
        .instantiate(&state)
        .with_context(|| format!("{scene_name}: building the world"))?;
    // The result's robot, else the scene's: a profile, a URDF, or the shipped PR2.
    let profile = result
        .as_ref()
        .and_then(|r| r.robot.clone())
        .filter(|r| r != "pr2")
        .or_else(|| scene.robot.profile.clone());
    let robot = match &profile {
        Some(name) => Some(crate::robot::Robot::load(name, scene_path.parent())?),
        None => None,
    };
    let model = match (&robot, scene.urdf_path(scene_path)) {
        (Some(r), _) => r.model.clone(),
        (None, Some(p)) => RobotModel::from_urdf_file(&p)?,
        (None, None) => RobotModel::pr2()?,
    };
    let pose_of = |base: [f64; 3], torso: f64, arm: Option<&[f64; 7]>| match &robot {
        Some(r) => {
            let z = if r.is_mounted() { torso } else { 0.0 };
            let joint_torso = if r.is_mounted() { 0.0 } else { torso };
            // A robot that drives per goal is drawn where it drove to.
            let travel = arm.map_or(Pose::IDENTITY, |a| r.arm.base_motion(a));
            RobotPose {
                base: Pose::planar(base[0], base[1], z, base[2]).mul_pose(&travel),
                q: r.display_q(joint_torso, arm),
            }
        }
        None => RobotPose {
            base: Pose::planar(base[0], base[1], 0.0, base[2]),
            q: display_q(&model, torso, arm),
        },
    };
    let configs: Vec<RobotPose> = if inputs.no_robot {
        Vec::new()
    } else if let Some(r) = &result {
        r.configs
            .iter()
            .map(|c| pose_of(c.base, c.torso, c.arm.iter().flatten().next()))
            .collect()
    } else {
        match default_robot_base(scene, &world) {
            Some(base) => {
                let torso = scene.robot.torso[1].min(0.2);
                vec![match &robot {
                    Some(r) => {
                        let yaw = (base.rotation * glam::DVec3::X).truncate();
                        let mut p = pose_of(
                            [base.translation.x, base.translation.y, yaw.y.atan2(yaw.x)],
                            torso.max(scene.robot.torso[0]),
                            None,
                        );
                        p.q = r.display_q(if r.is_mounted() { 0.0 } else { torso }, None);
                        p
                    }
                    None => RobotPose {
                        base,
                        q: display_q(&model, torso, None),
                    },
                }]
            }
            None => {
                eprintln!("note: no free spot beside the person for the robot; drawing none");
                Vec::new()
            }
        }
    };
    let task_spec = inputs
        .task
        .map(str::to_string)
        .or_else(|| result.as_ref().and_then(|r| r.task.clone()));
    let mut freedoms = Vec::new();
    let mut strokes = Vec::new();
    let goals: Vec<(Pose, bool)> = match &task_spec {
        Some(spec) => match Task::resolve(spec) {
            Ok(task) => {
                freedoms = task.goals.iter().map(|g| g.freedom).collect();
                strokes = stroke_lines(&task, &world, result.as_ref());
                task_goal_poses(&task, &world)
                    .into_iter()
                    .enumerate()
                    .map(|(k, p)| {
                        let reached = result.as_ref().is_some_and(|r| {
                            r.configs.iter().any(|c| c.goals_reached.contains(&k))
                        });
                        (p, reached)
                    })
                    .collect()
            }
            // Asked for by the user: an error. Named only by the result: draw without arrows.
            Err(e) if inputs.task.is_some() => bail!("{e}"),
            Err(e) => {
                eprintln!("note: {e}; goal arrows omitted (pass --task FILE)");
                Vec::new()
            }
        },
        None => Vec::new(),
    };
    let room = scene.room;
    let view = SceneView {
        world: &world,
        robot: (!configs.is_empty()).then_some((&model, configs.as_slice())),
        goals: &goals,
        freedoms: &freedoms,
        strokes: &strokes,
        heatmap: heatmap.as_ref(),
        floor: Some(FloorRect {
            x: room.floor_x,
            y: room.floor_y,
        }),
    };
    let list = build_draw_list(&view);
    let focus = focus_bounds(&view).context("nothing to draw")?;
    let mut task_focus = Bounds::EMPTY;
    for p in goals.iter().map(|(g, _)| g.translation).chain(
        strokes
            .iter()
            .flat_map(|(s, _)| s.iter().map(|p| p.translation)),
    ) {
        task_focus.include_point(p - DVec3::splat(0.3));
        task_focus.include_point(p + DVec3::splat(0.3));
    }
    Ok(SceneDrawing {
        task_focus: task_focus.is_valid().then_some(task_focus),
        list,
        focus,
        head: world.person.frame(BodyFrame::Head),
        configs: configs.len(),
        goals: goals.len(),
    })
}

/// The preset camera for a scene drawing at the given size.
pub fn scene_camera(d: &SceneDrawing, preset: CameraPreset, w: u32, h: u32) -> Result<Camera> {
    Ok(preset.camera(&d.focus, w as f64 / h as f64, Some(&d.head)))
}

/// `toc-studio render`: the scene (optionally a result and a heatmap) to a PNG.
pub fn render_cmd(a: &RenderArgs) -> Result<()> {
    let t0 = Instant::now();
    let d = scene_drawing(
        &a.scene,
        &SceneInputs {
            result: a.result.as_deref(),
            heatmap: a.heatmap.as_deref(),
            task: a.task.as_deref(),
            no_robot: a.no_robot,
        },
    )?;
    let (w, h) = a.size;
    let cam = match (a.close_up, d.task_focus) {
        (true, Some(f)) => a.camera.camera(&f, w as f64 / h as f64, Some(&d.head)),
        (true, None) => {
            bail!("--close-up: the picture has no goals to frame (give --task or --result)")
        }
        _ => scene_camera(&d, a.camera, w, h)?,
    };
    let mut r = OffscreenRenderer::new()?;
    let mut img = r.render(&d.list, &cam, w, h)?;
    if let Some(c) = &a.caption {
        overlay::draw_caption(&mut img, c);
    }
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    img.save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    let out = serde_json::json!({
        "out": a.out.display().to_string(),
        "scene": a.scene.display().to_string(),
        "size": [w, h],
        "camera": a.camera.name(),
        "configs": d.configs,
        "goals": d.goals,
        "items": d.list.items.len(),
        "adapter": r.adapter_name(),
        "seconds": t0.elapsed().as_secs_f64(),
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// Frame rate of the iso view with and without read-back, and the time of one headless
/// render including adapter/device start-up.
pub fn bench_render(a: &BenchRenderArgs) -> Result<()> {
    let (w, h) = a.render_size;
    let frames = a.frames.max(1);
    let d = scene_drawing(&a.render_scene, &SceneInputs::default())?;
    let cam = scene_camera(&d, CameraPreset::Iso, w, h)?;
    let list = d.list;

    let t0 = Instant::now();
    let mut r = OffscreenRenderer::new()?;
    let startup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let first = r.render(&list, &cam, w, h)?;
    let first_frame = t1.elapsed().as_secs_f64();
    let one_render = t0.elapsed().as_secs_f64();
    drop(first);

    let t = Instant::now();
    for _ in 0..frames {
        r.draw(&list, &cam, w, h)?;
    }
    let draw_fps = frames as f64 / t.elapsed().as_secs_f64();
    let t = Instant::now();
    for _ in 0..frames {
        let _img = r.render_scene(&list, &cam, w, h)?;
    }
    let readback_fps = frames as f64 / t.elapsed().as_secs_f64();

    let out = serde_json::json!({
        "scene": a.render_scene.display().to_string(),
        "adapter": r.adapter_name(),
        "backend": format!("{:?}", r.adapter_info().backend),
        "device_type": format!("{:?}", r.adapter_info().device_type),
        "size": [w, h],
        "msaa": r.sample_count(),
        "items": list.items.len(),
        "frames": frames,
        "fps_render_to_texture": draw_fps,
        "fps_with_readback": readback_fps,
        "startup_seconds": startup,
        "first_frame_seconds": first_frame,
        "one_headless_render_seconds": one_render,
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_clear_errors() {
        assert_eq!(parse_size("1280x720"), Ok((1280, 720)));
        assert_eq!(parse_size("320×240"), Ok((320, 240)));
        assert!(parse_size("1280").unwrap_err().contains("1280x720"));
        assert!(parse_size("0x10").is_err());
        assert!(parse_size("axb").is_err());
    }

    const RESULT: &str = r#"{"task": "shaving", "person_offset": [0.0, 0.01],
        "configs": [{"base": [1.0, -0.8, 1.57], "torso": 0.2,
                     "dofs": {"bed.height": 0.1, "bed.headrest": 0.5},
                     "goals_reached": [0, 2], "arm": [null, [0.1, 0.2, 0.3, -0.4, 0.5, -0.6, 0.7]]}]}"#;

    fn bed_wall() -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bed_wall.ron");
        Scene::load(&path).unwrap()
    }

    #[test]
    fn result_parses_and_sets_the_bed() {
        let r = parse_result(RESULT, "r.json").unwrap();
        assert_eq!(r.task.as_deref(), Some("shaving"));
        assert_eq!(r.configs[0].arm.iter().flatten().count(), 1);
        let scene = bed_wall();
        let state = state_for(&scene, &r.configs[0], r.person_offset, "r.json", 0).unwrap();
        let specs = scene.controllable_dofs();
        let h = specs.iter().position(|d| d.name == "bed.height").unwrap();
        assert_eq!(state.dofs[h], 0.1);
        assert_eq!(state.person_offset, DVec2::new(0.0, 0.01));
    }

    #[test]
    fn bad_results_name_the_file_and_field() {
        let e = parse_result("{\"configs\": []}", "r.json").unwrap_err();
        assert!(e.to_string().contains("r.json: configs is empty"), "{e}");
        let e = parse_result("{\"configs\": [{\"base\": [1, 2]}]}", "r.json").unwrap_err();
        assert!(format!("{e:#}").contains("r.json"), "{e:#}");
        let scene = bed_wall();
        let mut r = parse_result(RESULT, "r.json").unwrap();
        r.configs[0].dofs.insert("bed.tilt".into(), 0.0);
        let e = state_for(&scene, &r.configs[0], None, "r.json", 0).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("configs[0].dofs.bed.tilt") && msg.contains("bed.height"),
            "{msg}"
        );
        // Degrees where radians belong: refused, with a hint.
        let mut r = parse_result(RESULT, "r.json").unwrap();
        r.configs[0].dofs.insert("bed.headrest".into(), 45.0);
        let msg = state_for(&scene, &r.configs[0], None, "r.json", 0)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("outside") && msg.contains("degrees"), "{msg}");
    }

    #[test]
    fn heatmap_parses_nulls_and_blocked_cells_as_no_data() {
        let text = r#"{"x": [0, 1], "y": [0, 2], "nx": 2, "ny": 2,
                       "values": [0.5, null, 1.0, 0.25], "blocked": [false, false, true, false],
                       "label": "score"}"#;
        let h = parse_heatmap(text, "h.json").unwrap();
        assert!(h.values[1].is_nan() && h.values[2].is_nan());
        assert_eq!(
            h.blocked,
            [false, false, true, false],
            "blocked drawn apart from null"
        );
        assert_eq!((h.vmin, h.vmax), (0.25, 0.5));
        let bad = r#"{"x": [0, 1], "y": [0, 2], "nx": 3, "ny": 2, "values": [1, 2]}"#;
        let e = parse_heatmap(bad, "h.json").unwrap_err().to_string();
        assert!(
            e.contains("h.json") && e.contains("2 values for a 3×2 grid"),
            "{e}"
        );
        let e = parse_heatmap("[1, 2]", "h.json").unwrap_err();
        assert!(
            format!("{e:#}").contains("h.json: not a heatmap file"),
            "{e:#}"
        );
    }

    #[test]
    fn task_goals_follow_the_head() {
        let scene = bed_wall();
        let world = scene.instantiate(&scene.default_state()).unwrap();
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/render/goals.ron");
        let goals = task_goal_poses(&Task::load(&path).unwrap(), &world);
        assert_eq!(goals.len(), 5);
        let head = world.person.frame(BodyFrame::Head);
        let local = head.inverse().mul_pose(&goals[0]);
        assert!((local.translation - DVec3::new(0.10, 0.0, -0.09)).length() < 1e-9);
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.ron");
        std::fs::write(
            &bad,
            "(name: \"bad\", goals: [(frame: \"elbow\", position: (0, 0, 0), quaternion: (0, 0, 0, 1))])",
        )
        .unwrap();
        let e = Task::load(&bad).unwrap_err().to_string();
        assert!(e.contains("goals[0].frame") && e.contains("elbow"), "{e}");
    }

    #[test]
    fn default_robot_stands_beside_the_person_clear_of_the_bed() {
        let scene = bed_wall();
        let world = scene.instantiate(&scene.default_state()).unwrap();
        let base = default_robot_base(&scene, &world).expect("a free spot");
        let torso = world.person.frame(BodyFrame::Torso).translation;
        assert!((base.translation.y - torso.y).abs() > 0.8);
        // Facing the bed.
        let fwd = base.transform_vector(DVec3::X);
        assert!(fwd.dot(DVec3::new(0.0, torso.y - base.translation.y, 0.0)) > 0.0);
    }
}
