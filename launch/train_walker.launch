<!-- Trains a Walker2d controller with OPAC (mean of the smaller two critics),
     training at once:  roslaunch opac train_walker.launch
     Then, for example:  rosservice call /opac/evaluate "episodes: 20"
     To load a checkpoint: rosservice call /opac/pause first, or start with
     autostart:=false (or checkpoint:=<file> to resume from it). -->
<launch>
  <arg name="algorithm" default="opac_mean"/>
  <arg name="seed" default="0"/>
  <arg name="log_dir" default=""/>
  <arg name="autostart" default="true"/>   <!-- false: wait for /opac/train -->
  <arg name="checkpoint" default=""/>      <!-- resume from this checkpoint -->
  <arg name="rviz" default="false"/>
  <arg name="nodelets" default="true"/>   <!-- false: the sims and the agent as processes -->
  <include file="$(find opac)/launch/train.launch">
    <arg name="task" value="walker2d"/>
    <arg name="algorithm" value="$(arg algorithm)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="autostart" value="$(arg autostart)"/>
    <arg name="log_dir" value="$(arg log_dir)"/>
    <arg name="checkpoint" value="$(arg checkpoint)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="nodelets" value="$(arg nodelets)"/>
  </include>
</launch>
