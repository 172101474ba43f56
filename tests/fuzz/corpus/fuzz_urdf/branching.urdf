<?xml version="1.0"?>
<!-- PUMA 560 with a camera on link3: the tree branches at link3, no tip chosen. -->
<robot name="puma560_urdf">
  <link name="base_link"/>
  <link name="link1"><collision><geometry><cylinder radius="0.10" length="0.6"/></geometry></collision></link>
  <link name="link2"><collision><geometry><cylinder radius="0.075" length="0.43"/></geometry></collision></link>
  <link name="link3"><collision><geometry><cylinder radius="0.06" length="0.43"/></geometry></collision></link>
  <link name="link4"><collision><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision></link>
  <link name="link5"><collision><geometry><cylinder radius="0.045" length="0.1"/></geometry></collision></link>
  <link name="link6"><collision><geometry><cylinder radius="0.035" length="0.05"/></geometry></collision></link>
  <link name="flange"/>
  <link name="camera"/>
  <joint name="camera_joint" type="fixed">
    <parent link="link3"/><child link="camera"/>
    <origin xyz="0.2 0 0.1" rpy="0 0 0"/>
  </joint>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" velocity="1.5" effort="100"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.67183" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" velocity="1.5" effort="100"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.9269908169872414" upper="0.7853981633974483" velocity="1.5" effort="100"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.9198621771937625" upper="2.9670597283903604" velocity="3.0" effort="50"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" velocity="3.0" effort="50"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.642575810304916" upper="4.642575810304916" velocity="3.0" effort="50"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/><child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
