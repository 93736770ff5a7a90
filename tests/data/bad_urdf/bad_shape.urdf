<?xml version="1.0"?>
<!-- A collision box with a zero side. -->
<robot name="bad_shape">
  <link name="base">
    <collision>
      <geometry><box size="0.1 0 0.1"/></geometry>
    </collision>
  </link>
</robot>
