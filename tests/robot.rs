//! Robot model, kinematics and IK: known values, round trips, cross-checks, bad input.

use glam::{DQuat, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use toc_studio::geometry::Pose;
use toc_studio::robot::{
    ArmSide, DEFAULT_IK_STEP, JointKind, NumericIk, PR2_ARM_JOINTS, PR2_RIGHT_ARM_TUCKED, Pr2ArmIk,
    RobotError, RobotModel, pose_distance, wrap_angle,
};

/// Counts heap allocations made by the current thread (to show the IK hot path makes none).
struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a const-initialised thread-local
// without a destructor, so touching it never allocates.
unsafe impl std::alloc::GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn pr2() -> RobotModel {
    RobotModel::pr2().expect("the shipped PR2 loads")
}

fn random_arm(rng: &mut ChaCha8Rng, ik: &Pr2ArmIk) -> [f64; 7] {
    let lim = ik.limits();
    std::array::from_fn(|i| rng.random_range(lim[i].0..=lim[i].1))
}

/// Independent FK of the left arm from the URDF numbers, written out joint by joint.
fn hand_fk(q: &[f64; 7], torso: f64) -> Pose {
    let rz = |a: f64| DQuat::from_rotation_z(a);
    let ry = |a: f64| DQuat::from_rotation_y(a);
    let rx = |a: f64| DQuat::from_rotation_x(a);
    let mut p = DVec3::new(-0.05, 0.188, 0.739675 + torso);
    let mut r = rz(q[0]);
    p += r * DVec3::new(0.1, 0.0, 0.0);
    r = r * ry(q[1]) * rx(q[2]);
    p += r * DVec3::new(0.4, 0.0, 0.0);
    r = r * ry(q[3]) * rx(q[4]);
    p += r * DVec3::new(0.321, 0.0, 0.0);
    r = r * ry(q[5]) * rx(q[6]);
    p += r * DVec3::new(0.18, 0.0, 0.0);
    Pose::new(p, r)
}

#[test]
fn pr2_loads_with_expected_structure() {
    let m = pr2();
    assert_eq!(m.name, "pr2");
    assert_eq!(m.links[0].name, "base_footprint");
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    // torso, head ×2, 7 per arm, 2 fingers per gripper.
    assert_eq!(m.dof(), 1 + 2 + 2 * (7 + 2));
    for side in ["l_", "r_"] {
        for j in PR2_ARM_JOINTS {
            assert!(m.q_index(&format!("{side}{j}")).is_some(), "{side}{j}");
        }
    }
    let torso = &m.joints[m.joint_index("torso_lift_joint").unwrap()];
    assert_eq!(torso.kind, JointKind::Prismatic);
    assert_eq!(torso.limits, Some((0.0, 0.33)));
    let fr = &m.joints[m.joint_index("l_forearm_roll_joint").unwrap()];
    assert_eq!(fr.kind, JointKind::Continuous);
    // Parents come before children.
    for (i, l) in m.links.iter().enumerate().skip(1) {
        let j = l.parent_joint.unwrap();
        assert!(m.joints[j].parent < i);
        assert_eq!(m.joints[j].child, i);
    }
    // Arm links carry geometry for collision and drawing.
    for l in [
        "l_upper_arm_link",
        "l_forearm_link",
        "l_gripper_palm_link",
        "base_link",
        "head_tilt_link",
    ] {
        let link = &m.links[m.link_index(l).unwrap()];
        assert!(
            !link.collisions.is_empty() && !link.visuals.is_empty(),
            "{l}"
        );
    }
    assert_eq!(m.default_q(), vec![0.0; m.dof()]);
}

#[test]
fn fk_at_zero_matches_published_numbers() {
    let m = pr2();
    let mut poses = Vec::new();
    for torso in [0.0, 0.2] {
        let mut q = m.default_q();
        q[m.q_index("torso_lift_joint").unwrap()] = torso;
        m.link_poses(&q, &mut poses);
        let tool = poses[m.link_index("l_gripper_tool_frame").unwrap()];
        assert!((tool.translation - DVec3::new(0.951, 0.188, 0.790675 + torso)).length() < 1e-12);
        assert!(tool.angle_to(&Pose::IDENTITY) < 1e-9);
        let pan = poses[m.link_index("l_shoulder_pan_link").unwrap()];
        assert!((pan.translation - DVec3::new(-0.05, 0.188, 0.790675 + torso)).length() < 1e-12);
        let r_tool = poses[m.link_index("r_gripper_tool_frame").unwrap()];
        assert!(
            (r_tool.translation - DVec3::new(0.951, -0.188, 0.790675 + torso)).length() < 1e-12
        );
        // Chain FK is in base_link: 0.051 lower.
        let chain = m.chain("base_link", "l_gripper_tool_frame").unwrap();
        let mut qc = vec![0.0; chain.dof()];
        qc[0] = torso;
        let t = chain.fk(&m, &qc);
        assert!((t.translation - DVec3::new(0.951, 0.188, 0.739675 + torso)).length() < 1e-12);
        let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
        let t2 = ik.fk(&[0.0; 7], torso);
        assert!((t2.translation - t.translation).length() < 1e-12);
    }
}

#[test]
fn fk_at_hand_checked_configurations() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let half = std::f64::consts::FRAC_PI_2;
    // Pan 90°: the arm points along +y from the shoulder; lift centre at (−0.05, 0.288).
    let t = ik.fk(&[half, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.1);
    let want = DVec3::new(-0.05, 0.188 + 0.1 + 0.4 + 0.321 + 0.18, 0.839675);
    assert!((t.translation - want).length() < 1e-12, "{}", t.translation);
    // Elbow −90°: the forearm points up (+z) from the elbow at x = 0.45.
    let t = ik.fk(&[0.0, 0.0, 0.0, -half, 0.0, 0.0, 0.0], 0.0);
    let want = DVec3::new(-0.05 + 0.1 + 0.4, 0.188, 0.739675 + 0.321 + 0.18);
    assert!((t.translation - want).length() < 1e-12, "{}", t.translation);
    // Lift 90° (down), then roll 90°, elbow −90°: forearm along ∓y.
    let t = ik.fk(&[0.0, half, half, -half, 0.0, 0.0, 0.0], 0.0);
    // Upper arm straight down to the elbow at (0.05, 0.188, 0.339675); the roll turns the
    // elbow's bend so the forearm and gripper point along −y.
    assert!(pose_distance(&t, &hand_fk(&[0.0, half, half, -half, 0.0, 0.0, 0.0], 0.0)).0 < 1e-12);
    let want = DVec3::new(0.05, 0.188 - 0.501, 0.339675);
    assert!((t.translation - want).length() < 1e-12, "{}", t.translation);
}

#[test]
fn chain_fk_and_closed_form_fk_agree_with_hand_fk() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let chain = m.chain("base_link", "l_gripper_tool_frame").unwrap();
    assert_eq!(chain.dof(), 8);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut poses = Vec::new();
    let tool = m.link_index("l_gripper_tool_frame").unwrap();
    let base = m.link_index("base_link").unwrap();
    for _ in 0..200 {
        let q = random_arm(&mut rng, &ik);
        let torso = rng.random_range(0.0..=0.33);
        let want = hand_fk(&q, torso);
        let mut qc = vec![torso];
        qc.extend_from_slice(&q);
        for got in [chain.fk(&m, &qc), ik.fk(&q, torso)] {
            let (dp, dr) = pose_distance(&got, &want);
            assert!(dp < 1e-12 && dr < 1e-12, "{dp} {dr}");
        }
        // link_poses agrees too (root frame = base_footprint).
        let mut full = m.default_q();
        full[m.q_index("torso_lift_joint").unwrap()] = torso;
        for (i, name) in PR2_ARM_JOINTS.iter().enumerate() {
            full[m.q_index(&format!("l_{name}")).unwrap()] = q[i];
        }
        m.link_poses(&full, &mut poses);
        let rel = poses[base].inverse().mul_pose(&poses[tool]);
        let (dp, dr) = pose_distance(&rel, &want);
        assert!(dp < 1e-12 && dr < 1e-12, "{dp} {dr}");
    }
}

