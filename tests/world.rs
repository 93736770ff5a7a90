//! The world layer: scene files, the person's body frames, the furniture, and collision checks
//! (environment, margin, robot body, robot arm, self-collision). No display or GPU needed.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec2, DVec3};
use toc_studio::geometry::{PlacedShape, Pose, Shape};
use toc_studio::robot::{ArmSide, Pr2ArmIk, RobotModel};
use toc_studio::world::furniture::{self, BED_MATTRESS_TOP, WHEELCHAIR_TABLE_TOP};
use toc_studio::world::{
    BodyFrame, Category, Collider, CollisionWorld, DEFAULT_MARGIN, EnvState, Obstacle,
    PersonInstance, RobotCollision, Scene, SceneError, WorldError, WorldInstance,
};

// ---------------------------------------------------------------------------------------------
// A per-thread allocation counter, to show that the hot paths do not allocate.

struct CountingAlloc;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

// ---------------------------------------------------------------------------------------------
// Helpers.

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scene(name: &str) -> Scene {
    let path = root().join("scenes").join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn instance(s: &Scene, f: impl FnOnce(&mut EnvState)) -> WorldInstance {
    let mut st = s.default_state();
    f(&mut st);
    s.instantiate(&st).expect("instantiate")
}

/// Bed scene with the bed at height `h` (m) and head rest `deg`.
fn bed(h: f64, deg: f64) -> WorldInstance {
    let s = scene("bed_wall.ron");
    instance(&s, |st| {
        st.dofs[0] = h;
        st.dofs[1] = deg.to_radians();
    })
}

fn pos(w: &WorldInstance, f: BodyFrame) -> DVec3 {
    w.person.frame(f).translation
}

fn axis(w: &WorldInstance, f: BodyFrame, a: DVec3) -> DVec3 {
    w.person.frame(f).rotation * a
}

#[track_caller]
fn assert_near(a: DVec3, b: DVec3, tol: f64, what: &str) {
    assert!(
        (a - b).length() <= tol,
        "{what}: {a:.4} vs {b:.4} (off by {:.4} m, tolerance {tol})",
        (a - b).length()
    );
}

fn empty_person() -> PersonInstance {
    PersonInstance {
        frames: Vec::new(),
        parts: Vec::new(),
        body: toc_studio::world::Body::MALE50,
    }
}

fn pr2() -> (RobotModel, RobotCollision) {
    let m = RobotModel::pr2().expect("PR2 loads");
    let rc = RobotCollision::new(&m, &[]).expect("PR2 collision model");
    (m, rc)
}

// ---------------------------------------------------------------------------------------------
// Scene files.

#[test]
fn shipped_scenes_load_with_their_dofs() {
    let s = scene("bed_wall.ron");
    let names: Vec<_> = s.controllable_dofs().into_iter().map(|d| d.name).collect();
    assert_eq!(names, ["bed.height", "bed.headrest"]);
    let d = s.controllable_dofs();
    assert_eq!((d[0].min, d[0].max, d[0].unit), (0.0, 0.25, "m"));
    assert!((d[1].max - 75f64.to_radians()).abs() < 1e-12 && d[1].unit == "rad");
    assert_eq!(s.free_neck_yaw, vec![0.0]);
    assert_eq!(s.robot.base_x, [0.3, 3.0]);
    assert_eq!(s.robot.base_y, [-1.7, 1.7]);
    assert_eq!(s.robot.torso, [0.0, 0.3]);
    assert!(s.robot.urdf.is_none());

    let s = scene("bed_no_wall.ron");
    assert!(s.objects.iter().all(|o| o.name != "wall"));
    assert_eq!(s.controllable_dofs().len(), 2);

    let s = scene("wheelchair.ron");
    assert!(s.controllable_dofs().is_empty());
    assert_eq!(s.robot.base_x, [0.0, 2.5]);
    let deg: Vec<f64> = s.free_neck_yaw.iter().map(|b| b.to_degrees()).collect();
    assert_eq!(deg.len(), 3);
    for (d, want) in deg.iter().zip([-45.0, 0.0, 45.0]) {
        assert!((d - want).abs() < 1e-9);
    }
    assert_eq!(s.posture_kind(), Some("seated"));

    let s = scene("bedroom.ron");
    let kinds: Vec<_> = s.objects.iter().map(|o| o.kind.kind_name()).collect();
    assert_eq!(kinds, ["Wall", "Wall", "Bed", "Nightstand", "Dresser"]);
    assert_eq!(
        s.uncontrollable_objects(),
        vec![("nightstand".to_string(), 2)]
    );
    let d = s.controllable_dofs();
    assert!(
        (d[1].max - 60f64.to_radians()).abs() < 1e-12,
        "user bound on the head rest"
    );
    assert!(
        (d[0].default - 0.1).abs() < 1e-12 && (d[1].default - 20f64.to_radians()).abs() < 1e-12
    );
}

#[test]
fn load_save_load_is_identical() {
    let dir = tempfile::tempdir().expect("temp dir");
    for name in [
        "bed_wall.ron",
        "bed_no_wall.ron",
        "wheelchair.ron",
        "bedroom.ron",
    ] {
        let a = scene(name);
        let path = dir.path().join(name);
        a.save(&path).expect("save");
        let b = Scene::load(&path).expect("reload");
        assert_eq!(a, b, "{name}");
        // Saving again writes the same text (stable output), and leaves no temporary file.
        let text = std::fs::read_to_string(&path).unwrap();
        b.save(&path).unwrap();
        assert_eq!(text, std::fs::read_to_string(&path).unwrap());
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".ron"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn awkward_angles_survive_the_degree_round_trip() {
    let mut s = scene("wheelchair.ron");
    s.free_neck_yaw = vec![-0.7, 0.123456789, 1e-9, 0.785];
    s.person.neck_yaw_deg = [-89.0, 89.0];
    s.objects[0].pose.yaw_deg = 12.345678901;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.ron");
    s.save(&path).unwrap();
    let back = Scene::load(&path).unwrap();
    assert_eq!(back, s);
}

#[test]
fn save_refuses_an_invalid_scene_and_keeps_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    let good = scene("bed_wall.ron");
    good.save(&path).unwrap();
    let mut bad = good.clone();
    if let toc_studio::world::ObjectKind::Bed { headrest_deg, .. } = &mut bad.objects[1].kind {
        *headrest_deg = 80.0;
    }
    let e = bad.save(&path).unwrap_err().to_string();
    assert!(e.contains("headrest_deg = 80 is outside 0…75"), "{e}");
    assert_eq!(Scene::load(&path).unwrap(), good);
}

#[test]
fn defaults_and_implicit_some_make_short_scenes_readable() {
    let text = r#"(
        version: 1,
        room: (floor_x: (0.0, 2.0), floor_y: (-1.0, 1.0)),
        objects: [(name: "chair", kind: Wheelchair(), pose: (x: 0.0, y: 0.0))],
        person: (on: "chair"),
        robot: (urdf: "robot.urdf", base_x: (0.0, 2.0), base_y: (-1.0, 1.0), torso: (0.0, 0.3)),
    )"#;
    let s = Scene::from_ron_str(text, "short.ron").expect("parses");
    assert_eq!(s.robot.urdf.as_deref(), Some("robot.urdf"));
    assert_eq!(s.free_neck_yaw, vec![0.0]);
    assert_eq!(s.person.neck_yaw_deg, [-45.0, 45.0]);
    assert!(matches!(
        s.objects[0].kind,
        toc_studio::world::ObjectKind::Wheelchair {
            overlap_table: true
        }
    ));
    assert_eq!(
        s.urdf_path(Path::new("/data/scenes/short.ron")),
        Some(PathBuf::from("/data/scenes/robot.urdf"))
    );
}

// One test per bad file in tests/data/bad_scenes/: each is reference_valid.ron with one mistake.

fn bad(name: &str) -> String {
    let path = root().join("tests/data/bad_scenes").join(name);
    match Scene::load(&path) {
        Ok(_) => panic!("{name} loaded but should not"),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains(&path.display().to_string()),
                "names the file: {msg}"
            );
            msg
        }
    }
}

