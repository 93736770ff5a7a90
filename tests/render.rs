//! Offscreen rendering of a synthetic draw list: structure (objects where the camera
//! projects them, background elsewhere), determinism, golden comparison and its failure
//! when an object moves, shader validation.

use glam::{DQuat, DVec3};
use image::RgbaImage;
use toc_studio::geometry::{PlacedShape, Pose, Shape};
use toc_studio::render::golden::{self, GoldenTolerance};
use toc_studio::render::{
    Arrow, Bounds, Camera, CameraPreset, DrawList, FloorHeatmap, OffscreenRenderer, RenderError,
};

const W: u32 = 320;
const H: u32 = 240;

/// A renderer, or `None` (test skipped, loudly) when the machine has no adapter at all and
/// `REQUIRE_GPU` is not set.
fn renderer() -> Option<OffscreenRenderer> {
    match OffscreenRenderer::new() {
        Ok(r) => {
            eprintln!(
                "adapter: {} ({:?}, {:?})",
                r.adapter_name(),
                r.adapter_info().backend,
                r.adapter_info().device_type
            );
            Some(r)
        }
        Err(e) if !golden::gpu_required() => {
            eprintln!("SKIPPED (no adapter; set REQUIRE_GPU=1 to fail instead): {e}");
            None
        }
        Err(e) => panic!("REQUIRE_GPU=1 but {e}"),
    }
}

/// Goldens are only meaningful on the canonical software rasterizer.
fn golden_renderer() -> Option<OffscreenRenderer> {
    let r = renderer()?;
    if !r.is_canonical() {
        let msg = format!(
            "golden images are made on Mesa lavapipe (WGPU_BACKEND=vulkan); this adapter is {} ({:?}, {:?})",
            r.adapter_name(),
            r.adapter_info().backend,
            r.adapter_info().device_type
        );
        assert!(!golden::gpu_required(), "REQUIRE_GPU=1 but {msg}");
        eprintln!("SKIPPED golden comparison: {msg}");
        return None;
    }
    Some(r)
}

const RED: [f32; 4] = [0.85, 0.2, 0.15, 1.0];
const BLUE: [f32; 4] = [0.2, 0.4, 0.85, 1.0];
const GREEN: [f32; 4] = [0.2, 0.75, 0.3, 1.0];
const GHOST: [f32; 4] = [0.3, 0.8, 0.95, 0.35];

fn box_pose() -> Pose {
    Pose::planar(0.0, 0.0, 0.25, 0.3)
}

fn synthetic() -> DrawList {
    let mut list = DrawList::default();
    list.push(
        PlacedShape {
            pose: box_pose(),
            shape: Shape::cuboid(0.5, 0.5, 0.5),
        },
        RED,
    );
    list.push(
        PlacedShape {
            pose: Pose::from_translation(DVec3::new(1.0, 0.5, 0.3)),
            shape: Shape::Sphere { radius: 0.3 },
        },
        BLUE,
    );
    list.push(
        PlacedShape {
            pose: Pose::new(DVec3::new(-1.0, 0.5, 0.5), DQuat::from_rotation_x(0.6)),
            shape: Shape::Capsule {
                radius: 0.15,
                half_height: 0.3,
            },
        },
        GREEN,
    );
    list.push(
        PlacedShape {
            pose: Pose::from_translation(DVec3::new(-0.2, 1.0, 0.35)),
            shape: Shape::Cylinder {
                radius: 0.2,
                half_height: 0.35,
            },
        },
        [0.9, 0.75, 0.3, 1.0],
    );
    // A ghost copy of the box, shifted back.
    list.push(
        PlacedShape {
            pose: Pose::planar(0.5, 1.2, 0.25, 0.3),
            shape: Shape::cuboid(0.5, 0.5, 0.5),
        },
        GHOST,
    );
    for (i, reached) in [true, false, true].into_iter().enumerate() {
        let x = -0.6 + 0.6 * i as f64;
        list.arrows.push(Arrow {
            from: DVec3::new(x, -0.8, 0.9),
            to: DVec3::new(x + 0.1, -0.8, 0.75),
            color: if reached {
                [0.1, 0.75, 0.2, 1.0]
            } else {
                [0.85, 0.1, 0.1, 1.0]
            },
        });
    }
    let (nx, ny) = (12, 4);
    let values = (0..nx * ny)
        .map(|k| {
            let (i, j) = (k % nx, k / nx);
            if i == 0 && j == 0 {
                f64::NAN
            } else {
                i as f64 / (nx - 1) as f64
            }
        })
        .collect();
    list.floor_heatmap = Some(FloorHeatmap {
        x: [-1.5, 1.5],
        y: [-1.6, -0.6],
        nx,
        ny,
        values,
        vmin: 0.0,
        vmax: 1.0,
        label: "score".into(),
        blocked: Vec::new(),
    });
    list
}

