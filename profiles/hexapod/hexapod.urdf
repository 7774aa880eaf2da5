<?xml version="1.0"?>
<!-- motionkit's own simple hexapod, sized like a hobby kit of XL430-W250s (body 0.2 x 0.14 m; coxa 50 mm, femur 80 mm, tibia 120 mm). Axes: x forward, y left, z up; at zero every leg is straight out, level; femur angles lift the leg, tibia angles fold it down, coxa angles swing it forward on both sides. -->
<robot name="hexapod">
  <link name="base_link"/>
  <link name="coxa_lf"/>
  <link name="femur_lf"/>
  <link name="tibia_lf"/>
  <link name="foot_lf"/>
  <link name="coxa_lm"/>
  <link name="femur_lm"/>
  <link name="tibia_lm"/>
  <link name="foot_lm"/>
  <link name="coxa_lb"/>
  <link name="femur_lb"/>
  <link name="tibia_lb"/>
  <link name="foot_lb"/>
  <link name="coxa_rf"/>
  <link name="femur_rf"/>
  <link name="tibia_rf"/>
  <link name="foot_rf"/>
  <link name="coxa_rm"/>
  <link name="femur_rm"/>
  <link name="tibia_rm"/>
  <link name="foot_rm"/>
  <link name="coxa_rb"/>
  <link name="femur_rb"/>
  <link name="tibia_rb"/>
  <link name="foot_rb"/>
  <joint name="coxa_lf" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_lf"/>
    <origin xyz="0.1 0.06 0" rpy="0 0 0.785398163"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.04719755" upper="1.04719755" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="femur_lf" type="revolute">
    <parent link="coxa_lf"/>
    <child link="femur_lf"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="tibia_lf" type="revolute">
    <parent link="femur_lf"/>
    <child link="tibia_lf"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="2.0943951" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="foot_lf" type="fixed">
    <parent link="tibia_lf"/>
    <child link="foot_lf"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="coxa_lm" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_lm"/>
    <origin xyz="0 0.07 0" rpy="0 0 1.57079633"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.04719755" upper="1.04719755" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="femur_lm" type="revolute">
    <parent link="coxa_lm"/>
    <child link="femur_lm"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="tibia_lm" type="revolute">
    <parent link="femur_lm"/>
    <child link="tibia_lm"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="2.0943951" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="foot_lm" type="fixed">
    <parent link="tibia_lm"/>
    <child link="foot_lm"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="coxa_lb" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_lb"/>
    <origin xyz="-0.1 0.06 0" rpy="0 0 2.35619449"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.04719755" upper="1.04719755" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="femur_lb" type="revolute">
    <parent link="coxa_lb"/>
    <child link="femur_lb"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="tibia_lb" type="revolute">
    <parent link="femur_lb"/>
    <child link="tibia_lb"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="2.0943951" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="foot_lb" type="fixed">
    <parent link="tibia_lb"/>
    <child link="foot_lb"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="coxa_rf" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_rf"/>
    <origin xyz="0.1 -0.06 0" rpy="0 0 -0.785398163"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.04719755" upper="1.04719755" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="femur_rf" type="revolute">
    <parent link="coxa_rf"/>
    <child link="femur_rf"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="tibia_rf" type="revolute">
    <parent link="femur_rf"/>
    <child link="tibia_rf"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="2.0943951" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="foot_rf" type="fixed">
    <parent link="tibia_rf"/>
    <child link="foot_rf"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="coxa_rm" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_rm"/>
    <origin xyz="0 -0.07 0" rpy="0 0 -1.57079633"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.04719755" upper="1.04719755" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="femur_rm" type="revolute">
    <parent link="coxa_rm"/>
    <child link="femur_rm"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="tibia_rm" type="revolute">
    <parent link="femur_rm"/>
    <child link="tibia_rm"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="2.0943951" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="foot_rm" type="fixed">
    <parent link="tibia_rm"/>
    <child link="foot_rm"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="coxa_rb" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_rb"/>
    <origin xyz="-0.1 -0.06 0" rpy="0 0 -2.35619449"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.04719755" upper="1.04719755" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="femur_rb" type="revolute">
    <parent link="coxa_rb"/>
    <child link="femur_rb"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57079633" upper="1.57079633" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="tibia_rb" type="revolute">
    <parent link="femur_rb"/>
    <child link="tibia_rb"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="2.0943951" velocity="4.1887902" effort="1.5"/>
  </joint>
  <joint name="foot_rb" type="fixed">
    <parent link="tibia_rb"/>
    <child link="foot_rb"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
</robot>
