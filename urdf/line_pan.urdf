<?xml version="1.0"?>
<robot name="line_pan">
  <!-- Armoured face conveyor line pan, 1.5 m pitch. SI units (m, kg).
       Frames: x towards the coal face, y along the face (the pan's length),
       z up; origin on the floor under the middle of the pan. Connection
       points are listed in urdf/README.md. -->
  <material name="pan_steel">
    <color rgba="0.45 0.47 0.5 1"/>
  </material>
  <material name="base_grey">
    <color rgba="0.35 0.36 0.38 1"/>
  </material>
  <!-- line_pan: 1455 kg, effective density 7723 kg/m^3 over its 4 solid(s) -->
  <link name="line_pan">
    <inertial>
      <origin xyz="0 0 0.136338" rpy="0 0 0"/>
      <mass value="1455"/>
      <inertia ixx="283.277" ixy="0" ixz="0" iyy="128.882" iyz="0" izz="391.23"/>
    </inertial>
    <visual>
      <origin xyz="-0.33 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.14 1.5 0.3"/></geometry>
      <material name="pan_steel"/>
    </visual>
    <visual>
      <origin xyz="0.33 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.14 1.5 0.3"/></geometry>
      <material name="pan_steel"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.165" rpy="0 0 0"/>
      <geometry><box size="0.52 1.5 0.05"/></geometry>
      <material name="pan_steel"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.52 1.5 0.03"/></geometry>
      <material name="pan_steel"/>
    </visual>
    <collision>
      <origin xyz="-0.33 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.14 1.5 0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.33 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.14 1.5 0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.165" rpy="0 0 0"/>
      <geometry><box size="0.52 1.5 0.05"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.52 1.5 0.03"/></geometry>
    </collision>
  </link>
  <!-- push_lug: 45 kg, effective density 7813 kg/m^3 over its 1 solid(s) -->
  <link name="push_lug">
    <inertial>
      <origin xyz="-0.46 0 0.12" rpy="0 0 0"/>
      <mass value="45"/>
      <inertia ixx="0.4335" ixy="0" ixz="3.46667e-32" iyy="0.15" iyz="0" izz="0.3915"/>
    </inertial>
    <visual>
      <origin xyz="-0.46 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.12 0.3 0.16"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.46 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.12 0.3 0.16"/></geometry>
    </collision>
  </link>
  <joint name="push_lug_mount" type="fixed">
    <parent link="line_pan"/>
    <child link="push_lug"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
