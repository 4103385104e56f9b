<?xml version="1.0"?>
<!--
  SensAble / 3D Systems PHANTOM Omni (Touch): the arm from the base to the gimbal centre.

  RECONSTRUCTED here, not copied: the kinematic chain of the Omni URDF of jhu-saw/sawSensablePhantom
  (models/urdf/omni.urdf), rebuilt from the figures of it that our SPEC section 8 quotes (the file
  itself was not at hand when this one was written):
  - base to the waist axis 0.090 m; waist to the shoulder axis 0.035 m up (shoulder height 0.125 m);
  - the shoulder joint 7.5 mm along its own axis from the waist axis, and the upper arm bringing the
    elbow back by the same 7.5 mm (the two offsets cancel at the tool point);
  - upper arm 0.134 m; the elbow's origin turned by rpy -1.5 rad about the shoulder-elbow axis;
  - lower arm 0.080 m to the wrist, then 0.0525 m to the tip, the gimbal centre (the origin of the
    source's pitch joint);
  - ranges: waist +-0.98 rad, shoulder 0 to 1.75 rad, elbow -0.81 to 1.25 rad (as the source gives
    them; robots/omni.yaml says on which angle the elbow's range really is: the parallelogram).
  Our choices where the figures are silent: axes (waist about +z, shoulder and elbow about +x, so that
  positive angles raise the arm), the world axes (at q = 0 the upper arm points along +y, horizontal),
  and leaving out the gimbal (yaw, pitch, roll): its axes meet at the tip, which does not depend on them.
  Checked: with the sheet's PHANTOM model, the tip is the sheet's tool point with L1 = 0 and
  theta3 = elbow - 1.5 rad (tests/test_omni.py).

  Effort and velocity: placeholders (URDF requires them): robots/omni.yaml gives the cited values.
  Inertias: STAND-INS, the identified PHANToM Premium 1.5 model of mahilab/Phantom
  (cpp/src/PhantomModel.hpp): turret 0.36159 kg, links 0.026220 kg and 0.026146 kg and their
  principal inertias; centres of mass at mid-link (our assumption), the turret's 0.03 m below
  the shoulder axis. The Omni's own masses are not published in a form we found.
-->
<robot name="omni">
  <link name="base"/>
  <joint name="waist" type="revolute">
    <parent link="base"/>
    <child link="torso"/>
    <origin xyz="0 0 0.090" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.98" upper="0.98" effort="1.0" velocity="100.0"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.36159"/>
      <inertia ixx="1.3427e-3" ixy="0" ixz="0" iyy="7.5505e-4" iyz="0" izz="1.5725e-3"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="torso"/>
    <child link="upper_arm"/>
    <origin xyz="-0.0075 0 0.035" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.75" effort="1.0" velocity="100.0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0.067 0" rpy="0 0 0"/>
      <mass value="0.026220"/>
      <inertia ixx="6.004e-5" ixy="0" ixz="0" iyy="5.7e-7" iyz="0" izz="6.029e-5"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="lower_arm"/>
    <origin xyz="0.0075 0.134 0" rpy="-1.5 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.81" upper="1.25" effort="1.0" velocity="100.0"/>
  </joint>
  <link name="lower_arm">
    <inertial>
      <origin xyz="0 0.06625 0" rpy="0 0 0"/>
      <mass value="0.026146"/>
      <inertia ixx="1.3138e-4" ixy="0" ixz="0" iyy="8.9e-7" iyz="0" izz="1.3177e-4"/>
    </inertial>
  </link>
  <joint name="lower_arm_wrist" type="fixed">
    <parent link="lower_arm"/>
    <child link="wrist"/>
    <origin xyz="0 0.080 0" rpy="0 0 0"/>
  </joint>
  <link name="wrist"/>
  <joint name="wrist_tip" type="fixed">
    <parent link="wrist"/>
    <child link="tip"/>
    <origin xyz="0 0.0525 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
