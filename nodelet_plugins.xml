<!-- The package's nodelets (package.xml exports this file to nodelet):
       nodelet load opac/MujocoSimNodelet <manager>
       nodelet load opac/AgentNodelet <manager>
       nodelet load opac/PolicyNodelet <manager>
     Each takes the parameters of its node (mujoco_sim, opac_agent). -->
<library path="lib/libopac_nodelets">
  <class name="opac/MujocoSimNodelet" type="opac::MujocoSimNodelet" base_class_type="nodelet::Nodelet">
    <description>mujoco_sim as a nodelet: one MuJoCo task, in lockstep or realtime.</description>
  </class>
  <class name="opac/PolicyNodelet" type="opac::PolicyNodelet" base_class_type="nodelet::Nodelet">
    <description>opac_policy as a nodelet: a trained policy as a controller, from JointState and tf to effort commands, with a watchdog.</description>
  </class>
  <class name="opac/AgentNodelet" type="opac::AgentNodelet" base_class_type="nodelet::Nodelet">
    <description>opac_agent as a nodelet: the trainer over a training and an evaluation sim.</description>
  </class>
</library>
