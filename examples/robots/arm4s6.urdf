<?xml version="1.0"?>
<!--
  arm4s6: the 4-joint arm of scenario S6-space (examples/scenarios/s6_space.toml), built with
  fmu_build with the URDF examples/robots/arm4s6.urdf and the tip link tool0 (its robot file
  arm4s6.toml beside it, read by default: joints 1-3 rigid, joint 4 elastic, no gravity).
  It is the arm of tests/spatial_compensation.rs as a URDF: a base yaw (joint1, about z), then
  a shoulder and an elbow that pitch (about y) and a wrist joint about the tilted axis
  (0.3, 1, 0.2) (fmu_build normalises it), so that the chain is not planar; at zero angles every
  link points straight up (z).

  The numbers are assumed, not a real robot's: the proportions of the thesis' chapter-6 arm with
  S6-line-midmass' mass distribution, in space. The shoulder sits 0.3 m above the base joint
  (link1: 5 kg on the yaw axis, centred at 0.15 m), then three links of 1 m with 10 kg each,
  centred mid-link (mass away from the tips, where the compensation has authority: on the
  thesis arm, mass at the tip, it has none). Each link's inertia about its centre of mass is a
  thin rod's, m L^2 / 12 across its axis, and 0.002 m along it (m the mass in kg; so that the
  tensor is positive definite). The tool point tool0 is 1 m beyond joint 4, at the end of link 4.
-->
<robot name="arm4s6">
  <link name="base_link"/>
  <!-- Yaw column: 5 kg, 0.3 m, centre of mass at 0.15 m; m L^2 / 12 = 0.0375 across, 0.01 along. -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0375" ixy="0" ixz="0" iyy="0.0375" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <!-- Upper arm: 10 kg, 1 m, mid-link; m L^2 / 12 = 10/12 across, 0.02 along. -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8333333333333334" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <!-- Forearm: as the upper arm. -->
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8333333333333334" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <!-- Hand link behind the elastic wrist: as the upper arm. -->
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8333333333333334" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <!-- The tool point at the end of link 4: massless. -->
  <link name="tool0"/>

  <!-- Continuous joints: the FMUs carry no joint limits. -->
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="joint4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <axis xyz="0.3 1 0.2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link4"/>
    <child link="tool0"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
  </joint>
</robot>