#[test]
fn right_arm_mirrors_left() {
    let m = pr2();
    let l = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let r = Pr2ArmIk::new(&m, ArmSide::Right).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..50 {
        let q = random_arm(&mut rng, &l);
        let qm = [-q[0], q[1], -q[2], q[3], -q[4], q[5], -q[6]];
        let a = l.fk(&q, 0.1);
        let b = r.fk(&qm, 0.1);
        let t = a.translation;
        assert!((b.translation - DVec3::new(t.x, -t.y, t.z)).length() < 1e-12);
    }
    let (lo, hi) = r.limits()[0];
    assert!((lo + 2.285398).abs() < 1e-12 && (hi - 0.714602).abs() < 1e-12);
}

#[test]
fn unknown_links_and_non_chains_are_errors() {
    let m = pr2();
    assert!(matches!(
        m.chain("base_link", "nope"),
        Err(RobotError::UnknownLink { .. })
    ));
    let e = m.chain("l_gripper_tool_frame", "base_link").unwrap_err();
    assert!(e.to_string().contains("not an ancestor"), "{e}");
    let e = Pr2ArmIk::new(
        &RobotModel::from_urdf_str(SIMPLE, "simple.urdf").unwrap(),
        ArmSide::Left,
    )
    .unwrap_err();
    assert!(e.to_string().contains("l_gripper_tool_frame"), "{e}");
}

const SIMPLE: &str = r#"<robot name="simple">
  <link name="base_link"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="a"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"#;

#[test]
fn wrap_angle_is_half_open() {
    let pi = std::f64::consts::PI;
    assert_eq!(wrap_angle(pi), pi);
    assert_eq!(wrap_angle(-pi), pi);
    assert!((wrap_angle(3.0 * pi + 0.5) - (-pi + 0.5)).abs() < 1e-12);
    let _ = DEFAULT_IK_STEP;
    let _ = NumericIk::new;
}

fn chain_q(torso: f64, q: &[f64; 7]) -> Vec<f64> {
    let mut v = vec![torso];
    v.extend_from_slice(q);
    v
}

fn in_limits(ik: &Pr2ArmIk, q: &[f64; 7]) -> bool {
    let lim = ik.limits();
    let cont = ik.is_continuous();
    (0..7).all(|i| {
        let pi = std::f64::consts::PI;
        if cont[i] {
            q[i] > -pi && q[i] <= pi
        } else {
            q[i] >= lim[i].0 && q[i] <= lim[i].1
        }
    })
}

fn same_config(ik: &Pr2ArmIk, a: &[f64; 7], b: &[f64; 7], tol: f64) -> bool {
    let cont = ik.is_continuous();
    (0..7).all(|i| {
        let d = a[i] - b[i];
        (if cont[i] { wrap_angle(d) } else { d }).abs() < tol
    })
}

