<?xml version="1.0"?>
<!-- A single-link object URDF in the layout of PyBullet's object sets (pybullet-object-models,
     YCB): collision and visual mesh, <inertial> mass, <contact> friction. The mesh is
     scenes/meshes/screwdriver.obj, copied. -->
<robot name="screwdriver">
  <link name="screwdriver_link">
    <contact>
      <lateral_friction value="0.45"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.085"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://screwdriver/meshes/screwdriver.obj" scale="1 1 1"/></geometry>
      <material name="handle"><color rgba="0.8 0.2 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://screwdriver/meshes/screwdriver.obj" scale="1 1 1"/></geometry>
    </collision>
  </link>
</robot>
