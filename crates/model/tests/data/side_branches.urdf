<?xml version="1.0"?>
<!--
  A four-joint arm (revolute, revolute, prismatic, continuous) with side branches of both
  kinds, written for the importer's tests (no real robot):
  * rigid payload on fixed joints only: a camera on a tilted mount on link1 (its optical frame
    below it on a second fixed joint), a tool plate on link4 carrying the gripper body;
  * subtrees behind movable joints off the chain: an antenna on a revolute joint of link2 (a
    fixed weight at its end), and the gripper's fingers, one prismatic, one revolute mimicking
    it with a fixed fingertip;
  * a sensor fixed to the base (part of the fixed base: no effect on the dynamics).
  The chain is base_link to tcp (a massless frame on link4). Inertials have offsets, rotated
  frames and products of inertia; origins have general rpy.
-->
<robot name="side_branches">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="sensor_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base_sensor"/>
    <origin xyz="0.1 0 0.02" rpy="0 0 0.7"/>
  </joint>
  <link name="base_sensor">
    <inertial>
      <mass value="0.4"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.01 -0.02 0.15" rpy="0.1 0.2 -0.3"/>
      <mass value="2.1"/>
      <inertia ixx="0.031" iyy="0.027" izz="0.012" ixy="0.0011" ixz="-0.0007" iyz="0.0005"/>
    </inertial>
  </link>
  <joint name="camera_mount_joint" type="fixed">
    <parent link="link1"/>
    <child link="camera_link"/>
    <origin xyz="0.06 0.03 0.21" rpy="0.3 -0.25 0.5"/>
  </joint>
  <link name="camera_link">
    <inertial>
      <origin xyz="0.02 0 0.01" rpy="0 0.4 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.0009" iyy="0.0004" izz="0.0007" ixy="0.00005" ixz="0" iyz="-0.00002"/>
    </inertial>
  </link>
  <joint name="camera_optical_joint" type="fixed">
    <parent link="camera_link"/>
    <child link="camera_optical_frame"/>
    <origin xyz="0.03 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="camera_optical_frame">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" iyy="0.00002" izz="0.00001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.08 0.3" rpy="0.15 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="2" effort="80"/>
    <dynamics damping="0.3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0.02" rpy="0 -0.1 0.05"/>
      <mass value="1.6"/>
      <inertia ixx="0.004" iyy="0.03" izz="0.029" ixy="-0.0004" ixz="0.0002" iyz="0"/>
    </inertial>
  </link>
  <joint name="antenna_joint" type="revolute">
    <parent link="link2"/>
    <child link="antenna"/>
    <origin xyz="0.15 0.05 0.04" rpy="0 0.4 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
  <link name="antenna">
    <inertial>
      <origin xyz="0 0 0.06"/>
      <mass value="0.12"/>
      <inertia ixx="0.00015" iyy="0.00015" izz="0.00001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="antenna_weight_joint" type="fixed">
    <parent link="antenna"/>
    <child link="antenna_weight"/>
    <origin xyz="0 0.01 0.12" rpy="0.2 0 0"/>
  </joint>
  <link name="antenna_weight">
    <inertial>
      <mass value="0.08"/>
      <inertia ixx="0.00001" iyy="0.00001" izz="0.00001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="j3" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.2" velocity="0.5" effort="200"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.01 -0.05"/>
      <mass value="0.9"/>
      <inertia ixx="0.003" iyy="0.003" izz="0.0008" ixy="0" ixz="0.0001" iyz="0"/>
    </inertial>
  </link>

  <joint name="j4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.1" rpy="-0.2 0.1 0.3"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="0.6"/>
      <inertia ixx="0.0006" iyy="0.0007" izz="0.0004" ixy="0.00003" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tool_plate_joint" type="fixed">
    <parent link="link4"/>
    <child link="tool_plate"/>
    <origin xyz="0 0 0.06" rpy="0 0 0.7853981633974483"/>
  </joint>
  <link name="tool_plate">
    <inertial>
      <origin xyz="0.005 0 0.01"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003" iyy="0.0003" izz="0.0005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="gripper_joint" type="fixed">
    <parent link="tool_plate"/>
    <child link="gripper_base"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
  </joint>
  <link name="gripper_base">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0.1"/>
      <mass value="0.45"/>
      <inertia ixx="0.0004" iyy="0.0006" izz="0.0003" ixy="0.00001" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="gripper_base"/>
    <child link="finger_left"/>
    <origin xyz="0 0.02 0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="20"/>
  </joint>
  <link name="finger_left">
    <inertial>
      <origin xyz="0 0.005 0.02"/>
      <mass value="0.04"/>
      <inertia ixx="0.00001" iyy="0.00001" izz="0.000004" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="finger_right_joint" type="revolute">
    <parent link="gripper_base"/>
    <child link="finger_right"/>
    <origin xyz="0 -0.02 0.07" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" velocity="1" effort="5"/>
    <mimic joint="finger_left_joint" multiplier="10"/>
  </joint>
  <link name="finger_right">
    <inertial>
      <origin xyz="0 0.004 0.025" rpy="0.1 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000012" iyy="0.000011" izz="0.000005" ixy="0" ixz="0" iyz="0.000001"/>
    </inertial>
  </link>
  <joint name="fingertip_joint" type="fixed">
    <parent link="finger_right"/>
    <child link="fingertip"/>
    <origin xyz="0 0 0.05" rpy="0 0.3 0"/>
  </joint>
  <link name="fingertip">
    <inertial>
      <origin xyz="0 0 0.005"/>
      <mass value="0.015"/>
      <inertia ixx="0.000001" iyy="0.000001" izz="0.000001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="link4"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.16" rpy="0 0 -0.4"/>
  </joint>
  <link name="tcp"/>
</robot>