#[track_caller]
fn has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "expected {p:?} in: {msg}");
    }
}

#[test]
fn bad_scene_reference_is_valid() {
    Scene::load(&root().join("tests/data/bad_scenes/reference_valid.ron")).expect("valid");
}

#[test]
fn bad_scene_malformed_reports_line_and_column() {
    let path = root().join("tests/data/bad_scenes/malformed.ron");
    let Err(SceneError::Parse { line, column, .. }) = Scene::load(&path) else {
        panic!("expected a parse error");
    };
    // `pose: (x: 0.3 y: 0.8, …)`: the missing comma is on line 15, before `y` at column 27.
    assert_eq!((line, column), (15, 27));
    has(&bad("malformed.ron"), &["malformed.ron:15:27"]);
}

#[test]
fn bad_scene_unknown_kind() {
    has(
        &bad("unknown_kind.ron"),
        &["unknown_kind.ron:14:19", "Sofa", "Nightstand"],
    );
}

#[test]
fn bad_scene_negative_size() {
    has(
        &bad("negative_size.ron"),
        &["objects[1] \"nightstand\": size[0] = -0.45 must be greater than 0"],
    );
}

#[test]
fn bad_scene_zero_size() {
    has(
        &bad("zero_size.ron"),
        &["objects[1] \"nightstand\": size[2] = 0 must be greater than 0"],
    );
}

#[test]
fn bad_scene_nan() {
    has(
        &bad("nan_pose.ron"),
        &["objects[1] \"nightstand\": pose.x = NaN must be a finite number"],
    );
}

#[test]
fn bad_scene_headrest_out_of_range() {
    has(
        &bad("headrest_out_of_range.ron"),
        &["objects[0] \"bed\": headrest_deg = 90 is outside 0…75"],
    );
}

#[test]
fn bad_scene_bed_height_out_of_range() {
    has(
        &bad("height_out_of_range.ron"),
        &["objects[0] \"bed\": height = 0.3 is outside 0…0.25"],
    );
}

#[test]
fn bad_scene_preference_bounds_out_of_range() {
    has(
        &bad("bounds_out_of_range.ron"),
        &[
            "objects[0] \"bed\": control.headrest_deg = Range(0, 80) is outside the physical range 0…75",
        ],
    );
}

#[test]
fn bad_scene_missing_urdf() {
    has(
        &bad("missing_urdf.ron"),
        &["robot.urdf = \"robots/no_such_robot.urdf\": no such file"],
    );
}

#[test]
fn bad_scene_unknown_version() {
    let path = root().join("tests/data/bad_scenes/unknown_version.ron");
    assert!(matches!(
        Scene::load(&path),
        Err(SceneError::Version { found: 2, .. })
    ));
    has(
        &bad("unknown_version.ron"),
        &["version = 2 is not supported", "version 1"],
    );
}

#[test]
fn bad_scene_unknown_field() {
    has(&bad("unknown_field.ron"), &["unknown_field.ron:15:", "yaw"]);
}

#[test]
fn bad_scene_person_on_missing_object() {
    has(
        &bad("person_on_missing.ron"),
        &[
            "person.on = \"sofa\": no object has that name",
            "bed, nightstand",
        ],
    );
}

#[test]
fn bad_scene_person_on_nightstand() {
    has(
        &bad("person_on_nightstand.ron"),
        &[
            "person.on = \"nightstand\"",
            "is a Nightstand",
            "Bed or sits in a Wheelchair",
        ],
    );
}

#[test]
fn bad_scene_controllable_nightstand() {
    has(
        &bad("controllable_nightstand.ron"),
        &[
            "objects[1] \"nightstand\": control = Controllable, but a Nightstand has no controllable DoF",
        ],
    );
}

#[test]
fn bad_scene_duplicate_name() {
    has(
        &bad("duplicate_name.ron"),
        &["objects[1] \"bed\": name is used by another object"],
    );
}

#[test]
fn bad_scene_neck_sample_out_of_range() {
    has(
        &bad("neck_sample_out_of_range.ron"),
        &[
            "free_neck_yaw_deg[1] = 60",
            "outside person.neck_yaw_deg -45…45",
        ],
    );
}

#[test]
fn bad_scene_torso_out_of_range() {
    has(
        &bad("torso_out_of_range.ron"),
        &["robot.torso = (0, 0.5) is outside the PR2's torso range 0…0.33"],
    );
}

#[test]
fn bad_scene_inverted_bounds() {
    has(
        &bad("inverted_bounds.ron"),
        &["robot.base_y = (1.7, -1.7): the minimum must be at most the maximum"],
    );
}

#[test]
fn bad_states_are_refused() {
    let s = scene("bed_wall.ron");
    let mut st = s.default_state();
    st.dofs.pop();
    let e = s.instantiate(&st).unwrap_err();
    assert!(matches!(e, WorldError::State(_)));
    has(
        &e.to_string(),
        &["expected 2 DoF values (bed.height, bed.headrest), got 1"],
    );
    let mut st = s.default_state();
    st.dofs[1] = f64::NAN;
    has(
        &s.instantiate(&st).unwrap_err().to_string(),
        &["bed.headrest = NaN rad"],
    );
    let mut st = s.default_state();
    st.dofs[0] = 0.3;
    has(
        &s.instantiate(&st).unwrap_err().to_string(),
        &["bed.height = 0.3 m is outside"],
    );
    let mut st = s.default_state();
    st.neck_yaw = 2.0;
    has(
        &s.instantiate(&st).unwrap_err().to_string(),
        &["neck_yaw = 2 rad"],
    );
    let b = scene("bedroom.ron");
    let e = b.instantiate_variant(&b.default_state(), &[2]).unwrap_err();
    has(
        &e.to_string(),
        &["\"nightstand\": variant 2 does not exist"],
    );
}

#[test]
fn body_frame_names_round_trip() {
    assert_eq!(BodyFrame::ALL.len(), 24);
    for f in BodyFrame::ALL {
        assert_eq!(f.name().parse::<BodyFrame>(), Ok(f));
        assert_eq!(f.to_string(), f.name());
    }
    assert!("left_ear".parse::<BodyFrame>().is_err());
    assert_eq!("left_knee".parse::<BodyFrame>(), Ok(BodyFrame::LeftKnee));
}

