<!-- Plays a recorded bag with its clock into rviz (config/opac.rviz shows
     the robot from tf and markers, following the torso):
       roslaunch opac view_bag.launch bag:=/tmp/walker.bag -->
<launch>
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="loop" default="false"/>
  <param name="use_sim_time" value="true"/>
  <node name="play" pkg="rosbag" type="play" output="screen" required="true"
        args="--clock --rate $(arg rate) $(eval '--loop' if arg('loop') else '') $(arg bag)"/>
  <node name="rviz" pkg="rviz" type="rviz" args="-d $(find opac)/config/opac.rviz"/>
</launch>
