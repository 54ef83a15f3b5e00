<!-- Trains a controller: a training sim (namespace train), an evaluation sim
     (namespace eval) and the opac_agent node, configured from
     config/algorithms.yaml and config/<task>.yaml.
       roslaunch opac train.launch task:=hopper algorithm:=sac seed:=200 -->
<launch>
  <arg name="task" default="walker2d"/>
  <arg name="algorithm" default="opac_mean"/>   <!-- opac_mean | opac_median | sac | td3 -->
  <arg name="seed" default="0"/>
  <arg name="autostart" default="true"/>        <!-- train to total_steps at once -->
  <arg name="log_dir" default=""/>              <!-- "" = ~/.ros/opac/<task>_<algorithm>_seed<seed> -->
  <arg name="checkpoint" default=""/>           <!-- resume from this checkpoint -->
  <arg name="use_sim_time" default="false"/>    <!-- the training sim publishes /clock -->
  <arg name="rviz" default="false"/>            <!-- watch the training sim in rviz -->

  <param name="use_sim_time" value="$(arg use_sim_time)"/>

  <group ns="train">
    <node name="sim" pkg="opac" type="mujoco_sim" output="screen" required="true">
      <param name="task" value="$(arg task)"/>
      <param name="mode" value="lockstep"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="publish_clock" value="$(arg use_sim_time)"/>
      <param name="publish_tf" value="true"/>
      <param name="publish_markers" value="true"/>
    </node>
  </group>

  <!-- Only one node may publish /clock and /tf: the evaluation sim does neither. -->
  <group ns="eval">
    <node name="sim" pkg="opac" type="mujoco_sim" output="screen" required="true">
      <param name="task" value="$(arg task)"/>
      <param name="mode" value="lockstep"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="publish_clock" value="false"/>
      <param name="publish_tf" value="false"/>
      <param name="publish_markers" value="false"/>
    </node>
  </group>

  <node name="opac_agent" pkg="opac" type="opac_agent" output="screen" required="true">
    <rosparam file="$(find opac)/config/algorithms.yaml" command="load"/>
    <rosparam file="$(find opac)/config/$(arg task).yaml" command="load"/>
    <param name="task" value="$(arg task)"/>
    <param name="preset" value="$(arg algorithm)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="autostart" value="$(arg autostart)"/>
    <param name="log_dir" value="$(arg log_dir)"/>
    <param name="checkpoint" value="$(arg checkpoint)"/>
  </node>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find opac)/config/opac.rviz"/>
</launch>
