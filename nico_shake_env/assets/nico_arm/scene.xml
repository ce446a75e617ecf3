<mujoco model="nico_shake_scene">
  <include file="robot.xml"/>
  <!-- 3 ms steps: the fastest grains (1 m/s) move 3 mm a step, well under a wall's 12 mm. CG is the fastest
       of MuJoCo's solvers for this many small contacts; pyramidal cones made the grains spin up and gain
       energy, elliptic cones do not. 15 iterations at tolerance 1e-6 (mean 12.5 used) cost 86 us a step on
       gravel-2 against 104 us for 30 at 1e-8 (2 ms steps), with no grain lost in benchmarks/containment.py. -->
  <option timestep="0.003" solver="CG" iterations="15" tolerance="1e-6" cone="elliptic"/>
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
