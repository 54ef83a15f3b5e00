<!--
  OPAC model of the Ant task (Gym -v2 figures).

  A free-floating spherical torso with four two-segment legs. Each leg is a
  rigid "hip link" welded to the torso, a thigh turning about the vertical
  (hip_N) and a shin turning about a horizontal axis across the leg
  (ankle_N). All lengths in metres, angles in degrees, local coordinates.

  Body, joint and geom names are the Gym ones (observations, rewards and the
  tests use them); the shin bodies and the motors are unnamed, as in Gym.
  Physics: timestep 0.01 s, RK4; the task steps 5 times per control step.
  Only the torso/leg geoms (contype 1) collide, and only with the floor
  (the only geom with conaffinity 1).
-->
<mujoco model="ant">
  <compiler angle="degree" coordinate="local" inertiafromgeom="true"/>

  <option timestep="0.01" integrator="RK4"/>

  <default>
    <joint limited="true" damping="1" armature="1"/>
    <geom density="5" friction="1 0.5 0.5" condim="3" contype="1" conaffinity="0"
          margin="0.01" material="ant_body"/>

    <!-- every leg segment is a capsule of radius 8 cm -->
    <default class="segment">
      <geom type="capsule" size="0.08"/>
    </default>
    <default class="hip">
      <joint type="hinge" axis="0 0 1" range="-30 30"/>
    </default>
    <default class="ankle">
      <joint type="hinge"/>
    </default>
    <default class="leg_motor">
      <motor gear="150" ctrllimited="true" ctrlrange="-1 1"/>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.1 0.1 0.15"
             width="64" height="64"/>
    <texture name="ground" type="2d" builtin="checker" rgb1="0.25 0.3 0.3" rgb2="0.6 0.65 0.6"
             width="64" height="64"/>
    <material name="ground" texture="ground" texrepeat="40 40" reflectance="0.2"/>
    <material name="ant_body" rgba="0.75 0.55 0.35 1" specular="0.3" shininess="0.4"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0.2 0.1 -1" diffuse="0.9 0.9 0.9"
           specular="0.1 0.1 0.1"/>
    <!-- the floor: half-sizes 40 x 40 m (third figure: rendering spacing) -->
    <geom name="floor" type="plane" size="40 40 40" conaffinity="1" condim="3" material="ground"/>

    <body name="torso" pos="0 0 0.75">
      <joint name="root" type="free" limited="false" damping="0" armature="0" margin="0.01"/>
      <geom name="torso_geom" type="sphere" size="0.25"/>
      <camera name="track" mode="trackcom" pos="0 -3 0.3" xyaxes="1 0 0 0 0 1"/>

      <!-- leg 1: front left, along +x +y -->
      <body name="front_left_leg">
        <geom name="aux_1_geom" class="segment" fromto="0 0 0  0.2 0.2 0"/>
        <body name="aux_1" pos="0.2 0.2 0">
          <joint name="hip_1" class="hip"/>
          <geom name="left_leg_geom" class="segment" fromto="0 0 0  0.2 0.2 0"/>
          <body pos="0.2 0.2 0">
            <joint name="ankle_1" class="ankle" axis="-1 1 0" range="30 70"/>
            <geom name="left_ankle_geom" class="segment" fromto="0 0 0  0.4 0.4 0"/>
          </body>
        </body>
      </body>

      <!-- leg 2: front right, along -x +y -->
      <body name="front_right_leg">
        <geom name="aux_2_geom" class="segment" fromto="0 0 0  -0.2 0.2 0"/>
        <body name="aux_2" pos="-0.2 0.2 0">
          <joint name="hip_2" class="hip"/>
          <geom name="right_leg_geom" class="segment" fromto="0 0 0  -0.2 0.2 0"/>
          <body pos="-0.2 0.2 0">
            <joint name="ankle_2" class="ankle" axis="1 1 0" range="-70 -30"/>
            <geom name="right_ankle_geom" class="segment" fromto="0 0 0  -0.4 0.4 0"/>
          </body>
        </body>
      </body>

      <!-- leg 3: back, along -x -y -->
      <body name="back_leg">
        <geom name="aux_3_geom" class="segment" fromto="0 0 0  -0.2 -0.2 0"/>
        <body name="aux_3" pos="-0.2 -0.2 0">
          <joint name="hip_3" class="hip"/>
          <geom name="back_leg_geom" class="segment" fromto="0 0 0  -0.2 -0.2 0"/>
          <body pos="-0.2 -0.2 0">
            <joint name="ankle_3" class="ankle" axis="-1 1 0" range="-70 -30"/>
            <geom name="third_ankle_geom" class="segment" fromto="0 0 0  -0.4 -0.4 0"/>
          </body>
        </body>
      </body>

      <!-- leg 4: right back, along +x -y -->
      <body name="right_back_leg">
        <geom name="aux_4_geom" class="segment" fromto="0 0 0  0.2 -0.2 0"/>
        <body name="aux_4" pos="0.2 -0.2 0">
          <joint name="hip_4" class="hip"/>
          <geom name="rightback_leg_geom" class="segment" fromto="0 0 0  0.2 -0.2 0"/>
          <body pos="0.2 -0.2 0">
            <joint name="ankle_4" class="ankle" axis="1 1 0" range="30 70"/>
            <geom name="fourth_ankle_geom" class="segment" fromto="0 0 0  0.4 -0.4 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- 8 motors, 150 N m per unit of control; Gym's order: leg 4, 1, 2, 3,
       hip before ankle -->
  <actuator>
    <motor class="leg_motor" joint="hip_4"/>
    <motor class="leg_motor" joint="ankle_4"/>
    <motor class="leg_motor" joint="hip_1"/>
    <motor class="leg_motor" joint="ankle_1"/>
    <motor class="leg_motor" joint="hip_2"/>
    <motor class="leg_motor" joint="ankle_2"/>
    <motor class="leg_motor" joint="hip_3"/>
    <motor class="leg_motor" joint="ankle_3"/>
  </actuator>
</mujoco>
