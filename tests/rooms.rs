//! Mesh rooms: the solid a scan cannot fool, the floor fit, the file formats, bad input, and
//! the same TOC answer on a scene and on its furniture as a mesh.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::{DVec2, DVec3};
use toc_studio::geometry::{Pose, Shape};
use toc_studio::task::Task;
use toc_studio::toc::{Problem, ScoringParams, SearchParams, optimize};
use toc_studio::world::furniture::RoomRef;
use toc_studio::world::room::{
    self, FloorMode, MeshData, MeshUnits, RoomParams, RoomSolid, Seeds, UpAxis,
};
use toc_studio::world::room_gen::{self, GenOptions};
use toc_studio::world::{
    Category, Collider, CollisionWorld, Engine, Obstacle, PersonInstance, Scene, WorldInstance,
};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A closed box shell [lo, hi], each face gridded into cells of about `cell` (0: two
/// triangles), leaving out the cells `skip(face, i, j)` says (holes).
fn box_shell(
    lo: DVec3,
    hi: DVec3,
    cell: f64,
    skip: &dyn Fn(usize, usize, usize) -> bool,
) -> MeshData {
    let mut m = MeshData::default();
    let c = |x: f64, y: f64, z: f64| {
        DVec3::new(
            if x > 0.0 { hi.x } else { lo.x },
            if y > 0.0 { hi.y } else { lo.y },
            if z > 0.0 { hi.z } else { lo.z },
        )
    };
    let faces = [
        (c(1., -1., -1.), c(1., 1., -1.), c(1., -1., 1.)),
        (c(-1., -1., -1.), c(-1., 1., -1.), c(-1., -1., 1.)),
        (c(-1., 1., -1.), c(1., 1., -1.), c(-1., 1., 1.)),
        (c(-1., -1., -1.), c(1., -1., -1.), c(-1., -1., 1.)),
        (c(-1., -1., 1.), c(1., -1., 1.), c(-1., 1., 1.)),
        (c(-1., -1., -1.), c(1., -1., -1.), c(-1., 1., -1.)),
    ];
    for (f, (o, a, b)) in faces.into_iter().enumerate() {
        let (u, v) = (a - o, b - o);
        let n = |e: DVec3| {
            if cell > 0.0 {
                (e.length() / cell).round().max(1.0) as usize
            } else {
                1
            }
        };
        let (nu, nv) = (n(u), n(v));
        let base = m.positions.len() as u32;
        for j in 0..=nv {
            for i in 0..=nu {
                m.positions
                    .push(o + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64));
            }
        }
        let at = |i: usize, j: usize| base + (i + j * (nu + 1)) as u32;
        for j in 0..nv {
            for i in 0..nu {
                if skip(f, i, j) {
                    continue;
                }
                m.triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                m.triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }
    m
}

fn params(seed: DVec3) -> RoomParams {
    RoomParams {
        file: PathBuf::from("test-box"),
        units: MeshUnits::Metres,
        up: UpAxis::Z,
        scale: 1.0,
        floor: FloorMode::Keep,
        exclude: Vec::new(),
        pose: [0.0, 0.0, 0.0],
        voxel: 0.02,
        simplify: 0.0,
        seeds: Seeds::Point(seed, Vec::new()),
    }
}

fn solid(mesh: MeshData, seed: DVec3) -> Arc<RoomSolid> {
    Arc::new(room::build_from(mesh, &params(seed), "test-box", 0.0).expect("the room builds"))
}

fn world_of(room: &Arc<RoomSolid>, margin: f64) -> CollisionWorld {
    let w = WorldInstance {
        obstacles: vec![Obstacle {
            name: "room".into(),
            category: Category::Room,
            parts: Vec::new(),
            mesh: Some(RoomRef(room.clone())),
        }],
        person: PersonInstance {
            frames: Vec::new(),
            parts: Vec::new(),
            body: toc_studio::world::Body::MALE50,
        },
    };
    CollisionWorld::new(&w, margin)
}

fn sphere(r: f64) -> Collider {
    Collider::new(&Shape::Sphere { radius: r })
}

fn at(p: DVec3) -> Pose {
    Pose::from_translation(p)
}

const LO: DVec3 = DVec3::new(0.5, 0.5, 0.2);
const HI: DVec3 = DVec3::new(1.5, 1.3, 1.2);
const OUTSIDE: DVec3 = DVec3::new(2.5, 2.5, 0.6);

#[test]
fn a_link_inside_a_hollow_box_mesh_collides_and_one_in_the_open_room_does_not() {
    let room = solid(box_shell(LO, HI, 0.0, &|_, _, _| false), OUTSIDE);
    let w = world_of(&room, 0.0);
    let centre = (LO + HI) / 2.0;
    // Wholly inside: touches no triangle, but the box is solid.
    assert!(w.intersects(&sphere(0.05), &at(centre)));
    let link = Collider::new(&Shape::Capsule {
        radius: 0.04,
        half_height: 0.2,
    });
    let turned = Pose::from_xyz_rpy(centre.to_array(), [0.4, 0.9, -0.3]);
    assert!(w.intersects(&link, &turned));
    assert!(
        w.item_label(w.first_hit(&link, &turned).unwrap())
            .contains("room mesh")
    );
    // In the open room: free.
    assert!(!w.intersects(&sphere(0.05), &at(OUTSIDE)));
    assert!(!w.intersects(&link, &at(DVec3::new(2.2, 0.9, 0.7))));
    // Exact near the surface: 1.5 cm from the +x face.
    let near = DVec3::new(HI.x + 0.015, 0.9, 0.7);
    assert!(!w.intersects(&sphere(0.01), &at(near)));
    assert!(w.intersects(&sphere(0.02), &at(near)));
    // The margin counts: the same 1 cm sphere with a 1 cm margin touches.
    assert!(world_of(&room, 0.01).intersects(&sphere(0.01), &at(near)));
    // Distances: 0 inside, the gap outside.
    assert_eq!(w.distance(&sphere(0.05), &at(centre), 1.0), 0.0);
    let d = w.distance(&sphere(0.01), &at(near), 1.0);
    assert!((d - 0.005).abs() < 1e-6, "{d}");
}

#[test]
fn a_box_with_a_two_centimetre_hole_still_encloses_and_a_wide_hole_does_not() {
    let centre = (LO + HI) / 2.0;
    // Face 0 (+x) gridded at 2 cm: 40 × 50 cells; one cell out in its middle.
    let holed = box_shell(LO, HI, 0.02, &|f, i, j| f == 0 && i == 20 && j == 25);
    let room = solid(holed, OUTSIDE);
    let w = world_of(&room, 0.0);
    assert!(
        w.intersects(&sphere(0.05), &at(centre)),
        "inside the holed box"
    );
    // A thin probe (4 mm radius) through the middle of the 2 cm hole touches no triangle but
    // reaches the enclosed space.
    let hole = DVec3::new(HI.x, LO.y + 0.02 * 20.5, LO.z + 0.02 * 25.5);
    let probe = Collider::new(&Shape::Capsule {
        radius: 0.004,
        half_height: 0.05,
    });
    let through = Pose::new(
        hole,
        glam::DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
    );
    assert!(w.intersects(&probe, &through), "through the hole");
    // The same probe wholly outside, in front of the hole, is free.
    let outside = Pose::new(hole + DVec3::X * 0.08, through.rotation);
    assert!(!w.intersects(&probe, &outside));
    // A 20 cm hole is not sealed: the inside is open air.
    let open = box_shell(LO, HI, 0.02, &|f, i, j| {
        f == 0 && (15..25).contains(&i) && (20..30).contains(&j)
    });
    let w = world_of(&solid(open, OUTSIDE), 0.0);
    assert!(
        !w.intersects(&sphere(0.05), &at(centre)),
        "a wide hole leaks"
    );
    assert!(room::sealed_hole_width(0.02) >= 0.02);
}

/// Random shapes near a box: the mesh box (with a 3 cm margin) answers exactly "is the shape
/// within 3 cm of the box", except within a millimetre of grazing contact; the primitive box
/// (inflated as a larger box) agrees away from its edges and corners.
#[test]
fn the_mesh_box_is_exact_with_its_margin() {
    use rand::{Rng, SeedableRng};
    let margin = 0.03;
    let room = solid(box_shell(LO, HI, 0.05, &|_, _, _| false), OUTSIDE);
    let mesh_world = world_of(&room, margin);
    let prim = WorldInstance {
        obstacles: vec![Obstacle {
            name: "box".into(),
            category: Category::Furniture,
            parts: vec![toc_studio::geometry::PlacedShape {
                pose: at((LO + HI) / 2.0),
                shape: Shape::Cuboid {
                    half_extents: (HI - LO) / 2.0,
                },
            }],
            mesh: None,
        }],
        person: PersonInstance {
            frames: Vec::new(),
            parts: Vec::new(),
            body: toc_studio::world::Body::MALE50,
        },
    };
    let prim_world = CollisionWorld::new(&prim, margin);
    let exact = CollisionWorld::new(&prim, 0.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(25);
    let (mut hits, mut grazing, mut corner) = (0, 0, 0);
    for _ in 0..3000 {
        let shape = match rng.random_range(0..3) {
            0 => Shape::Sphere {
                radius: rng.random_range(0.02..0.15),
            },
            1 => Shape::Capsule {
                radius: rng.random_range(0.02..0.08),
                half_height: rng.random_range(0.0..0.2),
            },
            _ => Shape::cuboid(
                rng.random_range(0.04..0.3),
                rng.random_range(0.04..0.3),
                rng.random_range(0.04..0.3),
            ),
        };
        let c = Collider::new(&shape);
        let p = DVec3::new(
            rng.random_range(0.2..1.8),
            rng.random_range(0.2..1.6),
            rng.random_range(0.1..1.5),
        );
        let pose = Pose::from_xyz_rpy(
            p.to_array(),
            [
                rng.random_range(-3.0..3.0),
                rng.random_range(-1.5..1.5),
                rng.random_range(-3.0..3.0),
            ],
        );
        let a = mesh_world.intersects(&c, &pose);
        let d = exact.distance(&c, &pose, 1.0);
        if a != (d <= margin) {
            assert!(
                (d - margin).abs() < 1e-3,
                "mesh {a} at {p} ({shape:?}), distance {d}"
            );
            grazing += 1;
        }
        let b = prim_world.intersects(&c, &pose);
        if a != b {
            // The primitive's box-shaped inflation reaches past the edges by up to (√3 − 1)·m.
            assert!(
                b && d <= margin * 3f64.sqrt() + 1e-3,
                "mesh {a} primitive {b}, {d}"
            );
            corner += 1;
        }
        hits += a as usize;
    }
    assert!(hits > 500 && hits < 2800, "{hits}");
    assert!(grazing < 10, "{grazing}");
    assert!(corner < 300, "{corner}");
}

#[test]
fn the_floor_is_fitted_from_a_tilted_raised_scan() {
    let scene = Scene::load(&root().join("scenes/bed_wall.ron")).unwrap();
    let opts = GenOptions {
        max_edge: 0.25,
        tilt_deg: 2.0,
        lift: 0.3,
        ..GenOptions::default()
    };
    let mesh = room_gen::furniture_mesh(&scene, &opts).unwrap();
    let mut p = params(DVec3::new(1.5, 1.0, 0.8));
    p.floor = FloorMode::Fit;
    let r = Arc::new(room::build_from(mesh, &p, "tilted", 0.0).unwrap());
    let fit = r.floor.expect("a floor was fitted");
    assert!((fit.tilt_deg - 2.0).abs() < 0.05, "{fit:?}");
    // The wall's room-side face is at x = -0.087 again, standing on z = 0.
    let w = world_of(&r, 0.0);
    for z in [0.1, 1.0, 2.3] {
        assert!(
            !w.intersects(&sphere(0.01), &at(DVec3::new(-0.087 + 0.02, 0.0, z))),
            "{z}"
        );
        assert!(
            w.intersects(&sphere(0.03), &at(DVec3::new(-0.087 + 0.02, 0.0, z))),
            "{z}"
        );
    }
    // Nothing below the floor: the robot stands on it.
    assert!(!w.intersects(&sphere(0.05), &at(DVec3::new(1.5, 1.0, 0.04))));
}

#[test]
fn every_format_reads_back_what_was_written() {
    let scene = Scene::load(&root().join("scenes/bedroom.ron")).unwrap();
    let opts = GenOptions {
        max_edge: 0.5,
        ..GenOptions::default()
    };
    let mesh = room_gen::furniture_mesh(&scene, &opts).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for ext in ["obj", "ply", "glb"] {
        let f = dir.path().join(format!("room.{ext}"));
        room::write_mesh(&f, &mesh).unwrap();
        let back = room::read_mesh(&f).unwrap();
        assert_eq!(back.triangles.len(), mesh.triangles.len(), "{ext}");
        let area = |m: &MeshData| -> f64 {
            m.triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| m.positions[i as usize]);
                    (b - a).cross(c - a).length() / 2.0
                })
                .sum()
        };
        assert!((area(&back) - area(&mesh)).abs() < 1e-3, "{ext}");
    }
}

