<?xml version="1.0"?>
<robot name="exotraj_sagittal">
  <material name="patient">
    <color rgba="0.90 0.62 0.0 1" />
  </material>
  <material name="device">
    <color rgba="0.0 0.45 0.70 1" />
  </material>
  <link name="ground" />
  <link name="feet">
    <visual>
      <origin xyz="0.08225 0.1 -0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0.1 0.1 -0.07425" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
      <material name="device" />
    </visual>
    <visual>
      <origin xyz="0.08225 -0.1 -0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0.1 -0.1 -0.07425" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
      <material name="device" />
    </visual>
    <collision>
      <origin xyz="0.08225 0.1 -0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0.1 0.1 -0.07425" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0.08225 -0.1 -0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0.1 -0.1 -0.07425" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
    </collision>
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
    <visual>
      <origin xyz="0 0.0953342668 0.21525" rpy="0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0 -0.0953342668 0.21525" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
      <material name="patient" />
    </visual>
    <collision>
      <origin xyz="0 0.0953342668 0.21525" rpy="0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.0953342668 0.21525" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
    </collision>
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
    <limit lower="-0.6981317008" upper="0.5235987756" effort="150" velocity="4" />
    <dynamics damping="5" friction="0" />
    <safety_controller soft_lower_limit="-0.6981317008" soft_upper_limit="0.5235987756" k_position="40" k_velocity="37.5" />
  </joint>
  <link name="thighs">
    <visual>
      <origin xyz="0 0.0860217668 0.214375" rpy="0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0 -0.0860217668 0.214375" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
      <material name="patient" />
    </visual>
    <collision>
      <origin xyz="0 0.0860217668 0.214375" rpy="0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.0860217668 0.214375" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
    </collision>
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
    <limit lower="-2.094395102" upper="0.0872664626" effort="200" velocity="5" />
    <dynamics damping="5" friction="0" />
    <safety_controller soft_lower_limit="-2.094395102" soft_upper_limit="0.0872664626" k_position="50" k_velocity="40" />
  </joint>
  <link name="trunk">
    <visual>
      <origin xyz="0 0 0.277" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.174888247" length="0.39352" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0 0 0.6195" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.09625" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0 0.081375 0" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
      <material name="device" />
    </visual>
    <visual>
      <origin xyz="0 -0.081375 0" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
      <material name="device" />
    </visual>
    <collision>
      <origin xyz="0 0 0.277" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.174888247" length="0.39352" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.6195" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.09625" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.081375 0" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.081375 0" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.2928439472" rpy="0 0 0" />
      <mass value="56.85" />
      <inertia ixx="3.562282475" ixy="0" ixz="0" iyy="3.562282475" iyz="0" izz="0.6456035541" />
    </inertial>
  </link>
  <joint name="hip_pitch" type="revolute">
    <origin xyz="0 0 0.42875" rpy="0 0 0" />
    <parent link="thighs" />
    <child link="trunk" />
    <axis xyz="0 1 0" />
    <limit lower="-0.5235987756" upper="2.35619449" effort="200" velocity="5" />
    <dynamics damping="5" friction="0" />
    <safety_controller soft_lower_limit="-0.5235987756" soft_upper_limit="2.35619449" k_position="50" k_velocity="40" />
  </joint>
  <link name="shoulder" />
  <joint name="shoulder_frame" type="fixed">
    <origin xyz="0 0 0.504" rpy="0 0 0" />
    <parent link="trunk" />
    <child link="shoulder" />
  </joint>
</robot>