#[test]
fn analytic_ik_round_trip_10k() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let chain = m.chain("base_link", "l_gripper_tool_frame").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut sols = Vec::new();
    let mut fixed = Vec::new();
    let (mut found, mut family_found, mut total_solutions) = (0, 0, 0);
    let (mut worst_p, mut worst_r) = (0.0_f64, 0.0_f64);
    let n = 10_000;
    for _ in 0..n {
        let q = random_arm(&mut rng, &ik);
        let torso = rng.random_range(0.0..=0.33);
        let target = chain.fk(&m, &chain_q(torso, &q));
        ik.solve(&target, torso, DEFAULT_IK_STEP, &mut sols);
        if !sols.is_empty() {
            found += 1;
        }
        total_solutions += sols.len();
        for s in &sols {
            assert!(in_limits(&ik, s), "{s:?}");
            let (dp, dr) = pose_distance(&chain.fk(&m, &chain_q(torso, s)), &target);
            worst_p = worst_p.max(dp);
            worst_r = worst_r.max(dr);
        }
        // No two returned solutions are near-duplicates.
        for i in 0..sols.len() {
            for j in i + 1..sols.len() {
                assert!(!same_config(&ik, &sols[i], &sols[j], 1e-8));
            }
        }
        // With the pan at the original value, the original configuration is among the answers.
        ik.solve_with_free(&target, torso, q[0], &mut fixed);
        if fixed.iter().any(|s| same_config(&ik, s, &q, 1e-6)) {
            family_found += 1;
        }
        for s in &fixed {
            let (dp, dr) = pose_distance(&chain.fk(&m, &chain_q(torso, s)), &target);
            worst_p = worst_p.max(dp);
            worst_r = worst_r.max(dr);
        }
    }
    eprintln!(
        "round trip: found {found}/{n}, original recovered {family_found}/{n}, mean {:.1} solutions, worst {worst_p:.2e} m {worst_r:.2e} rad",
        total_solutions as f64 / n as f64
    );
    assert!(worst_p < 1e-9 && worst_r < 1e-9, "{worst_p} {worst_r}");
    assert!(found as f64 >= 0.99 * n as f64, "found {found}/{n}");
    assert!(
        family_found as f64 >= 0.999 * n as f64,
        "recovered {family_found}/{n}"
    );
}

#[test]
fn analytic_ik_samples_the_pan_on_the_grid() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let q = [0.4, 0.3, 1.2, -1.1, 0.7, -0.9, 0.3];
    let target = ik.fk(&q, 0.15);
    let mut coarse = Vec::new();
    let mut fine = Vec::new();
    ik.solve(&target, 0.15, 0.1, &mut coarse);
    ik.solve(&target, 0.15, 0.01, &mut fine);
    assert!(
        fine.len() > 5 * coarse.len() && !coarse.is_empty(),
        "{} {}",
        fine.len(),
        coarse.len()
    );
    let lo = ik.limits()[0].0;
    // Interior samples lie on lo + k·step; the two ends of each feasible interval are extra.
    let off_grid = fine
        .iter()
        .filter(|s| {
            let k = (s[0] - lo) / 0.01;
            (k - k.round()).abs() > 1e-6
        })
        .count();
    assert!(off_grid <= 4 * 4, "{off_grid}");
    // The family closest to the original pan contains a configuration close to q.
    let near = fine.iter().any(|s| same_config(&ik, s, &q, 0.05));
    assert!(near);
    // Unreachable target: far away, no solutions.
    let far = Pose::from_translation(DVec3::new(3.0, 0.0, 1.0));
    assert_eq!(ik.solve(&far, 0.1, DEFAULT_IK_STEP, &mut fine), 0);
    assert!(fine.is_empty());
    // Invalid inputs give nothing rather than garbage.
    assert_eq!(ik.solve(&target, 0.15, 0.0, &mut fine), 0);
    assert_eq!(ik.solve(&target, 0.15, f64::NAN, &mut fine), 0);
    assert_eq!(ik.solve(&target, 0.5, DEFAULT_IK_STEP, &mut fine), 0);
}

#[test]
fn right_arm_ik_round_trip() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Right).unwrap();
    let chain = m.chain("base_link", "r_gripper_tool_frame").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut sols = Vec::new();
    let mut found = 0;
    for _ in 0..500 {
        let q = random_arm(&mut rng, &ik);
        let target = chain.fk(&m, &chain_q(0.1, &q));
        ik.solve(&target, 0.1, DEFAULT_IK_STEP, &mut sols);
        found += usize::from(!sols.is_empty());
        for s in &sols {
            let (dp, dr) = pose_distance(&chain.fk(&m, &chain_q(0.1, s)), &target);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
    }
    assert!(found >= 495, "{found}");
}

#[test]
fn jacobians_match_finite_differences() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let chain = m.chain("base_link", "l_gripper_tool_frame").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let h = 1e-6;
    let mut cols = vec![[0.0; 6]; chain.dof()];
    for _ in 0..50 {
        let q = random_arm(&mut rng, &ik);
        let torso = rng.random_range(0.0..=0.33);
        let qc = chain_q(torso, &q);
        chain.jacobian(&m, &qc, &mut cols);
        let ja = ik.jacobian(&q, torso);
        for k in 0..chain.dof() {
            let (mut qp, mut qm) = (qc.clone(), qc.clone());
            qp[k] += h;
            qm[k] -= h;
            let (tp, tm) = (chain.fk(&m, &qp), chain.fk(&m, &qm));
            let v = (tp.translation - tm.translation) / (2.0 * h);
            // Angular velocity: log(Rp Rmᵀ) / 2h in the base frame.
            let d = tp.rotation * tm.rotation.conjugate();
            let (axis, angle) = d.to_axis_angle();
            let w = axis * angle / (2.0 * h);
            let fd = [v.x, v.y, v.z, w.x, w.y, w.z];
            for r in 0..6 {
                assert!(
                    (cols[k][r] - fd[r]).abs() < 1e-6,
                    "chain col {k} row {r}: {} vs {}",
                    cols[k][r],
                    fd[r]
                );
                if k >= 1 {
                    assert!(
                        (ja[r][k - 1] - fd[r]).abs() < 1e-6,
                        "arm col {} row {r}",
                        k - 1
                    );
                }
            }
        }
    }
}