// ---------------------------------------------------------------------------------------------
// The person's body frames.

#[test]
fn flat_bed_frames_match_the_reference_model() {
    let w = bed(0.0, 0.0);
    let tol = 0.005;
    assert_near(
        pos(&w, BodyFrame::Head),
        DVec3::new(0.345, 0.0, 0.645),
        tol,
        "head",
    );
    for (f, y) in [
        (BodyFrame::LeftUpperArm, 0.175),
        (BodyFrame::RightUpperArm, -0.175),
    ] {
        assert_near(pos(&w, f), DVec3::new(0.592, y, 0.63), tol, f.name());
    }
    for (f, y) in [
        (BodyFrame::LeftThigh, 0.086),
        (BodyFrame::RightThigh, -0.086),
    ] {
        assert_near(pos(&w, f), DVec3::new(1.049, y, 0.63), tol, f.name());
    }
    for (f, y) in [(BodyFrame::LeftKnee, 0.086), (BodyFrame::RightKnee, -0.086)] {
        assert_near(pos(&w, f), DVec3::new(1.476, y, 0.614), tol, f.name());
    }
    // Head frame: x out of the face (up), y to the person's left (+y), z to the crown (-x).
    assert_near(
        axis(&w, BodyFrame::Head, DVec3::X),
        DVec3::Z,
        1e-9,
        "head x",
    );
    assert_near(
        axis(&w, BodyFrame::Head, DVec3::Y),
        DVec3::Y,
        1e-9,
        "head y",
    );
    assert_near(
        axis(&w, BodyFrame::Head, DVec3::Z),
        -DVec3::X,
        1e-9,
        "head z",
    );
    // Limb frames: x toward the distal end, y anterior (up when supine).
    let ua = axis(&w, BodyFrame::LeftUpperArm, DVec3::X);
    assert!(ua.x > 0.95, "upper arm runs toward the feet: {ua}");
    assert_near(
        axis(&w, BodyFrame::LeftThigh, DVec3::Y),
        DVec3::Z,
        0.05,
        "thigh anterior",
    );
    // The knee frame's -x runs down the shin toward the foot.
    let foot_dir = (pos(&w, BodyFrame::LeftFoot) - pos(&w, BodyFrame::LeftKnee)).normalize();
    assert!(axis(&w, BodyFrame::LeftKnee, -DVec3::X).dot(foot_dir) > 0.999);
    // The mouth is in front of and below the head centre.
    let m = w
        .person
        .frame(BodyFrame::Head)
        .inverse()
        .transform_point(pos(&w, BodyFrame::Mouth));
    assert!(m.x > 0.08 && m.z < -0.05, "{m}");
}

#[test]
fn every_frame_is_a_proper_rotation_and_finite() {
    for w in [
        bed(0.1, 33.0),
        bed(0.25, 75.0),
        instance(&scene("wheelchair.ron"), |_| {}),
    ] {
        assert_eq!(w.person.frames.len(), BodyFrame::ALL.len());
        for (i, (f, p)) in w.person.frames.iter().enumerate() {
            assert_eq!(*f, BodyFrame::ALL[i]);
            assert!(p.is_finite());
            assert!((p.rotation.length() - 1.0).abs() < 1e-9);
            let x = p.rotation * DVec3::X;
            let y = p.rotation * DVec3::Y;
            let z = p.rotation * DVec3::Z;
            assert!((x.cross(y) - z).length() < 1e-9, "{f} is right-handed");
        }
        for (_, part) in &w.person.parts {
            assert!(part.shape.is_valid() && part.pose.is_finite());
        }
    }
}

#[test]
fn raised_head_rest_puts_the_head_where_the_reference_model_does() {
    // The authors' head positions at head-rest 45° and 75° (bed height 0).
    assert_near(
        pos(&bed(0.0, 45.0), BodyFrame::Head),
        DVec3::new(0.543, 0.0, 1.067),
        0.01,
        "45°",
    );
    assert_near(
        pos(&bed(0.0, 75.0), BodyFrame::Head),
        DVec3::new(0.834, 0.0, 1.152),
        0.01,
        "75°",
    );
}

#[test]
fn raising_the_bed_lifts_head_mouth_and_knees_by_the_lift() {
    for deg in [0.0, 30.0, 60.0] {
        let low = bed(0.0, deg);
        let high = bed(0.2, deg);
        for f in [
            BodyFrame::Head,
            BodyFrame::Mouth,
            BodyFrame::LeftKnee,
            BodyFrame::RightKnee,
        ] {
            let d = pos(&high, f) - pos(&low, f);
            assert_near(d, DVec3::new(0.0, 0.0, 0.2), 1e-12, f.name());
            let a = low.person.frame(f).angle_to(&high.person.frame(f));
            assert!(a < 1e-9, "{f} keeps its orientation");
        }
    }
}

#[test]
fn raising_the_head_rest_lifts_the_head_and_turns_the_face_toward_the_feet() {
    let mut last_head_z = f64::NEG_INFINITY;
    let mut last_head_x = f64::NEG_INFINITY;
    let mut last_face_pitch = f64::NEG_INFINITY;
    let flat = bed(0.0, 0.0);
    let knee0 = pos(&bed(0.0, 0.0), BodyFrame::LeftKnee);
    for deg in [0.0, 10.0, 20.0, 30.0, 40.0, 45.0, 50.0, 60.0, 70.0, 75.0] {
        let w = bed(0.0, deg);
        let head = pos(&w, BodyFrame::Head);
        let mouth = pos(&w, BodyFrame::Mouth);
        let face = axis(&w, BodyFrame::Head, DVec3::X);
        // The head rises (the fitted model levels off within 2 mm near 75°) and moves
        // toward the feet.
        assert!(head.z > last_head_z - 0.002, "head rises at {deg}°");
        assert!(
            head.x > last_head_x - 1e-12,
            "head moves toward the feet at {deg}°"
        );
        // The face turns from straight up toward the feet (its pitch from vertical grows).
        let pitch = face.x.atan2(face.z);
        assert!(
            pitch > last_face_pitch - 1e-12,
            "face turns toward the feet at {deg}°"
        );
        // The mouth rides on the head: same point of the head frame, higher than lying flat
        // (near upright the chin drops toward the chest, so it need not rise monotonically).
        let in_head = w
            .person
            .frame(BodyFrame::Head)
            .inverse()
            .transform_point(mouth);
        assert_near(
            in_head,
            DVec3::from_array(toc_studio::world::person::MOUTH_IN_HEAD),
            1e-9,
            "mouth",
        );
        if deg > 0.0 {
            assert!(
                mouth.z > pos(&flat, BodyFrame::Mouth).z,
                "mouth higher than flat at {deg}°"
            );
        }
        assert!(
            head.y.abs() < 1e-12 && face.y.abs() < 1e-12,
            "stays in the mid-plane"
        );
        // The legs lie on the fixed leg rests: the knees do not move.
        assert_near(pos(&w, BodyFrame::LeftKnee), knee0, 1e-12, "knee");
        (last_head_z, last_head_x, last_face_pitch) = (head.z, head.x, pitch);
    }
    // Between the fitted angles the head still follows the head rest: at 30° it is at least
    // as high as the head rest's own head end would lift a point 0.41 m from the hinge.
    let w = bed(0.0, 30.0);
    let hinge = DVec3::new(0.755, 0.0, 0.53);
    let rigid = hinge + DQuat::from_rotation_y(30f64.to_radians()) * DVec3::new(-0.41, 0.0, 0.115);
    assert!(pos(&w, BodyFrame::Head).z >= rigid.z - 0.02);
}

