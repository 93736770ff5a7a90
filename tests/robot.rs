//! Robot model, kinematics and IK: known values, round trips, cross-checks, bad input.

use glam::{DQuat, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use toc_studio::geometry::Pose;
use toc_studio::robot::{
    ArmSide, DEFAULT_IK_STEP, JointKind, NumericIk, PR2_ARM_JOINTS, Pr2ArmIk, RobotError,
    RobotModel, pose_distance, wrap_angle,
};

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
