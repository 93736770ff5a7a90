<?xml version="1.0"?>
<!-- A floating joint: valid URDF, but not a joint a kinematic chain can use. -->
<robot name="floating">
  <link name="world"/>
  <link name="body"/>
  <joint name="free_flyer" type="floating">
    <parent link="world"/>
    <child link="body"/>
  </joint>
</robot>
