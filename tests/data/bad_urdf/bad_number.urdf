<?xml version="1.0"?>
<!-- A word where a number belongs. -->
<robot name="bad_number">
  <link name="base"/>
  <link name="arm"/>
  <joint name="lift" type="prismatic">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 zero 0.5"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
