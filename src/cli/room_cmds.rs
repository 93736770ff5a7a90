//! `room-mesh` (a scene's furniture as a triangle mesh, for tests and benchmarks) and
//! `bench rooms`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::json;

use crate::world::Scene;
use crate::world::room_gen::{self, GenOptions};

pub const ROOM_MESH_LONG_ABOUT: &str = "Writes the scene's fixed furniture (walls, boxes, \
nightstands, tables, dressers, a bed or wheelchair nobody is on: every object whose control and \
placement are Fixed, except the person's support and a robot mount) as one triangle mesh, with \
the room's floor, as OBJ, PLY or GLB (by the extension of --out; metres, z up).\n\n\
To look like a scan: --max-edge grids every face into cells no longer than that, --noise moves \
each vertex by up to that distance, --holes cuts square holes of that side (a --hole-rate \
fraction of the cells), --tilt-deg and --lift tilt and raise the whole mesh (the room's floor fit \
undoes them). --scene-out also writes the scene with those objects replaced by one Mesh object \
reading the mesh, which gives the same TOC answer as the original scene.\n\n\
Example: toc-studio room-mesh scenes/bed_wall.ron --out /tmp/room.glb --max-edge 0.02 \
--noise 0.005 --holes 0.02 --scene-out /tmp/bed_wall_mesh.ron";

#[derive(clap::Args, Debug)]
pub struct RoomMeshArgs {
    /// Scene file (RON) whose fixed furniture becomes the mesh.
    pub scene: PathBuf,
    /// The mesh to write: .obj, .ply or .glb.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the scene with the furniture replaced by one Mesh object reading --out.
    #[arg(long)]
    pub scene_out: Option<PathBuf>,
    /// Grid every face into cells at most this long (m); 0: two triangles a face.
    #[arg(long, default_value_t = 0.0)]
    pub max_edge: f64,
    /// Move each vertex by up to this much (m) in a random direction.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Cut square holes of this side (m); 0: none.
    #[arg(long, default_value_t = 0.0)]
    pub holes: f64,
    /// Fraction of the grid cells cut out as holes (with --holes).
    #[arg(long, default_value_t = 0.01)]
    pub hole_rate: f64,
    /// Random seed of the noise and the holes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Leave out the floor (the written scene then says `floor: Keep`).
    #[arg(long)]
    pub no_floor: bool,
    /// Tilt the whole mesh by this angle (degrees, about x).
    #[arg(long, default_value_t = 0.0)]
    pub tilt_deg: f64,
    /// Raise the whole mesh by this much (m).
    #[arg(long, default_value_t = 0.0)]
    pub lift: f64,
}

fn options(a: &RoomMeshArgs) -> Result<GenOptions> {
    for (name, v, hi) in [
        ("--max-edge", a.max_edge, 10.0),
        ("--noise", a.noise, 0.1),
        ("--holes", a.holes, 0.5),
        ("--lift", a.lift.abs(), 10.0),
    ] {
        if !(v.is_finite() && (0.0..=hi).contains(&v)) {
            bail!("{name} = {v} must be within 0…{hi}");
        }
    }
    if a.max_edge > 0.0 && a.max_edge < 0.002 || a.holes > 0.0 && a.holes < 0.002 {
        bail!("--max-edge and --holes must be at least 0.002 m (or 0)");
    }
    if !(a.hole_rate.is_finite() && (0.0..=0.5).contains(&a.hole_rate)) {
        bail!("--hole-rate = {} must be within 0…0.5", a.hole_rate);
    }
    if !(a.tilt_deg.is_finite() && a.tilt_deg.abs() <= 20.0) {
        bail!("--tilt-deg = {} must be within ±20", a.tilt_deg);
    }
    Ok(GenOptions {
        max_edge: a.max_edge,
        noise: a.noise,
        holes: a.holes,
        hole_rate: a.hole_rate,
        seed: a.seed,
        floor: !a.no_floor,
        tilt_deg: a.tilt_deg,
        lift: a.lift,
        ..GenOptions::default()
    })
}

