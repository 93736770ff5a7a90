<?xml version="1.0"?>
<!--
  PR2 kinematic model for TOC Studio.

  Joint origins, axes and limits follow the published PR2 description (pr2_description xacro):
  every joint origin has rpy = 0, so at q = 0 all link frames are parallel to base_link and the
  arms point along +x. Lengths: pan->lift 0.1, upper arm 0.4, forearm 0.321, wrist->tool 0.18.

  Geometry is a set of primitives (boxes, cylinders, capsules) approximating the collision meshes,
  sized from their bounding boxes and kept a little conservative. Cylinders and capsules run along
  their local z; the rpy of a geometry origin turns them onto the link x or y axis. A capsule
  "length" is the length of its cylindrical part (the caps add one radius at each end).
  Links one or two movable joints apart (e.g. upper arm and forearm around the elbow) may
  overlap by design; self-collision checks should skip such pairs.

  The gripper fingers are plain revolute joints (no mimic); their tips are fixed to them.
  The right arm mirrors the left: shoulder at y = -0.188, pan and upper-arm-roll limits negated.
-->
<robot name="pr2">
  <material name="pr2_light_grey"><color rgba="0.82 0.82 0.82 1"/></material>
  <material name="pr2_dark_grey"><color rgba="0.26 0.27 0.29 1"/></material>
  <material name="pr2_red"><color rgba="0.62 0.13 0.11 1"/></material>
  <material name="pr2_black"><color rgba="0.08 0.08 0.09 1"/></material>

  <!-- ================= base ================= -->
  <!-- Floor frame: the base's centre on the floor. TOC places this link at (x, y, yaw). -->
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.051" rpy="0 0 0"/>
  </joint>
  <!-- Base: the 0.668 x 0.668 footprint (top 0.286 above the floor, under the shoulders at the lowest torso), plus the fixed rear housing of the torso lift. -->
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.1175" rpy="0 0 0"/>
      <geometry><box size="0.668 0.668 0.235"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.262 0 0.4455" rpy="0 0 0"/>
      <geometry><box size="0.144 0.4 0.421"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <visual>
      <origin xyz="0.2246 0.2246 0.0238" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.0748" length="0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <visual>
      <origin xyz="0.2246 -0.2246 0.0238" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.0748" length="0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <visual>
      <origin xyz="-0.2246 0.2246 0.0238" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.0748" length="0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <visual>
      <origin xyz="-0.2246 -0.2246 0.0238" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.0748" length="0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1175" rpy="0 0 0"/>
      <geometry><box size="0.668 0.668 0.235"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.262 0 0.4455" rpy="0 0 0"/>
      <geometry><box size="0.144 0.4 0.421"/></geometry>
    </collision>
  </link>

  <!-- ================= torso and head ================= -->
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="-0.05 0 0.739675" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.33" effort="10000" velocity="0.013"/>
    <safety_controller soft_lower_limit="0.0115" soft_upper_limit="0.325" k_position="100" k_velocity="10"/>
  </joint>
  <!-- Torso: the spine behind the shoulders and a narrow plate between them. -->
  <link name="torso_lift_link">
    <visual>
      <origin xyz="-0.194 0 -0.096" rpy="0 0 0"/>
      <geometry><box size="0.188 0.4 0.82"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.04 0 -0.128" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.756"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.194 0 -0.096" rpy="0 0 0"/>
      <geometry><box size="0.188 0.4 0.82"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04 0 -0.128" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.756"/></geometry>
    </collision>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="-0.01707 0 0.38145" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.007" upper="3.007" effort="6" velocity="6"/>
  </joint>
  <link name="head_pan_link">
    <visual>
      <origin xyz="0.016 0 0.0065" rpy="0 0 0"/>
      <geometry><box size="0.258 0.32 0.145"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <collision>
      <origin xyz="0.016 0 0.0065" rpy="0 0 0"/>
      <geometry><box size="0.258 0.32 0.145"/></geometry>
    </collision>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.068 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.4712" upper="1.3963" effort="100" velocity="5"/>
  </joint>
  <link name="head_tilt_link">
    <visual>
      <origin xyz="-0.051 0 0.1005" rpy="0 0 0"/>
      <geometry><box size="0.264 0.294 0.109"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.051 0 0.1005" rpy="0 0 0"/>
      <geometry><box size="0.264 0.294 0.109"/></geometry>
    </collision>
  </link>

  <!-- ================= left arm ================= -->
  <joint name="l_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="l_shoulder_pan_link"/>
    <origin xyz="0 0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.714602" upper="2.285398" effort="30" velocity="2.088"/>
    <safety_controller soft_lower_limit="-0.564602" soft_upper_limit="2.135398" k_position="100" k_velocity="10"/>
  </joint>
  <!-- Shoulder housing around the pan axis, narrower below the lift joint. -->
  <link name="l_shoulder_pan_link">
    <visual>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.272"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.02 0 -0.3105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.361"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.272"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.02 0 -0.3105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.361"/></geometry>
    </collision>
  </link>
  <joint name="l_shoulder_lift_joint" type="revolute">
    <parent link="l_shoulder_pan_link"/>
    <child link="l_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30" velocity="2.082"/>
    <safety_controller soft_lower_limit="-0.3536" soft_upper_limit="1.2963" k_position="100" k_velocity="10"/>
  </joint>
  <link name="l_shoulder_lift_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.125" length="0.154"/></geometry>
      <material name="pr2_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.125" length="0.154"/></geometry>
    </collision>
  </link>
  <joint name="l_upper_arm_roll_joint" type="revolute">
    <parent link="l_shoulder_lift_link"/>
    <child link="l_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="3.9" effort="30" velocity="3.27"/>
    <safety_controller soft_lower_limit="-0.65" soft_upper_limit="3.75" k_position="100" k_velocity="10"/>
  </joint>
  <link name="l_upper_arm_roll_link"/>
  <joint name="l_upper_arm_joint" type="fixed">
    <parent link="l_upper_arm_roll_link"/>
    <child link="l_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Upper arm: capsule from 0.04 to 0.48 along x. -->
  <link name="l_upper_arm_link">
    <visual>
      <origin xyz="0.26 0 0" rpy="0 1.5707963268 0"/>
      <geometry><capsule radius="0.08" length="0.28"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.26 0 0" rpy="0 1.5707963268 0"/>
      <geometry><capsule radius="0.08" length="0.28"/></geometry>
    </collision>
  </link>
  <joint name="l_elbow_flex_joint" type="revolute">
    <parent link="l_upper_arm_link"/>
    <child link="l_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0" effort="30" velocity="3.3"/>
    <safety_controller soft_lower_limit="-2.1213" soft_upper_limit="-0.15" k_position="100" k_velocity="10"/>
  </joint>
  <link name="l_elbow_flex_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.08" length="0.094"/></geometry>
      <material name="pr2_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.08" length="0.094"/></geometry>
    </collision>
  </link>
  <joint name="l_forearm_roll_joint" type="continuous">
    <parent link="l_elbow_flex_link"/>
    <child link="l_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
  </joint>
  <link name="l_forearm_roll_link">
    <visual>
      <origin xyz="0.0415 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.041" length="0.131"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.0415 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.041" length="0.131"/></geometry>
    </collision>
  </link>
  <joint name="l_forearm_joint" type="fixed">
    <parent link="l_forearm_roll_link"/>
    <child link="l_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Forearm: 0.06 m cylinder up to the wrist clevis. -->
  <link name="l_forearm_link">
    <visual>
      <origin xyz="0.195 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.06" length="0.21"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.195 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.06" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="l_wrist_flex_joint" type="revolute">
    <parent link="l_forearm_link"/>
    <child link="l_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0" effort="10" velocity="3.078"/>
    <safety_controller soft_lower_limit="-2" soft_upper_limit="-0.1" k_position="100" k_velocity="10"/>
  </joint>
  <link name="l_wrist_flex_link">
    <visual>
      <origin xyz="-0.005 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.084"/></geometry>
      <material name="pr2_red"/>
    </visual>
    <collision>
      <origin xyz="-0.005 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.084"/></geometry>
    </collision>
  </link>
  <joint name="l_wrist_roll_joint" type="continuous">
    <parent link="l_wrist_flex_link"/>
    <child link="l_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
  </joint>
  <link name="l_wrist_roll_link"/>
  <joint name="l_gripper_palm_joint" type="fixed">
    <parent link="l_wrist_roll_link"/>
    <child link="l_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Palm. -->
  <link name="l_gripper_palm_link">
    <visual>
      <origin xyz="0.0775 0 0" rpy="0 0 0"/>
      <geometry><box size="0.105 0.106 0.054"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.0775 0 0" rpy="0 0 0"/>
      <geometry><box size="0.105 0.106 0.054"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_l_finger_joint" type="revolute">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_l_finger_link"/>
    <origin xyz="0.07691 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.548" effort="1000" velocity="0.5"/>
  </joint>
  <link name="l_gripper_l_finger_link">
    <visual>
      <origin xyz="0.04 0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.04 0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_l_finger_tip_joint" type="fixed">
    <parent link="l_gripper_l_finger_link"/>
    <child link="l_gripper_l_finger_tip_link"/>
    <origin xyz="0.09137 0.00495 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_l_finger_tip_link">
    <visual>
      <origin xyz="0.0055 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.0055 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_r_finger_joint" type="revolute">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_r_finger_link"/>
    <origin xyz="0.07691 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.548" effort="1000" velocity="0.5"/>
  </joint>
  <link name="l_gripper_r_finger_link">
    <visual>
      <origin xyz="0.04 -0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.04 -0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_r_finger_tip_joint" type="fixed">
    <parent link="l_gripper_r_finger_link"/>
    <child link="l_gripper_r_finger_tip_link"/>
    <origin xyz="0.09137 -0.00495 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_r_finger_tip_link">
    <visual>
      <origin xyz="0.0055 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.0055 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_tool_joint" type="fixed">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Tool frame: between the finger tips; x is the approach direction. -->
  <link name="l_gripper_tool_frame"/>

  <!-- ================= right arm ================= -->
  <joint name="r_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="r_shoulder_pan_link"/>
    <origin xyz="0 -0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.285398" upper="0.714602" effort="30" velocity="2.088"/>
    <safety_controller soft_lower_limit="-2.135398" soft_upper_limit="0.564602" k_position="100" k_velocity="10"/>
  </joint>
  <!-- Shoulder housing around the pan axis, narrower below the lift joint. -->
  <link name="r_shoulder_pan_link">
    <visual>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.272"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.02 0 -0.3105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.361"/></geometry>
      <material name="pr2_light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.272"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.02 0 -0.3105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.361"/></geometry>
    </collision>
  </link>
  <joint name="r_shoulder_lift_joint" type="revolute">
    <parent link="r_shoulder_pan_link"/>
    <child link="r_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30" velocity="2.082"/>
    <safety_controller soft_lower_limit="-0.3536" soft_upper_limit="1.2963" k_position="100" k_velocity="10"/>
  </joint>
  <link name="r_shoulder_lift_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.125" length="0.154"/></geometry>
      <material name="pr2_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.125" length="0.154"/></geometry>
    </collision>
  </link>
  <joint name="r_upper_arm_roll_joint" type="revolute">
    <parent link="r_shoulder_lift_link"/>
    <child link="r_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.9" upper="0.8" effort="30" velocity="3.27"/>
    <safety_controller soft_lower_limit="-3.75" soft_upper_limit="0.65" k_position="100" k_velocity="10"/>
  </joint>
  <link name="r_upper_arm_roll_link"/>
  <joint name="r_upper_arm_joint" type="fixed">
    <parent link="r_upper_arm_roll_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Upper arm: capsule from 0.04 to 0.48 along x. -->
  <link name="r_upper_arm_link">
    <visual>
      <origin xyz="0.26 0 0" rpy="0 1.5707963268 0"/>
      <geometry><capsule radius="0.08" length="0.28"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.26 0 0" rpy="0 1.5707963268 0"/>
      <geometry><capsule radius="0.08" length="0.28"/></geometry>
    </collision>
  </link>
  <joint name="r_elbow_flex_joint" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0" effort="30" velocity="3.3"/>
    <safety_controller soft_lower_limit="-2.1213" soft_upper_limit="-0.15" k_position="100" k_velocity="10"/>
  </joint>
  <link name="r_elbow_flex_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.08" length="0.094"/></geometry>
      <material name="pr2_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.08" length="0.094"/></geometry>
    </collision>
  </link>
  <joint name="r_forearm_roll_joint" type="continuous">
    <parent link="r_elbow_flex_link"/>
    <child link="r_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
  </joint>
  <link name="r_forearm_roll_link">
    <visual>
      <origin xyz="0.0415 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.041" length="0.131"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.0415 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.041" length="0.131"/></geometry>
    </collision>
  </link>
  <joint name="r_forearm_joint" type="fixed">
    <parent link="r_forearm_roll_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Forearm: 0.06 m cylinder up to the wrist clevis. -->
  <link name="r_forearm_link">
    <visual>
      <origin xyz="0.195 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.06" length="0.21"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.195 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.06" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="r_wrist_flex_joint" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0" effort="10" velocity="3.078"/>
    <safety_controller soft_lower_limit="-2" soft_upper_limit="-0.1" k_position="100" k_velocity="10"/>
  </joint>
  <link name="r_wrist_flex_link">
    <visual>
      <origin xyz="-0.005 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.084"/></geometry>
      <material name="pr2_red"/>
    </visual>
    <collision>
      <origin xyz="-0.005 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.084"/></geometry>
    </collision>
  </link>
  <joint name="r_wrist_roll_joint" type="continuous">
    <parent link="r_wrist_flex_link"/>
    <child link="r_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
  </joint>
  <link name="r_wrist_roll_link"/>
  <joint name="r_gripper_palm_joint" type="fixed">
    <parent link="r_wrist_roll_link"/>
    <child link="r_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Palm. -->
  <link name="r_gripper_palm_link">
    <visual>
      <origin xyz="0.0775 0 0" rpy="0 0 0"/>
      <geometry><box size="0.105 0.106 0.054"/></geometry>
      <material name="pr2_dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.0775 0 0" rpy="0 0 0"/>
      <geometry><box size="0.105 0.106 0.054"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_l_finger_joint" type="revolute">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_l_finger_link"/>
    <origin xyz="0.07691 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.548" effort="1000" velocity="0.5"/>
  </joint>
  <link name="r_gripper_l_finger_link">
    <visual>
      <origin xyz="0.04 0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.04 0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_l_finger_tip_joint" type="fixed">
    <parent link="r_gripper_l_finger_link"/>
    <child link="r_gripper_l_finger_tip_link"/>
    <origin xyz="0.09137 0.00495 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_l_finger_tip_link">
    <visual>
      <origin xyz="0.0055 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.0055 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_r_finger_joint" type="revolute">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_r_finger_link"/>
    <origin xyz="0.07691 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.548" effort="1000" velocity="0.5"/>
  </joint>
  <link name="r_gripper_r_finger_link">
    <visual>
      <origin xyz="0.04 -0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.04 -0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.04"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_r_finger_tip_joint" type="fixed">
    <parent link="r_gripper_r_finger_link"/>
    <child link="r_gripper_r_finger_tip_link"/>
    <origin xyz="0.09137 -0.00495 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_r_finger_tip_link">
    <visual>
      <origin xyz="0.0055 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
      <material name="pr2_black"/>
    </visual>
    <collision>
      <origin xyz="0.0055 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.051 0.032 0.022"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_tool_joint" type="fixed">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Tool frame: between the finger tips; x is the approach direction. -->
  <link name="r_gripper_tool_frame"/>
</robot>
