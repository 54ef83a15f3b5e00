<!-- Plays a recorded bag into rviz (config/opac.rviz shows the robot from
     tf and markers, following its base: the sim's opac_view frame). Bags of record.launch hold the
     sim's own /clock, which drives the playback's time (a second clock from
     rosbag play - -clock would make time jump back):
       roslaunch opac view_bag.launch bag:=/tmp/walker.bag -->
<launch>
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="loop" default="false"/>
  <param name="use_sim_time" value="true"/>
  <node name="play" pkg="rosbag" type="play" output="screen" required="true"
        args="--rate $(arg rate) $(eval '--loop' if arg('loop') else '') $(arg bag)"/>
  <node name="rviz" pkg="rviz" type="rviz" args="-d $(find opac)/config/opac.rviz"/>
</launch>