#[test]
fn bad_urdfs_give_clear_errors() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad_urdf");
    // (file, substrings the message must contain besides the file name)
    let cases: &[(&str, &[&str])] = &[
        (
            "missing_parent.urdf",
            &["joint 'j2' (line 13)", "parent link 'forearm'"],
        ),
        ("cycle.urdf", &["cycle", "'a_to_b'", "'b_to_a'"]),
        (
            "unknown_joint_type.urdf",
            &["joint 'shoulder' (line 6)", "unknown joint type 'hinge'"],
        ),
        ("nan_origin.urdf", &["joint 'elbow' (line 6)", "not finite"]),
        (
            "malformed.urdf",
            &["malformed XML", "</robot>", "<link> opened at line 5"],
        ),
        (
            "two_roots.urdf",
            &[
                "2 root links",
                "link 'base' (line 4)",
                "link 'tool' (line 6)",
            ],
        ),
        (
            "limits_inverted.urdf",
            &[
                "joint 'wrist' (line 6)",
                "lower (1.5) is greater than upper (-1.5)",
            ],
        ),
        (
            "limits_degenerate.urdf",
            &["joint 'torso_lift_joint' (line 6)", "degenerate", "1.84e-8"],
        ),
        (
            "floating_joint.urdf",
            &["joint 'free_flyer' (line 6)", "'floating' is not supported"],
        ),
        ("missing_limit.urdf", &["joint 'pan' (line 6)", "<limit"]),
        ("duplicate_link.urdf", &["link 'arm'", "second link"]),
        ("bad_shape.urdf", &["link 'base' (line 4)", "collision 1"]),
        ("bad_number.urdf", &["line 9", "joint 'lift'", "<origin>"]),
    ];
    let listed: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(listed.len(), cases.len(), "every corpus file has a case");
    for (file, needles) in cases {
        let path = dir.join(file);
        let err = RobotModel::from_urdf_file(&path).expect_err(file);
        let msg = err.to_string();
        eprintln!("{msg}");
        assert!(matches!(err, RobotError::Urdf { .. }), "{file}: {err:?}");
        assert!(
            msg.contains(file),
            "{file}: message does not name the file: {msg}"
        );
        for n in *needles {
            assert!(msg.contains(n), "{file}: expected {n:?} in: {msg}");
        }
    }
    // A missing file names the path.
    let err = RobotModel::from_urdf_file(&dir.join("nope.urdf")).unwrap_err();
    assert!(matches!(err, RobotError::Io { .. }) && err.to_string().contains("nope.urdf"));
}

#[test]
fn a_mesh_that_cannot_be_found_is_an_error_naming_the_link() {
    let text = r#"<robot name="m"><link name="base"><visual><geometry><mesh filename="base.stl"/></geometry></visual>
        <collision><geometry><sphere radius="0.2"/></geometry></collision></link></robot>"#;
    let e = RobotModel::from_urdf_str(text, "m.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.urdf")
            && e.contains("link 'base'")
            && e.contains("base.stl")
            && e.contains("relative"),
        "{e}"
    );
}

#[test]
fn numerical_ik_agrees_with_analytic() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let chain = m.chain("base_link", "l_gripper_tool_frame").unwrap();
    let num = NumericIk::new(&m, chain.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let (mut num_ok, mut both, mut total) = (0, 0, 0);
    let mut fam = Vec::new();
    let mut sols = Vec::new();
    for _ in 0..300 {
        let q = random_arm(&mut rng, &ik);
        let torso = rng.random_range(0.0..=0.33);
        let target = chain.fk(&m, &chain_q(torso, &q));
        let mut fixed = vec![None; 8];
        fixed[0] = Some(torso);
        let found = num.solve(&target, &fixed);
        total += 1;
        ik.solve(&target, torso, DEFAULT_IK_STEP, &mut sols);
        if found.is_empty() {
            continue;
        }
        num_ok += 1;
        if !sols.is_empty() {
            both += 1;
        }
        for s in &found {
            assert_eq!(s.len(), 8);
            assert_eq!(s[0], torso, "the torso stays locked");
            let (dp, dr) = pose_distance(&chain.fk(&m, s), &target);
            assert!(dp < 1e-9 && dr < 1e-9, "{dp} {dr}");
            // Each numerical solution is a member of the analytic family at its own pan.
            let arm: [f64; 7] = std::array::from_fn(|i| s[i + 1]);
            assert!(in_limits(&ik, &arm), "{arm:?}");
            // The descent projects onto the limits, so a solution can sit exactly on one,
            // where the closed form lands a rounding error outside: skip those.
            let lim = ik.limits();
            if (0..7).any(|i| {
                !ik.is_continuous()[i] && (arm[i] - lim[i].0).min(lim[i].1 - arm[i]) < 1e-8
            }) {
                continue;
            }
            ik.solve_with_free(&target, torso, arm[0], &mut fam);
            // (1e-4: near the straight-elbow singularity the two rolls are poorly separated.)
            assert!(
                fam.iter().any(|a| same_config(&ik, a, &arm, 1e-4)),
                "{arm:?} not in {fam:?}"
            );
        }
    }
    eprintln!("numerical solved {num_ok}/{total}, both {both}");
    assert!(num_ok as f64 >= 0.95 * total as f64, "{num_ok}/{total}");
    assert!(both as f64 >= 0.95 * total as f64);
}

#[test]
fn numerical_ik_on_another_chain() {
    // A generic chain with no analytic solver: torso_lift_link → l_wrist_roll_link.
    let m = pr2();
    let chain = m.chain("torso_lift_link", "l_wrist_roll_link").unwrap();
    assert_eq!(chain.dof(), 7);
    let num = NumericIk::new(&m, chain.clone());
    let ranges = chain.ranges(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut ok = 0;
    for _ in 0..40 {
        let q: Vec<f64> = ranges
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        let target = chain.fk(&m, &q);
        if let Some(s) = num.solve_first(&target, &[]) {
            let (dp, dr) = pose_distance(&chain.fk(&m, &s), &target);
            assert!(dp < 1e-9 && dr < 1e-9);
            ok += 1;
        }
    }
    assert!(ok >= 38, "{ok}/40");
    // Deterministic: the same call twice gives the same answer.
    let target = chain.fk(&m, &[0.3; 7]);
    assert_eq!(num.solve(&target, &[]), num.solve(&target, &[]));
}

// ---- CLI ----

fn cli(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .args(args)
        .output()
        .expect("run toc-studio");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s.trim()).unwrap_or_else(|e| panic!("{e}: {s}"))
}

