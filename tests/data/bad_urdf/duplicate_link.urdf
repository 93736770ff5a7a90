<?xml version="1.0"?>
<!-- Two links called "arm". -->
<robot name="duplicate_link">
  <link name="base"/>
  <link name="arm"/>
  <link name="arm"/>
  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="arm"/>
  </joint>
</robot>
