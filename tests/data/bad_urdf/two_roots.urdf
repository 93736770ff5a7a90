<?xml version="1.0"?>
<!-- Link "tool" is attached to nothing, so the tree has two roots. -->
<robot name="two_roots">
  <link name="base"/>
  <link name="arm"/>
  <link name="tool"/>
  <joint name="j1" type="prismatic">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" effort="1" velocity="1"/>
  </joint>
</robot>