#[test]
fn wheelchair_frames_match_the_reference_model() {
    let w = instance(&scene("wheelchair.ron"), |_| {});
    let tol = 0.01;
    assert_near(
        pos(&w, BodyFrame::Head),
        DVec3::new(0.446, 0.0, 1.349),
        tol,
        "head",
    );
    let face = axis(&w, BodyFrame::Head, DVec3::X);
    assert_near(face, DVec3::new(0.955, 0.0, -0.296), 0.02, "face direction");
    for (f, y) in [
        (BodyFrame::LeftUpperArm, 0.175),
        (BodyFrame::RightUpperArm, -0.175),
    ] {
        assert_near(pos(&w, f), DVec3::new(0.346, y, 1.155), tol, f.name());
    }
    for (f, y) in [
        (BodyFrame::LeftThigh, 0.086),
        (BodyFrame::RightThigh, -0.086),
    ] {
        assert_near(pos(&w, f), DVec3::new(0.506, y, 0.744), tol, f.name());
    }
    for (f, y) in [(BodyFrame::LeftKnee, 0.086), (BodyFrame::RightKnee, -0.086)] {
        assert_near(pos(&w, f), DVec3::new(0.93, y, 0.698), tol, f.name());
    }
    // Seated: the knee frame's x points up the shin, y forward; the foot points forward.
    assert!(axis(&w, BodyFrame::LeftKnee, DVec3::X).z > 0.95);
    assert!(axis(&w, BodyFrame::LeftKnee, DVec3::Y).x > 0.95);
    assert!(axis(&w, BodyFrame::LeftFoot, DVec3::X).x > 0.95);
    // Upper arms reach forward and down to the table; their anterior y faces forward and up.
    let ua = axis(&w, BodyFrame::LeftUpperArm, DVec3::X);
    assert!(ua.z < -0.6 && ua.x > 0.6, "{ua}");
    let ant = axis(&w, BodyFrame::LeftUpperArm, DVec3::Y);
    assert!(ant.x > 0.6 && ant.z > 0.6, "{ant}");
}

#[test]
fn forearms_rest_on_the_overlap_table() {
    let w = instance(&scene("wheelchair.ron"), |_| {});
    for (f, hand) in [
        (BodyFrame::LeftForearm, BodyFrame::LeftHand),
        (BodyFrame::RightForearm, BodyFrame::RightHand),
    ] {
        let elbow = pos(&w, f);
        let wrist = pos(&w, hand);
        // Horizontal, pointing forward, its underside (radius 0.035) on the table top.
        assert!((wrist.z - elbow.z).abs() < 0.01, "{f} is level");
        assert!(axis(&w, f, DVec3::X).x > 0.98, "{f} points forward");
        assert!(
            (wrist.z - 0.035 - WHEELCHAIR_TABLE_TOP).abs() < 0.005,
            "{f} rests on the table"
        );
        // The wrist is over the table (x 0.56…1.02, |y| ≤ 0.34).
        assert!(wrist.x > 0.56 && wrist.x < 1.02 && wrist.y.abs() < 0.34);
    }
}

#[test]
fn neck_yaw_turns_the_head_about_the_torso_axis_on_the_bed() {
    let s = scene("bed_wall.ron");
    let w0 = instance(&s, |_| {});
    let w = instance(&s, |st| st.neck_yaw = 45f64.to_radians());
    let face = axis(&w, BodyFrame::Head, DVec3::X);
    // Flat on the back the torso axis is -x: the face turns from up toward the person's left.
    assert_near(
        face,
        DVec3::new(0.0, 0.5f64.sqrt(), 0.5f64.sqrt()),
        1e-9,
        "face",
    );
    assert!(
        axis(&w, BodyFrame::Head, DVec3::Z).dot(-DVec3::X) > 0.999,
        "crown still toward the wall"
    );
    // The head turns about the neck: its centre moves by its small offset only.
    assert!((pos(&w, BodyFrame::Head) - pos(&w0, BodyFrame::Head)).length() < 0.015);
    // The mouth swings toward the left; the neck and the body do not move.
    assert!(pos(&w, BodyFrame::Mouth).y > 0.05);
    assert_eq!(
        w.person.frame(BodyFrame::Neck),
        w0.person.frame(BodyFrame::Neck)
    );
    assert_eq!(
        w.person.frame(BodyFrame::LeftKnee),
        w0.person.frame(BodyFrame::LeftKnee)
    );
}

#[test]
fn neck_yaw_turns_the_head_about_the_vertical_in_the_wheelchair() {
    let s = scene("wheelchair.ron");
    let w0 = instance(&s, |_| {});
    let face0 = axis(&w0, BodyFrame::Head, DVec3::X);
    for deg in [-45.0f64, 45.0] {
        let w = instance(&s, |st| st.neck_yaw = deg.to_radians());
        let face = axis(&w, BodyFrame::Head, DVec3::X);
        let want = DQuat::from_rotation_z(deg.to_radians()) * face0;
        assert_near(face, want, 1e-9, "face turns about +z");
        assert!((face.z - face0.z).abs() < 1e-12, "the head keeps its pitch");
        assert!(
            face.y.signum() == deg.signum(),
            "positive yaw looks to the person's left"
        );
    }
}

#[test]
fn person_offset_shifts_the_whole_body_in_the_support_frame() {
    // A bed turned by 90°: an offset along the bed moves the body along world +y.
    let mut s = scene("bed_no_wall.ron");
    s.objects[0].pose.yaw_deg = 90.0;
    s.person.offset_x = [-0.1, 0.1];
    s.person.offset_y = [-0.1, 0.1];
    let st = s.default_state();
    let w0 = s.instantiate(&st).unwrap();
    let mut st1 = st.clone();
    st1.person_offset = DVec2::new(0.05, -0.02);
    let w1 = s.instantiate(&st1).unwrap();
    let shift = DVec3::new(0.02, 0.05, 0.0);
    for f in BodyFrame::ALL {
        assert_near(pos(&w1, f) - pos(&w0, f), shift, 1e-12, f.name());
    }
    for ((_, a), (_, b)) in w0.person.parts.iter().zip(&w1.person.parts) {
        assert_near(
            b.pose.translation - a.pose.translation,
            shift,
            1e-12,
            "part",
        );
    }
}

