<!--
  opac: Walker2d, a planar biped (the Gym Walker2d-v2 task).

  Written for this project in local coordinates; its physical figures equal
  those of Gym's walker2d.xml (bodies, capsule sizes, density, joints and
  ranges, armature, damping, friction, gears, timestep, integrator), checked
  with opac_compare_models. Body, joint and geom names are Gym's.

  Every body frame sits on the joint that moves it (torso: its centre, 1.25 m
  up; thigh: hip, 1.05 m; leg: knee, 0.6 m; foot: ankle, 0.1 m), so each
  joint is at the origin of its body frame.

  qpos = [rootx, rootz, rooty, thigh, leg, foot, thigh_left, leg_left, foot_left].
  rootz has ref 1.25, so qpos[1] is the torso height (1.25 standing).
-->
<mujoco model="walker2d">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>

  <default>
    <joint limited="true" armature="0.01" damping="0.1"/>
    <geom type="capsule" density="1000" contype="1" conaffinity="0" condim="3" friction="0.7 0.1 0.1"
          material="body_right"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="100"/>
    <!-- the three planar root degrees of freedom: free, undamped -->
    <default class="planar_root">
      <joint limited="false" armature="0" damping="0" stiffness="0"/>
    </default>
    <default class="limb">
      <joint type="hinge" axis="0 -1 0"/>
      <geom friction="0.9 0.1 0.1"/>
    </default>
  </default>

  <asset>
    <texture name="ground_checker" type="2d" builtin="checker" width="128" height="128"
             rgb1="0.25 0.3 0.35" rgb2="0.45 0.5 0.55"/>
    <material name="ground" texture="ground_checker" texrepeat="40 40" reflectance="0.1"/>
    <material name="body_right" rgba="0.85 0.55 0.3 1"/>
    <material name="body_left" rgba="0.55 0.35 0.7 1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0 0 -1" diffuse="0.9 0.9 0.9" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="40 40 40" conaffinity="1" condim="3" material="ground"/>

    <body name="torso" pos="0 0 1.25">
      <camera name="track" mode="trackcom" pos="0 -3.2 0" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" class="planar_root" type="slide" axis="1 0 0"/>
      <joint name="rootz" class="planar_root" type="slide" axis="0 0 1" ref="1.25"/>
      <joint name="rooty" class="planar_root" type="hinge" axis="0 1 0"/>
      <geom name="torso_geom" class="limb" fromto="0 0 0.2  0 0 -0.2" size="0.05"/>

      <!-- right leg -->
      <body name="thigh" pos="0 0 -0.2" childclass="limb">
        <joint name="thigh_joint" range="-150 0"/>
        <geom name="thigh_geom" fromto="0 0 0  0 0 -0.45" size="0.05"/>
        <body name="leg" pos="0 0 -0.45">
          <joint name="leg_joint" range="-150 0"/>
          <geom name="leg_geom" fromto="0 0 0  0 0 -0.5" size="0.04"/>
          <body name="foot" pos="0 0 -0.5">
            <joint name="foot_joint" range="-45 45"/>
            <geom name="foot_geom" fromto="0 0 0  0.2 0 0" size="0.06"/>
          </body>
        </body>
      </body>

      <!-- left leg: the same figures, but a grippier foot (friction 1.9) -->
      <body name="thigh_left" pos="0 0 -0.2" childclass="limb">
        <joint name="thigh_left_joint" range="-150 0"/>
        <geom name="thigh_left_geom" fromto="0 0 0  0 0 -0.45" size="0.05" material="body_left"/>
        <body name="leg_left" pos="0 0 -0.45">
          <joint name="leg_left_joint" range="-150 0"/>
          <geom name="leg_left_geom" fromto="0 0 0  0 0 -0.5" size="0.04" material="body_left"/>
          <body name="foot_left" pos="0 0 -0.5">
            <joint name="foot_left_joint" range="-45 45"/>
            <geom name="foot_left_geom" fromto="0 0 0  0.2 0 0" size="0.06" friction="1.9 0.1 0.1"
                  material="body_left"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="thigh_motor" joint="thigh_joint"/>
    <motor name="leg_motor" joint="leg_joint"/>
    <motor name="foot_motor" joint="foot_joint"/>
    <motor name="thigh_left_motor" joint="thigh_left_joint"/>
    <motor name="leg_left_motor" joint="leg_left_joint"/>
    <motor name="foot_left_motor" joint="foot_left_joint"/>
  </actuator>
</mujoco>