fn engine() -> Arc<Engine> {
    static ENGINE: std::sync::OnceLock<Arc<Engine>> = std::sync::OnceLock::new();
    ENGINE
        .get_or_init(|| Arc::new(Engine::pr2().expect("the shipped PR2 loads")))
        .clone()
}

fn toc(scene: &Scene, task: &str) -> (usize, f64) {
    let task = Task::builtin(task).unwrap();
    let p = Problem::new(
        engine(),
        scene.clone(),
        task,
        DVec2::ZERO,
        ScoringParams::default(),
    )
    .expect("problem");
    let params = SearchParams {
        max_iter: 200,
        ..SearchParams::default()
    };
    let r = optimize(&p, &params, &AtomicBool::new(false), &mut |_| {}).expect("optimize");
    (r.configs.len(), r.objective)
}

/// The scene with its fixed furniture replaced by a generated mesh, written to `dir`.
fn mesh_version(scene_file: &str, opts: &GenOptions, dir: &Path, ext: &str) -> Scene {
    let scene = Scene::load(&root().join("scenes").join(scene_file)).unwrap();
    let mesh = room_gen::furniture_mesh(&scene, opts).unwrap();
    let file = dir.join(format!("room.{ext}"));
    room::write_mesh(&file, &mesh).unwrap();
    let out = dir.join("scene.ron");
    room_gen::mesh_scene(&scene, &format!("room.{ext}"), true)
        .save(&out)
        .unwrap();
    Scene::load(&out).expect("the mesh scene loads")
}

