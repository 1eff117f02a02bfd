<?xml version="1.0"?>
<robot name="exotraj_frontal_left">
  <link name="ground" />
  <link name="left_foot">
    <inertial>
      <origin xyz="0.09075299401 0 -0.05047230539" rpy="0 0 0" />
      <mass value="2.0875" />
      <inertia ixx="0.004194455944" ixy="0" ixz="0.0003155540793" iyy="0.0262319989" iyz="0" izz="0.02562533508" />
    </inertial>
  </link>
  <joint name="left_foot_to_ground" type="fixed">
    <origin xyz="0 0.1 0.06825" rpy="0 0 0" />
    <parent link="ground" />
    <child link="left_foot" />
  </joint>
  <link name="left_leg">
    <inertial>
      <origin xyz="0 -0.01121032519 0.5171797002" rpy="0 0 0" />
      <mass value="15.9875" />
      <inertia ixx="0.9609285603" ixy="0" ixz="0" iyy="0.9606128218" iyz="0.01456635239" izz="0.04106092587" />
    </inertial>
  </link>
  <joint name="left_ankle_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_foot" />
    <child link="left_leg" />
    <axis xyz="-1 0 0" />
    <limit lower="-0.436332313" upper="0.436332313" effort="150" velocity="4" />
    <dynamics damping="2.5" friction="0" />
  </joint>
  <link name="pelvis">
    <inertial>
      <origin xyz="0 -0.081375 0.2928439472" rpy="0 0 0" />
      <mass value="56.85" />
      <inertia ixx="3.562282475" ixy="0" ixz="0" iyy="3.562282475" iyz="0" izz="0.5221517781" />
    </inertial>
  </link>
  <joint name="left_hip_roll" type="revolute">
    <origin xyz="0 -0.018625 0.85925" rpy="0 0 0" />
    <parent link="left_leg" />
    <child link="pelvis" />
    <axis xyz="-1 0 0" />
    <limit lower="-0.5235987756" upper="0.5235987756" effort="200" velocity="4" />
    <dynamics damping="2.5" friction="0" />
  </joint>
  <link name="right_hip" />
  <joint name="right_hip_roll" type="revolute">
    <origin xyz="0 -0.16275 0" rpy="0 0 0" />
    <parent link="pelvis" />
    <child link="right_hip" />
    <axis xyz="-1 0 0" />
    <limit lower="-0.5235987756" upper="0.5235987756" effort="200" velocity="4" />
    <dynamics damping="2.5" friction="0" />
  </joint>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 -0.004202004837 -0.19385625" rpy="0 0 0" />
      <mass value="10.5" />
      <inertia ixx="0.1952397629" ixy="0" ixz="0" iyy="0.1952397629" iyz="0" izz="0.02797744691" />
    </inertial>
  </link>
  <joint name="right_hip_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_hip" />
    <child link="right_thigh" />
    <axis xyz="0 -1 0" />
    <limit lower="-0.5235987756" upper="2.35619449" effort="200" velocity="5" />
    <dynamics damping="2.5" friction="0" />
  </joint>
  <link name="right_shank">
    <inertial>
      <origin xyz="0 -0.004268391281 -0.1969189374" rpy="0 0 0" />
      <mass value="5.4875" />
      <inertia ixx="0.09336563368" ixy="0" ixz="0" iyy="0.09336563368" iyz="0" izz="0.01276774045" />
    </inertial>
  </link>
  <joint name="right_knee_pitch" type="revolute">
    <origin xyz="0 -0.009293533605 -0.42875" rpy="0 0 0" />
    <parent link="right_thigh" />
    <child link="right_shank" />
    <axis xyz="0 -1 0" />
    <limit lower="-2.094395102" upper="0.0872664626" effort="200" velocity="5" />
    <dynamics damping="2.5" friction="0" />
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.09075299401 0 0.01777769461" rpy="0 0 0" />
      <mass value="2.0875" />
      <inertia ixx="0.004194455944" ixy="0" ixz="0.0003155540793" iyy="0.0262319989" iyz="0" izz="0.02562533508" />
    </inertial>
  </link>
  <joint name="right_foot_frame" type="fixed">
    <origin xyz="0 -0.009331466395 -0.49875" rpy="0 0 0" />
    <parent link="right_shank" />
    <child link="right_foot" />
  </joint>
</robot>
