<!-- ./opac bench ros: a lockstep mujoco_sim process in namespace bench (no
     tf, markers or clock) and the benchmark driving it.
     client cpp (bench/bench_ros.cpp): the C++ RosEnvironment; the benchmark
     also loads a second sim with the same parameters, as a nodelet, into
     itself (namespace bench_nodelet) and drives both in alternating rounds.
     client python: opac.SimEnv (examples/random_walker2d.py - -bench). -->
<launch>
  <arg name="task" default="walker2d"/>
  <arg name="steps" default="20000"/>   <!-- per mode -->
  <arg name="rounds" default="20"/>   <!-- chunks of steps/rounds per mode, alternating -->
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
    <param name="rounds" value="$(arg rounds)"/>
    <param name="sim_namespace" value="bench"/>
    <param name="nodelet_namespace" value="bench_nodelet"/>
  </node>
  <node if="$(eval client == 'python')" name="bench_ros_python" pkg="opac" type="random_walker2d.py"
        args="--ns bench --steps $(arg steps) --bench" output="screen" required="true"/>
</launch>
