<?xml version="1.0"?>
<!-- A revolute joint without its <limit>. -->
<robot name="missing_limit">
  <link name="base"/>
  <link name="arm"/>
  <joint name="pan" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
