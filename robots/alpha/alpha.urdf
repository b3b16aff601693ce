<?xml version="1.0"?>
<!--
Alpha (SDU dung-beetle hexapod), written for this project. Z up, x forward, y left.
Published: modelled after a dung beetle at 1:22 scale; front, middle and hind legs differ in
  length and range; three joints per leg (TC, CF, FT); an extra body joint at the back that the
  paper keeps fixed (here: abdomen_fixed, a fixed joint).
Chosen (no dimensions are published; a ~2 cm Scarabaeus-like beetle scaled 22x):
  thorax (base_link) box 0.20 x 0.16 x 0.07 m, 1.5 kg; abdomen box 0.18 x 0.19 x 0.06 m,
  0.6 kg, its centre 0.18 m behind the thorax centre and 1 cm higher (fixed joint).
  Mounts (x, +-y) m: front (+0.08, 0.085), middle (-0.01, 0.09), hind (-0.075, 0.105): the
    coxae hinge just outside the thorax, the hind legs in front of the abdomen.
  Segments (length m, radius m, mass kg), servos MX-64-class (6.0 N m stall, 6.6 rad/s):
    front  coxa 0.030/0.018/0.15, femur 0.100/0.016/0.16, tibia 0.125/0.010/0.06 (short digging legs)
    middle coxa 0.030/0.018/0.15, femur 0.125/0.016/0.17, tibia 0.150/0.010/0.07
    hind   coxa 0.030/0.018/0.15, femur 0.150/0.016/0.18, tibia 0.185/0.010/0.08 (long pushing legs)
    feet: spheres r = 0.014 m, 0.01 kg.
  Ranges (deg; TC from the lateral direction, + forward): front TC 15..60, CF -40..80,
    FT -130..0; middle TC -20..20, CF -50..80, FT -140..0; hind TC -60..-15, CF -50..80,
    FT -140..0. Chosen so that no command inside them puts a leg into the body or into
    another leg (paper Fig. 5: ranges of freedom): every corner of a leg's range with the
    others standing, and neighbouring legs swung towards each other as a tripod does, are
    checked by legged_sim's tests. CF stops short of vertical (beyond it the femur crosses
    over the thorax's edge).
  Total mass 4.50 kg. Inertias: solid box / cylinder / sphere of the stated size and mass.
Conventions as MORF: leg frame x away from the body, TC about +z (positive = left backward,
  right forward), CF and FT about -y (positive lifts).
