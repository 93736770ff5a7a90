<?xml version="1.0"?>
<!-- The <link name="arm"> element is never closed. -->
<robot name="malformed">
  <link name="base"/>
  <link name="arm">
    <visual>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
    </visual>
  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="arm"/>
  </joint>
</robot>