fn iso(list: &DrawList) -> (Camera, Bounds) {
    let b = list.bounds().expect("non-empty");
    (CameraPreset::Iso.camera(&b, W as f64 / H as f64, None), b)
}

fn px(img: &RgbaImage, p: [f64; 2]) -> [u8; 4] {
    img.get_pixel(p[0] as u32, p[1] as u32).0
}

fn save_for_inspection(name: &str, img: &RgbaImage) {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.png"));
    img.save(&path).expect("save");
    eprintln!("wrote {}", path.display());
}

#[test]
fn objects_land_where_the_camera_projects_them() {
    let Some(mut r) = renderer() else { return };
    let list = synthetic();
    let (cam, b) = iso(&list);
    let img = r.render(&list, &cam, W, H).expect("render");
    save_for_inspection("synthetic_iso", &img);
    assert_eq!(img.dimensions(), (W, H));
    // The top face centre of the red box is red.
    let top = cam
        .project(
            box_pose().transform_point(DVec3::new(0.0, 0.0, 0.24)),
            W,
            H,
            &b,
        )
        .unwrap();
    let c = px(&img, top);
    assert!(
        c[0] as i32 > c[1] as i32 + 60 && c[0] as i32 > c[2] as i32 + 60,
        "box pixel {c:?}"
    );
    // The sphere's centre is blue.
    let s = cam.project(DVec3::new(1.0, 0.5, 0.3), W, H, &b).unwrap();
    let c = px(&img, s);
    assert!(c[2] as i32 > c[0] as i32 + 50, "sphere pixel {c:?}");
    // The capsule is green.
    let s = cam.project(DVec3::new(-1.0, 0.5, 0.5), W, H, &b).unwrap();
    let c = px(&img, s);
    assert!(c[1] as i32 > c[0] as i32 + 40, "capsule pixel {c:?}");
    // The top-left corner is background: light, nearly neutral, and not an object colour.
    let c = img.get_pixel(2, 2).0;
    assert!(c[0] > 200 && c[1] > 200 && c[2] > 200, "background {c:?}");
    // The heatmap cell of highest value (bright yellow-green) shows; the NaN cell does not.
    let h = list.floor_heatmap.as_ref().unwrap();
    let cell = |i: usize, j: usize| {
        let dx = (h.x[1] - h.x[0]) / h.nx as f64;
        let dy = (h.y[1] - h.y[0]) / h.ny as f64;
        DVec3::new(
            h.x[0] + (i as f64 + 0.5) * dx,
            h.y[0] + (j as f64 + 0.5) * dy,
            0.0,
        )
    };
    let hot = px(&img, cam.project(cell(11, 1), W, H, &b).unwrap());
    assert!(hot[1] > 150 && hot[2] < 120, "hot cell {hot:?}");
    // Same bounds (same floor), every cell NaN: the bare floor.
    let mut bare = list.clone();
    let bh = bare.floor_heatmap.as_mut().unwrap();
    bh.values.iter_mut().for_each(|v| *v = f64::NAN);
    let bare_img = r.render(&bare, &cam, W, H).expect("render");
    let nan_px = cam.project(cell(0, 0), W, H, &b).unwrap();
    let (a, z) = (px(&img, nan_px), px(&bare_img, nan_px));
    assert!(
        (0..3).all(|k| a[k].abs_diff(z[k]) <= 2),
        "NaN cell should show the floor: {a:?} vs {z:?}"
    );
}

