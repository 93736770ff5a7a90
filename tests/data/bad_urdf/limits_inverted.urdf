<?xml version="1.0"?>
<!-- Lower limit above the upper limit. -->
<robot name="limits_inverted">
  <link name="base"/>
  <link name="arm"/>
  <joint name="wrist" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="1.5" upper="-1.5" effort="1" velocity="1"/>
  </joint>
</robot>
