<?xml version="1.0"?>
<!-- Dobot Magician, kinematics only, from the modified-DH table with the theta offsets folded into the origins (see README.md) -->
<robot name="dobot_magician">
  <link name="dobot_base"/>
  <link name="dobot_link1"/>
  <link name="dobot_link2"/>
  <link name="dobot_link3"/>
  <link name="dobot_link4"/>
  <link name="dobot_flange"/>
  <!-- base rotation -->
  <joint name="dobot_j1" type="revolute">
    <parent link="dobot_base"/>
    <child link="dobot_link1"/>
    <origin xyz="0 0 0.139" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.35619449019234" upper="2.35619449019234" effort="5" velocity="3"/>
  </joint>
  <!-- shoulder (upper arm; 0 = vertical, + leans forward) -->
  <joint name="dobot_j2" type="revolute">
    <parent link="dobot_link1"/>
    <child link="dobot_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267949 -1.5707963267949 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.48352986419518" effort="5" velocity="3"/>
  </joint>
  <!-- elbow, relative to the upper arm (0 = forearm horizontal when j2 = 0, + lowers it) -->
  <joint name="dobot_j3" type="revolute">
    <parent link="dobot_link2"/>
    <child link="dobot_link3"/>
    <origin xyz="0.135 0 0" rpy="0 0 1.5707963267949"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.174532925199433" upper="1.65806278939461" effort="5" velocity="3"/>
  </joint>
  <!-- passive parallelogram joint, relative angle: dobot_j4 = -(dobot_j2 + dobot_j3) -->
  <joint name="dobot_j4" type="revolute">
    <parent link="dobot_link3"/>
    <child link="dobot_link4"/>
    <origin xyz="0.147 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.22885911618951" upper="0.261799387799149" effort="5" velocity="3"/>
  </joint>
  <!-- end-effector rotation -->
  <joint name="dobot_j5" type="revolute">
    <parent link="dobot_link4"/>
    <child link="dobot_flange"/>
    <origin xyz="0.061 0.006 0" rpy="1.5707963267949 0 3.14159265358979"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.61799387799149" upper="2.61799387799149" effort="5" velocity="3"/>
  </joint>
</robot>
