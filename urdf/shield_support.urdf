<?xml version="1.0"?>
<robot name="shield_support">
  <!-- ZY3200/08/18D-class two-leg shield support. SI units (m, kg, rad, N).
       Frames: x towards the coal face, y along the face, z up; the base frame
       lies on the floor under the middle of the base. Reference configuration
       (every joint at 0): canopy top 1.50 m above the floor, ram retracted.
       Loops are closed by urdf/shield_support.loops.toml; see urdf/README.md. -->
  <material name="base_grey">
    <color rgba="0.35 0.36 0.38 1"/>
  </material>
  <material name="canopy_yellow">
    <color rgba="0.95 0.75 0.1 1"/>
  </material>
  <material name="shield_yellow">
    <color rgba="0.85 0.65 0.1 1"/>
  </material>
  <material name="link_orange">
    <color rgba="0.9 0.45 0.1 1"/>
  </material>
  <material name="cylinder_red">
    <color rgba="0.7 0.12 0.1 1"/>
  </material>
  <material name="chrome">
    <color rgba="0.82 0.84 0.86 1"/>
  </material>
  <!-- base: 4850 kg, effective density 6441 kg/m^3 over its 3 solid(s) -->
  <link name="base">
    <inertial>
      <origin xyz="-0.11504 0 0.195319" rpy="0 0 0"/>
      <mass value="4850"/>
      <inertia ixx="933.003" ixy="0" ixz="156.046" iyy="2530.88" iyz="0" izz="3264.52"/>
    </inertial>
    <visual>
      <origin xyz="0 0.425 0.15" rpy="0 0 0"/>
      <geometry><box size="2.4 0.45 0.3"/></geometry>
      <material name="base_grey"/>
    </visual>
    <visual>
      <origin xyz="0 -0.425 0.15" rpy="0 0 0"/>
      <geometry><box size="2.4 0.45 0.3"/></geometry>
      <material name="base_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.825 0 0.475" rpy="0 0 0"/>
      <geometry><box size="0.75 0.4 0.35"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.425 0.15" rpy="0 0 0"/>
      <geometry><box size="2.4 0.45 0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.425 0.15" rpy="0 0 0"/>
      <geometry><box size="2.4 0.45 0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.825 0 0.475" rpy="0 0 0"/>
      <geometry><box size="0.75 0.4 0.35"/></geometry>
    </collision>
  </link>
  <!-- canopy: 3200 kg, effective density 2949 kg/m^3 over its 1 solid(s) -->
  <link name="canopy">
    <inertial>
      <origin xyz="1.5 0 0.155" rpy="0 0 0"/>
      <mass value="3200"/>
      <inertia ixx="539.333" ixy="0" ixz="0" iyy="2579.33" iyz="0" izz="3085.33"/>
    </inertial>
    <visual>
      <origin xyz="1.5 0 0.155" rpy="0 0 0"/>
      <geometry><box size="3.1 1.4 0.25"/></geometry>
      <material name="canopy_yellow"/>
    </visual>
    <collision>
      <origin xyz="1.5 0 0.155" rpy="0 0 0"/>
      <geometry><box size="3.1 1.4 0.25"/></geometry>
    </collision>
  </link>
  <!-- caving_shield: 1500 kg, effective density 5056 kg/m^3 over its 1 solid(s) -->
  <link name="caving_shield">
    <inertial>
      <origin xyz="0.25 0 0.255" rpy="0 0 0"/>
      <mass value="1500"/>
      <inertia ixx="264.767" ixy="0" ixz="-42.191" iyy="145.313" iyz="0" izz="370.546"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0.255" rpy="0 -0.336675 0"/>
      <geometry><box size="1.05948 1.4 0.2"/></geometry>
      <material name="shield_yellow"/>
    </visual>
    <collision>
      <origin xyz="0.25 0 0.255" rpy="0 -0.336675 0"/>
      <geometry><box size="1.05948 1.4 0.2"/></geometry>
    </collision>
  </link>
  <!-- front_link: 380 kg, effective density 2986 kg/m^3 over its 1 solid(s) -->
  <link name="front_link">
    <inertial>
      <origin xyz="-0.25 0 0.25" rpy="0 0 0"/>
      <mass value="380"/>
      <inertia ixx="53.8729" ixy="0" ixz="7.56042" iyy="16.5458" iyz="0" izz="53.8729"/>
    </inertial>
    <visual>
      <origin xyz="-0.25 0 0.25" rpy="0 -2.35619 0"/>
      <geometry><box size="0.707107 1.2 0.15"/></geometry>
      <material name="link_orange"/>
    </visual>
    <collision>
      <origin xyz="-0.25 0 0.25" rpy="0 -2.35619 0"/>
      <geometry><box size="0.707107 1.2 0.15"/></geometry>
    </collision>
  </link>
  <!-- rear_link: 460 kg, effective density 3991 kg/m^3 over its 1 solid(s) -->
  <link name="rear_link">
    <inertial>
      <origin xyz="-0.25 0 0.2" rpy="0 0 0"/>
      <mass value="460"/>
      <inertia ixx="61.8592" ixy="0" ixz="7.24593" iyy="16.5792" iyz="0" izz="65.1199"/>
    </inertial>
    <visual>
      <origin xyz="-0.25 0 0.2" rpy="0 -2.46685 0"/>
      <geometry><box size="0.640312 1.2 0.15"/></geometry>
      <material name="link_orange"/>
    </visual>
    <collision>
      <origin xyz="-0.25 0 0.2" rpy="0 -2.46685 0"/>
      <geometry><box size="0.640312 1.2 0.15"/></geometry>
    </collision>
  </link>
  <!-- leg_left_barrel: 280 kg, effective density 5753 kg/m^3 over its 1 solid(s) -->
  <link name="leg_left_barrel">
    <inertial>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <mass value="280"/>
      <inertia ixx="18.1341" ixy="0" ixz="0" iyy="18.1341" iyz="0" izz="2.5515"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.135" length="0.85"/></geometry>
      <material name="cylinder_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.135" length="0.85"/></geometry>
    </collision>
  </link>
  <!-- leg_left_piston: 160 kg, effective density 6159 kg/m^3 over its 1 solid(s) -->
  <link name="leg_left_piston">
    <inertial>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <mass value="160"/>
      <inertia ixx="7.941" ixy="0" ixz="0" iyy="7.941" iyz="0" izz="0.882"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.75"/></geometry>
      <material name="chrome"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.75"/></geometry>
    </collision>
  </link>
  <!-- leg_right_barrel: 280 kg, effective density 5753 kg/m^3 over its 1 solid(s) -->
  <link name="leg_right_barrel">
    <inertial>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <mass value="280"/>
      <inertia ixx="18.1341" ixy="0" ixz="0" iyy="18.1341" iyz="0" izz="2.5515"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.135" length="0.85"/></geometry>
      <material name="cylinder_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.135" length="0.85"/></geometry>
    </collision>
  </link>
  <!-- leg_right_piston: 160 kg, effective density 6159 kg/m^3 over its 1 solid(s) -->
  <link name="leg_right_piston">
    <inertial>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <mass value="160"/>
      <inertia ixx="7.941" ixy="0" ixz="0" iyy="7.941" iyz="0" izz="0.882"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.75"/></geometry>
      <material name="chrome"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.75"/></geometry>
    </collision>
  </link>
  <!-- balance_jack_barrel: 60 kg, effective density 7545 kg/m^3 over its 1 solid(s) -->
  <link name="balance_jack_barrel">
    <inertial>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="1.09688" ixy="0" ixz="0" iyy="1.09688" iyz="0" izz="0.16875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.45"/></geometry>
      <material name="cylinder_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.45"/></geometry>
    </collision>
  </link>
  <!-- balance_jack_rod: 18 kg, effective density 7958 kg/m^3 over its 1 solid(s) -->
  <link name="balance_jack_rod">
    <inertial>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.31095" ixy="0" ixz="0" iyy="0.31095" iyz="0" izz="0.0144"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.45"/></geometry>
      <material name="chrome"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.45"/></geometry>
    </collision>
  </link>
  <!-- ram_barrel: 150 kg, effective density 6609 kg/m^3 over its 1 solid(s) -->
  <link name="ram_barrel">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="150"/>
      <inertia ixx="12.7709" ixy="0" ixz="0" iyy="12.7709" iyz="0" izz="0.541875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="1"/></geometry>
      <material name="cylinder_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="1"/></geometry>
    </collision>
  </link>
  <!-- ram_rod: 53 kg, effective density 7871 kg/m^3 over its 1 solid(s) -->
  <link name="ram_rod">
    <inertial>
      <origin xyz="0 0 -0.475" rpy="0 0 0"/>
      <mass value="53"/>
      <inertia ixx="4.01594" ixy="0" ixz="0" iyy="4.01594" iyz="0" izz="0.0597906"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.475" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0475" length="0.95"/></geometry>
      <material name="chrome"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.475" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0475" length="0.95"/></geometry>
    </collision>
  </link>
  <!-- push_bar: 449 kg, effective density 7982 kg/m^3 over its 1 solid(s) -->
  <link name="push_bar">
    <inertial>
      <origin xyz="0.625 0 0" rpy="0 0 0"/>
      <mass value="449"/>
      <inertia ixx="3.55084" ixy="0" ixz="0" iyy="59.6758" iyz="0" izz="60.8021"/>
    </inertial>
    <visual>
      <origin xyz="0.625 0 0" rpy="0 0 0"/>
      <geometry><box size="1.25 0.25 0.18"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision>
      <origin xyz="0.625 0 0" rpy="0 0 0"/>
      <geometry><box size="1.25 0.25 0.18"/></geometry>
    </collision>
  </link>
  <joint name="rear_link_base" type="revolute">
    <parent link="base"/>
    <child link="rear_link"/>
    <origin xyz="-1.05 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0.2"/>
  </joint>
  <joint name="caving_shield_rear" type="revolute">
    <parent link="rear_link"/>
    <child link="caving_shield"/>
    <origin xyz="-0.5 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0.2"/>
  </joint>
  <joint name="canopy_hinge" type="revolute">
    <parent link="caving_shield"/>
    <child link="canopy"/>
    <origin xyz="0.85 0 0.37" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.35" upper="0.35" effort="0" velocity="0.2"/>
  </joint>
  <joint name="front_link_base" type="revolute">
    <parent link="base"/>
    <child link="front_link"/>
    <origin xyz="-0.6 0 0.55" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0.2"/>
  </joint>
  <joint name="leg_left_base" type="revolute">
    <parent link="base"/>
    <child link="leg_left_barrel"/>
    <origin xyz="0.15 0.425 0.15" rpy="0 0.197396 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="0.3" effort="0" velocity="0.2"/>
  </joint>
  <joint name="leg_left" type="prismatic">
    <parent link="leg_left_barrel"/>
    <child link="leg_left_piston"/>
    <origin xyz="0 0 1.27475" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.3" effort="1.6e+06" velocity="0.1"/>
  </joint>
  <joint name="leg_right_base" type="revolute">
    <parent link="base"/>
    <child link="leg_right_barrel"/>
    <origin xyz="0.15 -0.425 0.15" rpy="0 0.197396 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="0.3" effort="0" velocity="0.2"/>
  </joint>
  <joint name="leg_right" type="prismatic">
    <parent link="leg_right_barrel"/>
    <child link="leg_right_piston"/>
    <origin xyz="0 0 1.27475" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.3" effort="1.6e+06" velocity="0.1"/>
  </joint>
  <joint name="balance_jack_shield" type="revolute">
    <parent link="caving_shield"/>
    <child link="balance_jack_barrel"/>
    <origin xyz="0.6 0 0.13" rpy="0 1.26629 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0.2"/>
  </joint>
  <joint name="balance_jack" type="prismatic">
    <parent link="balance_jack_barrel"/>
    <child link="balance_jack_rod"/>
    <origin xyz="0 0 0.733757" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.15" upper="0.15" effort="300000" velocity="0.05"/>
  </joint>
  <joint name="ram_barrel_mount" type="fixed">
    <parent link="base"/>
    <child link="ram_barrel"/>
    <origin xyz="-1 0 0.12" rpy="0 1.5708 0"/>
  </joint>
  <joint name="ram" type="prismatic">
    <parent link="ram_barrel"/>
    <child link="ram_rod"/>
    <origin xyz="0 0 1.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.7" effort="485100" velocity="0.1"/>
  </joint>
  <joint name="push_bar_pin" type="revolute">
    <parent link="ram_rod"/>
    <child link="push_bar"/>
    <origin xyz="0 0 0" rpy="0 -1.5708 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="0.1" effort="0" velocity="0.1"/>
  </joint>
</robot>
