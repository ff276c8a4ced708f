<?xml version="1.0"?>
<!-- A test arm: a revolute shoulder, a prismatic (telescoping) link and a revolute wrist, with
     offset centres of mass and full inertia tensors, so every term of M, C and g is exercised. -->
<robot name="prismatic_arm">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0.2 0.01 0.02" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0.0005" iyy="0.03" iyz="0.0002" izz="0.025"/>
    </inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" effort="100" velocity="0.5"/>
  </joint>
  <link name="fore">
    <inertial>
      <origin xyz="0.1 0 -0.01" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.05 0.02 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0.00001" ixz="0" iyy="0.0005" iyz="0" izz="0.0006"/>
    </inertial>
  </link>
</robot>
