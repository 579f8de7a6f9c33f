<?xml version="1.0"?>
<!--
  arm4: a small 4-joint arm for the spatial FMUs (fmu_build with the URDF examples/robots/arm4.urdf and the tip link tool0;
  its robot file arm4.toml beside it is read by default).
  A turntable (joint1, about z) carrying a shoulder, an elbow and a wrist that all pitch (about y);
  at zero angles every link points straight up (z).

  The numbers are assumed, not taken from a real robot: lengths and masses sized like a light
  arm of about 1 m reach from the shoulder and 7 kg moving mass (the order of a 3 kg payload cobot), each mass
  including its joint's actuator. Each link is taken as a uniform solid cylinder of the radius r
  and length L given beside it, its centre of mass at the cylinder's middle, so its inertia about
  that centre is m(3r² + L²)/12 across the axis (ixx, iyy) and m r²/2 along it (izz).
  The <dynamics> of the rigid joints 2 and 4 (viscous damping, Coulomb friction) are assumed too;
  the elastic joints 1 and 3 get theirs on the motor side from arm4.toml.
-->
<robot name="arm4">
  <!-- The fixed base (contributes nothing to the dynamics): r 0.08, L 0.10, 4 kg. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00973333" ixy="0" ixz="0" iyy="0.00973333" iyz="0" izz="0.0128"/>
    </inertial>
  </link>
  <!-- Turntable housing with the shoulder actuator: r 0.06, L 0.15, 2.0 kg. -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.00555" ixy="0" ixz="0" iyy="0.00555" iyz="0" izz="0.0036"/>
    </inertial>
  </link>
  <!-- Upper arm with the elbow actuator: r 0.045, L 0.40, 2.5 kg. -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.034599" ixy="0" ixz="0" iyy="0.034599" iyz="0" izz="0.00253125"/>
    </inertial>
  </link>
  <!-- Forearm with the wrist actuator: r 0.04, L 0.35, 1.6 kg. -->
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.0169733" ixy="0" ixz="0" iyy="0.0169733" iyz="0" izz="0.00128"/>
    </inertial>
  </link>
  <!-- Wrist: r 0.035, L 0.10, 0.7 kg. -->
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.000797708" ixy="0" ixz="0" iyy="0.000797708" iyz="0" izz="0.00042875"/>
    </inertial>
  </link>
  <!-- Tool flange, fixed to the wrist (merged into link4): r 0.04, L 0.02, 0.2 kg. -->
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="8.66667e-05" ixy="0" ixz="0" iyy="8.66667e-05" iyz="0" izz="0.00016"/>
    </inertial>
  </link>
  <!-- The tool centre point, 0.1 beyond the flange face: massless. -->
  <link name="tool0"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="60" velocity="2.0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="60" velocity="2.0"/>
    <dynamics damping="1.0" friction="0.5"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="2.5"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="3.0"/>
    <dynamics damping="0.2" friction="0.1"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link4"/>
    <child link="flange"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
</robot>
