<!--
  opac: HalfCheetah, a planar two-legged runner (the Gym HalfCheetah-v2 task).

  Written for this project; its physical figures equal those of Gym's
  half_cheetah.xml (capsule placements and sizes, total mass 14 kg spread by
  geom volume, joint ranges, stiffness, damping, armature, soft joint limits,
  contact softness, friction, gears, timestep, Euler integrator), checked with
  opac_compare_models. Body, joint, geom and actuator names are Gym's.

  Angles are in radians; each capsule is placed by its centre (pos), its tilt
  about the y axis (euler="0 tilt 0") and its radius and half-length (size).
  Each leg joint is a spring (stiffness, rest at 0) with a damper.

  qpos = [rootx, rootz, rooty, bthigh, bshin, bfoot, fthigh, fshin, ffoot];
  rootz has no ref, so qpos[1] is the torso height minus 0.7 m.
-->
<mujoco model="half_cheetah">
  <compiler angle="radian" inertiafromgeom="true" settotalmass="14"/>
  <option timestep="0.01" integrator="Euler" gravity="0 0 -9.81"/>

  <default>
    <joint type="hinge" axis="0 1 0" limited="true" armature="0.1" damping="0.01" stiffness="8"
           solreflimit="0.02 1" solimplimit="0 0.8 0.03"/>
    <geom type="capsule" contype="1" conaffinity="0" condim="3" friction="0.4 0.1 0.1"
          solref="0.02 1" solimp="0 0.8 0.01" material="upper"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
    <default class="planar_root">
      <joint limited="false" armature="0" damping="0" stiffness="0"/>
    </default>
    <default class="lower">
      <geom material="lower"/>
    </default>
  </default>

  <asset>
    <texture name="ground_checker" type="2d" builtin="checker" width="128" height="128"
             rgb1="0.25 0.3 0.35" rgb2="0.45 0.5 0.55"/>
    <material name="ground" texture="ground_checker" texrepeat="40 40" reflectance="0.1"/>
    <material name="upper" rgba="0.85 0.55 0.3 1"/>
    <material name="lower" rgba="0.9 0.45 0.45 1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0 0 -1" diffuse="0.9 0.9 0.9" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="40 40 40" conaffinity="1" condim="3" material="ground"/>

    <body name="torso" pos="0 0 0.7">
      <camera name="track" mode="trackcom" pos="0 -3.2 0.3" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" class="planar_root" type="slide" axis="1 0 0"/>
      <joint name="rootz" class="planar_root" type="slide" axis="0 0 1"/>
      <joint name="rooty" class="planar_root" type="hinge" axis="0 1 0"/>
      <geom name="torso" fromto="-0.5 0 0  0.5 0 0" size="0.046"/>
      <geom name="head" pos="0.6 0 0.1" euler="0 0.87 0" size="0.046 0.15"/>

      <!-- back leg: hip at the rear end of the spine -->
      <body name="bthigh" pos="-0.5 0 0">
        <joint name="bthigh" range="-0.52 1.05" stiffness="240" damping="6"/>
        <geom name="bthigh" pos="0.1 0 -0.13" euler="0 -3.8 0" size="0.046 0.145"/>
        <body name="bshin" pos="0.16 0 -0.25">
          <joint name="bshin" range="-0.785 0.785" stiffness="180" damping="4.5"/>
          <geom name="bshin" class="lower" pos="-0.14 0 -0.07" euler="0 -2.03 0" size="0.046 0.15"/>
          <body name="bfoot" pos="-0.28 0 -0.14">
            <joint name="bfoot" range="-0.4 0.785" stiffness="120" damping="3"/>
            <geom name="bfoot" class="lower" pos="0.03 0 -0.097" euler="0 -0.27 0" size="0.046 0.094"/>
          </body>
        </body>
      </body>

      <!-- front leg: hip at the front end of the spine -->
      <body name="fthigh" pos="0.5 0 0">
        <joint name="fthigh" range="-1 0.7" stiffness="180" damping="4.5"/>
        <geom name="fthigh" pos="-0.07 0 -0.12" euler="0 0.52 0" size="0.046 0.133"/>
        <body name="fshin" pos="-0.14 0 -0.24">
          <joint name="fshin" range="-1.2 0.87" stiffness="120" damping="3"/>
          <geom name="fshin" class="lower" pos="0.065 0 -0.09" euler="0 -0.6 0" size="0.046 0.106"/>
          <body name="ffoot" pos="0.13 0 -0.18">
            <joint name="ffoot" range="-0.5 0.5" stiffness="60" damping="1.5"/>
            <geom name="ffoot" class="lower" pos="0.045 0 -0.07" euler="0 -0.6 0" size="0.046 0.07"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="bthigh" joint="bthigh" gear="120"/>
    <motor name="bshin" joint="bshin" gear="90"/>
    <motor name="bfoot" joint="bfoot" gear="60"/>
    <motor name="fthigh" joint="fthigh" gear="120"/>
    <motor name="fshin" joint="fshin" gear="60"/>
    <motor name="ffoot" joint="ffoot" gear="30"/>
  </actuator>
</mujoco>
