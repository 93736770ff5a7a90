<?xml version="1.0"?>
<!-- A NaN in a joint origin. -->
<robot name="nan_origin">
  <link name="base"/>
  <link name="arm"/>
  <joint name="elbow" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0.4 NaN 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="0" effort="1" velocity="1"/>
  </joint>
</robot>
