<!--
  A NICO-like left arm holding a capsule next to its left ear.
  The world frame is the head frame: origin between the ears, x forward, y left, z up, metres.
  Joint names follow NICO's motor names; the elbow's joint value is NICO's elbow angle in degrees (ref=100).
  The capsule's collision shell and its contents are added by nico_shake_env.physics.scene (they depend on
  the material); this file holds the capsule body and its visual geom only.
-->
<mujoco model="nico_left_arm">
  <compiler angle="degree" autolimits="true"/>

  <default>
    <default class="nico">
      <geom contype="0" conaffinity="0" group="1" rgba="0.92 0.92 0.90 1"/>
      <!-- Dynamixel MX-64: stall torque 6.0 Nm at 12 V; tracking gains give a ~30 Hz servo bandwidth. -->
      <position kp="250" kv="2.5" forcerange="-6 6"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.6 0.4 0.8" dir="-0.6 -0.4 -0.8"/>
    <body name="head" childclass="nico">
      <geom name="skull" type="ellipsoid" size="0.075 0.065 0.085" class="visual"/>
      <geom name="left_pinna" type="ellipsoid" size="0.012 0.006 0.022" pos="0 0.068 0" rgba="0.85 0.8 0.75 1"
            class="visual"/>
      <geom name="right_pinna" type="ellipsoid" size="0.012 0.006 0.022" pos="0 -0.068 0"
            rgba="0.85 0.8 0.75 1" class="visual"/>
      <site name="left_ear" pos="0 0.075 0" size="0.004"/>
      <site name="right_ear" pos="0 -0.075 0" size="0.004"/>
      <geom name="neck" type="cylinder" fromto="0 0 -0.07 0 0 -0.14" size="0.03" class="visual"/>
      <geom name="torso" type="box" size="0.06 0.11 0.12" pos="0 0 -0.26" class="visual"/>
      <geom name="upper_arm" type="capsule" fromto="0.02 0.14 -0.2 0.19 0.17 -0.035" size="0.022" class="visual"/>
    </body>

    <!-- Elbow (l_elbow_y): the elbow in front of the face, the forearm pointing back to the ear; flexing the
         elbow moves the hand up and down beside the ear. -->
    <body name="forearm" childclass="nico" pos="0.19 0.17 -0.035" zaxis="-1 0 0.1">
      <joint name="l_elbow_y" type="hinge" axis="0 1 0" ref="100" range="50 140" damping="0.05" armature="0.002"/>
      <geom name="forearm" type="capsule" fromto="0 0 0 0 0 0.13" size="0.018" mass="0.25"/>
      <!-- Wrist (l_wrist_z): rotation about the forearm; 0 and 90 degrees are the paper's two movements. -->
      <body name="hand" pos="0 0 0.15">
        <joint name="l_wrist_z" type="hinge" axis="0 0 1" range="-10 100" damping="0.02" armature="0.001"/>
        <geom name="palm" type="box" size="0.022 0.012 0.018" mass="0.12"/>
        <geom name="thumb" type="capsule" fromto="0.015 0 0.015 0.02 0 0.035" size="0.006" mass="0.01"/>
        <geom name="finger_1" type="capsule" fromto="-0.015 0.006 0.015 -0.02 0.006 0.035" size="0.006"
              mass="0.01"/>
        <geom name="finger_2" type="capsule" fromto="-0.015 -0.006 0.015 -0.02 -0.006 0.035" size="0.006"
              mass="0.01"/>
        <!-- The capsule, held in the fingers with its long axis along the elbow's direction of motion. -->
        <body name="capsule" pos="0 0 0.035" xyaxes="0 1 0 0 0 1">
          <geom name="capsule_visual" type="capsule" size="0.015 0.01" mass="0.004" rgba="0.95 0.95 0.95 0.35"
                class="visual"/>
          <site name="capsule_centre" size="0.002"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="l_elbow_y" joint="l_elbow_y" class="nico" ctrlrange="0.873 2.443"/>
    <position name="l_wrist_z" joint="l_wrist_z" class="nico" kp="8" kv="0.15" forcerange="-2.5 2.5"
              ctrlrange="-0.175 1.745"/>
  </actuator>
</mujoco>