#[test]
fn cli_fk_and_ik_round_trip() {
    let (ok, out, err) = cli(&["fk", "--joints", "0,0,0,0,0,0,0", "--torso", "0.1"]);
    assert!(ok, "{err}");
    let v = json(&out);
    let p: Vec<f64> = serde_json::from_value(v["position"].clone()).unwrap();
    assert!(
        (p[0] - 0.951).abs() < 1e-12
            && (p[1] - 0.188).abs() < 1e-12
            && (p[2] - 0.839675).abs() < 1e-12
    );
    let q: Vec<f64> = serde_json::from_value(v["quaternion"].clone()).unwrap();
    assert_eq!(q, vec![0.0, 0.0, 0.0, 1.0]);

    let joints = "0.3,0.2,1.0,-1.2,0.4,-0.8,0.2";
    let (ok, out, _) = cli(&["fk", &format!("--joints={joints}"), "--torso", "0.2"]);
    assert!(ok);
    let v = json(&out);
    let p: Vec<f64> = serde_json::from_value(v["position"].clone()).unwrap();
    let q: Vec<f64> = serde_json::from_value(v["quaternion"].clone()).unwrap();
    let pose: Vec<String> = p.iter().chain(&q).map(|x| format!("{x}")).collect();
    let pose = pose.join(",");
    let (ok, out, err) = cli(&["ik", &format!("--pose={pose}"), "--torso", "0.2"]);
    assert!(ok, "{err}");
    let sols: Vec<Vec<f64>> = serde_json::from_value(json(&out)["solutions"].clone()).unwrap();
    assert!(sols.len() > 3);
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let target = Pose::from_array([p[0], p[1], p[2], q[0], q[1], q[2], q[3]]).unwrap();
    for s in &sols {
        let s: [f64; 7] = s.as_slice().try_into().unwrap();
        let (dp, dr) = pose_distance(&ik.fk(&s, 0.2), &target);
        assert!(dp < 1e-9 && dr < 1e-9);
    }
    // A coarser step gives fewer solutions.
    let (_, out2, _) = cli(&[
        "ik",
        &format!("--pose={pose}"),
        "--torso",
        "0.2",
        "--step",
        "0.2",
    ]);
    let coarse: Vec<Vec<f64>> = serde_json::from_value(json(&out2)["solutions"].clone()).unwrap();
    assert!(!coarse.is_empty() && coarse.len() < sols.len());
}

#[test]
fn cli_ik_poses_file_one_line_per_input() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("poses.jsonl");
    std::fs::write(
        &good,
        "{\"pose\":[0.7,0.3,0.6,0,0,0,1],\"torso\":0.1}\n\n{\"pose\":[3,0,1,0,0,0,1],\"torso\":0.0}\n{\"pose\":[0.951,0.188,0.839675,0,0,0,1],\"torso\":0.1}\n",
    )
    .unwrap();
    let (ok, out, err) = cli(&["ik", "--poses", good.to_str().unwrap()]);
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 3, "{out}");
    let n: Vec<usize> = lines
        .iter()
        .map(|l| json(l)["solutions"].as_array().unwrap().len())
        .collect();
    assert!(n[0] > 0 && n[1] == 0 && n[2] > 0, "{n:?}");

    let bad = dir.path().join("bad.jsonl");
    std::fs::write(
        &bad,
        "{\"pose\":[0.7,0.3,0.6,0,0,0,1],\"torso\":0.1}\n{\"pose\":[1,2,3]}\n",
    )
    .unwrap();
    let (ok, out, err) = cli(&["ik", "--poses", bad.to_str().unwrap()]);
    assert!(!ok && out.is_empty());
    assert!(err.contains("bad.jsonl:2"), "{err}");
    std::fs::write(&bad, "{\"pose\":[0.7,0.3,0.6,0,0,0,1],\"torso\":0.9}\n").unwrap();
    let (ok, _, err) = cli(&["ik", "--poses", bad.to_str().unwrap()]);
    assert!(
        !ok && err.contains("bad.jsonl:1") && err.contains("torso"),
        "{err}"
    );
}

#[test]
fn cli_errors_and_other_robots() {
    let (ok, _, err) = cli(&["fk", "--joints", "0,0,0"]);
    assert!(!ok && err.contains("expected 7 values"), "{err}");
    let (ok, _, err) = cli(&["ik", "--pose", "1,2,3,0,0,0,0"]);
    assert!(!ok && err.contains("--pose"), "{err}");
    let (ok, _, err) = cli(&["ik", "--pose", "0.7,0.3,0.6,0,0,0,1", "--step", "0"]);
    assert!(!ok && err.contains("--step"), "{err}");
    let bad = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/bad_urdf/cycle.urdf"
    );
    let (ok, _, err) = cli(&["fk", "--urdf", bad, "--joints", "0"]);
    assert!(
        !ok && err.contains("cycle.urdf") && err.contains("cycle"),
        "{err}"
    );

    // A simple 2-link planar arm through --urdf: numerical solver, no torso.
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("planar.urdf");
    std::fs::write(&urdf, PLANAR).unwrap();
    let u = urdf.to_str().unwrap();
    let sel = ["--urdf", u, "--base", "base", "--tip", "tool"];
    let mut args = vec!["fk"];
    args.extend(sel);
    args.push("--joints=0.3,-0.6,0.2");
    let (ok, out, err) = cli(&args);
    assert!(ok, "{err}");
    let v = json(&out);
    let p: Vec<f64> = serde_json::from_value(v["position"].clone()).unwrap();
    let q: Vec<f64> = serde_json::from_value(v["quaternion"].clone()).unwrap();
    let pose = p
        .iter()
        .chain(&q)
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let mut args = vec!["ik"];
    args.extend(sel);
    let pose_arg = format!("--pose={pose}");
    args.push(&pose_arg);
    let (ok, out, err) = cli(&args);
    assert!(ok, "{err}");
    let sols: Vec<Vec<f64>> = serde_json::from_value(json(&out)["solutions"].clone()).unwrap();
    assert!(
        sols.iter().any(|s| (s[0] - 0.3).abs() < 1e-6
            && (s[1] + 0.6).abs() < 1e-6
            && (s[2] - 0.2).abs() < 1e-6),
        "{sols:?}"
    );
    let mut args = vec!["fk"];
    args.extend(sel);
    args.extend(["--joints", "0,0,0", "--torso", "0.1"]);
    let (ok, _, err) = cli(&args);
    assert!(!ok && err.contains("torso_lift_joint"), "{err}");
}

