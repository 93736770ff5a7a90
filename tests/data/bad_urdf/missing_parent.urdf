<?xml version="1.0"?>
<!-- Joint j2 names a parent link that is never defined. -->
<robot name="missing_parent">
  <link name="base"/>
  <link name="arm"/>
  <link name="hand"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="forearm"/>
    <child link="hand"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
