<?xml version="1.0"?>
<!-- simgrasp's parallel-plate gripper: a palm and two fingers on prismatic joints along the palm's X
     axis; the right finger mimics the left. Opening 0 to 0.10 m between the pads, 15 N per finger.
     Palm frame: Z points from the palm towards the fingertips (the approach direction), X along
     the closing direction. The fixed link `tool` is the tool frame: midway between the fingertips.
     Collision geometry matches the visuals. -->
<robot name="simgrasp_parallel_gripper">
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <material name="pad"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0007" iyz="0" izz="0.0008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.05 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.05 0.03"/></geometry>
    </collision>
  </link>

  <link name="finger_left">
    <inertial>
      <origin xyz="-0.006 0 0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.000004"/>
    </inertial>
    <visual>
      <origin xyz="-0.006 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.03 0.06"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="-0.006 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.03 0.06"/></geometry>
    </collision>
  </link>

  <link name="finger_right">
    <inertial>
      <origin xyz="0.006 0 0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.000004"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.03 0.06"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.03 0.06"/></geometry>
    </collision>
  </link>

  <link name="tool"/>

  <!-- q = 0: pads touching at the centre; q = 0.05: 0.10 m apart. -->
  <joint name="finger_left_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_left"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.05" effort="15" velocity="0.1"/>
  </joint>

  <joint name="finger_right_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_right"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.05" effort="15" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="1" offset="0"/>
  </joint>

  <joint name="tool_joint" type="fixed">
    <parent link="palm"/>
    <child link="tool"/>
    <origin xyz="0 0 0.075" rpy="0 0 0"/>
  </joint>
</robot>
