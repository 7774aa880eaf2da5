<?xml version="1.0"?>
<!-- motionkit's own simple pan-tilt head of two XL330-M288 (pan axis 50 mm up, tilt 40 mm above it, the camera 50 mm forward). Axes: x forward, y left, z up; tilt angles look up. -->
<robot name="pan-tilt">
  <link name="base_link"/>
  <link name="pan_link"/>
  <link name="tilt_link"/>
  <link name="camera"/>
  <joint name="pan" type="revolute">
    <parent link="base_link"/>
    <child link="pan_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="5.23598776" effort="1.5"/>
  </joint>
  <joint name="tilt" type="revolute">
    <parent link="pan_link"/>
    <child link="tilt_link"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.785398163" upper="0.785398163" velocity="5.23598776" effort="1.5"/>
  </joint>
  <joint name="lens" type="fixed">
    <parent link="tilt_link"/>
    <child link="camera"/>
    <origin xyz="0.05 0 0.02" rpy="0 0 0"/>
  </joint>
</robot>
