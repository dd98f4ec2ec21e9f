<?xml version="1.0"?>
<robot name="r">
  <link name="root"/>
  <link name="ring_a"/>
  <link name="ring_b"/>
  <joint name="j0" type="revolute"><parent link="root"/><child link="ring_a"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="ja" type="revolute"><parent link="ring_a"/><child link="ring_b"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jb" type="revolute"><parent link="ring_b"/><child link="ring_a"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
