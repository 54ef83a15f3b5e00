<!--
  opac: Hopper, a planar one-legged robot (the Gym Hopper-v2 task).

  Written for this project in local coordinates; its physical figures equal
  those of Gym's hopper.xml (bodies, capsule sizes, density, joints and
  ranges, armature, damping, contact softness and margin, friction, gears,
  timestep, integrator), checked with opac_compare_models. Body, joint and
  geom names are Gym's.

  Each body frame sits on the joint that moves it (torso: its centre, 1.25 m
  up; thigh: hip, 1.05 m; leg: knee, 0.6 m; foot: ankle, 0.1 m). The foot
  reaches 0.13 m behind and 0.26 m in front of the ankle.

  qpos = [rootx, rootz, rooty, thigh, leg, foot]. rootz has ref 1.25, so
  qpos[1] is the torso height (1.25 standing).
-->
<mujoco model="hopper">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <visual>
    <map znear="0.02"/>
  </visual>

  <default>
    <joint limited="true" armature="1" damping="1"/>
    <!-- soft contacts with a 1 mm margin; condim 1 (frictionless) except where set -->
    <geom type="capsule" contype="1" conaffinity="1" condim="1" margin="0.001" solref="0.02 1" solimp="0.8 0.8 0.01"
          material="limb"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="200"/>
    <default class="planar_root">
      <joint limited="false" armature="0" damping="0" stiffness="0"/>
    </default>
    <default class="limb">
      <joint type="hinge" axis="0 -1 0"/>
    </default>
  </default>

  <asset>
    <texture name="ground_checker" type="2d" builtin="checker" width="128" height="128"
             rgb1="0.25 0.3 0.35" rgb2="0.45 0.5 0.55"/>
    <material name="ground" texture="ground_checker" texrepeat="20 20" reflectance="0.1"/>
    <material name="limb" rgba="0.85 0.55 0.3 1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0 0 -1" diffuse="0.9 0.9 0.9" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="20 20 0.125" condim="3" material="ground"/>

    <body name="torso" pos="0 0 1.25">
      <camera name="track" mode="trackcom" pos="0 -3.2 0" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" class="planar_root" type="slide" axis="1 0 0"/>
      <joint name="rootz" class="planar_root" type="slide" axis="0 0 1" ref="1.25"/>
      <joint name="rooty" class="planar_root" type="hinge" axis="0 1 0"/>
      <geom name="torso_geom" fromto="0 0 0.2  0 0 -0.2" size="0.05" friction="0.9 0.005 0.0001"/>

      <body name="thigh" pos="0 0 -0.2" childclass="limb">
        <joint name="thigh_joint" range="-150 0"/>
        <geom name="thigh_geom" fromto="0 0 0  0 0 -0.45" size="0.05" friction="0.9 0.005 0.0001"/>
        <body name="leg" pos="0 0 -0.45">
          <joint name="leg_joint" range="-150 0"/>
          <geom name="leg_geom" fromto="0 0 0  0 0 -0.5" size="0.04" friction="0.9 0.005 0.0001"/>
          <body name="foot" pos="0 0 -0.5">
            <joint name="foot_joint" range="-45 45"/>
            <geom name="foot_geom" fromto="-0.13 0 0  0.26 0 0" size="0.06" friction="2 0.005 0.0001"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="thigh_motor" joint="thigh_joint"/>
    <motor name="leg_motor" joint="leg_joint"/>
    <motor name="foot_motor" joint="foot_joint"/>
  </actuator>
</mujoco>