#[test]
fn translucent_ghost_blends_with_what_is_behind() {
    let Some(mut r) = renderer() else { return };
    let mut list = DrawList::default();
    let wall = PlacedShape {
        pose: Pose::from_translation(DVec3::new(0.0, 1.0, 0.5)),
        shape: Shape::cuboid(2.0, 0.1, 1.0),
    };
    list.push(wall, RED);
    let cam = Camera::look_at(
        DVec3::new(0.0, -3.0, 0.5),
        DVec3::new(0.0, 0.0, 0.5),
        DVec3::Z,
        40.0,
    );
    let b = list.bounds().unwrap();
    let centre = cam.project(DVec3::new(0.0, 0.0, 0.5), W, H, &b).unwrap();
    let plain = r.render(&list, &cam, W, H).unwrap();
    let ghost_shape = PlacedShape {
        pose: Pose::from_translation(DVec3::new(0.0, 0.0, 0.5)),
        shape: Shape::Sphere { radius: 0.25 },
    };
    let mut ghosted = list.clone();
    ghosted.push(ghost_shape, [0.1, 0.3, 1.0, 0.4]);
    let mut solid = list.clone();
    solid.push(ghost_shape, [0.1, 0.3, 1.0, 1.0]);
    let g = px(&r.render(&ghosted, &cam, W, H).unwrap(), centre);
    let s = px(&r.render(&solid, &cam, W, H).unwrap(), centre);
    let p = px(&plain, centre);
    // The ghost's pixel lies strictly between the wall alone and the solid sphere.
    assert!(
        g[0] < p[0] && g[0] > s[0],
        "red: wall {p:?} ghost {g:?} solid {s:?}"
    );
    assert!(
        g[2] > p[2] && g[2] < s[2],
        "blue: wall {p:?} ghost {g:?} solid {s:?}"
    );
}

#[test]
fn the_same_list_renders_identically_twice() {
    let Some(mut r) = renderer() else { return };
    let list = synthetic();
    let (cam, _) = iso(&list);
    let a = r.render(&list, &cam, W, H).unwrap();
    let b = r.render(&list, &cam, W, H).unwrap();
    assert!(a == b, "two renders of the same list differ");
    // A fresh device gives the same image too.
    let Some(mut r2) = renderer() else { return };
    let c = r2.render(&list, &cam, W, H).unwrap();
    assert!(a == c, "a second renderer gives a different image");
}

#[test]
fn synthetic_golden_and_perturbation() {
    let Some(mut r) = golden_renderer() else {
        return;
    };
    let list = synthetic();
    let (cam, _) = iso(&list);
    let img = r.render(&list, &cam, W, H).unwrap();
    if let Err(e) = golden::check_golden("synthetic_iso", &img) {
        panic!("{e}");
    }
    // Moving the box by 0.3 m (same camera) must break the comparison.
    let mut moved = list.clone();
    moved.items[0].shape.pose.translation.x += 0.3;
    let moved_img = r.render(&moved, &cam, W, H).unwrap();
    let golden_img = image::open(golden::golden_dir().join("synthetic_iso.png"))
        .unwrap()
        .to_rgba8();
    let d = golden::compare(&moved_img, &golden_img, GoldenTolerance::default());
    assert!(!d.passed, "moved box still matches the golden: {d:?}");
    // Removing the sphere must break it as well.
    let mut removed = list.clone();
    removed.items.remove(1);
    let d = golden::compare(
        &r.render(&removed, &cam, W, H).unwrap(),
        &golden_img,
        GoldenTolerance::default(),
    );
    assert!(!d.passed, "missing sphere still matches the golden: {d:?}");
}

