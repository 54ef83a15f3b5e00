<!-- One mujoco_sim node for scripts (opac.SimEnv, examples/): a lockstep sim
     in namespace `ns`, publishing tf and markers for rviz.
       roslaunch opac sim.launch task:=inverted_pendulum
       examples/balance_inverted_pendulum.py -->
<launch>
  <arg name="task" default="walker2d"/>
  <arg name="ns" default="sim"/>
  <arg name="mode" default="lockstep"/>       <!-- lockstep | realtime -->
  <arg name="seed" default="0"/>
  <arg name="episode_limit" default="1000"/>
  <arg name="rviz" default="false"/>

  <group ns="$(arg ns)">
    <node name="sim" pkg="opac" type="mujoco_sim" output="screen" required="true">
      <param name="task" value="$(arg task)"/>
      <param name="mode" value="$(arg mode)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="episode_limit" value="$(arg episode_limit)"/>
      <param name="publish_tf" value="true"/>
      <param name="publish_markers" value="true"/>
    </node>
  </group>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find opac)/config/opac.rviz"/>
</launch>
