<mujoco model="nico_shake_scene">
  <include file="robot.xml"/>
  <!-- 1 ms steps: the fastest grains move about 1 mm per step, well under a wall's 3 mm. CG is the fastest
       of MuJoCo's solvers for this many small contacts; pyramidal cones made the grains spin up and gain
       energy, elliptic cones do not. -->
  <option timestep="0.002" solver="CG" iterations="30" tolerance="1e-8" cone="elliptic"/>
  <statistic center="0 0.12 0" extent="0.3"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3"/>
    <global azimuth="150" elevation="-15"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="512"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 -0.9" material="groundplane" contype="0"
          conaffinity="0"/>
  </worldbody>
  <keyframe>
    <!-- The ear pose: elbow at the bottom of NICO's demo stroke (89 deg), wrist at 0. Particles at rest. -->
    <key name="home" qpos="1.553 0" ctrl="1.553 0"/>
  </keyframe>
</mujoco>
