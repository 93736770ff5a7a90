//! The robot's links against the world and against itself.

/// The right arm's parked (tucked) pose: joint name and value (rad).
pub const DEFAULT_PARKED_RIGHT_ARM: [(&str, f64); 7] = [
    ("r_shoulder_pan_joint", -0.0236),
    ("r_shoulder_lift_joint", 1.1072),
    ("r_upper_arm_roll_joint", -1.5567),
    ("r_elbow_flex_joint", -2.1244),
    ("r_forearm_roll_joint", -1.4175),
    ("r_wrist_flex_joint", -1.8417),
    ("r_wrist_roll_joint", 0.2144),
];
