<?xml version="1.0"?>
<!-- motionkit's own simple description of the ROBOTIS Bioloid Premium humanoid, type A (18 AX-12A), for previews.
  Lengths (metres) are those of the type A model in Brazilian-Institute-of-Robotics/bioloid_b (bioloid_typea_description/typea.urdf),
  simplified: shoulders 32 mm to the side of the torso's origin at shoulder height, the roll joint 30 mm further out,
  upper arm 67.5 mm, forearm and hand 90 mm; hips 38.5 mm to the side and 65.5 mm down, 50 mm down again to the roll and pitch
  axes, thigh 75 mm, shin 71 mm, sole 33 mm below the ankle axes, toe 50 mm ahead; the knee's 14.5 mm forward offset is left out.
  Axes: x forward, y left, z up (REP 103). Joint angles are robot.toml's (0 = the servo at 512; left servos mirrored).
  Directions and zeros are not from ROBOTIS: they were chosen so that the stock motions look as they are named, and the tests
  check the facts they rest on. In the stock Walk Ready pose (hip pitch -50, knee -80, ankle pitch +40 deg) both soles are level
  with each other, and pitched 10 deg toes-up against the torso, so the robot stands leaning 10 deg forward; Push Up's last pose
  has straight legs (hip -5, knee -6). At shoulder pitch 0 and roll -90 an arm points forward: Walk Ready's -81 deg has it
  hanging 9 deg ahead of straight down, and Scratch Head's +90 raises it overhead through the front. At roll 0 an arm points
  straight out to the side, and the elbow bends about the roll axis: Clapping's hands meet within 8 mm. Ids 7 and 8 (hip
  yaw) sit at -45 deg in every stock motion, which this file takes for the type A's mounting: the legs point forward there,
  the yaw joints' zero turned by 45 deg. In L Kick the right foot comes under the body before the left one lifts. The sign
  of hip yaw (the turning gaits) is not checked. -->
<robot name="bioloid-premium-a">
  <link name="torso"/>
  <link name="head"/>
  <joint name="neck" type="fixed"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.06" rpy="0 0 0"/></joint>
  <!-- right arm -->
  <link name="r_shoulder"/>
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="r_shoulder"/>
    <origin xyz="0 -0.032 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_upper_arm"/>
  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 -0.03 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_forearm"/>
  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 -0.0675 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_hand"/>
  <joint name="r_wrist" type="fixed"><parent link="r_forearm"/><child link="r_hand"/><origin xyz="0 -0.09 0" rpy="0 0 0"/></joint>
  <!-- left arm -->
  <link name="l_shoulder"/>
  <joint name="l_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="l_shoulder"/>
    <origin xyz="0 0.032 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_upper_arm"/>
  <joint name="l_shoulder_roll" type="revolute">
    <parent link="l_shoulder"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0.03 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_forearm"/>
  <joint name="l_elbow" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0 0.0675 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_hand"/>
  <joint name="l_wrist" type="fixed"><parent link="l_forearm"/><child link="l_hand"/><origin xyz="0 0.09 0" rpy="0 0 0"/></joint>
  <!-- right leg -->
  <link name="r_hip"/>
  <joint name="r_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="r_hip"/>
    <origin xyz="0 -0.0385 -0.0655" rpy="0 0 0.78539816"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_pelvis"/>
  <joint name="r_hip_roll" type="revolute">
    <parent link="r_hip"/>
    <child link="r_pelvis"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_thigh"/>
  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_pelvis"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_shin"/>
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shin"/>
    <origin xyz="0 0 -0.075" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_ankle"/>
  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_shin"/>
    <child link="r_ankle"/>
    <origin xyz="0 0 -0.071" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_foot"/>
  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_ankle"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-2.61799388" upper="2.61288061" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="r_sole"/>
  <joint name="r_sole_joint" type="fixed"><parent link="r_foot"/><child link="r_sole"/><origin xyz="0 0 -0.033" rpy="0 0 0"/></joint>
  <link name="r_toe"/>
  <joint name="r_toe_joint" type="fixed"><parent link="r_sole"/><child link="r_toe"/><origin xyz="0.05 0 0" rpy="0 0 0"/></joint>
  <!-- left leg -->
  <link name="l_hip"/>
  <joint name="l_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="l_hip"/>
    <origin xyz="0 0.0385 -0.0655" rpy="0 0 -0.78539816"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_pelvis"/>
  <joint name="l_hip_roll" type="revolute">
    <parent link="l_hip"/>
    <child link="l_pelvis"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_thigh"/>
  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_pelvis"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_shin"/>
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shin"/>
    <origin xyz="0 0 -0.075" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_ankle"/>
  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_shin"/>
    <child link="l_ankle"/>
    <origin xyz="0 0 -0.071" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_foot"/>
  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_ankle"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.61288061" upper="2.61799388" velocity="5.23598776" effort="1.5"/>
  </joint>
  <link name="l_sole"/>
  <joint name="l_sole_joint" type="fixed"><parent link="l_foot"/><child link="l_sole"/><origin xyz="0 0 -0.033" rpy="0 0 0"/></joint>
  <link name="l_toe"/>
  <joint name="l_toe_joint" type="fixed"><parent link="l_sole"/><child link="l_toe"/><origin xyz="0.05 0 0" rpy="0 0 0"/></joint>
</robot>
