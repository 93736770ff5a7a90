<?xml version="1.0"?>
<!-- "hinge" is not a URDF joint type. -->
<robot name="unknown_type">
  <link name="base"/>
  <link name="arm"/>
  <joint name="shoulder" type="hinge">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
