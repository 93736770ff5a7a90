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
