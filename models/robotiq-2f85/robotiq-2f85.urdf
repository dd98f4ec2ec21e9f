<?xml version="1.0"?>
<!-- Robotiq 2F-85 gripper, kinematics only, approximate public geometry (see README.md) -->
<robot name="robotiq_2f85">
  <link name="robotiq_85_base_link"/>
  <link name="left_outer_knuckle"/>
  <link name="left_outer_finger"/>
  <link name="left_inner_knuckle"/>
  <link name="left_inner_finger"/>
  <link name="left_inner_finger_pad"/>
  <link name="right_outer_knuckle"/>
  <link name="right_outer_finger"/>
  <link name="right_inner_knuckle"/>
  <link name="right_inner_finger"/>
  <link name="right_inner_finger_pad"/>
  <joint name="finger_joint" type="revolute">
    <parent link="robotiq_85_base_link"/>
    <child link="left_outer_knuckle"/>
    <origin xyz="0 -0.0306011 0.054904" rpy="0 0 3.14159265358979"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" effort="10" velocity="2"/>
  </joint>
  <joint name="left_outer_finger_joint" type="fixed">
    <parent link="left_outer_knuckle"/>
    <child link="left_outer_finger"/>
    <origin xyz="0 0.0315 -0.0041" rpy="0 0 0"/>
  </joint>
  <joint name="left_inner_knuckle_joint" type="revolute">
    <parent link="robotiq_85_base_link"/>
    <child link="left_inner_knuckle"/>
    <origin xyz="0 -0.0127 0.06142" rpy="0 0 3.14159265358979"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="10" velocity="2"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <!-- multiplier -1 with limits [0, 0.8757]: contradictory on purpose (as in the public description); jointly check must warn -->
  <joint name="left_inner_finger_joint" type="revolute">
    <parent link="left_outer_finger"/>
    <child link="left_inner_finger"/>
    <origin xyz="0 0.0061 0.0471" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="10" velocity="2"/>
    <mimic joint="finger_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="left_inner_finger_pad_joint" type="fixed">
    <parent link="left_inner_finger"/>
    <child link="left_inner_finger_pad"/>
    <origin xyz="0 -0.0220203 0.03242" rpy="0 0 0"/>
  </joint>
  <joint name="right_outer_knuckle_joint" type="revolute">
    <parent link="robotiq_85_base_link"/>
    <child link="right_outer_knuckle"/>
    <origin xyz="0 0.0306011 0.054904" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" effort="10" velocity="2"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="right_outer_finger_joint" type="fixed">
    <parent link="right_outer_knuckle"/>
    <child link="right_outer_finger"/>
    <origin xyz="0 0.0315 -0.0041" rpy="0 0 0"/>
  </joint>
  <joint name="right_inner_knuckle_joint" type="revolute">
    <parent link="robotiq_85_base_link"/>
    <child link="right_inner_knuckle"/>
    <origin xyz="0 0.0127 0.06142" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="10" velocity="2"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <!-- multiplier -1 with limits [0, 0.8757]: contradictory on purpose (as in the public description); jointly check must warn -->
  <joint name="right_inner_finger_joint" type="revolute">
    <parent link="right_outer_finger"/>
    <child link="right_inner_finger"/>
    <origin xyz="0 0.0061 0.0471" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="10" velocity="2"/>
    <mimic joint="finger_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="right_inner_finger_pad_joint" type="fixed">
    <parent link="right_inner_finger"/>
    <child link="right_inner_finger_pad"/>
    <origin xyz="0 -0.0220203 0.03242" rpy="0 0 0"/>
  </joint>
</robot>