const PLANAR: &str = r#"<robot name="planar">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="tool"/>
    <origin xyz="0.4 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.3" effort="1" velocity="1"/></joint>
</robot>"#;

#[test]
fn analytic_ik_does_not_allocate() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let targets: Vec<(Pose, f64)> = (0..500)
        .map(|_| {
            let q = random_arm(&mut rng, &ik);
            let h = rng.random_range(0.0..=0.33);
            (ik.fk(&q, h), h)
        })
        .collect();
    let mut buf = Vec::with_capacity(4096);
    let before = allocations();
    let mut total = 0;
    for (t, h) in &targets {
        total += ik.solve(t, *h, DEFAULT_IK_STEP, &mut buf);
        total += ik.solve_with_free(t, *h, 0.3, &mut buf);
    }
    assert_eq!(allocations() - before, 0);
    assert!(total > 1000);
    // The counter does count.
    let before = allocations();
    std::hint::black_box(Vec::<u8>::with_capacity(10));
    assert_eq!(allocations() - before, 1);
}

/// Pairs of links more than two movable joints apart whose collision shapes intersect.
fn distant_overlaps(m: &RobotModel, q: &[f64]) -> Vec<(String, String)> {
    use parry3d_f64::math::{Pose as PPose, Rot3, Vector};
    use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, SharedShape};
    use toc_studio::geometry::Shape;
    let to_parry = |p: &Pose| {
        let (t, r) = (p.translation, p.rotation);
        PPose::from_parts(
            Vector::new(t.x, t.y, t.z),
            Rot3::from_xyzw(r.x, r.y, r.z, r.w),
        )
    };
    // parry cylinders run along y; ours along z.
    let shape = |s: &Shape| match *s {
        Shape::Cuboid { half_extents: h }
        | Shape::Hull {
            half_extents: h, ..
        } => (
            SharedShape::new(Cuboid::new(Vector::new(h.x, h.y, h.z))),
            Pose::IDENTITY,
        ),
        Shape::Sphere { radius } => (SharedShape::new(Ball::new(radius)), Pose::IDENTITY),
        Shape::Cylinder {
            radius,
            half_height,
        } => (
            SharedShape::new(Cylinder::new(half_height, radius)),
            Pose::from_rotation(DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)),
        ),
        Shape::Capsule {
            radius,
            half_height,
        } => (
            SharedShape::new(Capsule::new_z(half_height, radius)),
            Pose::IDENTITY,
        ),
    };
    let mut poses = Vec::new();
    m.link_poses(q, &mut poses);
    let mut hits = Vec::new();
    for a in 0..m.links.len() {
        for b in a + 1..m.links.len() {
            if m.movable_joints_between(a, b) <= 2 {
                continue;
            }
            for sa in &m.links[a].collisions {
                for sb in &m.links[b].collisions {
                    let (ga, fa) = shape(&sa.shape);
                    let (gb, fb) = shape(&sb.shape);
                    let pa = to_parry(&poses[a].mul_pose(&sa.pose).mul_pose(&fa));
                    let pb = to_parry(&poses[b].mul_pose(&sb.pose).mul_pose(&fb));
                    let hit =
                        parry3d_f64::query::intersection_test(&pa, ga.as_ref(), &pb, gb.as_ref())
                            .unwrap()
                            .intersecting;
                    if hit {
                        hits.push((m.links[a].name.clone(), m.links[b].name.clone()));
                    }
                }
            }
        }
    }
    hits
}

#[test]
fn body_shapes_leave_room_for_typical_poses() {
    let m = pr2();
    assert_eq!(
        m.movable_joints_between(
            m.link_index("l_upper_arm_link").unwrap(),
            m.link_index("l_forearm_link").unwrap()
        ),
        2
    );
    assert_eq!(
        m.movable_joints_between(
            m.link_index("l_gripper_palm_link").unwrap(),
            m.link_index("l_gripper_tool_frame").unwrap()
        ),
        0
    );
    let set = |q: &mut Vec<f64>, side: &str, v: &[f64; 7]| {
        for (i, n) in PR2_ARM_JOINTS.iter().enumerate() {
            q[m.q_index(&format!("{side}{n}")).unwrap()] = v[i];
        }
    };
    let left_poses = [
        [0.0; 7],
        [0.5, 0.3, 1.5, -1.2, 0.0, -0.8, 0.0],
        [0.0, 0.0, 0.0, -1.6, 0.0, -1.2, 0.0],
        [0.2, 0.0, 1.57, -2.0, 0.0, -0.6, 0.0],
        [-0.7, 0.0, 0.0, -0.5, 0.0, -1.0, 0.0],
        [1.0, 1.3, 0.0, -0.2, 0.0, -0.3, 0.0],
    ];
    for torso in [0.0, 0.3] {
        for l in &left_poses {
            let mut q = m.default_q();
            q[m.q_index("torso_lift_joint").unwrap()] = torso;
            set(&mut q, "r_", &PR2_RIGHT_ARM_TUCKED);
            set(&mut q, "l_", l);
            let hits = distant_overlaps(&m, &q);
            assert!(hits.is_empty(), "torso {torso}, left {l:?}: {hits:?}");
        }
    }
    // The check does fire: the left arm folded back through the torso.
    let mut q = m.default_q();
    set(&mut q, "l_", &[-0.7, 1.3, 0.0, -2.3, 0.0, 0.0, 0.0]);
    assert!(!distant_overlaps(&m, &q).is_empty());
}

// ---------------------------------------------------------------------------------------------
// Mesh geometry: package:// and relative names, STL, OBJ and COLLADA files.

