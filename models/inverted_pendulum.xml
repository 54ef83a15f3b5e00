<!--
  opac: InvertedPendulum, a pole on a cart (the Gym InvertedPendulum-v2 task).

  Written for this project; its physical figures equal those of Gym's
  inverted_pendulum.xml (cart and pole capsules, joints and ranges, damping,
  gear and control range, timestep, RK4), checked with opac_compare_models.
  Body, joint, geom and actuator names are Gym's.

  Nothing collides (every geom has contype 0): the cart slides on the x axis
  between the joint limits +-1 m, the pole hinges about y, limited to +-90 deg.
  The pole leans 1 mm forward over its 0.6 m length, so upright is not an
  exact equilibrium.

  qpos = [slider (cart x), hinge (pole angle)].
-->
<mujoco model="inverted_pendulum">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81"/>

  <default>
    <joint limited="true" armature="0" damping="1"/>
    <geom contype="0" friction="1 0.1 0.1" material="cart"/>
    <motor ctrllimited="true" ctrlrange="-3 3"/>
  </default>

  <asset>
    <material name="rail" rgba="0.3 0.35 0.75 1"/>
    <material name="cart" rgba="0.75 0.7 0.1 1"/>
    <material name="pole" rgba="0.1 0.7 0.7 1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0 0 -1" diffuse="0.9 0.9 0.9" specular="0.1 0.1 0.1"/>
    <camera name="side" pos="0 -3 0.3" xyaxes="1 0 0 0 0 1"/>
    <!-- the rail along x (visual only: the world body has no mass) -->
    <geom name="rail" type="capsule" quat="0.707 0 0.707 0" size="0.02 1" material="rail"/>

    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0" range="-1 1"/>
      <geom name="cart" type="capsule" quat="0.707 0 0.707 0" size="0.1 0.1"/>
      <body name="pole">
        <joint name="hinge" type="hinge" axis="0 1 0" range="-90 90"/>
        <geom name="cpole" type="capsule" fromto="0 0 0  0.001 0 0.6" size="0.049" material="pole"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="slide" joint="slider" gear="100"/>
  </actuator>
</mujoco>