#[test]
fn the_person_lies_on_the_mattress_not_inside_the_frame() {
    for h in [0.0, 0.12, 0.25] {
        for deg in [0.0, 20.0, 45.0, 60.0, 75.0] {
            let w = bed(h, deg);
            // Base, platform, headboard, footboard (the first four bed parts) vs every body part.
            let frame = furniture::bed_parts(h, deg.to_radians());
            let only_frame = WorldInstance {
                obstacles: vec![Obstacle {
                    name: "frame".into(),
                    category: Category::Bed,
                    parts: frame[..4].to_vec(),
                    mesh: None,
                }],
                person: empty_person(),
            };
            let cw = CollisionWorld::new(&only_frame, 0.0);
            for (f, p) in &w.person.parts {
                assert!(
                    !cw.intersects(&Collider::new(&p.shape), &p.pose),
                    "{f} inside the bed frame at h {h} head rest {deg}°"
                );
            }
        }
    }
    // Flat: the lowest body points rest on the mattress (sinking at most a few centimetres).
    let w = bed(0.0, 0.0);
    for f in [
        BodyFrame::Hips,
        BodyFrame::LeftThigh,
        BodyFrame::LeftUpperArm,
    ] {
        let low = w
            .person
            .parts
            .iter()
            .filter(|(g, _)| *g == f)
            .map(|(_, p)| lowest_point(p))
            .fold(f64::INFINITY, f64::min);
        assert!((low - BED_MATTRESS_TOP).abs() < 0.06, "{f} bottom at {low}");
    }
}

