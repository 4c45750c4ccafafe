<?xml version="1.0"?>
<!-- An articulated object (two links and a joint): not an object simgrasp reads. -->
<robot name="scissors">
  <link name="blade_a">
    <collision><geometry><mesh filename="screwdriver/meshes/screwdriver.obj"/></geometry></collision>
  </link>
  <link name="blade_b">
    <collision><geometry><mesh filename="screwdriver/meshes/screwdriver.obj"/></geometry></collision>
  </link>
  <joint name="pivot" type="revolute">
    <parent link="blade_a"/><child link="blade_b"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
