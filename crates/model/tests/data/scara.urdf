<?xml version="1.0"?>
<!--
  A generic four-axis SCARA (RRPR): two horizontal arms of 0.325 m and 0.275 m, a prismatic
  quill that moves down by up to 0.15 m, a roll axis, and a gripper on a fixed mount with a
  massless tool-centre-point frame. Not a particular product: the values are typical of a
  6 kg-payload SCARA of 0.6 m reach, with box and cylinder inertias.
-->
<robot name="scara">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <link name="base_link">
    <visual>
      <geometry><cylinder radius="0.1" length="0.4"/></geometry>
      <origin xyz="0 0 0.2"/>
      <material name="grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="10"/>
      <inertia ixx="0.158" iyy="0.158" izz="0.05" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="arm1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="6.0" effort="50"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>

  <!-- box 0.40 x 0.10 x 0.08 m -->
  <link name="arm1">
    <collision><geometry><box size="0.4 0.1 0.08"/></geometry></collision>
    <inertial>
      <origin xyz="0.16 0 0.03" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0054666666666667" iyy="0.0554666666666667" izz="0.0566666666666667"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="arm1"/>
    <child link="arm2"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="6.0" effort="30"/>
    <dynamics damping="0.05"/>
  </joint>

  <!-- cylinder r = 0.04 m, l = 0.3 m along x: the inertial frame's z is turned onto x -->
  <link name="arm2">
    <inertial>
      <origin xyz="0.14 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0237" iyy="0.0237" izz="0.0024" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="quill" type="prismatic">
    <parent link="arm2"/>
    <child link="quill_link"/>
    <origin xyz="0.275 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.15" velocity="1.0" effort="200"/>
    <dynamics damping="5.0"/>
  </joint>

  <!-- cylinder r = 0.01 m, l = 0.3 m along z -->
  <link name="quill_link">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="1.0"/>
      <inertia ixx="0.007525" iyy="0.007525" izz="0.00005"/>
    </inertial>
  </link>

  <joint name="wrist" type="revolute">
    <parent link="quill_link"/>
    <child link="flange"/>
    <origin xyz="0 0 -0.05"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-6.28" upper="6.28" velocity="20" effort="5"/>
  </joint>

  <link name="flange">
    <inertial>
      <origin xyz="0 0 -0.01"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" iyy="0.0002" izz="0.0003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- the gripper hangs from the flange with its z axis pointing down -->
  <joint name="tool_mount" type="fixed">
    <parent link="flange"/>
    <child link="gripper"/>
    <origin xyz="0 0 -0.04" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="gripper">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004" iyy="0.0004" izz="0.0002" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="tcp_joint" type="fixed">
    <parent link="gripper"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.06"/>
  </joint>
  <link name="tcp"/>

  <gazebo reference="arm1"><material>Gazebo/Grey</material></gazebo>
  <transmission name="t1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>80</mechanicalReduction></actuator>
  </transmission>
</robot>
