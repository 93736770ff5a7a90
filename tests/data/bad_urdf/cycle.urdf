<?xml version="1.0"?>
<!-- Links a and b are each other's parent: a loop cut off from the root. -->
<robot name="cycle">
  <link name="base"/>
  <link name="a"/>
  <link name="b"/>
  <joint name="a_to_b" type="fixed">
    <parent link="a"/>
    <child link="b"/>
  </joint>
  <joint name="b_to_a" type="continuous">
    <parent link="b"/>
    <child link="a"/>
    <axis xyz="1 0 0"/>
  </joint>
</robot>
