<?xml version="1.0"?>
<!--
MORF (Modular Robot Framework, SDU), compact hexapod configuration, written for this project.
Z up, x forward, y left (REP-103). Legs L1 L2 L3 (left front, middle, hind), R1 R2 R3.

Published (a public inverse-kinematics project for MORF, and the authors' controller code):
  body-to-coxa offset 0.0170 m, coxa 0.0398 m, femur 0.0701 m, tibia 0.1154 m.
  Joint ranges: the REAL robot's joint limiter, which this URDF's <limit>s are (simulation,
  controller clamp and both bridges read them from here): TC front -110..22 deg (22 deg
  backward, 110 forward; mirrored left/right), middle -22..22 deg, hind the fore-aft mirror of
  the front (its range is not published); CF -5..130 deg; FT -80..0 deg in the authors'
  convention. (Their simulation allowed CF -60..130 and FT -175..0, more than the robot can.)
  FT zero convention: the authors' FT 0 is the tibia perpendicular to the femur (the servo's
  centre position on MORF's right-angle tibia bracket), negative folding it towards the
  femur. In this URDF FT 0 is a straight leg, so the authors' -80..0 deg is -170..-90 deg
  here. Why: the published -80..0 deg cannot hold a standing hexapod in a straight-leg
  convention (it would stand on tibiae pointing outward or up), while in the perpendicular
  convention the standing pose (tibia 100 deg below the femur, FT -100 deg here) is 10 deg
  inside. Confirm on the robot with the calibration (hardware.yaml) before the first run.
  The standing pose (robots/morf/robot.yaml) is FT -120 deg here, 30 deg inside.
  Servos: Dynamixel XM430-class, 4.1 N m stall torque, 4.8 rad/s no-load speed (effort, velocity).
Chosen (not published):
  body box 0.26 x 0.12 x 0.05 m, 1.9 kg (frame, battery, computer, IMU, the six TC servos);
  legs mounted at x = +0.11 / 0 / -0.11 m, y = +-(0.06 + 0.017) m, z = 0 (body centre);
  coxa 0.12 kg (CF servo ~82 g + bracket), femur 0.11 kg (FT servo + bracket),
  tibia 0.04 kg (carbon tube), foot 0.01 kg rubber sphere r = 0.012 m;
  segment collision capsules r = 0.015 / 0.014 / 0.008 m. Total mass 3.58 kg.
  Inertias: solid box / cylinder / sphere of the stated size and mass.
Conventions: each leg frame has x pointing away from the body. TC about +z (positive =
  left leg backward, right leg forward: left_mirror_signs -1 for TC), CF and FT about -y of the
  leg frame (positive lifts the femur / tibia; FT = 0 is a straight leg, negative folds down).
-->
<robot name="morf">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.9"/>
      <inertia ixx="0.00267583333" ixy="0" ixz="0" iyy="0.0110991667" iyz="0" izz="0.0129833333"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.26 0.12 0.05"/></geometry>
    </collision>
  </link>
  <joint name="l1_tc" type="revolute">
    <origin xyz="0.11 0.077 0" rpy="0 0 1.57079633"/>
    <parent link="base_link"/>
    <child link="l1_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.91986218" upper="0.383972435" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l1_coxa">
    <inertial>
      <origin xyz="0.0199 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="1.35e-05" ixy="0" ixz="0" iyy="2.25904e-05" iyz="0" izz="2.25904e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0199 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.015" length="0.0398"/></geometry>
    </collision>
  </link>
  <joint name="l1_cf" type="revolute">
    <origin xyz="0.0398 0 0" rpy="0 0 0"/>
    <parent link="l1_coxa"/>
    <child link="l1_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.0872664626" upper="2.26892803" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l1_femur">
    <inertial>
      <origin xyz="0.03505 0 0" rpy="0 0 0"/>
      <mass value="0.11"/>
      <inertia ixx="1.078e-05" ixy="0" ixz="0" iyy="5.04350917e-05" iyz="0" izz="5.04350917e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.03505 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.014" length="0.0701"/></geometry>
    </collision>
  </link>
  <joint name="l1_ft" type="revolute">
    <origin xyz="0.0701 0 0" rpy="0 0 0"/>
    <parent link="l1_femur"/>
    <child link="l1_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.96705973" upper="-1.57079633" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l1_tibia">
    <inertial>
      <origin xyz="0.0577 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28e-06" ixy="0" ixz="0" iyy="4.50305333e-05" iyz="0" izz="4.50305333e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0577 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.008" length="0.1154"/></geometry>
    </collision>
  </link>
  <joint name="l1_foot_fixed" type="fixed">
    <origin xyz="0.1154 0 0" rpy="0 0 0"/>
    <parent link="l1_tibia"/>
    <child link="l1_foot"/>
  </joint>
  <link name="l1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.76e-07" ixy="0" ixz="0" iyy="5.76e-07" iyz="0" izz="5.76e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="l2_tc" type="revolute">
    <origin xyz="0 0.077 0" rpy="0 0 1.57079633"/>
    <parent link="base_link"/>
    <child link="l2_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.383972435" upper="0.383972435" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l2_coxa">
    <inertial>
      <origin xyz="0.0199 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="1.35e-05" ixy="0" ixz="0" iyy="2.25904e-05" iyz="0" izz="2.25904e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0199 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.015" length="0.0398"/></geometry>
    </collision>
  </link>
  <joint name="l2_cf" type="revolute">
    <origin xyz="0.0398 0 0" rpy="0 0 0"/>
    <parent link="l2_coxa"/>
    <child link="l2_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.0872664626" upper="2.26892803" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l2_femur">
    <inertial>
      <origin xyz="0.03505 0 0" rpy="0 0 0"/>
      <mass value="0.11"/>
      <inertia ixx="1.078e-05" ixy="0" ixz="0" iyy="5.04350917e-05" iyz="0" izz="5.04350917e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.03505 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.014" length="0.0701"/></geometry>
    </collision>
  </link>
  <joint name="l2_ft" type="revolute">
    <origin xyz="0.0701 0 0" rpy="0 0 0"/>
    <parent link="l2_femur"/>
    <child link="l2_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.96705973" upper="-1.57079633" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l2_tibia">
    <inertial>
      <origin xyz="0.0577 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28e-06" ixy="0" ixz="0" iyy="4.50305333e-05" iyz="0" izz="4.50305333e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0577 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.008" length="0.1154"/></geometry>
    </collision>
  </link>
  <joint name="l2_foot_fixed" type="fixed">
    <origin xyz="0.1154 0 0" rpy="0 0 0"/>
    <parent link="l2_tibia"/>
    <child link="l2_foot"/>
  </joint>
  <link name="l2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.76e-07" ixy="0" ixz="0" iyy="5.76e-07" iyz="0" izz="5.76e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="l3_tc" type="revolute">
    <origin xyz="-0.11 0.077 0" rpy="0 0 1.57079633"/>
    <parent link="base_link"/>
    <child link="l3_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.383972435" upper="1.91986218" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l3_coxa">
    <inertial>
      <origin xyz="0.0199 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="1.35e-05" ixy="0" ixz="0" iyy="2.25904e-05" iyz="0" izz="2.25904e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0199 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.015" length="0.0398"/></geometry>
    </collision>
  </link>
  <joint name="l3_cf" type="revolute">
    <origin xyz="0.0398 0 0" rpy="0 0 0"/>
    <parent link="l3_coxa"/>
    <child link="l3_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.0872664626" upper="2.26892803" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l3_femur">
    <inertial>
      <origin xyz="0.03505 0 0" rpy="0 0 0"/>
      <mass value="0.11"/>
      <inertia ixx="1.078e-05" ixy="0" ixz="0" iyy="5.04350917e-05" iyz="0" izz="5.04350917e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.03505 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.014" length="0.0701"/></geometry>
    </collision>
  </link>
  <joint name="l3_ft" type="revolute">
    <origin xyz="0.0701 0 0" rpy="0 0 0"/>
    <parent link="l3_femur"/>
    <child link="l3_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.96705973" upper="-1.57079633" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="l3_tibia">
    <inertial>
      <origin xyz="0.0577 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28e-06" ixy="0" ixz="0" iyy="4.50305333e-05" iyz="0" izz="4.50305333e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0577 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.008" length="0.1154"/></geometry>
    </collision>
  </link>
  <joint name="l3_foot_fixed" type="fixed">
    <origin xyz="0.1154 0 0" rpy="0 0 0"/>
    <parent link="l3_tibia"/>
    <child link="l3_foot"/>
  </joint>
  <link name="l3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.76e-07" ixy="0" ixz="0" iyy="5.76e-07" iyz="0" izz="5.76e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="r1_tc" type="revolute">
    <origin xyz="0.11 -0.077 0" rpy="0 0 -1.57079633"/>
    <parent link="base_link"/>
    <child link="r1_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.383972435" upper="1.91986218" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r1_coxa">
    <inertial>
      <origin xyz="0.0199 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="1.35e-05" ixy="0" ixz="0" iyy="2.25904e-05" iyz="0" izz="2.25904e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0199 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.015" length="0.0398"/></geometry>
    </collision>
  </link>
  <joint name="r1_cf" type="revolute">
    <origin xyz="0.0398 0 0" rpy="0 0 0"/>
    <parent link="r1_coxa"/>
    <child link="r1_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.0872664626" upper="2.26892803" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r1_femur">
    <inertial>
      <origin xyz="0.03505 0 0" rpy="0 0 0"/>
      <mass value="0.11"/>
      <inertia ixx="1.078e-05" ixy="0" ixz="0" iyy="5.04350917e-05" iyz="0" izz="5.04350917e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.03505 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.014" length="0.0701"/></geometry>
    </collision>
  </link>
  <joint name="r1_ft" type="revolute">
    <origin xyz="0.0701 0 0" rpy="0 0 0"/>
    <parent link="r1_femur"/>
    <child link="r1_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.96705973" upper="-1.57079633" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r1_tibia">
    <inertial>
      <origin xyz="0.0577 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28e-06" ixy="0" ixz="0" iyy="4.50305333e-05" iyz="0" izz="4.50305333e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0577 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.008" length="0.1154"/></geometry>
    </collision>
  </link>
  <joint name="r1_foot_fixed" type="fixed">
    <origin xyz="0.1154 0 0" rpy="0 0 0"/>
    <parent link="r1_tibia"/>
    <child link="r1_foot"/>
  </joint>
  <link name="r1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.76e-07" ixy="0" ixz="0" iyy="5.76e-07" iyz="0" izz="5.76e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="r2_tc" type="revolute">
    <origin xyz="0 -0.077 0" rpy="0 0 -1.57079633"/>
    <parent link="base_link"/>
    <child link="r2_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.383972435" upper="0.383972435" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r2_coxa">
    <inertial>
      <origin xyz="0.0199 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="1.35e-05" ixy="0" ixz="0" iyy="2.25904e-05" iyz="0" izz="2.25904e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0199 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.015" length="0.0398"/></geometry>
    </collision>
  </link>
  <joint name="r2_cf" type="revolute">
    <origin xyz="0.0398 0 0" rpy="0 0 0"/>
    <parent link="r2_coxa"/>
    <child link="r2_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.0872664626" upper="2.26892803" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r2_femur">
    <inertial>
      <origin xyz="0.03505 0 0" rpy="0 0 0"/>
      <mass value="0.11"/>
      <inertia ixx="1.078e-05" ixy="0" ixz="0" iyy="5.04350917e-05" iyz="0" izz="5.04350917e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.03505 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.014" length="0.0701"/></geometry>
    </collision>
  </link>
  <joint name="r2_ft" type="revolute">
    <origin xyz="0.0701 0 0" rpy="0 0 0"/>
    <parent link="r2_femur"/>
    <child link="r2_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.96705973" upper="-1.57079633" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r2_tibia">
    <inertial>
      <origin xyz="0.0577 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28e-06" ixy="0" ixz="0" iyy="4.50305333e-05" iyz="0" izz="4.50305333e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0577 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.008" length="0.1154"/></geometry>
    </collision>
  </link>
  <joint name="r2_foot_fixed" type="fixed">
    <origin xyz="0.1154 0 0" rpy="0 0 0"/>
    <parent link="r2_tibia"/>
    <child link="r2_foot"/>
  </joint>
  <link name="r2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.76e-07" ixy="0" ixz="0" iyy="5.76e-07" iyz="0" izz="5.76e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="r3_tc" type="revolute">
    <origin xyz="-0.11 -0.077 0" rpy="0 0 -1.57079633"/>
    <parent link="base_link"/>
    <child link="r3_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.91986218" upper="0.383972435" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r3_coxa">
    <inertial>
      <origin xyz="0.0199 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="1.35e-05" ixy="0" ixz="0" iyy="2.25904e-05" iyz="0" izz="2.25904e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0199 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.015" length="0.0398"/></geometry>
    </collision>
  </link>
  <joint name="r3_cf" type="revolute">
    <origin xyz="0.0398 0 0" rpy="0 0 0"/>
    <parent link="r3_coxa"/>
    <child link="r3_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.0872664626" upper="2.26892803" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r3_femur">
    <inertial>
      <origin xyz="0.03505 0 0" rpy="0 0 0"/>
      <mass value="0.11"/>
      <inertia ixx="1.078e-05" ixy="0" ixz="0" iyy="5.04350917e-05" iyz="0" izz="5.04350917e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.03505 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.014" length="0.0701"/></geometry>
    </collision>
  </link>
  <joint name="r3_ft" type="revolute">
    <origin xyz="0.0701 0 0" rpy="0 0 0"/>
    <parent link="r3_femur"/>
    <child link="r3_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.96705973" upper="-1.57079633" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="r3_tibia">
    <inertial>
      <origin xyz="0.0577 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28e-06" ixy="0" ixz="0" iyy="4.50305333e-05" iyz="0" izz="4.50305333e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0577 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.008" length="0.1154"/></geometry>
    </collision>
  </link>
  <joint name="r3_foot_fixed" type="fixed">
    <origin xyz="0.1154 0 0" rpy="0 0 0"/>
    <parent link="r3_tibia"/>
    <child link="r3_foot"/>
  </joint>
  <link name="r3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.76e-07" ixy="0" ixz="0" iyy="5.76e-07" iyz="0" izz="5.76e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
</robot>
