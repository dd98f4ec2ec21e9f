<?xml version="1.0"?>
<!-- A planar arm whose mimic joint (and so its constraint) is named like a path out
     of the output directory: plot and CSV names must be sanitised (issue #12 item 1). -->
<robot name="../../../../../../ESCAPED_ROBOT">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="2"/></joint>
  <joint name="../../../../../../ESCAPED" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="2"/><mimic joint="j3" multiplier="0.5" offset="0"/></joint>
  <joint name="jtip" type="fixed"><parent link="l4"/><child link="tip"/><origin xyz="0.1 0 0" rpy="0 0 0"/></joint>
</robot>