/// The file name to write into a scene so that it finds `mesh` from `scene_out`'s folder.
fn relative_name(scene_out: &Path, mesh: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (s, m) = (abs(scene_out), abs(mesh));
    match (s.parent(), m.parent()) {
        (Some(a), Some(b)) if a == b => m.file_name().map_or_else(
            || m.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        ),
        _ => m.display().to_string(),
    }
}

pub fn room_mesh_cmd(a: &RoomMeshArgs) -> Result<()> {
    let opts = options(a)?;
    let scene = Scene::load(&a.scene)?;
    let mesh = room_gen::furniture_mesh(&scene, &opts)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.scene.display()))?;
    crate::world::room::write_mesh(&a.out, &mesh).map_err(anyhow::Error::msg)?;
    let baked: Vec<String> = room_gen::bakeable(&scene)
        .into_iter()
        .map(|i| scene.objects[i].name.clone())
        .collect();
    let mut scene_file = None;
    if let Some(out) = &a.scene_out {
        let name = relative_name(out, &a.out);
        let s = room_gen::mesh_scene(&scene, &name, !a.no_floor);
        s.save(out)
            .with_context(|| format!("writing {}", out.display()))?;
        scene_file = Some(out.display().to_string());
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&json!({
            "mesh": a.out.display().to_string(),
            "vertices": mesh.positions.len(),
            "triangles": mesh.triangles.len(),
            "objects": baked,
            "scene": scene_file,
        }))?
    );
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct BenchRoomsArgs {
    /// `bench rooms`: the scene whose furniture becomes the big rooms.
    #[arg(long, default_value = "scenes/bedroom.ron")]
    pub room_scene: PathBuf,
    /// `bench rooms`: triangle counts of the generated rooms.
    #[arg(long, value_delimiter = ',', default_value = "100000,1000000")]
    pub room_triangles: Vec<usize>,
    /// `bench rooms`: the task timed (heatmap, optimize).
    #[arg(long, default_value = "shaving")]
    pub room_task: String,
    /// `bench rooms`: configurations scored per throughput measurement.
    #[arg(long, default_value_t = 400)]
    pub room_candidates: usize,
    /// `bench rooms`: instead, every shipped scene with its fixed furniture as a mesh (clean,
    /// and with 5 mm noise and 2 cm holes) against the primitive scene, for shaving and
    /// cleaning-arms: same number of configurations, objective within 0.02 (exit ≠ 0 if not).
    #[arg(long)]
    pub equivalence: bool,
}