#[test]
fn shaving_by_the_wall_gives_the_same_answer_on_the_mesh_room_clean_noisy_and_turned() {
    let base = Scene::load(&root().join("scenes/bed_wall.ron")).unwrap();
    let (n0, obj0) = toc(&base, "shaving");
    let dir = tempfile::tempdir().unwrap();
    let clean = mesh_version("bed_wall.ron", &GenOptions::default(), dir.path(), "obj");
    let (n1, obj1) = toc(&clean, "shaving");
    assert_eq!((n1, obj1), (n0, obj0), "clean mesh");
    let dir2 = tempfile::tempdir().unwrap();
    let scan = GenOptions {
        max_edge: 0.04,
        noise: 0.005,
        holes: 0.02,
        seed: 7,
        ..GenOptions::default()
    };
    let noisy = mesh_version("bed_wall.ron", &scan, dir2.path(), "ply");
    let (n2, obj2) = toc(&noisy, "shaving");
    assert_eq!(n2, n0, "noisy mesh");
    assert!((obj2 - obj0).abs() <= 0.02, "noisy {obj2} vs {obj0}");
    // The mesh room at another heading and place: the same answer.
    let turned = clean.transformed(0.7, -0.4, 37.0);
    let (n3, obj3) = toc(&turned, "shaving");
    assert_eq!(n3, n0, "turned");
    assert!((obj3 - obj0).abs() <= 0.02, "turned {obj3} vs {obj0}");
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A bed_wall scene reading `mesh` (written into `dir`), with extra fields in the Mesh kind.
fn scene_with_mesh(dir: &Path, mesh: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"(
    version: 1,
    name: "mesh_test",
    room: (floor_x: (-0.1, 3.5), floor_y: (-2.0, 2.0)),
    objects: [
        (name: "room", kind: Mesh(file: "{mesh}"{extra}), pose: (x: 0.0, y: 0.0)),
        (name: "bed", kind: Bed(height: 0.0, headrest_deg: 0.0), pose: (x: 0.0, y: 0.0),
         control: Controllable(height: Full, headrest_deg: Full)),
    ],
    person: (on: "bed"),
    robot: (base_x: (0.3, 3.0), base_y: (-1.7, 1.7), torso: (0.0, 0.3)),
)"#
    );
    let p = dir.join("scene.ron");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_room_meshes_give_errors_that_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let box_obj = |path: &Path, lo: [f64; 3], hi: [f64; 3]| {
        let m = box_shell(
            DVec3::from_array(lo),
            DVec3::from_array(hi),
            0.0,
            &|_, _, _| false,
        );
        room::write_mesh(path, &m).unwrap();
    };
    std::fs::write(d.join("empty.obj"), "# nothing\n").unwrap();
    std::fs::write(
        d.join("nan.obj"),
        "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n",
    )
    .unwrap();
    // A scan of the walls without its floor.
    let scene = Scene::load(&root().join("scenes/bedroom.ron")).unwrap();
    let no_floor = GenOptions {
        floor: false,
        ..GenOptions::default()
    };
    let walls = room_gen::furniture_mesh(&scene, &no_floor).unwrap();
    room::write_mesh(&d.join("floorless.obj"), &walls).unwrap();
    // A room with its wall for the seed test; a closed box for the bad seed.
    box_obj(&d.join("box.obj"), [1.0, -1.0, 0.0], [2.0, 1.0, 1.0]);
    let scene = Scene::load(&root().join("scenes/bed_wall.ron")).unwrap();
    let room_mesh = room_gen::furniture_mesh(&scene, &GenOptions::default()).unwrap();
    room::write_mesh(&d.join("room.obj"), &room_mesh).unwrap();
    std::fs::write(
        d.join("draco.gltf"),
        r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],
            "extensionsRequired":["KHR_draco_mesh_compression"],"meshes":[]}"#,
    )
    .unwrap();
    std::fs::write(d.join("room.fbx"), "x").unwrap();
    let cases: [(&str, &str, &[&str]); 8] = [
        ("missing.obj", "", &["missing.obj", "no such file"]),
        ("empty.obj", "", &["empty.obj", "no triangles"]),
        ("nan.obj", ", floor: Keep", &["nan.obj"]),
        (
            "floorless.obj",
            "",
            &["floorless.obj", "no floor", "floor: Keep"],
        ),
        (
            "room.obj",
            ", seed: (-0.0925, 0.0, 1.0)",
            &["room.obj", "seed", "inside solid"],
        ),
        (
            "box.obj",
            ", floor: Keep, seed: (1.5, 0.0, 0.5)",
            &["box.obj", "seed (1.500, 0.000, 0.500)", "inside solid"],
        ),
        (
            "draco.gltf",
            "",
            &["draco.gltf", "KHR_draco_mesh_compression", "re-export"],
        ),
        ("room.fbx", "", &["room.fbx", "unsupported mesh format"]),
    ];
    for (mesh, extra, words) in cases {
        let s = scene_with_mesh(d, mesh, extra);
        let (code, _, err) = run(&["check", s.to_str().unwrap()]);
        assert_ne!(code, 0, "{mesh}: {err}");
        assert!(!err.contains("panicked"), "{mesh}: {err}");
        assert!(err.contains("scene.ron"), "{mesh}: {err}");
        for w in words {
            assert!(err.contains(w), "{mesh}: `{w}` not in: {err}");
        }
    }
    // The good room loads and names itself in `check`.
    let s = scene_with_mesh(d, "room.obj", "");
    let (code, out, err) = run(&["check", s.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"Mesh\""), "{out}");
}

