<!-- ./opac bench ros: a lockstep mujoco_sim in namespace bench (no tf,
     markers or clock) and the benchmark driving it: client cpp, the C++
     RosEnvironment (bench/bench_ros.cpp); client python, opac.SimEnv
     (examples/random_walker2d.py - -bench). -->
<launch>
  <arg name="task" default="walker2d"/>
  <arg name="steps" default="20000"/>
  <arg name="client" default="cpp"/>   <!-- cpp | python -->
  <group ns="bench">
    <node name="sim" pkg="opac" type="mujoco_sim" required="true">
      <param name="task" value="$(arg task)"/>
      <param name="mode" value="lockstep"/>
      <param name="publish_clock" value="false"/>
      <param name="publish_tf" value="false"/>
      <param name="publish_markers" value="false"/>
    </node>
  </group>
  <node if="$(eval client == 'cpp')" name="bench_ros" pkg="opac" type="opac_bench_ros" output="screen" required="true">
    <param name="task" value="$(arg task)"/>
    <param name="steps" value="$(arg steps)"/>
    <param name="sim_namespace" value="bench"/>
  </node>
  <node if="$(eval client == 'python')" name="bench_ros_python" pkg="opac" type="random_walker2d.py"
        args="--ns bench --steps $(arg steps) --bench" output="screen" required="true"/>
</launch>