fn rss_mb() -> (f64, f64) {
    let text = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        text.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse::<f64>().ok())
            .map_or(0.0, |kb| kb / 1024.0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn problem_for(scene: &Scene, task: &str) -> Result<crate::toc::Problem> {
    let engine = std::sync::Arc::new(crate::world::Engine::pr2()?);
    let task = crate::task::Task::builtin(task).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(crate::toc::Problem::new(
        engine,
        scene.clone(),
        task,
        glam::DVec2::ZERO,
        crate::toc::ScoringParams::default(),
    )?)
}

/// Configurations scored per second (single thread) over the same random candidates.
fn candidates_per_second(p: &crate::toc::Problem, n: usize) -> f64 {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(25);
    let r = &p.scene.robot;
    let configs: Vec<crate::toc::Config> = (0..n)
        .map(|_| {
            let u = rng.random_range(r.base_x[0]..=r.base_x[1]);
            let v = rng.random_range(r.base_y[0]..=r.base_y[1]);
            let (x, y) = r.region_to_world(u, v);
            p.clamp_config(&crate::toc::Config {
                x,
                y,
                yaw: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                torso: rng.random_range(r.torso[0]..=r.torso[1]),
                dofs: p.dofs.iter().map(|d| d.default).collect(),
            })
        })
        .collect();
    let t = std::time::Instant::now();
    let mut reached = 0usize;
    for c in &configs {
        reached += p.score_config(c).reached.iter().filter(|&&r| r).count();
    }
    std::hint::black_box(reached);
    n as f64 / t.elapsed().as_secs_f64()
}

fn optimize_once(p: &crate::toc::Problem) -> Result<(usize, f64, f64)> {
    let t = std::time::Instant::now();
    let r = crate::toc::optimize(
        p,
        &crate::toc::SearchParams::default(),
        &std::sync::atomic::AtomicBool::new(false),
        &mut |_| {},
    )?;
    Ok((r.configs.len(), r.objective, t.elapsed().as_secs_f64()))
}

fn heatmap_seconds(p: &crate::toc::Problem) -> Result<f64> {
    let spec = crate::eval::heatmap::HeatmapSpec {
        resolution: 0.1,
        yaw_step_deg: 45.0,
        torso: 0.15,
        dofs: p.dofs.iter().map(|d| d.default).collect(),
        x: None,
        y: None,
    };
    let t = std::time::Instant::now();
    crate::eval::heatmap::base_heatmap(
        p,
        &spec,
        &std::sync::atomic::AtomicBool::new(false),
        &|_, _| {},
    )
    .map_err(anyhow::Error::msg)?;
    Ok(t.elapsed().as_secs_f64())
}

/// `bench rooms`: big generated rooms (load, build, memory, collision throughput against the
/// primitive scene, heatmap and optimize), or `--equivalence` over the shipped scenes.
pub fn bench_rooms(a: &BenchRoomsArgs) -> Result<()> {
    if a.equivalence {
        return bench_equivalence();
    }
    let scene = Scene::load(&a.room_scene)?;
    let dir = tempfile_dir()?;
    let prim = problem_for(&scene, &a.room_task)?;
    let prim_rate = candidates_per_second(&prim, a.room_candidates);
    let prim_heat = heatmap_seconds(&prim)?;
    let (pn, pobj, psec) = optimize_once(&prim)?;
    eprintln!(
        "primitive {}: {prim_rate:.0} candidates/s, heatmap {prim_heat:.2} s, optimize {psec:.1} s",
        a.room_scene.display()
    );
    // The clean mesh's area sets the grid cell for a triangle count.
    let clean =
        room_gen::furniture_mesh(&scene, &GenOptions::default()).map_err(anyhow::Error::msg)?;
    let area: f64 = clean
        .triangles
        .iter()
        .map(|t| {
            let [p, q, r] = t.map(|i| clean.positions[i as usize]);
            (q - p).cross(r - p).length() / 2.0
        })
        .sum();
    let mut rows = Vec::new();
    for &n in &a.room_triangles {
        let cell = (2.0 * area / n.max(1) as f64).sqrt();
        let opts = GenOptions {
            max_edge: cell,
            noise: 0.003f64.min(cell / 4.0),
            ..GenOptions::default()
        };
        let mesh = room_gen::furniture_mesh(&scene, &opts).map_err(anyhow::Error::msg)?;
        let file = dir.join(format!("room_{n}.glb"));
        crate::world::room::write_mesh(&file, &mesh).map_err(anyhow::Error::msg)?;
        let name = file.display().to_string();
        let mscene_path = dir.join(format!("room_{n}.ron"));
        room_gen::mesh_scene(&scene, &name, true).save(&mscene_path)?;
        let tris = mesh.triangles.len();
        drop(mesh);
        let (rss0, _) = rss_mb();
        let t = std::time::Instant::now();
        let mscene = Scene::load(&mscene_path)?;
        let load = t.elapsed().as_secs_f64();
        let (rss1, hwm) = rss_mb();
        let params = mscene
            .room_params(0)
            .ok_or_else(|| anyhow::anyhow!("the mesh scene has no mesh"))?;
        let solid = crate::world::room::load(&params).map_err(anyhow::Error::msg)?;
        let p = problem_for(&mscene, &a.room_task)?;
        let rate = candidates_per_second(&p, a.room_candidates);
        let heat = heatmap_seconds(&p)?;
        let (mn, mobj, msec) = optimize_once(&p)?;
        eprintln!(
            "{tris} triangles: load {load:.2} s (read {:.2}, build {:.2}), +{:.0} MB, \
             {rate:.0} candidates/s ({:.2}× primitive), heatmap {heat:.2} s, optimize {msec:.1} s",
            solid.stats.read_seconds,
            solid.stats.build_seconds,
            rss1 - rss0,
            rate / prim_rate
        );
        rows.push(json!({
            "triangles": tris,
            "cell_m": cell,
            "file_mb": std::fs::metadata(&file).map(|m| m.len() as f64 / 1e6).unwrap_or(0.0),
            "load_seconds": load,
            "read_seconds": solid.stats.read_seconds,
            "build_seconds": solid.stats.build_seconds,
            "voxels": solid.stats.voxels,
            "interior_voxels": solid.stats.interior_voxels,
            "rss_added_mb": rss1 - rss0,
            "peak_rss_mb": hwm,
            "solid_mb": solid.stats.bytes as f64 / 1e6,
            "candidates_per_second": rate,
            "vs_primitive": rate / prim_rate,
            "heatmap_seconds": heat,
            "optimize": { "configs": mn, "objective": mobj, "seconds": msec },
        }));
        drop(p);
        drop(solid);
        let _ = std::fs::remove_file(&file);
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&json!({
            "scene": a.room_scene.display().to_string(),
            "task": a.room_task,
            "primitive": {
                "candidates_per_second": prim_rate,
                "heatmap_seconds": prim_heat,
                "optimize": { "configs": pn, "objective": pobj, "seconds": psec },
            },
            "rooms": rows,
        }))?
    );
    Ok(())
}

