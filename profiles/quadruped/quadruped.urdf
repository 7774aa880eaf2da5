<?xml version="1.0"?>
<!-- motionkit's own simple quadruped, sized like a small XM430-W350 dog (body 0.3 x 0.15 m, thigh and shank 120 mm). Axes: x forward, y left, z up; at zero the legs hang straight down; abduction angles move a leg outward on both sides. -->
<robot name="quadruped">
  <link name="base_link"/>
  <link name="abduction_lf"/>
  <link name="thigh_lf"/>
  <link name="shank_lf"/>
  <link name="foot_lf"/>
  <link name="abduction_rf"/>
  <link name="thigh_rf"/>
  <link name="shank_rf"/>
  <link name="foot_rf"/>
  <link name="abduction_lh"/>
  <link name="thigh_lh"/>
  <link name="shank_lh"/>
  <link name="foot_lh"/>
  <link name="abduction_rh"/>
  <link name="thigh_rh"/>
  <link name="shank_rh"/>
  <link name="foot_rh"/>
  <joint name="abduction_lf" type="revolute">
    <parent link="base_link"/>
    <child link="abduction_lf"/>
    <origin xyz="0.15 0.075 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523598776" upper="0.523598776" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="hip_lf" type="revolute">
    <parent link="abduction_lf"/>
    <child link="thigh_lf"/>
    <origin xyz="0 0.03 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="knee_lf" type="revolute">
    <parent link="thigh_lf"/>
    <child link="shank_lf"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.61799388" upper="0" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="foot_lf" type="fixed">
    <parent link="shank_lf"/>
    <child link="foot_lf"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>
  <joint name="abduction_rf" type="revolute">
    <parent link="base_link"/>
    <child link="abduction_rf"/>
    <origin xyz="0.15 -0.075 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523598776" upper="0.523598776" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="hip_rf" type="revolute">
    <parent link="abduction_rf"/>
    <child link="thigh_rf"/>
    <origin xyz="0 -0.03 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="knee_rf" type="revolute">
    <parent link="thigh_rf"/>
    <child link="shank_rf"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.61799388" upper="0" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="foot_rf" type="fixed">
    <parent link="shank_rf"/>
    <child link="foot_rf"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>
  <joint name="abduction_lh" type="revolute">
    <parent link="base_link"/>
    <child link="abduction_lh"/>
    <origin xyz="-0.15 0.075 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523598776" upper="0.523598776" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="hip_lh" type="revolute">
    <parent link="abduction_lh"/>
    <child link="thigh_lh"/>
    <origin xyz="0 0.03 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="knee_lh" type="revolute">
    <parent link="thigh_lh"/>
    <child link="shank_lh"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.61799388" upper="0" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="foot_lh" type="fixed">
    <parent link="shank_lh"/>
    <child link="foot_lh"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>
  <joint name="abduction_rh" type="revolute">
    <parent link="base_link"/>
    <child link="abduction_rh"/>
    <origin xyz="-0.15 -0.075 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523598776" upper="0.523598776" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="hip_rh" type="revolute">
    <parent link="abduction_rh"/>
    <child link="thigh_rh"/>
    <origin xyz="0 -0.03 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="knee_rh" type="revolute">
    <parent link="thigh_rh"/>
    <child link="shank_rh"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.61799388" upper="0" velocity="3.4906585" effort="1.5"/>
  </joint>
  <joint name="foot_rh" type="fixed">
    <parent link="shank_rh"/>
    <child link="foot_rh"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>
</robot>
