<?xml version="1.0"?>
<!--
  A two-link arm of our own, for opac's examples: a base, an upper arm and a
  forearm of 0.3 m each, turning about vertical axes (so that gravity does
  not load the joints), and a tool frame at the forearm's end. Written for
  this package; the figures are those of a small desktop arm.
-->
<robot name="two_link_arm">
  <link name="base_link">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><cylinder radius="0.05" length="0.04"/></geometry></visual>
  </link>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001" iyy="0.0023" izz="0.0023" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.3"/></geometry>
    </visual>
  </link>

  <link name="forearm">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" iyy="0.0015" izz="0.0015" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.015" length="0.3"/></geometry>
    </visual>
  </link>

  <link name="tool"/>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="1.0" velocity="6"/>
    <dynamics damping="0.02"/>
  </joint>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="0.5" velocity="6"/>
    <dynamics damping="0.02"/>
  </joint>

  <joint name="tool_joint" type="fixed">
    <parent link="forearm"/>
    <child link="tool"/>
    <origin xyz="0.3 0 0"/>
  </joint>
</robot>
