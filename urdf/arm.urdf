<?xml version="1.0"?>
<!--
  The packing cell's arm: a 6-DOF manipulator with UR5 link lengths (shoulder 0.089159, upper arm
  0.425, forearm 0.39225, wrist offsets 0.093 / 0.09465 / 0.0823, shoulder offsets 0.13585 / -0.1197)
  and a parallel-jaw gripper (two prismatic fingers, a tool-centre-point link `tcp`).

  Zero configuration: the arm stands straight up ("candle"), every link frame parallel to base_link.
  Revolute axes: shoulder_pan z, shoulder_lift y, elbow y, wrist_1 y, wrist_2 z, wrist_3 y.
  `tool0` is the flange: its z axis is the wrist_3 axis (out of the flange); the gripper hangs along
  tool0 +z, the jaws close along tool0 y, `tcp` sits between the finger tips.
  Primitive visual and collision geometry, so RViz / Foxglove draw it without meshes.
  Every link carries an inertial so no link is squeezed away by the loader.
-->
<robot name="packing_arm">
  <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="blue"><color rgba="0.2 0.35 0.7 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="base_link">
    <inertial><origin xyz="0 0 0.045"/><mass value="4.0"/>
      <inertia ixx="0.0061" ixy="0" ixz="0" iyy="0.0061" iyz="0" izz="0.0113"/></inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.075" length="0.09"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.075" length="0.09"/></geometry></collision>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0"/><mass value="3.7"/>
      <inertia ixx="0.0103" ixy="0" ixz="0" iyy="0.0103" iyz="0" izz="0.0067"/></inertial>
    <visual><origin xyz="0 0.06 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0.06 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry></collision>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0.2125"/><mass value="8.393"/>
      <inertia ixx="0.1339" ixy="0" ixz="0" iyy="0.1339" iyz="0" izz="0.0151"/></inertial>
    <visual><origin xyz="0 0 0.2125"/><geometry><cylinder radius="0.054" length="0.425"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.2125"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></collision>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0.196"/><mass value="2.275"/>
      <inertia ixx="0.0312" ixy="0" ixz="0" iyy="0.0312" iyz="0" izz="0.0041"/></inertial>
    <visual><origin xyz="0 0 0.196"/><geometry><cylinder radius="0.04" length="0.392"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0 0.196"/><geometry><cylinder radius="0.04" length="0.392"/></geometry></collision>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0.05 0"/><mass value="1.219"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0021" iyz="0" izz="0.0021"/></inertial>
    <visual><origin xyz="0 0.05 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.04" length="0.11"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.05 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.04" length="0.11"/></geometry></collision>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="1.219"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0021" iyz="0" izz="0.0021"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.04" length="0.11"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.04" length="0.11"/></geometry></collision>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0.06 0"/><mass value="0.1879"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
    <visual><origin xyz="0 0.06 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.04" length="0.045"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.06 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.04" length="0.045"/></geometry></collision>
  </link>

  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.5708 0 0"/>
  </joint>
  <link name="tool0">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000001" iyz="0" izz="0.000001"/></inertial>
  </link>

  <joint name="gripper_mount_joint" type="fixed">
    <parent link="tool0"/><child link="gripper_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_base">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.5"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0012"/></inertial>
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.05 0.17 0.06"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.05 0.17 0.06"/></geometry></collision>
  </link>

  <!-- Finger joint value = distance of the finger's inner face from the jaw centre (half the opening). -->
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_base"/><child link="left_finger"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.075" effort="100" velocity="0.2"/>
  </joint>
  <link name="left_finger">
    <inertial><origin xyz="0 0.006 0.045"/><mass value="0.05"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.000003"/></inertial>
    <visual><origin xyz="0 0.006 0.045"/><geometry><box size="0.02 0.012 0.09"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.006 0.045"/><geometry><box size="0.02 0.012 0.09"/></geometry></collision>
  </link>

  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_base"/><child link="right_finger"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.075" effort="100" velocity="0.2"/>
  </joint>
  <link name="right_finger">
    <inertial><origin xyz="0 -0.006 0.045"/><mass value="0.05"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.000003"/></inertial>
    <visual><origin xyz="0 -0.006 0.045"/><geometry><box size="0.02 0.012 0.09"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 -0.006 0.045"/><geometry><box size="0.02 0.012 0.09"/></geometry></collision>
  </link>

  <joint name="tcp_joint" type="fixed">
    <parent link="gripper_base"/><child link="tcp"/>
    <origin xyz="0 0 0.14" rpy="0 0 0"/>
  </joint>
  <link name="tcp">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000001" iyz="0" izz="0.000001"/></inertial>
  </link>
</robot>
