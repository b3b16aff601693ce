<?xml version="1.0"?>
<!--
Unitree Laikago, written for this project from Unitree's published numbers. Z up, x forward.
Legs LF RF LH RH (left front, right front, left hind, right hind), joints hip (abduction, about
x), thigh and calf (about y).
Published: trunk 0.5616 x 0.172 x 0.1875 m, 13.733 kg; hip 1.096 kg, thigh 1.528 kg,
  calf 0.241 kg, foot 0.06 kg; thigh and calf 0.25 m; thigh offset 0.037 m; hips at
  x = +-0.21935 m, y = +-0.0875 m. Limits: hip -50..60 deg, thigh -30..225 deg, calf
  -159..-35 deg. Torque 18.954 N m (hip), 40 N m (thigh, calf); velocity 27 rad/s (hip),
  12.794 rad/s (thigh, calf): our reading of "27 / 12.794".
Chosen: hip -50..60 deg is taken as inward..outward, so the right legs' hip range is
  mirrored (-60..50 deg); hip link a cylinder r = 0.045 m, 0.08 m long along x; thigh a
  box 0.25 x 0.045 x 0.05 m along -z; calf a rod r = 0.015 m; foot sphere r = 0.025 m.
  Collision: trunk box, thigh and calf capsules, foot spheres (hip links have none).
  Inertias: solid box / cylinder / sphere of the stated size and mass. Total 25.433 kg.
Conventions: hip positive moves the foot to +y (left legs outward: left_mirror_signs -1 for
  hip), thigh positive moves the foot backward, calf negative folds the knee (knee behind).
