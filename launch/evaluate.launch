<!-- Runs a trained policy from a checkpoint as a controller (opac_policy) of
     a realtime sim (namespace play) that publishes /clock, /tf, joint states
     and markers; optionally records a bag of it and shows it in rviz. The
     policy reads the sim's joint_states and sends effort commands, as it
     would on a real robot (docs/your_robot.md).
       roslaunch opac evaluate.launch task:=walker2d checkpoint:=/path/checkpoint.bin record:=true -->
<launch>
  <arg name="task" default="walker2d"/>
  <arg name="checkpoint"/>
  <arg name="seed" default="0"/>
  <arg name="realtime_factor" default="1.0"/>
  <arg name="record" default="false"/>
  <!-- ~/opac_<the task's name>.bag, for a spec's path too (its file name without .yaml) -->
  <arg name="bag" default="$(eval env('HOME') + '/opac_' + arg('task').rstrip('/').split('/')[-1].rsplit('.yaml', 1)[0].rsplit('.yml', 1)[0] + '.bag')"/>
  <arg name="rviz" default="false"/>
  <arg name="randomize" default="false"/>   <!-- the spec's randomisation in the sim (its latency, noise, pushes) -->

  <param name="use_sim_time" value="true"/>

  <group ns="play">
    <node name="sim" pkg="opac" type="mujoco_sim" output="screen" required="true">
      <param name="task" value="$(arg task)"/>
      <param name="mode" value="realtime"/>
      <param name="realtime_factor" value="$(arg realtime_factor)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="publish_clock" value="true"/>
      <param name="publish_tf" value="true"/>
      <param name="publish_markers" value="true"/>
      <param name="randomize" value="$(arg randomize)"/>
    </node>
    <node name="policy" pkg="opac" type="opac_policy" output="screen" required="true">
      <param name="checkpoint" value="$(arg checkpoint)"/>
      <param name="realtime_factor" value="$(arg realtime_factor)"/>
      <remap from="command" to="effort_command"/>
    </node>
  </group>

  <include if="$(arg record)" file="$(find opac)/launch/record.launch">
    <arg name="ns" value="play"/>
    <arg name="bag" value="$(arg bag)"/>
  </include>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find opac)/config/opac.rviz"/>
</launch>