#[test]
fn room_mesh_writes_a_mesh_and_a_scene_that_loads() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("bedroom.glb");
    let scene = dir.path().join("bedroom_mesh.ron");
    let (code, out, err) = run(&[
        "room-mesh",
        root().join("scenes/bedroom.ron").to_str().unwrap(),
        "--out",
        mesh.to_str().unwrap(),
        "--scene-out",
        scene.to_str().unwrap(),
        "--max-edge",
        "0.1",
        "--noise",
        "0.005",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The walls and the dresser; the bed (the person's) and the nightstand (it may move) stay.
    assert_eq!(
        v["objects"],
        serde_json::json!(["head_wall", "side_wall", "dresser"])
    );
    assert!(v["triangles"].as_u64().unwrap() > 1000, "{v}");
    let s = Scene::load(&scene).expect("the written scene loads");
    assert!(s.objects.iter().any(|o| o.name == "nightstand"));
    assert!(s.objects.iter().all(|o| o.name != "dresser"));
    let (code, _, err) = run(&["room-mesh", "scenes/none.ron", "--out", "/tmp/x.obj"]);
    assert_ne!(code, 0);
    assert!(err.contains("none.ron"), "{err}");
}

#[test]
fn base_region_from_room_is_the_floor_within_reach_and_turns_with_the_room() {
    let dir = tempfile::tempdir().unwrap();
    let scene = mesh_version("bedroom.ron", &GenOptions::default(), dir.path(), "obj");
    let text = scene
        .to_ron_string()
        .unwrap()
        .replace("base_x: (0.3, 3.5),", "")
        .replace("base_y: (-1.9, 0.8),", "base_region: FromRoom,");
    assert!(text.contains("FromRoom"), "{text}");
    let path = dir.path().join("from_room.ron");
    std::fs::write(&path, &text).unwrap();
    let s = Scene::load(&path).expect("FromRoom resolves");
    // The person lies at y ≈ 0.5 (x 0…2.2 along the bed); the room ends at the walls
    // (x ≥ -0.1, y ≤ 1.16) and the floor's edges.
    let (bx, by) = (s.robot.base_x, s.robot.base_y);
    assert!(bx[0] >= -0.2 && bx[0] <= 0.0, "{bx:?}");
    assert!(bx[1] > 3.0 && bx[1] <= 3.95, "{bx:?}");
    assert!(by[1] <= 1.2 && by[1] > 1.0, "{by:?}");
    assert!(by[0] < -0.5 && by[0] >= -2.45, "{by:?}");
    // Turned with the room: the same box in the support's axes.
    let turned = dir.path().join("turned.ron");
    let t = s.transformed(1.0, 2.0, 30.0);
    let mut t_text = t.to_ron_string().unwrap();
    for k in ["base_x", "base_y"] {
        let start = t_text.find(&format!("{k}: (")).unwrap();
        let end = start + t_text[start..].find("),").unwrap() + 2;
        t_text.replace_range(start..end, "");
    }
    std::fs::write(&turned, t_text).unwrap();
    let t = Scene::load(&turned).expect("turned FromRoom resolves");
    assert!((t.robot.base_region_yaw_deg - 30.0).abs() < 1e-9);
    let w = t.robot.base_x[1] - t.robot.base_x[0];
    assert!((w - (bx[1] - bx[0])).abs() < 0.05, "{w} vs {bx:?}");
    // Without a mesh room FromRoom is refused.
    let bad = text.replace("Mesh(", "Box(size: (1.0, 1.0, 1.0)), // ");
    assert!(Scene::from_ron_str(&bad, "bad.ron").is_err());
}

#[cfg(feature = "gui")]
mod app {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use toc_studio::app::{Dialogs, StudioApp};
    use toc_studio::world::ObjectKind;

    struct MeshDialog(PathBuf);

    impl Dialogs for MeshDialog {
        fn open_scene(&mut self) -> Option<PathBuf> {
            None
        }
        fn save_scene(&mut self, _: &str) -> Option<PathBuf> {
            None
        }
        fn save_png(&mut self, _: &str) -> Option<PathBuf> {
            None
        }
        fn save_json(&mut self, _: &str) -> Option<PathBuf> {
            None
        }
        fn open_json(&mut self) -> Option<PathBuf> {
            None
        }
        fn open_mesh(&mut self) -> Option<PathBuf> {
            Some(self.0.clone())
        }
    }

    /// File → Import room mesh… adds the room; the bed still moves inside it, and a bad mesh
    /// is refused with a message naming it.
    #[test]
    fn the_app_imports_a_room_mesh_and_the_bed_moves_inside_it() {
        let _ = std::fs::create_dir_all("/tmp/xdg-rooms");
        let dir = tempfile::tempdir().unwrap();
        let scene = Scene::load(&root().join("scenes/bedroom.ron")).unwrap();
        let mesh = room_gen::furniture_mesh(&scene, &GenOptions::default()).unwrap();
        let file = dir.path().join("bedroom.glb");
        room::write_mesh(&file, &mesh).unwrap();
        let app = StudioApp::new(
            Some(&root().join("scenes/bed_no_wall.ron")),
            None,
            Box::new(MeshDialog(file.clone())),
        );
        let mut h = Harness::builder()
            .with_size(egui::vec2(1280.0, 800.0))
            .build_ui_state(|ui, app: &mut StudioApp| app.ui(ui), app);
        h.run();
        h.get_by_label("File").click();
        h.run();
        h.get_by_label("Import room mesh…").click();
        h.run();
        let doc = &h.state().state.layout().doc;
        let mesh_obj = doc
            .scene
            .objects
            .iter()
            .find(|o| matches!(o.kind, ObjectKind::Mesh { .. }))
            .expect("a Mesh object was added");
        assert_eq!(mesh_obj.name, "room");
        let bed = doc
            .scene
            .objects
            .iter()
            .position(|o| o.name == "bed")
            .unwrap();
        let moved = h.state_mut().state.edit("Move bed", None, |d| {
            d.scene.objects[bed].pose.x += 0.2;
        });
        assert!(moved, "the bed moves inside the mesh room");
        // A missing mesh is refused, the scene unchanged.
        let n = h.state().state.layout().doc.scene.objects.len();
        assert!(
            !h.state_mut()
                .state
                .import_room_mesh(&dir.path().join("gone.obj"))
        );
        assert_eq!(h.state().state.layout().doc.scene.objects.len(), n);
    }
}

/// A noisy, holed scan tilted by 2° and raised by 30 cm: the floor is found (tilt and
/// height) although the noise tilts its small triangles by far more than 2°.
#[test]
fn the_floor_of_a_noisy_tilted_scan_is_fitted() {
    let scene = Scene::load(&root().join("scenes/bed_wall.ron")).unwrap();
    let opts = GenOptions {
        max_edge: 0.05,
        noise: 0.005,
        holes: 0.02,
        tilt_deg: 2.0,
        lift: 0.3,
        ..GenOptions::default()
    };
    let mesh = room_gen::furniture_mesh(&scene, &opts).unwrap();
    let mut p = params(DVec3::new(1.5, 1.0, 0.8));
    p.floor = FloorMode::Fit;
    let r = room::build_from(mesh, &p, "noisy", 0.0).unwrap();
    let fit = r.floor.expect("a floor was fitted");
    assert!((fit.tilt_deg - 2.0).abs() < 0.05, "{fit:?}");
    assert!(
        (fit.height - 0.3 * 2f64.to_radians().cos()).abs() < 0.003,
        "{fit:?}"
    );
    assert!(fit.area > 12.0, "{fit:?}");
}

/// Simplified triangles (vertex clustering) with their error added to the margin never miss
/// a collision of the full mesh, cut the triangle count, and keep probes well clear free.
#[test]
fn a_simplified_room_is_conservative_and_smaller() {
    use rand::{Rng, SeedableRng};
    let margin = 0.03;
    // A noisy 1 cm-gridded box: what a scan gives.
    let mut mesh = box_shell(LO, HI, 0.01, &|_, _, _| false);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for p in &mut mesh.positions {
        *p += DVec3::new(
            rng.random_range(-0.003..0.003),
            rng.random_range(-0.003..0.003),
            rng.random_range(-0.003..0.003),
        );
    }
    let full = solid(mesh.clone(), OUTSIDE);
    let mut p = params(OUTSIDE);
    p.simplify = 0.03;
    let simple = Arc::new(room::build_from(mesh, &p, "test-box", 0.0).expect("builds"));
    assert!(
        simple.tris.len() * 5 < full.tris.len(),
        "{} → {} triangles",
        full.tris.len(),
        simple.tris.len()
    );
    let err = simple.simplify_error;
    assert!((err - 3f64.sqrt() * 0.03).abs() < 1e-12);
    let (wf, ws) = (world_of(&full, margin), world_of(&simple, margin));
    let (mut both, mut only_simple, mut free_far) = (0, 0, 0);
    for _ in 0..3000 {
        let r = rng.random_range(0.01..0.08);
        let c = sphere(r);
        let q = at(DVec3::new(
            rng.random_range(0.2..1.8),
            rng.random_range(0.2..1.6),
            rng.random_range(0.1..1.5),
        ));
        let (a, b) = (wf.intersects(&c, &q), ws.intersects(&c, &q));
        assert!(!a || b, "a collision of the full mesh is kept");
        match (a, b) {
            (true, true) => both += 1,
            (false, true) => only_simple += 1,
            _ => {}
        }
        // Well clear of the full mesh (by the margin, the error twice and the noise): free.
        if wf.distance(&c, &q, 1.0) > 2.0 * err + 0.01 {
            assert!(!b, "a probe well clear stays free");
            free_far += 1;
        }
    }
    assert!(both > 100 && free_far > 100, "{both} {free_far}");
    // The extra margin costs some free space near the walls, not most of it.
    assert!(only_simple < both, "{only_simple} vs {both}");
}