-->
<robot name="laikago">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="13.733"/>
      <inertia ixx="0.0740898211" ixy="0" ixz="0" iyy="0.401176189" iyz="0" izz="0.394799214"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5616 0.172 0.1875"/></geometry>
    </collision>
  </link>
  <joint name="lf_hip" type="revolute">
    <origin xyz="0.21935 0.0875 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="lf_hip_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.872664626" upper="1.04719755" effort="18.954" velocity="27"/>
  </joint>
  <link name="lf_hip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.096"/>
      <inertia ixx="0.0011097" ixy="0" ixz="0" iyy="0.00113938333" iyz="0" izz="0.00113938333"/>
    </inertial>
  </link>
  <joint name="lf_thigh" type="revolute">
    <origin xyz="0 0.037 0" rpy="0 0 0"/>
    <parent link="lf_hip_link"/>
    <child link="lf_thigh_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="3.92699082" effort="40" velocity="12.794"/>
  </joint>
  <link name="lf_thigh_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="1.528"/>
      <inertia ixx="0.00827666667" ixy="0" ixz="0" iyy="0.00821618333" iyz="0" izz="0.000576183333"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.022" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="lf_calf" type="revolute">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="lf_thigh_link"/>
    <child link="lf_calf_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.77507351" upper="-0.610865238" effort="40" velocity="12.794"/>
  </joint>
  <link name="lf_calf_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00126876458" ixy="0" ixz="0" iyy="0.00126876458" iyz="0" izz="2.71125e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.015" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="lf_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="lf_calf_link"/>
    <child link="lf_foot"/>
  </joint>
  <link name="lf_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.5e-05" ixy="0" ixz="0" iyy="1.5e-05" iyz="0" izz="1.5e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="rf_hip" type="revolute">
    <origin xyz="0.21935 -0.0875 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="rf_hip_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.04719755" upper="0.872664626" effort="18.954" velocity="27"/>
  </joint>
  <link name="rf_hip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.096"/>
      <inertia ixx="0.0011097" ixy="0" ixz="0" iyy="0.00113938333" iyz="0" izz="0.00113938333"/>
    </inertial>
  </link>
  <joint name="rf_thigh" type="revolute">
    <origin xyz="0 -0.037 0" rpy="0 0 0"/>
    <parent link="rf_hip_link"/>
    <child link="rf_thigh_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="3.92699082" effort="40" velocity="12.794"/>
  </joint>
  <link name="rf_thigh_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="1.528"/>
      <inertia ixx="0.00827666667" ixy="0" ixz="0" iyy="0.00821618333" iyz="0" izz="0.000576183333"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.022" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="rf_calf" type="revolute">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="rf_thigh_link"/>
    <child link="rf_calf_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.77507351" upper="-0.610865238" effort="40" velocity="12.794"/>
  </joint>
  <link name="rf_calf_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00126876458" ixy="0" ixz="0" iyy="0.00126876458" iyz="0" izz="2.71125e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.015" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="rf_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="rf_calf_link"/>
    <child link="rf_foot"/>
  </joint>
  <link name="rf_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.5e-05" ixy="0" ixz="0" iyy="1.5e-05" iyz="0" izz="1.5e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="lh_hip" type="revolute">
    <origin xyz="-0.21935 0.0875 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="lh_hip_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.872664626" upper="1.04719755" effort="18.954" velocity="27"/>
  </joint>
  <link name="lh_hip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.096"/>
      <inertia ixx="0.0011097" ixy="0" ixz="0" iyy="0.00113938333" iyz="0" izz="0.00113938333"/>
    </inertial>
  </link>
  <joint name="lh_thigh" type="revolute">
    <origin xyz="0 0.037 0" rpy="0 0 0"/>
    <parent link="lh_hip_link"/>
    <child link="lh_thigh_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="3.92699082" effort="40" velocity="12.794"/>
  </joint>
  <link name="lh_thigh_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="1.528"/>
      <inertia ixx="0.00827666667" ixy="0" ixz="0" iyy="0.00821618333" iyz="0" izz="0.000576183333"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.022" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="lh_calf" type="revolute">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="lh_thigh_link"/>
    <child link="lh_calf_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.77507351" upper="-0.610865238" effort="40" velocity="12.794"/>
  </joint>
  <link name="lh_calf_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00126876458" ixy="0" ixz="0" iyy="0.00126876458" iyz="0" izz="2.71125e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.015" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="lh_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="lh_calf_link"/>
    <child link="lh_foot"/>
  </joint>
  <link name="lh_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.5e-05" ixy="0" ixz="0" iyy="1.5e-05" iyz="0" izz="1.5e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="rh_hip" type="revolute">
    <origin xyz="-0.21935 -0.0875 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="rh_hip_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.04719755" upper="0.872664626" effort="18.954" velocity="27"/>
  </joint>
  <link name="rh_hip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.096"/>
      <inertia ixx="0.0011097" ixy="0" ixz="0" iyy="0.00113938333" iyz="0" izz="0.00113938333"/>
    </inertial>
  </link>
  <joint name="rh_thigh" type="revolute">
    <origin xyz="0 -0.037 0" rpy="0 0 0"/>
    <parent link="rh_hip_link"/>
    <child link="rh_thigh_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="3.92699082" effort="40" velocity="12.794"/>
  </joint>
  <link name="rh_thigh_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="1.528"/>
      <inertia ixx="0.00827666667" ixy="0" ixz="0" iyy="0.00821618333" iyz="0" izz="0.000576183333"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.022" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="rh_calf" type="revolute">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="rh_thigh_link"/>
    <child link="rh_calf_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.77507351" upper="-0.610865238" effort="40" velocity="12.794"/>
  </joint>
  <link name="rh_calf_link">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00126876458" ixy="0" ixz="0" iyy="0.00126876458" iyz="0" izz="2.71125e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.015" length="0.25"/></geometry>
    </collision>
  </link>
  <joint name="rh_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <parent link="rh_calf_link"/>
    <child link="rh_foot"/>
  </joint>
  <link name="rh_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.5e-05" ixy="0" ixz="0" iyy="1.5e-05" iyz="0" izz="1.5e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
</robot>