/// The 8 corners and 12 triangles of an axis-aligned box of half sizes `h` centred at `c`.
fn box_mesh(h: [f64; 3], c: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let v: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            let s = |b: usize, k: usize| if i & b != 0 { c[k] + h[k] } else { c[k] - h[k] };
            [s(1, 0), s(2, 1), s(4, 2)]
        })
        .collect();
    let f = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, f)
}

fn write_stl(path: &std::path::Path, h: [f64; 3], c: [f64; 3]) {
    let (v, f) = box_mesh(h, c);
    let mut s = String::from("solid box\n");
    for t in f {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for i in t {
            s.push_str(&format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]));
        }
        s.push_str("endloop\nendfacet\n");
    }
    s.push_str("endsolid box\n");
    std::fs::write(path, s).unwrap();
}

fn write_obj(path: &std::path::Path, h: [f64; 3], c: [f64; 3]) {
    let (v, f) = box_mesh(h, c);
    let mut s = String::new();
    for p in &v {
        s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in f {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(path, s).unwrap();
}

fn write_dae(path: &std::path::Path, h: [f64; 3], c: [f64; 3]) {
    let (v, f) = box_mesh(h, c);
    let pos: Vec<String> = v.iter().flatten().map(|x| x.to_string()).collect();
    let idx: Vec<String> = f.iter().flatten().map(|i| i.to_string()).collect();
    let s = format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="box" name="box"><mesh>
      <source id="box-pos"><float_array id="box-pos-array" count="{n}">{pos}</float_array>
        <technique_common><accessor source="#box-pos-array" count="8" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>
      <triangles count="12"><input semantic="VERTEX" source="#box-vtx" offset="0"/><p>{idx}</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#box"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"##,
        n = pos.len(),
        pos = pos.join(" "),
        idx = idx.join(" ")
    );
    std::fs::write(path, s).unwrap();
}

fn urdf_with_meshes(visual: &str, collision: &str) -> String {
    format!(
        r#"<robot name="m">
  <link name="base"/>
  <link name="arm">
    <visual><origin xyz="0 0 0.5" rpy="0 0 0"/><geometry><mesh filename="{visual}"/></geometry></visual>
    <collision><origin xyz="0 0 0.5" rpy="0 0 0"/><geometry><mesh filename="{collision}" scale="2 1 1"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

/// Half extents of a box, or of a hull's box, sorted.
fn half_extents(s: &toc_studio::geometry::PlacedShape) -> [f64; 3] {
    use toc_studio::geometry::Shape;
    let (Shape::Cuboid { half_extents: h }
    | Shape::Hull {
        half_extents: h, ..
    }) = s.shape
    else {
        panic!("not a box or hull: {s:?}")
    };
    let mut v = [h.x, h.y, h.z];
    v.sort_by(f64::total_cmp);
    v
}

#[test]
fn urdf_meshes_load_from_stl_obj_and_collada_drawn_as_meshes_checked_as_hulls() {
    use toc_studio::robot::mesh::PackagePaths;
    let dir = tempfile::tempdir().unwrap();
    let pkg = dir.path().join("arm_description");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::create_dir_all(dir.path().join("urdf")).unwrap();
    let (h, c) = ([0.05, 0.15, 0.025], [0.0, 0.1, 0.0]);
    write_stl(&pkg.join("meshes/arm.stl"), h, c);
    write_obj(&pkg.join("meshes/arm.obj"), h, c);
    write_dae(&pkg.join("meshes/arm.dae"), h, c);
    let packages = PackagePaths {
        explicit: vec![("arm_description".into(), pkg.clone())],
        search: vec![],
    };
    for ext in ["stl", "obj", "dae"] {
        let urdf = dir.path().join("urdf").join(format!("m_{ext}.urdf"));
        std::fs::write(
            &urdf,
            urdf_with_meshes(
                &format!("package://arm_description/meshes/arm.{ext}"),
                &format!("../arm_description/meshes/arm.{ext}"),
            ),
        )
        .unwrap();
        let m = RobotModel::from_urdf_file_with(&urdf, &packages)
            .unwrap_or_else(|e| panic!("{ext}: {e}"));
        let link = &m.links[m.link_index("arm").unwrap()];
        assert_eq!(link.visuals.len(), 1, "{ext}");
        assert_eq!(link.collisions.len(), 1, "{ext}");
        let v = half_extents(&link.visuals[0].shape);
        assert!(
            (v[0] - 0.025).abs() < 1e-6 && (v[1] - 0.05).abs() < 1e-6 && (v[2] - 0.15).abs() < 1e-6,
            "{ext}: {v:?}"
        );
        // The visual's centre: the mesh's (0, 0.1, 0) above the origin's 0.5 m.
        let t = link.visuals[0].shape.pose.translation;
        assert!(
            (t - DVec3::new(0.0, 0.1, 0.5)).length() < 1e-6,
            "{ext}: {t}"
        );
        // The collision is the mesh's convex hull, scaled ×2 along x: 0.1 half size.
        assert!(
            matches!(
                link.collisions[0].shape,
                toc_studio::geometry::Shape::Hull { .. }
            ),
            "{ext}: {:?}",
            link.collisions[0]
        );
        let c = half_extents(&link.collisions[0]);
        assert!(
            (c[1] - 0.1).abs() < 1e-6 || (c[0] - 0.1).abs() < 1e-6,
            "{ext}: {c:?}"
        );
        assert!(
            m.warnings.iter().any(|w| w.contains("2 mesh(es)")),
            "{:?}",
            m.warnings
        );
    }

    // Bad files: each error names the URDF, the link and the mesh.
    let urdf = dir.path().join("urdf").join("bad.urdf");
    let cases = [
        ("package://nowhere/m.stl", "package 'nowhere' is not known"),
        (
            "package://arm_description/meshes/missing.stl",
            "no such file",
        ),
        ("../arm_description/meshes/missing.obj", "no such file"),
    ];
    for (name, want) in cases {
        std::fs::write(&urdf, urdf_with_meshes(name, name)).unwrap();
        let e = RobotModel::from_urdf_file_with(&urdf, &packages)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.urdf") && e.contains("link 'arm'") && e.contains(want),
            "{e}"
        );
    }
    std::fs::write(
        pkg.join("meshes/broken.stl"),
        b"solid x\nfacet normal 0 0 0\nouter loop\nvertex 1 2\n",
    )
    .unwrap();
    std::fs::write(
        &urdf,
        urdf_with_meshes(
            "../arm_description/meshes/broken.stl",
            "../arm_description/meshes/broken.stl",
        ),
    )
    .unwrap();
    let e = RobotModel::from_urdf_file_with(&urdf, &packages)
        .unwrap_err()
        .to_string();
    assert!(e.contains("broken.stl"), "{e}");
}

/// A non-manifold collision mesh (an edge shared by three triangles) is an error naming the
/// file and the link, unless the profile accepts the file; a triangle soup with repeated
/// vertices and triangles (as STL stores it) is manifold; a flat mesh (no volume) gets its box;
/// a file that is not a mesh is an error naming it.
#[test]
fn non_manifold_meshes_are_errors_unless_accepted_and_a_bad_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let stl = |name: &str, tris: &[[[f64; 3]; 3]]| {
        let mut s = String::from("solid m\n");
        for t in tris {
            s.push_str("facet normal 0 0 0\nouter loop\n");
            for v in t {
                s.push_str(&format!("vertex {} {} {}\n", v[0], v[1], v[2]));
            }
            s.push_str("endloop\nendfacet\n");
        }
        s.push_str("endsolid m\n");
        std::fs::write(dir.path().join(name), s).unwrap();
    };
    // A tetrahedron with a fin: the edge (0,0,0)–(1,0,0) belongs to three triangles.
    let (o, x, y, z) = (
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    );
    stl(
        "fin.stl",
        &[
            [o, y, x],
            [o, x, z],
            [o, z, y],
            [x, y, z],
            [o, x, [0.05, -0.1, 0.05]],
        ],
    );
    // The same tetrahedron without the fin, one face repeated.
    stl(
        "tet.stl",
        &[[o, y, x], [o, x, z], [o, z, y], [x, y, z], [x, y, z]],
    );
    stl("flat.stl", &[[o, x, y], [x, [0.1, 0.1, 0.0], y]]);
    std::fs::write(dir.path().join("junk.stl"), b"\x00\x01 not a mesh").unwrap();
    let urdf = |mesh: &str| {
        let p = dir.path().join(format!("{mesh}.urdf"));
        std::fs::write(
            &p,
            urdf_with_meshes(mesh, mesh).replace(" scale=\"2 1 1\"", ""),
        )
        .unwrap();
        p
    };
    let fin = urdf("fin.stl");
    let e = RobotModel::from_urdf_file(&fin).unwrap_err().to_string();
    assert!(
        e.contains("fin.stl")
            && e.contains("link 'arm'")
            && e.contains("not a manifold mesh")
            && e.contains("1 edge(s)")
            && e.contains("non_manifold_ok"),
        "{e}"
    );
    let text = std::fs::read_to_string(&fin).unwrap();
    let packages = toc_studio::robot::mesh::PackagePaths::default();
    let m = RobotModel::from_urdf_text(&text, "fin", Some(&fin), &packages, &["fin.stl".into()])
        .expect("an accepted non-manifold mesh loads");
    let link = &m.links[m.link_index("arm").unwrap()];
    assert!(
        link.visuals[0]
            .mesh
            .as_ref()
            .is_some_and(|(t, _)| t.triangles.len() == 5)
    );
    assert!(matches!(
        link.collisions[0].shape,
        toc_studio::geometry::Shape::Hull { .. }
    ));
    assert!(link.collisions[0].shape.is_valid());
    let m = RobotModel::from_urdf_file(&urdf("tet.stl")).expect("a repeated triangle is no fault");
    let link = &m.links[m.link_index("arm").unwrap()];
    assert!(matches!(
        link.collisions[0].shape,
        toc_studio::geometry::Shape::Hull { .. }
    ));
    let m = RobotModel::from_urdf_file(&urdf("flat.stl")).expect("a flat mesh loads");
    let link = &m.links[m.link_index("arm").unwrap()];
    assert!(matches!(
        link.collisions[0].shape,
        toc_studio::geometry::Shape::Cuboid { .. }
    ));
    let e = RobotModel::from_urdf_file(&urdf("junk.stl"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("junk.stl") && e.contains("link 'arm'"), "{e}");
}

/// `solve_first` answers as the whole set does: some solution is accepted exactly when one of
/// `solve`'s is, whatever the hint, and the accepted one is of that set.
#[test]
fn solve_first_accepts_exactly_what_the_whole_set_would() {
    let m = pr2();
    let ik = Pr2ArmIk::new(&m, ArmSide::Left).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (mut pans, mut buf, mut all) = (Vec::new(), Vec::new(), Vec::new());
    let mut both = [0usize; 2];
    for _ in 0..300 {
        let q = random_arm(&mut rng, &ik);
        let torso = rng.random_range(0.0..=0.3);
        let target = ik.fk(&q, torso);
        let hint = rng.random_range(-0.7..2.3);
        // Accept a changing part of the set: an elbow bent more than a threshold.
        let bend = rng.random_range(-2.0..-0.2);
        ik.solve(&target, torso, 0.05, &mut all);
        let want = all.iter().any(|s| s[3] < bend);
        let mut seen = None;
        let got = ik.solve_first(&target, torso, 0.05, hint, &mut pans, &mut buf, &mut |s| {
            let ok = s[3] < bend;
            if ok {
                seen = Some(*s);
            }
            ok
        });
        assert_eq!(got.is_some(), want);
        if let Some(s) = seen {
            assert!(
                all.iter().any(|a| a == &s),
                "an accepted solution is one of solve's"
            );
            assert!(
                (s[0] - got.unwrap_or(f64::NAN)).abs() < 1e-9,
                "its pan is returned"
            );
        }
        both[usize::from(want)] += 1;
    }
    // Both answers occur, so the check can fail either way.
    assert!(both[0] > 20 && both[1] > 20, "{both:?}");
}
