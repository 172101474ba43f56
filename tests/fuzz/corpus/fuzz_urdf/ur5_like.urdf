<?xml version="1.0"?>
<!-- A UR5-like 6R arm (not PUMA-type: shoulder-lift, elbow and wrist-1 axes
     are parallel, the wrist is not spherical), after the classic ROS
     ur_description layout: joint axes along the links' y, offsets along y
     and z, rpy turns. A fixed world -> base_link joint leads, and a fixed
     wrist_3_link -> tool0 tail with a turn ends the chain, so both ends
     exercise the folding of fixed joints. wrist_3 is continuous. No
     collision geometry on the wrist links: they take the default radius. -->
<robot name="ur5_like">
  <link name="world"/>
  <link name="base_link"><collision><geometry><cylinder radius="0.075" length="0.1"/></geometry></collision></link>
  <link name="shoulder_link"><collision><geometry><cylinder radius="0.07" length="0.14"/></geometry></collision></link>
  <link name="upper_arm_link"><collision><geometry><cylinder radius="0.06" length="0.42"/></geometry></collision></link>
  <link name="forearm_link"><collision><geometry><cylinder radius="0.045" length="0.39"/></geometry></collision></link>
  <link name="wrist_1_link"/>
  <link name="wrist_2_link"/>
  <link name="wrist_3_link"/>
  <link name="tool0"/>

  <joint name="world_joint" type="fixed">
    <parent link="world"/><child link="base_link"/>
    <origin xyz="0.1 -0.2 0.05" rpy="0 0 0.3"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="150"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="150"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="3.15" effort="150"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_3_joint" type="continuous">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit velocity="3.2" effort="28"/>
  </joint>
  <joint name="tool0_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
</robot>
