<?xml version="1.0"?>
<package format="3">
  <name>opac</name>
  <version>0.1.0</version>
  <description>
    Training learning controllers with OPAC (Opportunistic Actor-Critic), SAC and TD3
    on MuJoCo robots: a ROS-free C++ learning and simulation core (opac_core), ROS nodes
    around it, and a headless trainer for experiments.
  </description>
  <maintainer email="opac-dev@example.com">opac developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>

  <depend>roscpp</depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>eigen</depend>
  <depend>mujoco</depend>
  <depend>libopenblas-dev</depend>
  <depend>yaml-cpp</depend>
  <depend>tinyxml2</depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rosbash</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <exec_depend>rosbag</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosbag</test_depend>
  <test_depend>python3-nose</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
