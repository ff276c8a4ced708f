<?xml version="1.0"?>
<!-- A test arm with two continuous joints (Pinocchio stores them as cos/sin, so nq = 5 > nv = 3)
     around a revolute elbow, with a fixed tool link whose mass is merged into the last body. -->
<robot name="continuous_arm">
  <link name="base"/>
  <joint name="turret" type="continuous">
    <parent link="base"/><child link="turret_link"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="turret_link">
    <inertial>
      <origin xyz="0.01 0 0.05" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="turret_link"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="4"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="roll" type="continuous">
    <parent link="arm"/><child link="tool_flange"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <link name="tool_flange">
    <inertial>
      <origin xyz="0.02 0.01 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="tool_flange"/><child link="tool"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0.02 0 0.01" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
</robot>
