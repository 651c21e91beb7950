<?xml version="1.0"?>
<!--
  The packing cell around the arm: the table, the open box and where the arm is mounted.
  Frames (REP 103: x forward from the robot, y left, z up, metres):
    world      floor under the arm base
    table      centre of the table top surface (top at z = 0.85, as in the BoxED rig)
    box        centre of the box's inner floor surface; inner 0.346 x 0.228 x 0.165 (x, y, z),
               walls 16 mm, floor 15 mm (must match config/catalog.yaml; a test checks it)
    arm_mount  where urdf/arm.urdf's base_link is bolted to the table
  All joints are fixed; every link with collision geometry becomes a fixed rigid body.
-->
<robot name="packing_cell">
  <material name="wood"><color rgba="0.72 0.58 0.42 1"/></material>
  <material name="cardboard"><color rgba="0.78 0.65 0.45 1"/></material>

  <link name="world"/>

  <joint name="world_to_table" type="fixed">
    <parent link="world"/><child link="table"/>
    <origin xyz="0.2 0 0.85" rpy="0 0 0"/>
  </joint>
  <link name="table">
    <visual><origin xyz="0 0 -0.025"/><geometry><box size="1.6 1.6 0.05"/></geometry><material name="wood"/></visual>
    <collision><origin xyz="0 0 -0.025"/><geometry><box size="1.6 1.6 0.05"/></geometry></collision>
    <visual><origin xyz="0 0 -0.45"/><geometry><box size="0.1 0.1 0.8"/></geometry><material name="wood"/></visual>
  </link>

  <joint name="world_to_box" type="fixed">
    <parent link="world"/><child link="box"/>
    <origin xyz="0.48 0 0.865" rpy="0 0 0"/>
  </joint>
  <link name="box">
    <!-- floor: outer footprint (0.346 + 2 x 0.016) x (0.228 + 2 x 0.016), 15 mm thick, below z = 0 -->
    <visual><origin xyz="0 0 -0.0075"/><geometry><box size="0.378 0.26 0.015"/></geometry><material name="cardboard"/></visual>
    <collision><origin xyz="0 0 -0.0075"/><geometry><box size="0.378 0.26 0.015"/></geometry></collision>
    <!-- walls along x (at +-y), 0.18 high from the floor's underside to the rim at z = 0.165 -->
    <visual><origin xyz="0 0.122 0.075"/><geometry><box size="0.378 0.016 0.18"/></geometry><material name="cardboard"/></visual>
    <collision><origin xyz="0 0.122 0.075"/><geometry><box size="0.378 0.016 0.18"/></geometry></collision>
    <visual><origin xyz="0 -0.122 0.075"/><geometry><box size="0.378 0.016 0.18"/></geometry><material name="cardboard"/></visual>
    <collision><origin xyz="0 -0.122 0.075"/><geometry><box size="0.378 0.016 0.18"/></geometry></collision>
    <!-- walls along y (at +-x) -->
    <visual><origin xyz="0.181 0 0.075"/><geometry><box size="0.016 0.228 0.18"/></geometry><material name="cardboard"/></visual>
    <collision><origin xyz="0.181 0 0.075"/><geometry><box size="0.016 0.228 0.18"/></geometry></collision>
    <visual><origin xyz="-0.181 0 0.075"/><geometry><box size="0.016 0.228 0.18"/></geometry><material name="cardboard"/></visual>
    <collision><origin xyz="-0.181 0 0.075"/><geometry><box size="0.016 0.228 0.18"/></geometry></collision>
  </link>

  <joint name="world_to_arm_mount" type="fixed">
    <parent link="world"/><child link="arm_mount"/>
    <origin xyz="0 0 0.85" rpy="0 0 0"/>
  </joint>
  <link name="arm_mount"/>
</robot>
