<!--
  OPAC model of the Humanoid task (Gym -v2 figures).

  A free-floating 3D humanoid: torso (chest, head, upper waist), lower waist,
  pelvis, two legs (thigh, shin, foot) and two arms (upper arm, lower arm with
  hand); 17 hinge joints, each driven by one motor (control range -0.4..0.4).
  All lengths in metres, angles in degrees, local coordinates. Body, joint,
  geom, tendon and actuator names are the Gym ones.

  Physics: timestep 0.003 s, RK4, PGS solver with 50 iterations; the task
  steps 5 times per control step. All geoms collide with each other (apart
  from parent/child pairs, MuJoCo's default filter), with condim 1 except the
  floor (condim 3, friction 1 0.1 0.1).

  Several Gym figures are not mirror-symmetric and are kept as they are:
  right_hip_y armature 0.008 (left 0.01), left_knee stiffness 1 (right 0),
  and the lower-arm capsules' directions.
-->
<mujoco model="humanoid">
  <compiler angle="degree" coordinate="local" inertiafromgeom="true"/>

  <option timestep="0.003" integrator="RK4" solver="PGS" iterations="50"/>

  <default>
    <joint limited="true" damping="1" armature="1"/>
    <geom contype="1" conaffinity="1" condim="1" margin="0.001" material="skin"/>
    <motor ctrllimited="true" ctrlrange="-0.4 0.4"/>

    <!-- abdomen joints -->
    <default class="abdomen">
      <joint type="hinge" damping="5" armature="0.02"/>
    </default>
    <!-- hip joints: centred on the thigh body's origin -->
    <default class="hip">
      <joint type="hinge" damping="5" armature="0.01" stiffness="10"/>
    </default>
    <!-- knees: 2 cm above the shin body's origin, flexing backwards -->
    <default class="knee">
      <joint type="hinge" pos="0 0 0.02" axis="0 -1 0" range="-160 -2" armature="0.006"/>
    </default>
    <!-- shoulders and elbows keep the global damping 1 -->
    <default class="shoulder1">
      <joint type="hinge" armature="0.0068" stiffness="1"/>
    </default>
    <default class="shoulder2">
      <joint type="hinge" armature="0.0051" stiffness="1"/>
    </default>
    <default class="elbow">
      <joint type="hinge" armature="0.0028" range="-90 50"/>
    </default>
    <default class="limb">
      <geom type="capsule"/>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.45 0.55 0.7" rgb2="0.05 0.05 0.1"
             width="64" height="64"/>
    <texture name="ground" type="2d" builtin="checker" rgb1="0.2 0.25 0.25" rgb2="0.55 0.6 0.55"
             width="64" height="64"/>
    <material name="ground" texture="ground" texrepeat="30 30" reflectance="0.2"/>
    <material name="skin" rgba="0.7 0.55 0.4 1" specular="0.3" shininess="0.4"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0.2 0.1 -1" diffuse="0.9 0.9 0.9"
           specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="20 20 0.125" condim="3" friction="1 0.1 0.1"
          material="ground"/>

    <body name="torso" pos="0 0 1.4">
      <joint name="root" type="free" limited="false" damping="0" armature="0" stiffness="0"/>
      <camera name="track" mode="trackcom" pos="0 -4 0" xyaxes="1 0 0 0 0 1"/>
      <geom name="torso1" class="limb" size="0.07" fromto="0 -0.07 0  0 0.07 0"/>
      <geom name="head" type="sphere" size="0.09" pos="0 0 0.19"/>
      <geom name="uwaist" class="limb" size="0.06" fromto="-0.01 -0.06 -0.12  -0.01 0.06 -0.12"/>

      <!-- lower waist, pitched very slightly (quaternion 1 0 -0.002 0) -->
      <body name="lwaist" pos="-0.01 0 -0.26" quat="1 0 -0.002 0">
        <joint name="abdomen_z" class="abdomen" pos="0 0 0.065" axis="0 0 1" range="-45 45" stiffness="20"/>
        <joint name="abdomen_y" class="abdomen" pos="0 0 0.065" axis="0 1 0" range="-75 30" stiffness="10"/>
        <geom name="lwaist" class="limb" size="0.06" fromto="0 -0.06 0  0 0.06 0"/>

        <body name="pelvis" pos="0 0 -0.165" quat="1 0 -0.002 0">
          <joint name="abdomen_x" class="abdomen" pos="0 0 0.1" axis="1 0 0" range="-35 35" stiffness="10"/>
          <geom name="butt" class="limb" size="0.09" fromto="-0.02 -0.07 0  -0.02 0.07 0"/>

          <!-- right leg -->
          <body name="right_thigh" pos="0 -0.1 -0.04">
            <joint name="right_hip_x" class="hip" axis="1 0 0" range="-25 5"/>
            <joint name="right_hip_z" class="hip" axis="0 0 1" range="-60 35"/>
            <joint name="right_hip_y" class="hip" axis="0 1 0" range="-110 20" stiffness="20" armature="0.008"/>
            <geom name="right_thigh1" class="limb" size="0.06" fromto="0 0 0  0 0.01 -0.34"/>
            <body name="right_shin" pos="0 0.01 -0.403">
              <joint name="right_knee" class="knee"/>
              <geom name="right_shin1" class="limb" size="0.049" fromto="0 0 0  0 0 -0.3"/>
              <body name="right_foot" pos="0 0 -0.45">
                <geom name="right_foot" type="sphere" size="0.075" pos="0 0 0.1"/>
              </body>
            </body>
          </body>

          <!-- left leg: hip_x and hip_z axes reversed with respect to the right -->
          <body name="left_thigh" pos="0 0.1 -0.04">
            <joint name="left_hip_x" class="hip" axis="-1 0 0" range="-25 5"/>
            <joint name="left_hip_z" class="hip" axis="0 0 -1" range="-60 35"/>
            <joint name="left_hip_y" class="hip" axis="0 1 0" range="-110 20" stiffness="20"/>
            <geom name="left_thigh1" class="limb" size="0.06" fromto="0 0 0  0 -0.01 -0.34"/>
            <body name="left_shin" pos="0 -0.01 -0.403">
              <joint name="left_knee" class="knee" stiffness="1"/>
              <geom name="left_shin1" class="limb" size="0.049" fromto="0 0 0  0 0 -0.3"/>
              <body name="left_foot" pos="0 0 -0.45">
                <geom name="left_foot" type="sphere" size="0.075" pos="0 0 0.1"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right arm -->
      <body name="right_upper_arm" pos="0 -0.17 0.06">
        <joint name="right_shoulder1" class="shoulder1" axis="2 1 1" range="-85 60"/>
        <joint name="right_shoulder2" class="shoulder2" axis="0 -1 1" range="-85 60"/>
        <geom name="right_uarm1" class="limb" size="0.04" fromto="0 0 0  0.16 -0.16 -0.16"/>
        <body name="right_lower_arm" pos="0.18 -0.18 -0.18">
          <joint name="right_elbow" class="elbow" axis="0 -1 1"/>
          <geom name="right_larm" class="limb" size="0.031" fromto="0.01 0.01 0.01  0.17 0.17 0.17"/>
          <geom name="right_hand" type="sphere" size="0.04" pos="0.18 0.18 0.18"/>
        </body>
      </body>

      <!-- left arm -->
      <body name="left_upper_arm" pos="0 0.17 0.06">
        <joint name="left_shoulder1" class="shoulder1" axis="2 -1 1" range="-60 85"/>
        <joint name="left_shoulder2" class="shoulder2" axis="0 1 1" range="-60 85"/>
        <geom name="left_uarm1" class="limb" size="0.04" fromto="0 0 0  0.16 0.16 -0.16"/>
        <body name="left_lower_arm" pos="0.18 0.18 -0.18">
          <joint name="left_elbow" class="elbow" axis="0 -1 -1"/>
          <geom name="left_larm" class="limb" size="0.031" fromto="0.01 -0.01 0.01  0.17 -0.17 0.17"/>
          <geom name="left_hand" type="sphere" size="0.04" pos="0.18 -0.18 0.18"/>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- hip-knee coupling measures (no stiffness, damping or limits) -->
  <tendon>
    <fixed name="left_hipknee">
      <joint joint="left_hip_y" coef="-1"/>
      <joint joint="left_knee" coef="1"/>
    </fixed>
    <fixed name="right_hipknee">
      <joint joint="right_hip_y" coef="-1"/>
      <joint joint="right_knee" coef="1"/>
    </fixed>
  </tendon>

  <!-- 17 motors; Gym's order (abdomen y, z, x first) and gears -->
  <actuator>
    <motor name="abdomen_y" joint="abdomen_y" gear="100"/>
    <motor name="abdomen_z" joint="abdomen_z" gear="100"/>
    <motor name="abdomen_x" joint="abdomen_x" gear="100"/>
    <motor name="right_hip_x" joint="right_hip_x" gear="100"/>
    <motor name="right_hip_z" joint="right_hip_z" gear="100"/>
    <motor name="right_hip_y" joint="right_hip_y" gear="300"/>
    <motor name="right_knee" joint="right_knee" gear="200"/>
    <motor name="left_hip_x" joint="left_hip_x" gear="100"/>
    <motor name="left_hip_z" joint="left_hip_z" gear="100"/>
    <motor name="left_hip_y" joint="left_hip_y" gear="300"/>
    <motor name="left_knee" joint="left_knee" gear="200"/>
    <motor name="right_shoulder1" joint="right_shoulder1" gear="25"/>
    <motor name="right_shoulder2" joint="right_shoulder2" gear="25"/>
    <motor name="right_elbow" joint="right_elbow" gear="25"/>
    <motor name="left_shoulder1" joint="left_shoulder1" gear="25"/>
    <motor name="left_shoulder2" joint="left_shoulder2" gear="25"/>
    <motor name="left_elbow" joint="left_elbow" gear="25"/>
  </actuator>
</mujoco>
