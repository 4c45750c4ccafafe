<?xml version="1.0"?>
<!-- A second, smaller parallel gripper for tests: fingers slide along the palm's Y axis, no
     <mimic> (two independent joints), no tool link (the tool frame is derived), collision meshes
     in OBJ through a package:// path and in STL through a relative path. Opening 10 to 70 mm. -->
<robot name="small_test_gripper">
  <link name="base">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision><geometry><cylinder radius="0.03" length="0.02"/></geometry></collision>
  </link>
  <link name="pad_a">
    <inertial>
      <origin xyz="0 -0.004 0.02"/>
      <mass value="0.02"/>
      <inertia ixx="0.000003" ixy="0" ixz="0" iyy="0.000003" iyz="0" izz="0.000001"/>
    </inertial>
    <collision><geometry><mesh filename="package://small_gripper/meshes/finger.obj"/></geometry></collision>
  </link>
  <link name="pad_b">
    <inertial>
      <origin xyz="0 0.004 0.02"/>
      <mass value="0.02"/>
      <inertia ixx="0.000003" ixy="0" ixz="0" iyy="0.000003" iyz="0" izz="0.000001"/>
    </inertial>
    <collision><geometry><mesh filename="meshes/finger.stl" scale="1 1 1"/></geometry></collision>
  </link>
  <joint name="pad_a_joint" type="prismatic">
    <parent link="base"/>
    <child link="pad_a"/>
    <origin xyz="0 -0.005 0.01" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.03" effort="8" velocity="0.05"/>
  </joint>
  <joint name="pad_b_joint" type="prismatic">
    <parent link="base"/>
    <child link="pad_b"/>
    <origin xyz="0 0.005 0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.03" effort="8" velocity="0.05"/>
  </joint>
</robot>
