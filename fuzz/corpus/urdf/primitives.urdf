<?xml version="1.0"?>
<robot name="primitives">
  <link name="base">
    <visual><geometry><box size="0.2 0.3 0.1"/></geometry></visual>
  </link>
  <link name="upper">
    <visual><origin xyz="0 0 0.2" rpy="0 1.5708 0"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>
  </link>
  <link name="lower">
    <visual><geometry><capsule radius="0.03" length="0.2"/></geometry></visual>
    <visual><origin xyz="0 0 0.1"/><geometry><mesh filename="meshes/cube.obj" scale="0.05 0.05 -0.05"/></geometry></visual>
  </link>
  <link name="tip">
    <visual><geometry><sphere radius="0.02"/></geometry></visual>
  </link>
  <link name="slider"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="lower"/><child link="tip"/>
    <origin xyz="0 0 0.2"/>
  </joint>
  <joint name="rail" type="prismatic">
    <parent link="base"/><child link="slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.5" upper="1.0" effort="10" velocity="1"/>
  </joint>
</robot>
