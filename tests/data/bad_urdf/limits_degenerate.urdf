<?xml version="1.0"?>
<!-- A joint range of 18 nanometres: accepted by a URDF reader, usable by nothing. -->
<robot name="limits_degenerate">
  <link name="base"/>
  <link name="torso"/>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base"/>
    <child link="torso"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.0000000184" effort="1" velocity="1"/>
  </joint>
</robot>
