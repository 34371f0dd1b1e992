<?xml version="1.0"?>
<robot name="cr6000">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="265"/>
      <inertia ixx="110.41666666666666" ixy="0" ixz="0" iyy="149.28333333333333" iyz="0" izz="215.5333333333333"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="2.3999999999999999 2 1"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="2.3999999999999999 2 1"/></geometry></collision>
  </link>
  <joint name="forward_left__base" type="fixed">
    <parent link="base_link"/>
    <child link="forward_left__base"/>
    <origin xyz="1 0.80000000000000004 -0.40000000000000002" rpy="0 0 0.78539816339744828"/>
  </joint>
  <link name="forward_left__base"/>
  <joint name="forward_left__hip_yaw" type="revolute">
    <parent link="forward_left__base"/>
    <child link="forward_left__hip_yaw__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="forward_left__hip_yaw__moving"/>
  <joint name="forward_left__hip_yaw__link" type="fixed">
    <parent link="forward_left__hip_yaw__moving"/>
    <child link="forward_left__hip_yaw"/>
    <origin xyz="0.25 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_left__hip_yaw">
    <inertial>
      <origin xyz="-0.080000000000000002 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.20000000000000001" iyz="0" izz="0.20000000000000001"/>
    </inertial>
    <visual><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></visual>
    <collision><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></collision>
  </link>
  <joint name="forward_left__hip_pitch" type="revolute">
    <parent link="forward_left__hip_yaw"/>
    <child link="forward_left__hip_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.78539816339744828" upper="1.5707963267948966" effort="375" velocity="1.5707963267948966"/>
  </joint>
  <link name="forward_left__hip_pitch__moving"/>
  <joint name="forward_left__hip_pitch__link" type="fixed">
    <parent link="forward_left__hip_pitch__moving"/>
    <child link="forward_left__hip_pitch"/>
    <origin xyz="0.80000000000000004 0 0" rpy="0 0 0"/>
  </joint>
  <link name="forward_left__hip_pitch">
    <inertial>
      <origin xyz="-0.40000000000000002 0 0" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.059641173032993738" ixy="0" ixz="0" iyy="1.1607939418088227" iyz="0" izz="1.1607939418088227"/>
    </inertial>
    <visual><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></visual>
    <collision><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></collision>
  </link>
  <joint name="forward_left__knee" type="revolute">
    <parent link="forward_left__hip_pitch"/>
    <child link="forward_left__knee__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="forward_left__knee__moving"/>
  <joint name="forward_left__knee__link" type="fixed">
    <parent link="forward_left__knee__moving"/>
    <child link="forward_left__knee"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_left__knee">
    <inertial>
      <origin xyz="0 0 0.050000000000000003" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.012"/>
    </inertial>
    <visual><origin xyz="0 0 0.050000000000000003" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.065000000000000002" length="0.10000000000000001"/></geometry></visual>
    <collision><origin xyz="0 0 0.050000000000000003" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.065000000000000002" length="0.10000000000000001"/></geometry></collision>
  </link>
  <joint name="forward_left__forearm_roll" type="revolute">
    <parent link="forward_left__knee"/>
    <child link="forward_left__forearm_roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="52.800000000000004" velocity="6.9813170079773181"/>
  </joint>
  <link name="forward_left__forearm_roll__moving"/>
  <joint name="forward_left__forearm_roll__link" type="fixed">
    <parent link="forward_left__forearm_roll__moving"/>
    <child link="forward_left__forearm_roll"/>
    <origin xyz="0 0 0.55000000000000004" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_left__forearm_roll">
    <inertial>
      <origin xyz="0 0.22500000000000001 0" rpy="0 0 0"/>
      <mass value="7.6340701482231967"/>
      <inertia ixx="0.13569559688466734" ixy="0" ixz="0" iyy="0.013741326266801754" iyz="0" izz="0.13569559688466734"/>
    </inertial>
    <visual><origin xyz="0 0.22500000000000001 0" rpy="1.5707963267948966 -1.5707963267948966 0"/><geometry><cylinder radius="0.059999999999999998" length="0.45000000000000001"/></geometry></visual>
    <collision><origin xyz="0 0.22500000000000001 0" rpy="1.5707963267948966 -1.5707963267948966 0"/><geometry><cylinder radius="0.059999999999999998" length="0.45000000000000001"/></geometry></collision>
  </link>
  <joint name="forward_left__wrist_pitch" type="revolute">
    <parent link="forward_left__forearm_roll"/>
    <child link="forward_left__wrist_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="60" velocity="4.1887902047863905"/>
  </joint>
  <link name="forward_left__wrist_pitch__moving"/>
  <joint name="forward_left__wrist_pitch__link" type="fixed">
    <parent link="forward_left__wrist_pitch__moving"/>
    <child link="forward_left__wrist_pitch"/>
    <origin xyz="0.10000000000000001 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_left__wrist_pitch">
    <inertial>
      <origin xyz="-0.050000000000000003 0 0" rpy="0 0 0"/>
      <mass value="1.6964600329384882"/>
      <inertia ixx="0.0030536280592892784" ixy="0" ixz="0" iyy="0.0029405307237600469" iyz="0" izz="0.0029405307237600469"/>
    </inertial>
    <visual><origin xyz="-0.050000000000000003 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.10000000000000001"/></geometry></visual>
    <collision><origin xyz="-0.050000000000000003 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.10000000000000001"/></geometry></collision>
  </link>
  <joint name="forward_left__gripper_roll" type="revolute">
    <parent link="forward_left__wrist_pitch"/>
    <child link="forward_left__gripper_roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="20" velocity="8.3775804095727811"/>
  </joint>
  <link name="forward_left__gripper_roll__moving"/>
  <joint name="forward_left__gripper_roll__link" type="fixed">
    <parent link="forward_left__gripper_roll__moving"/>
    <child link="forward_left__gripper_roll"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
  </joint>
  <link name="forward_left__gripper_roll">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="2.8274333882308142"/>
      <inertia ixx="0.019250108984871457" ixy="0" ixz="0" iyy="0.01536238807605409" iyz="0" izz="0.0051600659335212361"/>
    </inertial>
    <visual><origin xyz="0 0 -0.125" rpy="0 0 1.5707963267948966"/><geometry><box size="0.16 0.059999999999999998 0.25"/></geometry></visual>
    <collision><origin xyz="0 0 -0.125" rpy="0 0 1.5707963267948966"/><geometry><box size="0.16 0.059999999999999998 0.25"/></geometry></collision>
  </link>
  <joint name="forward_right__base" type="fixed">
    <parent link="base_link"/>
    <child link="forward_right__base"/>
    <origin xyz="1 -0.80000000000000004 -0.40000000000000002" rpy="0 0 -0.78539816339744828"/>
  </joint>
  <link name="forward_right__base"/>
  <joint name="forward_right__hip_yaw" type="revolute">
    <parent link="forward_right__base"/>
    <child link="forward_right__hip_yaw__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="forward_right__hip_yaw__moving"/>
  <joint name="forward_right__hip_yaw__link" type="fixed">
    <parent link="forward_right__hip_yaw__moving"/>
    <child link="forward_right__hip_yaw"/>
    <origin xyz="0.25 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_right__hip_yaw">
    <inertial>
      <origin xyz="-0.080000000000000002 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.20000000000000001" iyz="0" izz="0.20000000000000001"/>
    </inertial>
    <visual><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></visual>
    <collision><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></collision>
  </link>
  <joint name="forward_right__hip_pitch" type="revolute">
    <parent link="forward_right__hip_yaw"/>
    <child link="forward_right__hip_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.78539816339744828" upper="1.5707963267948966" effort="375" velocity="1.5707963267948966"/>
  </joint>
  <link name="forward_right__hip_pitch__moving"/>
  <joint name="forward_right__hip_pitch__link" type="fixed">
    <parent link="forward_right__hip_pitch__moving"/>
    <child link="forward_right__hip_pitch"/>
    <origin xyz="0.80000000000000004 0 0" rpy="0 0 0"/>
  </joint>
  <link name="forward_right__hip_pitch">
    <inertial>
      <origin xyz="-0.40000000000000002 0 0" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.059641173032993738" ixy="0" ixz="0" iyy="1.1607939418088227" iyz="0" izz="1.1607939418088227"/>
    </inertial>
    <visual><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></visual>
    <collision><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></collision>
  </link>
  <joint name="forward_right__knee" type="revolute">
    <parent link="forward_right__hip_pitch"/>
    <child link="forward_right__knee__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="forward_right__knee__moving"/>
  <joint name="forward_right__knee__link" type="fixed">
    <parent link="forward_right__knee__moving"/>
    <child link="forward_right__knee"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_right__knee">
    <inertial>
      <origin xyz="0 0 0.050000000000000003" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.012"/>
    </inertial>
    <visual><origin xyz="0 0 0.050000000000000003" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.065000000000000002" length="0.10000000000000001"/></geometry></visual>
    <collision><origin xyz="0 0 0.050000000000000003" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.065000000000000002" length="0.10000000000000001"/></geometry></collision>
  </link>
  <joint name="forward_right__forearm_roll" type="revolute">
    <parent link="forward_right__knee"/>
    <child link="forward_right__forearm_roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="52.800000000000004" velocity="6.9813170079773181"/>
  </joint>
  <link name="forward_right__forearm_roll__moving"/>
  <joint name="forward_right__forearm_roll__link" type="fixed">
    <parent link="forward_right__forearm_roll__moving"/>
    <child link="forward_right__forearm_roll"/>
    <origin xyz="0 0 0.55000000000000004" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_right__forearm_roll">
    <inertial>
      <origin xyz="0 0.22500000000000001 0" rpy="0 0 0"/>
      <mass value="7.6340701482231967"/>
      <inertia ixx="0.13569559688466734" ixy="0" ixz="0" iyy="0.013741326266801754" iyz="0" izz="0.13569559688466734"/>
    </inertial>
    <visual><origin xyz="0 0.22500000000000001 0" rpy="1.5707963267948966 -1.5707963267948966 0"/><geometry><cylinder radius="0.059999999999999998" length="0.45000000000000001"/></geometry></visual>
    <collision><origin xyz="0 0.22500000000000001 0" rpy="1.5707963267948966 -1.5707963267948966 0"/><geometry><cylinder radius="0.059999999999999998" length="0.45000000000000001"/></geometry></collision>
  </link>
  <joint name="forward_right__wrist_pitch" type="revolute">
    <parent link="forward_right__forearm_roll"/>
    <child link="forward_right__wrist_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="60" velocity="4.1887902047863905"/>
  </joint>
  <link name="forward_right__wrist_pitch__moving"/>
  <joint name="forward_right__wrist_pitch__link" type="fixed">
    <parent link="forward_right__wrist_pitch__moving"/>
    <child link="forward_right__wrist_pitch"/>
    <origin xyz="0.10000000000000001 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="forward_right__wrist_pitch">
    <inertial>
      <origin xyz="-0.050000000000000003 0 0" rpy="0 0 0"/>
      <mass value="1.6964600329384882"/>
      <inertia ixx="0.0030536280592892784" ixy="0" ixz="0" iyy="0.0029405307237600469" iyz="0" izz="0.0029405307237600469"/>
    </inertial>
    <visual><origin xyz="-0.050000000000000003 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.10000000000000001"/></geometry></visual>
    <collision><origin xyz="-0.050000000000000003 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.10000000000000001"/></geometry></collision>
  </link>
  <joint name="forward_right__gripper_roll" type="revolute">
    <parent link="forward_right__wrist_pitch"/>
    <child link="forward_right__gripper_roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="20" velocity="8.3775804095727811"/>
  </joint>
  <link name="forward_right__gripper_roll__moving"/>
  <joint name="forward_right__gripper_roll__link" type="fixed">
    <parent link="forward_right__gripper_roll__moving"/>
    <child link="forward_right__gripper_roll"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
  </joint>
  <link name="forward_right__gripper_roll">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="2.8274333882308142"/>
      <inertia ixx="0.019250108984871457" ixy="0" ixz="0" iyy="0.01536238807605409" iyz="0" izz="0.0051600659335212361"/>
    </inertial>
    <visual><origin xyz="0 0 -0.125" rpy="0 0 1.5707963267948966"/><geometry><box size="0.16 0.059999999999999998 0.25"/></geometry></visual>
    <collision><origin xyz="0 0 -0.125" rpy="0 0 1.5707963267948966"/><geometry><box size="0.16 0.059999999999999998 0.25"/></geometry></collision>
  </link>
  <joint name="middle_left__base" type="fixed">
    <parent link="base_link"/>
    <child link="middle_left__base"/>
    <origin xyz="0 1 -0.40000000000000002" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="middle_left__base"/>
  <joint name="middle_left__hip_yaw" type="revolute">
    <parent link="middle_left__base"/>
    <child link="middle_left__hip_yaw__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="middle_left__hip_yaw__moving"/>
  <joint name="middle_left__hip_yaw__link" type="fixed">
    <parent link="middle_left__hip_yaw__moving"/>
    <child link="middle_left__hip_yaw"/>
    <origin xyz="0.25 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="middle_left__hip_yaw">
    <inertial>
      <origin xyz="-0.080000000000000002 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.20000000000000001" iyz="0" izz="0.20000000000000001"/>
    </inertial>
    <visual><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></visual>
    <collision><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></collision>
  </link>
  <joint name="middle_left__hip_pitch" type="revolute">
    <parent link="middle_left__hip_yaw"/>
    <child link="middle_left__hip_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.78539816339744828" upper="1.5707963267948966" effort="375" velocity="1.5707963267948966"/>
  </joint>
  <link name="middle_left__hip_pitch__moving"/>
  <joint name="middle_left__hip_pitch__link" type="fixed">
    <parent link="middle_left__hip_pitch__moving"/>
    <child link="middle_left__hip_pitch"/>
    <origin xyz="0.80000000000000004 0 0" rpy="0 0 0"/>
  </joint>
  <link name="middle_left__hip_pitch">
    <inertial>
      <origin xyz="-0.40000000000000002 0 0" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.059641173032993738" ixy="0" ixz="0" iyy="1.1607939418088227" iyz="0" izz="1.1607939418088227"/>
    </inertial>
    <visual><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></visual>
    <collision><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></collision>
  </link>
  <joint name="middle_left__knee" type="revolute">
    <parent link="middle_left__hip_pitch"/>
    <child link="middle_left__knee__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="middle_left__knee__moving"/>
  <joint name="middle_left__knee__link" type="fixed">
    <parent link="middle_left__knee__moving"/>
    <child link="middle_left__knee"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="middle_left__knee">
    <inertial>
      <origin xyz="0 0 0.074999999999999997" rpy="0 0 0"/>
      <mass value="2.5446900494077322"/>
      <inertia ixx="0.0070615148871064565" ixy="0" ixz="0" iyy="0.0070615148871064565" iyz="0" izz="0.0045804420889339181"/>
    </inertial>
    <visual><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></visual>
    <collision><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></collision>
  </link>
  <joint name="middle_left__roll" type="revolute">
    <parent link="middle_left__knee"/>
    <child link="middle_left__roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="52.800000000000004" velocity="6.9813170079773181"/>
  </joint>
  <link name="middle_left__roll__moving"/>
  <joint name="middle_left__roll__link" type="fixed">
    <parent link="middle_left__roll__moving"/>
    <child link="middle_left__roll"/>
    <origin xyz="0 0 0.90000000000000002" rpy="0 0 0"/>
  </joint>
  <link name="middle_left__roll">
    <inertial>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <mass value="13.253594007331941"/>
      <inertia ixx="0.69581368538492683" ixy="0" ixz="0" iyy="0.62333309315733021" iyz="0" izz="0.076622340354887783"/>
    </inertial>
    <visual><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></visual>
    <collision><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></collision>
  </link>
  <joint name="middle_right__base" type="fixed">
    <parent link="base_link"/>
    <child link="middle_right__base"/>
    <origin xyz="0 -1 -0.40000000000000002" rpy="0 0 -1.5707963267948966"/>
  </joint>
  <link name="middle_right__base"/>
  <joint name="middle_right__hip_yaw" type="revolute">
    <parent link="middle_right__base"/>
    <child link="middle_right__hip_yaw__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="middle_right__hip_yaw__moving"/>
  <joint name="middle_right__hip_yaw__link" type="fixed">
    <parent link="middle_right__hip_yaw__moving"/>
    <child link="middle_right__hip_yaw"/>
    <origin xyz="0.25 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="middle_right__hip_yaw">
    <inertial>
      <origin xyz="-0.080000000000000002 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.20000000000000001" iyz="0" izz="0.20000000000000001"/>
    </inertial>
    <visual><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></visual>
    <collision><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></collision>
  </link>
  <joint name="middle_right__hip_pitch" type="revolute">
    <parent link="middle_right__hip_yaw"/>
    <child link="middle_right__hip_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.78539816339744828" upper="1.5707963267948966" effort="375" velocity="1.5707963267948966"/>
  </joint>
  <link name="middle_right__hip_pitch__moving"/>
  <joint name="middle_right__hip_pitch__link" type="fixed">
    <parent link="middle_right__hip_pitch__moving"/>
    <child link="middle_right__hip_pitch"/>
    <origin xyz="0.80000000000000004 0 0" rpy="0 0 0"/>
  </joint>
  <link name="middle_right__hip_pitch">
    <inertial>
      <origin xyz="-0.40000000000000002 0 0" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.059641173032993738" ixy="0" ixz="0" iyy="1.1607939418088227" iyz="0" izz="1.1607939418088227"/>
    </inertial>
    <visual><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></visual>
    <collision><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></collision>
  </link>
  <joint name="middle_right__knee" type="revolute">
    <parent link="middle_right__hip_pitch"/>
    <child link="middle_right__knee__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="middle_right__knee__moving"/>
  <joint name="middle_right__knee__link" type="fixed">
    <parent link="middle_right__knee__moving"/>
    <child link="middle_right__knee"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="middle_right__knee">
    <inertial>
      <origin xyz="0 0 0.074999999999999997" rpy="0 0 0"/>
      <mass value="2.5446900494077322"/>
      <inertia ixx="0.0070615148871064565" ixy="0" ixz="0" iyy="0.0070615148871064565" iyz="0" izz="0.0045804420889339181"/>
    </inertial>
    <visual><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></visual>
    <collision><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></collision>
  </link>
  <joint name="middle_right__roll" type="revolute">
    <parent link="middle_right__knee"/>
    <child link="middle_right__roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="52.800000000000004" velocity="6.9813170079773181"/>
  </joint>
  <link name="middle_right__roll__moving"/>
  <joint name="middle_right__roll__link" type="fixed">
    <parent link="middle_right__roll__moving"/>
    <child link="middle_right__roll"/>
    <origin xyz="0 0 0.90000000000000002" rpy="0 0 0"/>
  </joint>
  <link name="middle_right__roll">
    <inertial>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <mass value="13.253594007331941"/>
      <inertia ixx="0.69581368538492683" ixy="0" ixz="0" iyy="0.62333309315733021" iyz="0" izz="0.076622340354887783"/>
    </inertial>
    <visual><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></visual>
    <collision><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></collision>
  </link>
  <joint name="rear_left__base" type="fixed">
    <parent link="base_link"/>
    <child link="rear_left__base"/>
    <origin xyz="-1 0.90000000000000002 -0.40000000000000002" rpy="0 0 2.3561944901923448"/>
  </joint>
  <link name="rear_left__base"/>
  <joint name="rear_left__hip_yaw" type="revolute">
    <parent link="rear_left__base"/>
    <child link="rear_left__hip_yaw__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="rear_left__hip_yaw__moving"/>
  <joint name="rear_left__hip_yaw__link" type="fixed">
    <parent link="rear_left__hip_yaw__moving"/>
    <child link="rear_left__hip_yaw"/>
    <origin xyz="0.25 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="rear_left__hip_yaw">
    <inertial>
      <origin xyz="-0.080000000000000002 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.20000000000000001" iyz="0" izz="0.20000000000000001"/>
    </inertial>
    <visual><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></visual>
    <collision><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></collision>
  </link>
  <joint name="rear_left__hip_pitch" type="revolute">
    <parent link="rear_left__hip_yaw"/>
    <child link="rear_left__hip_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.78539816339744828" upper="1.5707963267948966" effort="375" velocity="1.5707963267948966"/>
  </joint>
  <link name="rear_left__hip_pitch__moving"/>
  <joint name="rear_left__hip_pitch__link" type="fixed">
    <parent link="rear_left__hip_pitch__moving"/>
    <child link="rear_left__hip_pitch"/>
    <origin xyz="0.80000000000000004 0 0" rpy="0 0 0"/>
  </joint>
  <link name="rear_left__hip_pitch">
    <inertial>
      <origin xyz="-0.40000000000000002 0 0" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.059641173032993738" ixy="0" ixz="0" iyy="1.1607939418088227" iyz="0" izz="1.1607939418088227"/>
    </inertial>
    <visual><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></visual>
    <collision><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></collision>
  </link>
  <joint name="rear_left__knee" type="revolute">
    <parent link="rear_left__hip_pitch"/>
    <child link="rear_left__knee__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="rear_left__knee__moving"/>
  <joint name="rear_left__knee__link" type="fixed">
    <parent link="rear_left__knee__moving"/>
    <child link="rear_left__knee"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="rear_left__knee">
    <inertial>
      <origin xyz="0 0 0.074999999999999997" rpy="0 0 0"/>
      <mass value="2.5446900494077322"/>
      <inertia ixx="0.0070615148871064565" ixy="0" ixz="0" iyy="0.0070615148871064565" iyz="0" izz="0.0045804420889339181"/>
    </inertial>
    <visual><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></visual>
    <collision><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></collision>
  </link>
  <joint name="rear_left__roll" type="revolute">
    <parent link="rear_left__knee"/>
    <child link="rear_left__roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="52.800000000000004" velocity="6.9813170079773181"/>
  </joint>
  <link name="rear_left__roll__moving"/>
  <joint name="rear_left__roll__link" type="fixed">
    <parent link="rear_left__roll__moving"/>
    <child link="rear_left__roll"/>
    <origin xyz="0 0 0.90000000000000002" rpy="0 0 0"/>
  </joint>
  <link name="rear_left__roll">
    <inertial>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <mass value="13.253594007331941"/>
      <inertia ixx="0.69581368538492683" ixy="0" ixz="0" iyy="0.62333309315733021" iyz="0" izz="0.076622340354887783"/>
    </inertial>
    <visual><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></visual>
    <collision><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></collision>
  </link>
  <joint name="rear_right__base" type="fixed">
    <parent link="base_link"/>
    <child link="rear_right__base"/>
    <origin xyz="-1 -0.90000000000000002 -0.40000000000000002" rpy="0 0 -2.3561944901923448"/>
  </joint>
  <link name="rear_right__base"/>
  <joint name="rear_right__hip_yaw" type="revolute">
    <parent link="rear_right__base"/>
    <child link="rear_right__hip_yaw__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="rear_right__hip_yaw__moving"/>
  <joint name="rear_right__hip_yaw__link" type="fixed">
    <parent link="rear_right__hip_yaw__moving"/>
    <child link="rear_right__hip_yaw"/>
    <origin xyz="0.25 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="rear_right__hip_yaw">
    <inertial>
      <origin xyz="-0.080000000000000002 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.20000000000000001" iyz="0" izz="0.20000000000000001"/>
    </inertial>
    <visual><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></visual>
    <collision><origin xyz="-0.125 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.25"/></geometry></collision>
  </link>
  <joint name="rear_right__hip_pitch" type="revolute">
    <parent link="rear_right__hip_yaw"/>
    <child link="rear_right__hip_pitch__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.78539816339744828" upper="1.5707963267948966" effort="375" velocity="1.5707963267948966"/>
  </joint>
  <link name="rear_right__hip_pitch__moving"/>
  <joint name="rear_right__hip_pitch__link" type="fixed">
    <parent link="rear_right__hip_pitch__moving"/>
    <child link="rear_right__hip_pitch"/>
    <origin xyz="0.80000000000000004 0 0" rpy="0 0 0"/>
  </joint>
  <link name="rear_right__hip_pitch">
    <inertial>
      <origin xyz="-0.40000000000000002 0 0" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.059641173032993738" ixy="0" ixz="0" iyy="1.1607939418088227" iyz="0" izz="1.1607939418088227"/>
    </inertial>
    <visual><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></visual>
    <collision><origin xyz="-0.40000000000000002 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><geometry><cylinder radius="0.074999999999999997" length="0.80000000000000004"/></geometry></collision>
  </link>
  <joint name="rear_right__knee" type="revolute">
    <parent link="rear_right__hip_pitch"/>
    <child link="rear_right__knee__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="1.0471975511965976" effort="300" velocity="1.9634954084936207"/>
  </joint>
  <link name="rear_right__knee__moving"/>
  <joint name="rear_right__knee__link" type="fixed">
    <parent link="rear_right__knee__moving"/>
    <child link="rear_right__knee"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="rear_right__knee">
    <inertial>
      <origin xyz="0 0 0.074999999999999997" rpy="0 0 0"/>
      <mass value="2.5446900494077322"/>
      <inertia ixx="0.0070615148871064565" ixy="0" ixz="0" iyy="0.0070615148871064565" iyz="0" izz="0.0045804420889339181"/>
    </inertial>
    <visual><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></visual>
    <collision><origin xyz="0 0 0.074999999999999997" rpy="0 0 1.5707963267948966"/><geometry><cylinder radius="0.059999999999999998" length="0.14999999999999999"/></geometry></collision>
  </link>
  <joint name="rear_right__roll" type="revolute">
    <parent link="rear_right__knee"/>
    <child link="rear_right__roll__moving"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" effort="52.800000000000004" velocity="6.9813170079773181"/>
  </joint>
  <link name="rear_right__roll__moving"/>
  <joint name="rear_right__roll__link" type="fixed">
    <parent link="rear_right__roll__moving"/>
    <child link="rear_right__roll"/>
    <origin xyz="0 0 0.90000000000000002" rpy="0 0 0"/>
  </joint>
  <link name="rear_right__roll">
    <inertial>
      <origin xyz="0 0 -0.375" rpy="0 0 0"/>
      <mass value="13.253594007331941"/>
      <inertia ixx="0.69581368538492683" ixy="0" ixz="0" iyy="0.62333309315733021" iyz="0" izz="0.076622340354887783"/>
    </inertial>
    <visual><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></visual>
    <collision><origin xyz="0 0 -0.375" rpy="0 0 1.5707963267948966"/><geometry><box size="0.29999999999999999 0.050000000000000003 0.75"/></geometry></collision>
  </link>
</robot>