fn tempfile_dir() -> Result<PathBuf> {
    let d = std::env::temp_dir().join(format!("toc-rooms-{}", std::process::id()));
    std::fs::create_dir_all(&d).with_context(|| d.display().to_string())?;
    Ok(d)
}

fn bench_equivalence() -> Result<()> {
    let dir = tempfile_dir()?;
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    let mut scenes: Vec<PathBuf> = std::fs::read_dir("scenes")
        .context("scenes/")?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    scenes.sort();
    let variants = [
        ("clean", GenOptions::default(), "obj"),
        (
            "scan: 2 cm grid, 5 mm noise, 2 cm holes",
            GenOptions {
                max_edge: 0.02,
                noise: 0.005,
                holes: 0.02,
                seed: 3,
                ..GenOptions::default()
            },
            "ply",
        ),
    ];
    for path in &scenes {
        let scene = Scene::load(path)?;
        if room_gen::bakeable(&scene).is_empty() {
            eprintln!("{}: no fixed furniture to mesh; skipped", path.display());
            continue;
        }
        for task in ["shaving", "cleaning-arms"] {
            let (n0, obj0, s0) = optimize_once(&problem_for(&scene, task)?)?;
            for (label, opts, ext) in &variants {
                let stem = path
                    .file_stem()
                    .map_or("scene".into(), |s| s.to_string_lossy());
                let file = dir.join(format!("{stem}_{ext}.{ext}"));
                let mesh = room_gen::furniture_mesh(&scene, opts).map_err(anyhow::Error::msg)?;
                crate::world::room::write_mesh(&file, &mesh).map_err(anyhow::Error::msg)?;
                let sp = dir.join(format!("{stem}_{ext}.ron"));
                room_gen::mesh_scene(&scene, &file.display().to_string(), true).save(&sp)?;
                let ms = Scene::load(&sp)?;
                let (n1, obj1, s1) = optimize_once(&problem_for(&ms, task)?)?;
                let ok = n1 == n0 && (obj1 - obj0).abs() <= 0.02;
                eprintln!(
                    "{} {task} {label} ({} triangles): {n0} → {n1} configurations, objective \
                     {obj0:.4} → {obj1:.4} (Δ {:+.4}), {s0:.1} s → {s1:.1} s {}",
                    path.display(),
                    mesh.triangles.len(),
                    obj1 - obj0,
                    if ok { "ok" } else { "DIFFERENT" }
                );
                if !ok {
                    failures.push(format!("{} {task} {label}", path.display()));
                }
                rows.push(json!({
                    "scene": path.display().to_string(), "task": task, "mesh": label,
                    "triangles": mesh.triangles.len(),
                    "primitive": { "configs": n0, "objective": obj0, "seconds": s0 },
                    "mesh_room": { "configs": n1, "objective": obj1, "seconds": s1 },
                    "same": ok,
                }));
            }
        }
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&json!({ "cases": rows }))?
    );
    if !failures.is_empty() {
        bail!("different answers on mesh rooms: {}", failures.join("; "));
    }
    Ok(())
}
