<!-- One of the package's nodes, mujoco_sim, opac_agent or opac_policy (`type`), named
     `name` in the including namespace: a process, or with nodelets:=true its
     nodelet (opac/MujocoSimNodelet, opac/AgentNodelet, opac/PolicyNodelet) loaded into
     `manager`. Its private parameters are the includer's to set, under
     <name>/, for example:
       <group ns="train">
         <rosparam ns="sim">{task: hopper, mode: lockstep}</rosparam>
         <include file="$(find opac)/launch/opac_node.launch">
           <arg name="type" value="mujoco_sim"/>
           <arg name="name" value="sim"/>
         </include>
       </group> -->
<launch>
  <arg name="type"/>                               <!-- mujoco_sim | opac_agent | opac_policy -->
  <arg name="name"/>
  <arg name="nodelets" default="false"/>
  <arg name="manager" default="/opac_manager"/>    <!-- absolute: the loader resolves it in its namespace -->
  <arg name="required" default="false"/>
  <arg name="respawn" default="false"/>

  <node unless="$(arg nodelets)" name="$(arg name)" pkg="opac" type="$(arg type)" output="screen"
        required="$(arg required)" respawn="$(arg respawn)"/>
  <node if="$(arg nodelets)" name="$(arg name)" pkg="nodelet" type="nodelet" output="screen"
        required="$(arg required)" respawn="$(arg respawn)"
        args="$(eval 'load opac/' + {'mujoco_sim': 'MujocoSimNodelet', 'opac_agent': 'AgentNodelet', 'opac_policy': 'PolicyNodelet'}[arg('type')] + ' ' + arg('manager'))"/>
</launch>
