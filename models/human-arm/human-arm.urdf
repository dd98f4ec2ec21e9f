<?xml version="1.0"?>
<!-- Human right arm, MoBL-ARMS-like, simplified geometry and axes (see README.md) -->
<robot name="human_arm">
  <link name="thorax"/>
  <link name="clavicle_r2"/>
  <link name="clavicle"/>
  <link name="unrotscap_r3_link"/>
  <link name="scapphant"/>
  <link name="scapula_r1"/>
  <link name="scapula_r2"/>
  <link name="scapula"/>
  <link name="unrothum_r1_link"/>
  <link name="unrothum_r2_link"/>
  <link name="humphant"/>
  <link name="humphant1"/>
  <link name="humerus_elv"/>
  <link name="humerus"/>
  <link name="ulna"/>
  <link name="radius"/>
  <link name="hand"/>
  <!-- clavicle protraction(+)/retraction(-), SC joint -->
  <joint name="sternoclavicular_r2" type="revolute">
    <parent link="thorax"/>
    <child link="clavicle_r2"/>
    <origin xyz="0.0063 -0.0254 0.0069" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- clavicle elevation(+) -->
  <joint name="sternoclavicular_r3" type="revolute">
    <parent link="clavicle_r2"/>
    <child link="clavicle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- at the AC joint: undoes sternoclavicular_r3 (same axis) -->
  <joint name="unrotscap_r3" type="revolute">
    <parent link="clavicle"/>
    <child link="unrotscap_r3_link"/>
    <origin xyz="-0.015 -0.14 0.02" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- undoes sternoclavicular_r2 (same axis) -->
  <joint name="unrotscap_r2" type="revolute">
    <parent link="unrotscap_r3_link"/>
    <child link="scapphant"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- scapula posterior tilt(+) -->
  <joint name="acromioclavicular_r1" type="revolute">
    <parent link="scapphant"/>
    <child link="scapula_r1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- scapula internal rotation(+) -->
  <joint name="acromioclavicular_r2" type="revolute">
    <parent link="scapula_r1"/>
    <child link="scapula_r2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- scapula upward rotation(+) -->
  <joint name="acromioclavicular_r3" type="revolute">
    <parent link="scapula_r2"/>
    <child link="scapula"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- at the GH joint: undoes acromioclavicular_r1 (same axis) -->
  <joint name="unrothum_r1" type="revolute">
    <parent link="scapula"/>
    <child link="unrothum_r1_link"/>
    <origin xyz="-0.01 -0.025 -0.035" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- undoes acromioclavicular_r2 (same axis) -->
  <joint name="unrothum_r2" type="revolute">
    <parent link="unrothum_r1_link"/>
    <child link="unrothum_r2_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- undoes acromioclavicular_r3 (same axis) -->
  <joint name="unrothum_r3" type="revolute">
    <parent link="unrothum_r2_link"/>
    <child link="humphant"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="3"/>
  </joint>
  <!-- plane of elevation: 0 = frontal (abduction), pi/2 = sagittal (flexion) -->
  <joint name="elv_angle" type="revolute">
    <parent link="humphant"/>
    <child link="humphant1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="2.27" effort="100" velocity="3"/>
  </joint>
  <!-- elevation in that plane, 0 = arm hanging -->
  <joint name="shoulder_elv" type="revolute">
    <parent link="humphant1"/>
    <child link="humerus_elv"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="3.1416" effort="100" velocity="3"/>
  </joint>
  <!-- axial rotation about the humerus, + internal -->
  <joint name="shoulder1_r2" type="revolute">
    <parent link="humerus_elv"/>
    <child link="humerus"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="100" velocity="3"/>
  </joint>
  <!-- + flexes -->
  <joint name="elbow_flexion" type="revolute">
    <parent link="humerus"/>
    <child link="ulna"/>
    <origin xyz="0 0 -0.29" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.27" effort="100" velocity="3"/>
  </joint>
  <!-- about the forearm axis -->
  <joint name="pro_sup" type="revolute">
    <parent link="ulna"/>
    <child link="radius"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="100" velocity="3"/>
  </joint>
  <!-- palm centre: 0.24 m forearm + 0.08 m -->
  <joint name="hand_fixed" type="fixed">
    <parent link="radius"/>
    <child link="hand"/>
    <origin xyz="0 0 -0.32" rpy="0 0 0"/>
  </joint>
</robot>