fn lowest_point(p: &PlacedShape) -> f64 {
    let m = glam::DMat3::from_quat(p.pose.rotation);
    let c = p.pose.translation.z;
    match p.shape {
        Shape::Sphere { radius } => c - radius,
        Shape::Capsule {
            radius,
            half_height,
        } => c - (m.z_axis.z * half_height).abs() - radius,
        Shape::Cuboid { half_extents } | Shape::Hull { half_extents, .. } => {
            c - (m.x_axis.z.abs() * half_extents.x
                + m.y_axis.z.abs() * half_extents.y
                + m.z_axis.z.abs() * half_extents.z)
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => c - (m.z_axis.z * half_height).abs() - radius * (1.0 - m.z_axis.z.powi(2)).sqrt(),
    }
}

// ---------------------------------------------------------------------------------------------
// Environment collision with primitive probes.

#[test]
fn a_link_through_the_mattress_collides_and_one_above_it_does_not() {
    let w = bed(0.0, 0.0);
    // A forearm-like capsule across the side of the mattress, beside the shins (x = 1.7).
    let link = Collider::new(&Shape::Capsule {
        radius: 0.05,
        half_height: 0.2,
    });
    let across = |z: f64| Pose::new(DVec3::new(1.7, -0.45, z), DQuat::from_rotation_x(FRAC_PI_2));
    for margin in [0.0, DEFAULT_MARGIN] {
        let cw = CollisionWorld::new(&w, margin);
        assert!(
            cw.intersects(&link, &across(0.45)),
            "through the mattress, margin {margin}"
        );
        assert!(
            !cw.intersects(&link, &across(0.75)),
            "well above it, margin {margin}"
        );
    }
    // 2 cm above the mattress top: clear without a margin, a collision with the 3 cm margin.
    let near = across(BED_MATTRESS_TOP + 0.05 + 0.02);
    assert!(!CollisionWorld::new(&w, 0.0).intersects(&link, &near));
    let hit = CollisionWorld::new(&w, DEFAULT_MARGIN)
        .hit(&link, &near)
        .expect("margin hit");
    assert_eq!(
        (hit.name.as_str(), hit.category),
        ("bed", Some(Category::Bed))
    );
}

#[test]
fn the_overlap_table_blocks_the_thighs_from_above_but_face_knees_and_forearms_are_open() {
    let s = scene("wheelchair.ron");
    let w = instance(&s, |_| {});
    let cw = CollisionWorld::new(&w, DEFAULT_MARGIN);
    let tool = Collider::new(&Shape::Sphere { radius: 0.03 });
    let at = |f: BodyFrame, p: [f64; 3]| w.person.frame(f).transform_point(DVec3::from_array(p));
    let rod = Collider::new(&Shape::Capsule {
        radius: 0.03,
        half_height: 0.15,
    });
    let mut no_table = s.clone();
    no_table.objects[0].kind = toc_studio::world::ObjectKind::Wheelchair {
        overlap_table: false,
    };
    let open = CollisionWorld::new(&instance(&no_table, |_| {}), DEFAULT_MARGIN);
    for thigh in [BodyFrame::LeftThigh, BodyFrame::RightThigh] {
        // The leg-cleaning goal above the thigh lies in the table, even without a margin.
        let goal = at(thigh, [0.24, 0.2, 0.0]);
        let hit = CollisionWorld::new(&w, 0.0).hit(&tool, &Pose::from_translation(goal));
        assert_eq!(
            hit.map(|h| h.name).as_deref(),
            Some("wheelchair"),
            "{thigh} goal"
        );
        assert!(
            !open.sphere_intersects(goal, 0.03),
            "without the table the goal is free"
        );
        // A gripper-sized rod coming straight down, stopping 3 cm above the thigh surface,
        // passes through the table; without the table it is free.
        let surface = at(thigh, [0.24, 0.08, 0.0]);
        let rod_pose =
            Pose::from_translation(surface + DVec3::new(0.0, 0.0, 0.03 + 0.03 + 0.03 + 0.15));
        assert_eq!(
            cw.hit(&rod, &rod_pose).map(|h| h.name).as_deref(),
            Some("wheelchair")
        );
        assert!(
            !open.intersects(&rod, &rod_pose),
            "without the table the thigh is open"
        );
    }
    // Goal points of the face, knee and forearm tasks are free, and so are the approaches.
    let goals = [
        at(BodyFrame::Head, [0.15, 0.0, -0.065]), // wiping the mouth
        at(BodyFrame::Head, [0.33, 0.0, -0.065]), // feeding, farthest
        at(BodyFrame::LeftKnee, [0.0, 0.15, 0.0]), // scratching the knee, in front
        at(BodyFrame::LeftKnee, [-0.17, 0.11, 0.0]), // down the shin
        at(BodyFrame::LeftForearm, [0.23, 0.11, 0.0]), // on the forearm, from above
        at(BodyFrame::RightForearm, [0.23, 0.11, 0.0]),
    ];
    for g in goals {
        // The tool tip itself (1 cm) is free with the margin.
        assert!(!cw.sphere_intersects(g, 0.01), "goal {g:.3} is free");
    }
    // Straight down onto the forearm, the rod above the goal is free.
    let fa = at(BodyFrame::LeftForearm, [0.23, 0.11, 0.0]);
    assert!(!cw.intersects(
        &rod,
        &Pose::from_translation(fa + DVec3::new(0.0, 0.0, 0.16))
    ));
    // Horizontally from the front to the knee goal.
    let kn = at(BodyFrame::LeftKnee, [0.0, 0.15, 0.0]);
    let from_front = Pose::new(
        kn + DVec3::new(0.17, 0.0, 0.0),
        DQuat::from_rotation_y(FRAC_PI_2),
    );
    assert!(!cw.intersects(&rod, &from_front));
    assert!(!cw.intersects(&tool, &Pose::from_translation(kn)));
}

#[test]
fn part_margins_keep_the_head_at_its_true_size() {
    let w = bed(0.0, 0.0);
    let head = w.person.frame(BodyFrame::Head);
    // A point 2 cm in front of the face (head capsule radius 0.0975).
    let probe = Collider::new(&Shape::Sphere { radius: 0.001 });
    let near_face = Pose::from_translation(head.transform_point(DVec3::new(0.1175, 0.0, 0.0)));
    assert!(CollisionWorld::new(&w, DEFAULT_MARGIN).intersects(&probe, &near_face));
    let true_head = CollisionWorld::with_part_margins(&w, DEFAULT_MARGIN, &|f| {
        if f == BodyFrame::Head {
            0.0
        } else {
            DEFAULT_MARGIN
        }
    });
    assert!(!true_head.intersects(&probe, &near_face));
    // Other parts keep the margin: 2 cm above the thigh is still a collision.
    let thigh = w.person.frame(BodyFrame::LeftThigh);
    let above = Pose::from_translation(thigh.transform_point(DVec3::new(0.2, 0.1, 0.0)));
    assert!(true_head.intersects(&probe, &above));
}

#[test]
fn hit_names_the_obstacle_or_the_person() {
    let w = instance(&scene("bedroom.ron"), |_| {});
    let cw = CollisionWorld::new(&w, 0.0);
    let probe = Collider::new(&Shape::Sphere { radius: 0.05 });
    let hit = cw
        .hit(
            &probe,
            &Pose::from_translation(DVec3::new(0.25, -0.35, 0.3)),
        )
        .unwrap();
    assert_eq!(
        (hit.name.as_str(), hit.category),
        ("nightstand", Some(Category::Furniture))
    );
    let head = w.person.frame(BodyFrame::Head).translation;
    let hit = cw.hit(&probe, &Pose::from_translation(head)).unwrap();
    assert_eq!(hit.name, "person");
    // Messages name the object or the body part, not "the world".
    let at = |p: DVec3| {
        cw.first_hit(&probe, &Pose::from_translation(p))
            .map(|i| cw.item_label(i))
    };
    assert_eq!(
        at(DVec3::new(0.25, -0.35, 0.3)).as_deref(),
        Some("the nightstand")
    );
    assert_eq!(at(head).as_deref(), Some("the person's head"));
    // Middle of the left forearm capsule (it runs along the frame's x).
    let forearm = w.person.frame(BodyFrame::LeftForearm);
    let mid = forearm.transform_point(DVec3::new(0.12, 0.0, 0.0));
    let small = Collider::new(&Shape::Sphere { radius: 0.005 });
    let label = cw
        .first_hit(&small, &Pose::from_translation(mid))
        .map(|i| cw.item_label(i));
    assert_eq!(label.as_deref(), Some("the person's left forearm"));
    assert!(
        cw.hit(&probe, &Pose::from_translation(DVec3::new(3.0, -1.0, 1.5)))
            .is_none()
    );
}

// ---------------------------------------------------------------------------------------------
// The robot.

#[test]
fn base_overlapping_the_nightstand_collides_and_a_clear_base_does_not() {
    let (_, rc) = pr2();
    let s = scene("bedroom.ron");
    let w = instance(&s, |_| {});
    // Nightstand: x 0.025…0.475, y -0.575…-0.125. The base footprint is ±0.334.
    let cw = CollisionWorld::new(&w, DEFAULT_MARGIN);
    let overlapping = Pose::planar(0.6, -0.8, 0.0, 0.0);
    assert!(rc.body_collides(&cw, &overlapping, 0.1));
    assert_eq!(rc.body_hit(&cw, &overlapping, 0.1), Some("base_footprint"));
    assert_eq!(
        rc.body_hit_detail(&cw, &overlapping, 0.1),
        Some(("base_footprint".to_string(), "the nightstand".to_string()))
    );
    let clear = Pose::planar(0.8, -1.0, 0.0, 0.0);
    assert!(!rc.body_collides(&cw, &clear, 0.1));
    // 2 cm gap in y: clear without a margin, a collision with the default 3 cm margin.
    let near_miss = Pose::planar(0.6, -0.575 - 0.02 - 0.334, 0.0, 0.0);
    assert!(!rc.body_collides(&CollisionWorld::new(&w, 0.0), &near_miss, 0.1));
    assert!(rc.body_collides(&cw, &near_miss, 0.1));
    // The nightstand may also stand by the foot of the bed (its uncontrollable variant 1):
    // then the overlapping base is clear, and a base by the foot is not.
    let moved = s.instantiate_variant(&s.default_state(), &[1]).unwrap();
    let cw_moved = CollisionWorld::new(&moved, DEFAULT_MARGIN);
    assert!(!rc.body_collides(&cw_moved, &overlapping, 0.1));
    assert!(rc.body_collides(&cw_moved, &Pose::planar(2.45, -0.8, 0.0, 0.0), 0.1));
}

#[test]
fn base_beside_the_bed_touches_it_only_within_the_margin() {
    let (_, rc) = pr2();
    let w = bed(0.0, 0.0);
    // The bed's base reaches y = -0.491; the robot's footprint half width is 0.334.
    let at = |gap: f64| Pose::planar(1.2, -0.491 - 0.334 - gap, 0.0, 0.0);
    let cw0 = CollisionWorld::new(&w, 0.0);
    let cw = CollisionWorld::new(&w, DEFAULT_MARGIN);
    assert!(rc.body_collides(&cw0, &at(-0.01), 0.0), "1 cm overlap");
    assert!(
        !rc.body_collides(&cw0, &at(0.02), 0.0),
        "2 cm gap, no margin"
    );
    assert!(
        rc.body_collides(&cw, &at(0.02), 0.0),
        "2 cm gap, 3 cm margin"
    );
    assert!(!rc.body_collides(&cw, &at(0.05), 0.3), "5 cm gap");
}

/// Tool pointing straight down at `(x, y, z)` in the world, from a base at `base`.
fn ik_down(m: &RobotModel, base: &Pose, at: DVec3, torso: f64) -> Vec<[f64; 7]> {
    let ik = Pr2ArmIk::new(m, ArmSide::Left).expect("IK");
    let base_link = base.mul_pose(&Pose::from_translation(DVec3::new(0.0, 0.0, 0.051)));
    let target = base_link
        .inverse()
        .mul_pose(&Pose::new(at, DQuat::from_rotation_y(FRAC_PI_2)));
    let mut out = Vec::new();
    ik.solve(&target, torso, 0.05, &mut out);
    out
}

#[test]
fn arm_through_the_mattress_collides_arm_above_it_does_not_and_the_margin_catches_near_misses() {
    let (m, rc) = pr2();
    let w = bed(0.0, 0.0);
    let cw = CollisionWorld::new(&w, DEFAULT_MARGIN);
    let cw0 = CollisionWorld::new(&w, 0.0);
    // Robot beside the bed, left arm toward it; tool pointing down over the mattress beside
    // the shins.
    let base = Pose::planar(1.7, -0.88, 0.0, 0.0);
    assert!(!rc.body_collides(&cw, &base, 0.3));
    let inside = ik_down(&m, &base, DVec3::new(1.7, -0.30, 0.45), 0.3);
    assert!(!inside.is_empty(), "IK reaches into the mattress");
    let nothing = CollisionWorld::new(
        &WorldInstance {
            obstacles: Vec::new(),
            person: empty_person(),
        },
        0.0,
    );
    let mut world_hits = 0;
    for q in &inside {
        assert!(
            rc.arm_collides(&cw0, &base, 0.3, q),
            "through the mattress: {q:?}"
        );
        // Solutions free of self-collision hit the world (the mattress).
        if !rc.arm_collides(&nothing, &base, 0.3, q) {
            // The message names the scene object, not just "the world".
            let hit = rc.arm_hit(&cw0, &base, 0.3, q).unwrap();
            assert_eq!(hit.1, "the bed", "{hit:?}");
            world_hits += 1;
        }
    }
    assert!(world_hits > 0);
    let above = ik_down(&m, &base, DVec3::new(1.7, -0.30, 0.75), 0.3);
    let free: Vec<_> = above
        .iter()
        .filter(|q| !rc.arm_collides(&cw, &base, 0.3, q))
        .collect();
    assert!(!free.is_empty(), "some arm pose above the mattress is free");

    // Lowering the torso moves the arm straight down: find where it first touches the bare
    // mattress, then stop 2 cm above that.
    let q = *free[0];
    let (mut lo, mut hi) = (0.0, 0.3); // collides at lo, free at hi
    assert!(rc.arm_collides(&cw0, &base, lo, &q) && !rc.arm_collides(&cw0, &base, hi, &q));
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if rc.arm_collides(&cw0, &base, mid, &q) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert_eq!(
        rc.arm_hit(&cw0, &base, lo, &q).map(|h| h.1).as_deref(),
        Some("the bed")
    );
    let near = hi + 0.02;
    assert!(
        !rc.arm_collides(&cw0, &base, near, &q),
        "2 cm clear without a margin"
    );
    assert!(
        rc.arm_collides(&cw, &base, near, &q),
        "the 3 cm margin makes it a collision"
    );
    assert!(
        !rc.arm_collides(&cw, &base, hi + 0.04, &q),
        "4 cm clear with the margin"
    );
}

#[test]
fn self_collision_left_arm_against_body_and_parked_arm() {
    let (_, rc) = pr2();
    let empty = CollisionWorld::new(
        &WorldInstance {
            obstacles: Vec::new(),
            person: empty_person(),
        },
        DEFAULT_MARGIN,
    );
    let base = Pose::IDENTITY;
    // Straight forward: free; the body and the parked right arm are free too.
    assert!(!rc.arm_collides(&empty, &base, 0.0, &[0.0; 7]));
    assert!(!rc.body_collides(&empty, &base, 0.0));
    assert!(!rc.arm_collides(&empty, &base, 0.15, &[0.5, 0.3, 1.0, -1.0, 0.0, -0.5, 0.0]));
    // Arm hanging down in front: the upper arm meets the tucked right wrist.
    let down = [0.0, 1.3963, 0.0, -0.1, 0.0, 0.0, 0.0];
    let hit = rc
        .arm_hit(&empty, &base, 0.1, &down)
        .expect("hits the parked arm");
    assert_eq!(hit.0, "l_upper_arm_link");
    assert!(hit.1.starts_with("r_"), "{hit:?}");
    // Elbow folded back over the shoulder: the gripper meets the head.
    let at_head = [0.0, -0.2, 0.5, -2.2, -0.9, -0.5, -1.1];
    let hit = rc
        .arm_hit(&empty, &base, 0.0, &at_head)
        .expect("hits the head");
    assert!(
        hit.0.starts_with("l_gripper") && hit.1.starts_with("head"),
        "{hit:?}"
    );
    // Swung back with the elbow folded: the forearm meets the torso.
    let at_torso = [1.9, 1.2, 3.7, -2.2, -0.9, -1.2, 1.9];
    let hit = rc
        .arm_hit(&empty, &base, 0.0, &at_torso)
        .expect("hits the torso");
    assert_eq!(hit.1, "torso_lift_link", "{hit:?}");
    // Reaching down beside the robot at the lowest torso: the forearm meets the base.
    let at_base = [0.2, 0.9, 2.9, -0.7, 1.5, -0.6, 1.5];
    let hit = rc
        .arm_hit(&empty, &base, 0.0, &at_base)
        .expect("hits the base");
    assert_eq!(hit.1, "base_link", "{hit:?}");
    // Self-collision does not depend on where the robot stands.
    let elsewhere = Pose::planar(3.0, -2.0, 0.0, 1.0);
    for q in [&down, &at_head, &at_torso, &at_base] {
        assert!(rc.arm_collides(&empty, &elsewhere, 0.0, q));
    }
    assert!(rc.self_pair_count() > 50);
    assert!(rc.always_overlapping_pairs().is_empty());
}

#[test]
fn parked_overrides_are_checked() {
    let m = RobotModel::pr2().unwrap();
    let e = RobotCollision::new(&m, &[("r_elbow_flex_joint", 1.0)]).unwrap_err();
    has(
        &e.to_string(),
        &["r_elbow_flex_joint", "outside its limits"],
    );
    let e = RobotCollision::new(&m, &[("no_such_joint", 0.0)]).unwrap_err();
    has(&e.to_string(), &["no_such_joint", "does not exist"]);
    let e = RobotCollision::new(&m, &[("l_elbow_flex_joint", -1.0)]).unwrap_err();
    has(&e.to_string(), &["belongs to the searched arm"]);
    // Another parked pose for the right arm: straight out to the side.
    let rc = RobotCollision::new(
        &m,
        &[("r_shoulder_pan_joint", -1.5), ("r_elbow_flex_joint", 0.0)],
    )
    .unwrap();
    let empty = CollisionWorld::new(
        &WorldInstance {
            obstacles: Vec::new(),
            person: empty_person(),
        },
        0.0,
    );
    // Reaching forward and down meets the tucked right arm in front of the robot; with the
    // right arm parked out to the side it is free.
    let forward_down = [0.0, 0.8, 0.0, -0.1, 0.0, 0.0, 0.0];
    let tucked = RobotCollision::new(&m, &[]).unwrap();
    let hit = tucked
        .arm_hit(&empty, &Pose::IDENTITY, 0.1, &forward_down)
        .expect("hits");
    assert!(hit.1.starts_with("r_"), "{hit:?}");
    assert_eq!(
        rc.arm_hit(&empty, &Pose::IDENTITY, 0.1, &forward_down),
        None
    );
}

#[test]
fn robot_collision_agrees_with_the_models_link_poses() {
    // Every arm link's collision shape, placed by RobotModel::link_poses, hits a probe world
    // exactly when arm_collides says the arm hits it.
    let (m, rc) = pr2();
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let w = bed(0.1, 30.0);
    let cw = CollisionWorld::new(&w, DEFAULT_MARGIN);
    let arm: Vec<usize> = toc_studio::robot::PR2_ARM_JOINTS
        .iter()
        .map(|n| m.q_index(&format!("l_{n}")).unwrap())
        .collect();
    let torso_q = m.q_index("torso_lift_joint").unwrap();
    let arm_links: Vec<usize> = (0..m.links.len())
        .filter(|&l| m.links[l].name.starts_with("l_"))
        .collect();
    let mut poses = Vec::new();
    let mut both = [0usize; 2];
    for _ in 0..400 {
        let base = Pose::planar(
            rng.random_range(0.5..2.0),
            -0.85,
            0.0,
            rng.random_range(-0.4..0.4),
        );
        let torso = rng.random_range(0.0..0.3);
        let mut q7 = [0.0; 7];
        for (k, v) in q7.iter_mut().enumerate() {
            let (lo, hi) = m.joints[m
                .joint_index(&format!("l_{}", toc_studio::robot::PR2_ARM_JOINTS[k]))
                .unwrap()]
            .range();
            *v = rng.random_range(lo..hi);
        }
        let mut q = m.default_q();
        q[torso_q] = torso;
        for k in 0..7 {
            q[arm[k]] = q7[k];
        }
        m.link_poses(&q, &mut poses);
        let world_hit = arm_links.iter().any(|&l| {
            m.links[l].collisions.iter().any(|c| {
                let p = base.mul_pose(&poses[l]).mul_pose(&c.pose);
                cw.intersects(&Collider::new(&c.shape), &p)
            })
        });
        let ours = rc.arm_hit(&cw, &base, torso, &q7);
        match &ours {
            Some((_, what)) if what == "world" => assert!(world_hit),
            Some(_) => {} // a self-collision was found first
            None => assert!(!world_hit, "missed a world collision"),
        }
        both[world_hit as usize] += 1;
    }
    assert!(both[0] > 20 && both[1] > 20, "{both:?}");
}

#[test]
fn hot_paths_do_not_allocate() {
    let (_, rc) = pr2();
    let w = bed(0.1, 40.0);
    let cw = CollisionWorld::new(&w, DEFAULT_MARGIN);
    let probe = Collider::new(&Shape::Capsule {
        radius: 0.05,
        half_height: 0.1,
    });
    let configs: Vec<(Pose, [f64; 7])> = (0..64)
        .map(|i| {
            let t = i as f64 / 64.0;
            (
                Pose::planar(0.4 + 1.6 * t, -0.9 + 0.2 * t, 0.0, 0.3 * t),
                [
                    2.0 * t - 0.5,
                    1.2 * t - 0.3,
                    3.0 * t - 0.5,
                    -2.0 * t,
                    5.0 * t,
                    -1.9 * t,
                    t,
                ],
            )
        })
        .collect();
    // Warm up, then count.
    let mut hits = 0;
    for (b, q) in &configs {
        hits += rc.arm_collides(&cw, b, 0.1, q) as usize;
    }
    let before = allocations();
    for _ in 0..10 {
        for (b, q) in &configs {
            hits += rc.arm_collides(&cw, b, 0.1, q) as usize;
            hits += rc.body_collides(&cw, b, 0.2) as usize;
            hits += cw.intersects(&probe, b) as usize;
        }
    }
    assert_eq!(allocations() - before, 0, "collision checks allocated");
    assert!(hits > 0);
}

// ---------------------------------------------------------------------------------------------
// The `check` command.

#[test]
fn check_command_prints_a_summary_and_fails_on_bad_scenes() {
    use clap::Parser;
    use toc_studio::cli::world_cmds;
    use toc_studio::cli::{Cli, Command};
    // Parsed like the binary parses its arguments (run in-process: no shared binary needed).
    let run = |args: &[&str]| {
        let cli = Cli::try_parse_from(args).expect("arguments parse");
        let Some(Command::Check(mut a)) = cli.command else {
            panic!("not a check command")
        };
        a.scene = root().join(&a.scene);
        world_cmds::check(&a)
    };
    run(&["toc-studio", "check", "scenes/bed_wall.ron"]).expect("valid scene");
    run(&["toc-studio", "check", "--text", "scenes/wheelchair.ron"]).expect("valid scene");
    let e = run(&[
        "toc-studio",
        "check",
        "tests/data/bad_scenes/headrest_out_of_range.ron",
    ])
    .unwrap_err();
    has(&format!("{e:#}"), &["headrest_deg = 90 is outside 0…75"]);

    let path = root().join("scenes/bed_wall.ron");
    let v = world_cmds::scene_summary(&Scene::load(&path).unwrap(), &path).unwrap();
    assert_eq!(v["objects"][1]["kind"], "Bed");
    assert_eq!(v["objects"][1]["control"], "Controllable");
    assert_eq!(v["objects"][1]["dofs"][1], "bed.headrest");
    assert_eq!(v["dofs"][0]["name"], "bed.height");
    assert_eq!(v["robot"]["base_x"][1], 3.0);
    assert_eq!(v["robot"]["torso"][1], 0.3);
    let frames = v["person"]["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 24);
    assert_eq!(frames[0]["frame"], "head");
    assert!((frames[0]["position"][2].as_f64().unwrap() - 0.645).abs() < 0.005);

    let path = root().join("scenes/wheelchair.ron");
    let v = world_cmds::scene_summary(&Scene::load(&path).unwrap(), &path).unwrap();
    let text = world_cmds::summary_text(&v);
    assert!(
        text.contains("person on wheelchair (seated)") && text.contains("left_knee"),
        "{text}"
    );
}

#[test]
fn the_person_offset_in_the_file_sets_the_default_state_and_is_validated() {
    let text = std::fs::read_to_string(root().join("scenes/bed_wall.ron")).unwrap();
    let with = |offset: &str| {
        text.replace(
            "neck_yaw_deg: (-45.0, 45.0)),",
            &format!("neck_yaw_deg: (-45.0, 45.0), offset: {offset}),"),
        )
    };
    let s = Scene::from_ron_str(&with("(0.04, -0.02)"), "s.ron").unwrap();
    assert_eq!(s.default_state().person_offset, DVec2::new(0.04, -0.02));
    // Written back as it was read.
    let again = Scene::from_ron_str(&s.to_ron_string().unwrap(), "again.ron").unwrap();
    assert_eq!(again, s);
    for bad in ["(0.6, 0.0)", "(0.0, -0.51)"] {
        let e = Scene::from_ron_str(&with(bad), "s.ron")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.ron: person.offset = "), "{e}");
    }
    let e = Scene::from_ron_str(&with("(NaN, 0.0)"), "s.ron")
        .unwrap_err()
        .to_string();
    assert!(e.contains("person.offset") && e.contains("finite"), "{e}");
    // Without it: 0, as before.
    let plain = Scene::from_ron_str(&text, "s.ron").unwrap();
    assert_eq!(plain.person.offset, None);
    assert_eq!(plain.default_state().person_offset, DVec2::ZERO);
}
