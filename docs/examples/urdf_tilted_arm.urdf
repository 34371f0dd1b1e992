<?xml version="1.0"?>
<robot name="tilted_arm">
  <link name="base_link"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="5.0"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="mount" type="fixed"><parent link="base_link"/><child link="mount"/>
    <origin xyz="0.1 -0.2 0.05" rpy="0.3 -0.2 0.7"/></joint>
  <link name="mount"/>
  <joint name="j1" type="revolute"><parent link="mount"/><child link="l1"/>
    <origin xyz="0.05 0.02 -0.1" rpy="0.4 0.1 -0.3"/><axis xyz="0.3 -0.5 0.81"/>
    <limit lower="-2" upper="2" effort="40" velocity="3"/></joint>
  <link name="l1"><inertial><origin xyz="0.15 0.01 -0.02" rpy="0.2 -0.4 0.9"/><mass value="2.0"/><inertia ixx="0.012" iyy="0.03" izz="0.035" ixy="0.001" ixz="-0.002" iyz="0.0015"/></inertial>
  </link>
  <joint name="f1" type="fixed"><parent link="l1"/><child link="l1b"/>
    <origin xyz="0.4 0.05 0" rpy="0 0.5 0.2"/></joint>
  <link name="l1b"><inertial><origin xyz="0.03 0 0.01" rpy="0 0 0"/><mass value="0.7"/><inertia ixx="0.002" iyy="0.003" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j2" type="prismatic"><parent link="l1b"/><child link="l2"/>
    <origin xyz="0.1 0 0.05" rpy="-0.6 0.2 0.1"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="0.5"/></joint>
  <link name="l2"><inertial><origin xyz="0.0 0.1 0.05" rpy="0 0 0"/><mass value="1.3"/><inertia ixx="0.02" iyy="0.01" izz="0.025" ixy="0.0" ixz="0.001" iyz="0.0"/></inertial></link>
  <joint name="sensor_mount" type="fixed"><parent link="l2"/><child link="sensor"/>
    <origin xyz="0.05 -0.05 0.1" rpy="1.0 0 0"/></joint>
  <link name="sensor"><inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.4"/><inertia ixx="0.001" iyy="0.001" izz="0.0015" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.25 0.1" rpy="0.9 -0.7 0.3"/><axis xyz="1 1 0"/>
    <limit effort="20" velocity="4"/></joint>
  <link name="l3"><inertial><origin xyz="0 0 -0.15" rpy="0 0 0"/><mass value="0.9"/><inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="tip" type="fixed"><parent link="l3"/><child link="foot"/>
    <origin xyz="0 0 -0.3" rpy="0.2 0 0"/></joint>
  <link name="foot"/>
</robot>
