<?xml version="1.0"?>
<!-- motionkit's own simple 6-joint arm, sized like a desktop XM430/XL430 arm (upper arm 200 mm, forearm 180 mm, hand 50 mm, one 50 mm finger). Axes: z up; at zero the arm stands straight up. -->
<robot name="arm">
  <link name="base_link"/>
  <link name="turret"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="wrist"/>
  <link name="hand"/>
  <link name="finger"/>
  <link name="fingertip"/>
  <joint name="base_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.61799388" upper="2.61799388" velocity="2.0943951" effort="1.5"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.74532925" upper="1.74532925" velocity="2.0943951" effort="1.5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26892803" upper="2.26892803" velocity="2.0943951" effort="1.5"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0 0 0.18" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.91986218" upper="1.91986218" velocity="3.14159265" effort="1.5"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist"/>
    <child link="hand"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" velocity="3.14159265" effort="1.5"/>
  </joint>
  <joint name="gripper" type="revolute">
    <parent link="hand"/>
    <child link="finger"/>
    <origin xyz="0.02 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.174532925" upper="1.04719755" velocity="3.14159265" effort="1.5"/>
  </joint>
  <joint name="fingertip" type="fixed">
    <parent link="finger"/>
    <child link="fingertip"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
</robot>
