<!-- Records /tf, /clock, and a sim's joint states, markers and observations
     into a bag:  roslaunch opac record.launch ns:=play bag:=/tmp/walker.bag -->
<launch>
  <arg name="ns" default="play"/>
  <arg name="bag" default="$(env HOME)/opac.bag"/>
  <node name="record" pkg="rosbag" type="record" output="screen"
        args="-O $(arg bag) /tf /clock /$(arg ns)/joint_states /$(arg ns)/markers /$(arg ns)/observation"/>
</launch>
