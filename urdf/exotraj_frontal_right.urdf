<?xml version="1.0"?>
<robot name="exotraj_frontal_right">
  <material name="patient">
    <color rgba="0.90 0.62 0.0 1" />
  </material>
  <material name="device">
    <color rgba="0.0 0.45 0.70 1" />
  </material>
  <link name="ground" />
  <link name="right_foot">
    <visual>
      <origin xyz="0.08225 0 -0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0.1 0 -0.07425" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
      <material name="device" />
    </visual>
    <collision>
      <origin xyz="0.08225 0 -0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0.1 0 -0.07425" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.09075299401 0 -0.05047230539" rpy="0 0 0" />
      <mass value="2.0875" />
      <inertia ixx="0.004194455944" ixy="0" ixz="0.0003155540793" iyy="0.0262319989" iyz="0" izz="0.02562533508" />
    </inertial>
  </link>
  <joint name="right_foot_to_ground" type="fixed">
    <origin xyz="0 -0.1 0.06825" rpy="0 0 0" />
    <parent link="ground" />
    <child link="right_foot" />
  </joint>
  <link name="right_leg">
    <visual>
      <origin xyz="0 0.004665733198 0.21525" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0 0.0139782332 0.644875" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0 0.018625 0.85925" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
      <material name="device" />
    </visual>
    <collision>
      <origin xyz="0 0.004665733198 0.21525" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0139782332 0.644875" rpy="-0.02167248633 0 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.018625 0.85925" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.01164680347 0.5373162888" rpy="0 0 0" />
      <mass value="16.9875" />
      <inertia ixx="1.072029263" ixy="0" ixz="0" iyy="1.071986783" iyz="-0.01695338618" izz="0.04203766693" />
    </inertial>
  </link>
  <joint name="right_ankle_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_foot" />
    <child link="right_leg" />
    <axis xyz="1 0 0" />
    <limit lower="-0.436332313" upper="0.436332313" effort="150" velocity="4" />
    <dynamics damping="2.5" friction="0" />
    <safety_controller soft_lower_limit="-0.436332313" soft_upper_limit="0.436332313" k_position="40" k_velocity="37.5" />
  </joint>
  <link name="pelvis">
    <visual>
      <origin xyz="0 0.081375 0.277" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.174888247" length="0.39352" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0 0.081375 0.6195" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.09625" />
      </geometry>
      <material name="patient" />
    </visual>
    <collision>
      <origin xyz="0 0.081375 0.277" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.174888247" length="0.39352" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.081375 0.6195" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.09625" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.081375 0.3035219398" rpy="0 0 0" />
      <mass value="54.85" />
      <inertia ixx="3.369419568" ixy="0" ixz="0" iyy="3.382013349" iyz="0" izz="0.6305097728" />
    </inertial>
  </link>
  <joint name="right_hip_roll" type="revolute">
    <origin xyz="0 0.018625 0.85925" rpy="0 0 0" />
    <parent link="right_leg" />
    <child link="pelvis" />
    <axis xyz="1 0 0" />
    <limit lower="-0.5235987756" upper="0.5235987756" effort="200" velocity="4" />
    <dynamics damping="2.5" friction="0" />
    <safety_controller soft_lower_limit="-0.5235987756" soft_upper_limit="0.5235987756" k_position="40" k_velocity="50" />
  </joint>
  <link name="left_hip">
    <visual>
      <origin xyz="0 0 0" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
      <material name="device" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796327 0 0" />
      <geometry>
        <cylinder radius="0.05" length="0.06" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.000925" ixy="0" ixz="0" iyy="0.00125" iyz="0" izz="0.000925" />
    </inertial>
  </link>
  <joint name="left_hip_roll" type="revolute">
    <origin xyz="0 0.16275 0" rpy="0 0 0" />
    <parent link="pelvis" />
    <child link="left_hip" />
    <axis xyz="1 0 0" />
    <limit lower="-0.5235987756" upper="0.5235987756" effort="200" velocity="4" />
    <dynamics damping="2.5" friction="0" />
    <safety_controller soft_lower_limit="-0.5235987756" soft_upper_limit="0.5235987756" k_position="40" k_velocity="50" />
  </joint>
  <link name="left_thigh">
    <visual>
      <origin xyz="0 0.004646766802 -0.214375" rpy="-0.02167248633 3.141592654 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
      <material name="patient" />
    </visual>
    <collision>
      <origin xyz="0 0.004646766802 -0.214375" rpy="-0.02167248633 3.141592654 0" />
      <geometry>
        <cylinder radius="0.0728213925" length="0.3773886256" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.004202004837 -0.19385625" rpy="0 0 0" />
      <mass value="10.5" />
      <inertia ixx="0.1952397629" ixy="0" ixz="0" iyy="0.1952397629" iyz="0" izz="0.02797744691" />
    </inertial>
  </link>
  <joint name="left_hip_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_hip" />
    <child link="left_thigh" />
    <axis xyz="0 -1 0" />
    <limit lower="-0.5235987756" upper="2.35619449" effort="200" velocity="5" />
    <dynamics damping="2.5" friction="0" />
    <safety_controller soft_lower_limit="-0.5235987756" soft_upper_limit="2.35619449" k_position="50" k_velocity="40" />
  </joint>
  <link name="left_shank">
    <visual>
      <origin xyz="0 0.004665733198 -0.21525" rpy="-0.02167248633 3.141592654 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
      <material name="patient" />
    </visual>
    <collision>
      <origin xyz="0 0.004665733198 -0.21525" rpy="-0.02167248633 3.141592654 0" />
      <geometry>
        <cylinder radius="0.04955653632" length="0.3789289874" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.004268391281 -0.1969189374" rpy="0 0 0" />
      <mass value="5.4875" />
      <inertia ixx="0.09336563368" ixy="0" ixz="0" iyy="0.09336563368" iyz="0" izz="0.01276774045" />
    </inertial>
  </link>
  <joint name="left_knee_pitch" type="revolute">
    <origin xyz="0 0.009293533605 -0.42875" rpy="0 0 0" />
    <parent link="left_thigh" />
    <child link="left_shank" />
    <axis xyz="0 -1 0" />
    <limit lower="-2.094395102" upper="0.0872664626" effort="200" velocity="5" />
    <dynamics damping="2.5" friction="0" />
    <safety_controller soft_lower_limit="-2.094395102" soft_upper_limit="0.0872664626" k_position="50" k_velocity="40" />
  </joint>
  <link name="left_foot">
    <visual>
      <origin xyz="0.08225 0 0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
      <material name="patient" />
    </visual>
    <visual>
      <origin xyz="0.1 0 -0.006" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
      <material name="device" />
    </visual>
    <collision>
      <origin xyz="0.08225 0 0.034125" rpy="0 0 0" />
      <geometry>
        <box size="0.266 0.09625 0.06825" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0.1 0 -0.006" rpy="0 0 0" />
      <geometry>
        <box size="0.3 0.1 0.012" />
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.09075299401 0 0.01777769461" rpy="0 0 0" />
      <mass value="2.0875" />
      <inertia ixx="0.004194455944" ixy="0" ixz="0.0003155540793" iyy="0.0262319989" iyz="0" izz="0.02562533508" />
    </inertial>
  </link>
  <joint name="left_foot_frame" type="fixed">
    <origin xyz="0 0.009331466395 -0.49875" rpy="0 0 0" />
    <parent link="left_shank" />
    <child link="left_foot" />
  </joint>
</robot>