#[test]
fn presets_and_sizes() {
    let Some(mut r) = renderer() else { return };
    let list = synthetic();
    let b = list.bounds().unwrap();
    for preset in CameraPreset::ALL {
        let cam = preset.camera(&b, 1.0, None);
        let img = r.render(&list, &cam, 200, 200).unwrap();
        save_for_inspection(&format!("synthetic_{preset}"), &img);
        assert_eq!(img.dimensions(), (200, 200));
    }
    // An odd width exercises the padded read-back rows.
    let cam = CameraPreset::Top.camera(&b, 97.0 / 61.0, None);
    let img = r.render(&list, &cam, 97, 61).unwrap();
    assert_eq!(img.dimensions(), (97, 61));
    assert!(matches!(
        r.render(&list, &cam, 0, 10),
        Err(RenderError::InvalidSize { .. })
    ));
    // Bad input is an error naming the item, not a panic.
    let mut bad = list.clone();
    bad.items[2].shape.pose.translation.x = f64::NAN;
    let e = r.render(&bad, &cam, 64, 64).unwrap_err();
    assert!(e.to_string().contains("item 2"), "{e}");
    let mut bad = list.clone();
    bad.floor_heatmap.as_mut().unwrap().values.pop();
    let e = r.render(&bad, &cam, 64, 64).unwrap_err();
    assert!(e.to_string().contains("heatmap"), "{e}");
    // An empty list still draws floor and background.
    let empty = r.render(&DrawList::default(), &cam, 64, 64).unwrap();
    assert_eq!(empty.dimensions(), (64, 64));
}

#[test]
fn no_adapter_message_names_the_packages() {
    let msg = RenderError::NoAdapter("test".into()).to_string();
    assert!(msg.contains("mesa-vulkan-drivers libvulkan1"), "{msg}");
}

/// Every shader file parses and validates (naga, as wgpu would).
#[test]
fn every_wgsl_file_validates() {
    use wgpu::naga;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("shaders/") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
        n += 1;
    }
    assert!(n >= 1, "no .wgsl files in {}", dir.display());
}

#[test]
fn demo_room_renders() {
    let Some(mut r) = renderer() else { return };
    let list = toc_studio::render::demo::demo_list();
    let b = list.bounds().unwrap();
    let cam = CameraPreset::Iso.camera(&b, 16.0 / 9.0, None);
    let img = r.render(&list, &cam, 1280, 720).unwrap();
    save_for_inspection("demo_iso", &img);
    let c = img.get_pixel(2, 2).0;
    assert!(c[0] > 200, "background {c:?}");
}

#[test]
fn pr2_renders_solid_and_ghost() {
    use toc_studio::render::scene::{RobotStyle, add_robot};
    let Some(mut r) = renderer() else { return };
    let model = toc_studio::robot::RobotModel::pr2().unwrap();
    let q = model.default_q();
    let mut poses = Vec::new();
    let mut list = DrawList::default();
    add_robot(
        &mut list,
        &model,
        &q,
        &Pose::IDENTITY,
        RobotStyle::Solid,
        &mut poses,
    );
    add_robot(
        &mut list,
        &model,
        &q,
        &Pose::planar(1.2, 0.6, 0.0, 1.0),
        RobotStyle::GHOST,
        &mut poses,
    );
    let b = list.bounds().unwrap();
    let cam = CameraPreset::Iso.camera(&b, 4.0 / 3.0, None);
    let img = r.render(&list, &cam, 640, 480).unwrap();
    save_for_inspection("pr2_iso", &img);
    let c = px(
        &img,
        cam.project(DVec3::new(0.0, 0.0, 0.2), 640, 480, &b)
            .unwrap(),
    );
    assert!(c[0] < 235, "base pixel {c:?} looks like background");
}
