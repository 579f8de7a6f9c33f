<?xml version="1.0"?>
<!--
  panda_like: a rigid 7-joint arm of the Franka Emika Panda's proportions for S4-space
  (examples/scenarios/s4_space.toml), built with fmu_build with this URDF and the tip link tool0
  (its robot file panda_like.toml beside it is read by default), into dist/panda_like.
  The joint placements follow the Panda's published kinematics (d1 = 0.333 m, d3 = 0.316 m,
  a4 = 0.0825 m, d5 = 0.384 m, a7 = 0.088 m, the axes of the modified DH convention). The link
  masses, centres of mass and inertia tensors are ASSUMED numbers of the Panda's order
  (rounded, diagonal tensors), not the robot's identified or published inertial data; this is
  not a model of the real robot. Link 7 carries the hand's mass; the tool point tool0 is
  0.2104 m along the flange axis (flange 0.107 m + a hand's TCP 0.1034 m) and 0.06 m off it: on
  the axis, joint 7 would turn the hand about it without moving the tip, L would hardly depend
  on it, and the self-motion of S4-space would drift (tests/spatial_impact.rs).
-->
<robot name="panda_like">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.7" ixy="0" ixz="0" iyy="0.7" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0 -0.03 0" rpy="0 0 0"/>
      <mass value="0.65"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.028" iyz="0" izz="0.026"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.03 0.04 -0.07" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.037" ixy="0" ixz="0" iyy="0.036" iyz="0" izz="0.011"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="-0.05 0.1 0.03" rpy="0 0 0"/>
      <mass value="3.6"/>
      <inertia ixx="0.026" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.028"/>
    </inertial>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="-0.01 0.04 -0.04" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.036" ixy="0" ixz="0" iyy="0.029" iyz="0" izz="0.009"/>
    </inertial>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0.06 -0.01 -0.01" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.007"/>
    </inertial>
  </link>
  <link name="tool0"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.0"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.0"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.0"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.0"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.0"/>
  </joint>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.0"/>
  </joint>
  <joint name="tool0_joint" type="fixed">
    <parent link="link7"/>
    <child link="tool0"/>
    <origin xyz="0.06 0 0.2104" rpy="0 0 0"/>
  </joint>
</robot>
