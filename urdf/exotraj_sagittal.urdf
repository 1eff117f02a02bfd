<?xml version="1.0"?>
<robot name="exotraj_sagittal">
  <link name="ground" />
  <link name="feet">
    <inertial>
      <origin xyz="0.09075299401 0 -0.05047230539" rpy="0 0 0" />
      <mass value="4.175" />
      <inertia ixx="0.008388911887" ixy="0" ixz="0.0006311081587" iyy="0.05246399781" iyz="0" izz="0.05125067015" />
    </inertial>
  </link>
  <joint name="feet_to_ground" type="fixed">
    <origin xyz="0 0 0.06825" rpy="0 0 0" />
    <parent link="ground" />
    <child link="feet" />
  </joint>
  <link name="shanks">
    <inertial>
      <origin xyz="0 0 0.2335810626" rpy="0 0 0" />
      <mass value="10.975" />
      <inertia ixx="0.1867312674" ixy="0" ixz="0" iyy="0.1867312674" iyz="0" izz="0.0255354809" />
    </inertial>
  </link>
  <joint name="ankle_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="feet" />
    <child link="shanks" />
    <axis xyz="0 1 0" />
    <limit lower="-0.6981317008" upper="0.5235987756" effort="300" velocity="4" />
    <dynamics damping="5" friction="0" />
  </joint>
  <link name="thighs">
    <inertial>
      <origin xyz="0 0 0.23489375" rpy="0 0 0" />
      <mass value="21" />
      <inertia ixx="0.3904795258" ixy="0" ixz="0" iyy="0.3904795258" iyz="0" izz="0.05595489383" />
    </inertial>
  </link>
  <joint name="knee_pitch" type="revolute">
    <origin xyz="0 0 0.4305" rpy="0 0 0" />
    <parent link="shanks" />
    <child link="thighs" />
    <axis xyz="0 1 0" />
    <limit lower="-2.094395102" upper="0.0872664626" effort="400" velocity="5" />
    <dynamics damping="5" friction="0" />
  </joint>
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0.2928439472" rpy="0 0 0" />
      <mass value="56.85" />
      <inertia ixx="3.562282475" ixy="0" ixz="0" iyy="3.562282475" iyz="0" izz="0.5221517781" />
    </inertial>
  </link>
  <joint name="hip_pitch" type="revolute">
    <origin xyz="0 0 0.42875" rpy="0 0 0" />
    <parent link="thighs" />
    <child link="trunk" />
    <axis xyz="0 1 0" />
    <limit lower="-0.5235987756" upper="2.35619449" effort="400" velocity="5" />
    <dynamics damping="5" friction="0" />
  </joint>
  <link name="shoulder" />
  <joint name="shoulder_frame" type="fixed">
    <origin xyz="0 0 0.504" rpy="0 0 0" />
    <parent link="trunk" />
    <child link="shoulder" />
  </joint>
</robot>
