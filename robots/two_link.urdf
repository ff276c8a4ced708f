<?xml version="1.0"?>
<!--
  The two-link arm of Mustafa, Hamarash and Crane (2020), Table 1, as its Eq. 20 describes it:
  point masses m1 = 0.5 kg and m2 = 0.4 kg at the tips of massless links l1 = 0.6 m and l2 = 0.5 m,
  moving in the vertical x-z plane. q = 0 is horizontal (the links along +x); positive q raises the
  arm (joint axes along -y), so that G1 = (m1 + m2) g l1 cos q1 + m2 g l2 cos(q1 + q2).
  nasmc loads it with g = 9.807 m/s^2 (the paper's value).

  The paper's text calls the links "uniform bars", but its printed M, V and G are those of point
  masses at the tips; this file follows the equations (see docs/reproduction.md).
  The effort and velocity limits are not in the paper: they are generous values (well above the
  paper's torques and speeds) so that saturation studies have a number to start from.
  Visual geometry: thin cylinders for the links, spheres for the masses; no collision geometry.
-->
<robot name="two_link">
  <material name="link_grey"><color rgba="0.55 0.58 0.62 1.0"/></material>
  <material name="mass_blue"><color rgba="0.15 0.35 0.75 1.0"/></material>
  <material name="mass_orange"><color rgba="0.90 0.45 0.10 1.0"/></material>

  <link name="base">
    <visual>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="link_grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="20"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.012" length="0.6"/></geometry>
      <material name="link_grey"/>
    </visual>
    <visual>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="mass_blue"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="20"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.5"/></geometry>
      <material name="link_grey"/>
    </visual>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="mass_orange"/>
    </visual>
  </link>
</robot>
