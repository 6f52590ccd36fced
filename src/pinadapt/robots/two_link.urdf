<?xml version="1.0"?>
<!--
  The 2-link arm of Ohri & Dewan (2009), Section 4, Table 1.
  Planar 2R arm in a vertical plane: both joints turn about the world x axis, the links
  lie along their local +y axis, and gravity is -z, so q1 is measured from the horizontal
  and the gravity torque is g(q) = [(m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2),
  m2 lc2 g cos(q1 + q2)].
  m1 = 10 kg, m2 = 5 kg, l1 = l2 = 1 m, lc1 = lc2 = 0.5 m,
  I1 = 0.833 kg m^2, I2 = 0.416 kg m^2 about each centre of mass, about the joint axis.
  The inertia about the link's long axis (iyy) is that of a rod of radius 5 cm; it does
  not enter the planar dynamics.
-->
<robot name="two_link">
  <link name="base"/>

  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="2000" velocity="20"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.833" ixy="0" ixz="0" iyy="0.0125" iyz="0" izz="0.833"/>
    </inertial>
    <visual>
      <origin xyz="0 0.5 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="1.0"/></geometry>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="2000" velocity="20"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.416" ixy="0" ixz="0" iyy="0.00625" iyz="0" izz="0.416"/>
    </inertial>
    <visual>
      <origin xyz="0 0.5 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
    </visual>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