-->
<robot name="alpha">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0038125" ixy="0" ixz="0" iyy="0.0056125" iyz="0" izz="0.0082"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.16 0.07"/></geometry>
    </collision>
  </link>
  <!-- the paper's extra body joint, kept fixed -->
  <joint name="abdomen_fixed" type="fixed">
    <origin xyz="-0.18 0 0.01" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="abdomen"/>
  </joint>
  <link name="abdomen">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.001985" ixy="0" ixz="0" iyy="0.0018" iyz="0" izz="0.003425"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.18 0.19 0.06"/></geometry>
    </collision>
  </link>
  <joint name="l1_tc" type="revolute">
    <origin xyz="0.08 0.085 0" rpy="0 0 1.57079633"/>
    <parent link="base_link"/>
    <child link="l1_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.04719755" upper="-0.261799388" effort="6" velocity="6.6"/>
  </joint>
  <link name="l1_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="2.43e-05" ixy="0" ixz="0" iyy="2.34e-05" iyz="0" izz="2.34e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.018" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="l1_cf" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="l1_coxa"/>
    <child link="l1_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.698131701" upper="1.3962634" effort="6" velocity="6.6"/>
  </joint>
  <link name="l1_femur">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="2.048e-05" ixy="0" ixz="0" iyy="0.000143573333" iyz="0" izz="0.000143573333"/>
    </inertial>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.016" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="l1_ft" type="revolute">
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <parent link="l1_femur"/>
    <child link="l1_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.26892803" upper="0" effort="6" velocity="6.6"/>
  </joint>
  <link name="l1_tibia">
    <inertial>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="3e-06" ixy="0" ixz="0" iyy="7.9625e-05" iyz="0" izz="7.9625e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0625 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.01" length="0.125"/></geometry>
    </collision>
  </link>
  <joint name="l1_foot_fixed" type="fixed">
    <origin xyz="0.125 0 0" rpy="0 0 0"/>
    <parent link="l1_tibia"/>
    <child link="l1_foot"/>
  </joint>
  <link name="l1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="7.84e-07" ixy="0" ixz="0" iyy="7.84e-07" iyz="0" izz="7.84e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
    </collision>
  </link>
  <joint name="l2_tc" type="revolute">
    <origin xyz="-0.01 0.09 0" rpy="0 0 1.57079633"/>
    <parent link="base_link"/>
    <child link="l2_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.34906585" upper="0.34906585" effort="6" velocity="6.6"/>
  </joint>
  <link name="l2_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="2.43e-05" ixy="0" ixz="0" iyy="2.34e-05" iyz="0" izz="2.34e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.018" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="l2_cf" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="l2_coxa"/>
    <child link="l2_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872664626" upper="1.3962634" effort="6" velocity="6.6"/>
  </joint>
  <link name="l2_femur">
    <inertial>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <mass value="0.17"/>
      <inertia ixx="2.176e-05" ixy="0" ixz="0" iyy="0.000232234167" iyz="0" izz="0.000232234167"/>
    </inertial>
    <collision>
      <origin xyz="0.0625 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.016" length="0.125"/></geometry>
    </collision>
  </link>
  <joint name="l2_ft" type="revolute">
    <origin xyz="0.125 0 0" rpy="0 0 0"/>
    <parent link="l2_femur"/>
    <child link="l2_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.44346095" upper="0" effort="6" velocity="6.6"/>
  </joint>
  <link name="l2_tibia">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="0.07"/>
      <inertia ixx="3.5e-06" ixy="0" ixz="0" iyy="0.000133" iyz="0" izz="0.000133"/>
    </inertial>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.01" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="l2_foot_fixed" type="fixed">
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <parent link="l2_tibia"/>
    <child link="l2_foot"/>
  </joint>
  <link name="l2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="7.84e-07" ixy="0" ixz="0" iyy="7.84e-07" iyz="0" izz="7.84e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
    </collision>
  </link>
  <joint name="l3_tc" type="revolute">
    <origin xyz="-0.075 0.105 0" rpy="0 0 1.57079633"/>
    <parent link="base_link"/>
    <child link="l3_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.261799388" upper="1.04719755" effort="6" velocity="6.6"/>
  </joint>
  <link name="l3_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="2.43e-05" ixy="0" ixz="0" iyy="2.34e-05" iyz="0" izz="2.34e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.018" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="l3_cf" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="l3_coxa"/>
    <child link="l3_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872664626" upper="1.3962634" effort="6" velocity="6.6"/>
  </joint>
  <link name="l3_femur">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="0.18"/>
      <inertia ixx="2.304e-05" ixy="0" ixz="0" iyy="0.00034902" iyz="0" izz="0.00034902"/>
    </inertial>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.016" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="l3_ft" type="revolute">
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <parent link="l3_femur"/>
    <child link="l3_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.44346095" upper="0" effort="6" velocity="6.6"/>
  </joint>
  <link name="l3_tibia">
    <inertial>
      <origin xyz="0.0925 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="4e-06" ixy="0" ixz="0" iyy="0.000230166667" iyz="0" izz="0.000230166667"/>
    </inertial>
    <collision>
      <origin xyz="0.0925 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.01" length="0.185"/></geometry>
    </collision>
  </link>
  <joint name="l3_foot_fixed" type="fixed">
    <origin xyz="0.185 0 0" rpy="0 0 0"/>
    <parent link="l3_tibia"/>
    <child link="l3_foot"/>
  </joint>
  <link name="l3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="7.84e-07" ixy="0" ixz="0" iyy="7.84e-07" iyz="0" izz="7.84e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
    </collision>
  </link>
  <joint name="r1_tc" type="revolute">
    <origin xyz="0.08 -0.085 0" rpy="0 0 -1.57079633"/>
    <parent link="base_link"/>
    <child link="r1_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.261799388" upper="1.04719755" effort="6" velocity="6.6"/>
  </joint>
  <link name="r1_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="2.43e-05" ixy="0" ixz="0" iyy="2.34e-05" iyz="0" izz="2.34e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.018" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="r1_cf" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="r1_coxa"/>
    <child link="r1_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.698131701" upper="1.3962634" effort="6" velocity="6.6"/>
  </joint>
  <link name="r1_femur">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="2.048e-05" ixy="0" ixz="0" iyy="0.000143573333" iyz="0" izz="0.000143573333"/>
    </inertial>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.016" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="r1_ft" type="revolute">
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <parent link="r1_femur"/>
    <child link="r1_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.26892803" upper="0" effort="6" velocity="6.6"/>
  </joint>
  <link name="r1_tibia">
    <inertial>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="3e-06" ixy="0" ixz="0" iyy="7.9625e-05" iyz="0" izz="7.9625e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.0625 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.01" length="0.125"/></geometry>
    </collision>
  </link>
  <joint name="r1_foot_fixed" type="fixed">
    <origin xyz="0.125 0 0" rpy="0 0 0"/>
    <parent link="r1_tibia"/>
    <child link="r1_foot"/>
  </joint>
  <link name="r1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="7.84e-07" ixy="0" ixz="0" iyy="7.84e-07" iyz="0" izz="7.84e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
    </collision>
  </link>
  <joint name="r2_tc" type="revolute">
    <origin xyz="-0.01 -0.09 0" rpy="0 0 -1.57079633"/>
    <parent link="base_link"/>
    <child link="r2_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.34906585" upper="0.34906585" effort="6" velocity="6.6"/>
  </joint>
  <link name="r2_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="2.43e-05" ixy="0" ixz="0" iyy="2.34e-05" iyz="0" izz="2.34e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.018" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="r2_cf" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="r2_coxa"/>
    <child link="r2_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872664626" upper="1.3962634" effort="6" velocity="6.6"/>
  </joint>
  <link name="r2_femur">
    <inertial>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <mass value="0.17"/>
      <inertia ixx="2.176e-05" ixy="0" ixz="0" iyy="0.000232234167" iyz="0" izz="0.000232234167"/>
    </inertial>
    <collision>
      <origin xyz="0.0625 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.016" length="0.125"/></geometry>
    </collision>
  </link>
  <joint name="r2_ft" type="revolute">
    <origin xyz="0.125 0 0" rpy="0 0 0"/>
    <parent link="r2_femur"/>
    <child link="r2_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.44346095" upper="0" effort="6" velocity="6.6"/>
  </joint>
  <link name="r2_tibia">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="0.07"/>
      <inertia ixx="3.5e-06" ixy="0" ixz="0" iyy="0.000133" iyz="0" izz="0.000133"/>
    </inertial>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.01" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="r2_foot_fixed" type="fixed">
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <parent link="r2_tibia"/>
    <child link="r2_foot"/>
  </joint>
  <link name="r2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="7.84e-07" ixy="0" ixz="0" iyy="7.84e-07" iyz="0" izz="7.84e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
    </collision>
  </link>
  <joint name="r3_tc" type="revolute">
    <origin xyz="-0.075 -0.105 0" rpy="0 0 -1.57079633"/>
    <parent link="base_link"/>
    <child link="r3_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.04719755" upper="-0.261799388" effort="6" velocity="6.6"/>
  </joint>
  <link name="r3_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="2.43e-05" ixy="0" ixz="0" iyy="2.34e-05" iyz="0" izz="2.34e-05"/>
    </inertial>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.018" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="r3_cf" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="r3_coxa"/>
    <child link="r3_femur"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872664626" upper="1.3962634" effort="6" velocity="6.6"/>
  </joint>
  <link name="r3_femur">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="0.18"/>
      <inertia ixx="2.304e-05" ixy="0" ixz="0" iyy="0.00034902" iyz="0" izz="0.00034902"/>
    </inertial>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.016" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="r3_ft" type="revolute">
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <parent link="r3_femur"/>
    <child link="r3_tibia"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.44346095" upper="0" effort="6" velocity="6.6"/>
  </joint>
  <link name="r3_tibia">
    <inertial>
      <origin xyz="0.0925 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="4e-06" ixy="0" ixz="0" iyy="0.000230166667" iyz="0" izz="0.000230166667"/>
    </inertial>
    <collision>
      <origin xyz="0.0925 0 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.01" length="0.185"/></geometry>
    </collision>
  </link>
  <joint name="r3_foot_fixed" type="fixed">
    <origin xyz="0.185 0 0" rpy="0 0 0"/>
    <parent link="r3_tibia"/>
    <child link="r3_foot"/>
  </joint>
  <link name="r3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="7.84e-07" ixy="0" ixz="0" iyy="7.84e-07" iyz="0" izz="7.84e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
    </collision>
  </link>
</robot>
