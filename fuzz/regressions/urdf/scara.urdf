<?xml version="1.0"?>
<!-- The seed SCARA of formulation §3 (docs/formulation.md) (RRRP): L1 = 0.3 m, L2 = 0.2 m, l0 = 0.1 m,
     m = 2.0, 1.5, 0.3, 0.5 kg, I1 = m1 L1^2/12, I2 = m2 L2^2/12, I3 = 0.001, I4 = 0.0005 kg m^2
     (about the vertical axis through each COM), stroke -0.1 ... 0.2 m, torque limits 8, 4, 1 N m
     and 15 N. At q = 0 the arm is stretched along +y. Links 1-2 have their COM at mid-length,
     links 3 and 4 on the tool axis; link 3 turns with joint 3 but does not slide with joint 4,
     so joint 4 carries m4 only. Only izz matters for the dynamics (all revolute axes are vertical);
     ixx, iyy are slender-rod values for links 1-2 and equal to izz for links 3-4.
     The formulation gives no velocity limits: the values below (100 rad/s, 10 m/s) never bind. -->
<robot name="seed_scara">
  <link name="world"/>
  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
  </joint>
  <link name="base_link">
    <inertial>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>

  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="8" velocity="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0.15 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.015" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.015"/>
    </inertial>
  </link>

  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4" velocity="100"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.1 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.005"/>
    </inertial>
  </link>

  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="1" velocity="100"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>

  <joint name="joint4" type="prismatic">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.2" effort="15" velocity="10"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>

  <!-- massless tool frame on the tool axis, at the tool point -->
  <joint name="tool_joint" type="fixed">
    <parent link="link4"/>
    <child link="tool0"/>
  </joint>
  <link name="tool0"/>

  <transmission name="joint4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint4">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint4_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
