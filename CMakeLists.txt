cmake_minimum_required(VERSION 3.16)
project(opac LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS
  roscpp rospy std_msgs std_srvs sensor_msgs geometry_msgs visualization_msgs
  rosgraph_msgs tf2 tf2_ros tf2_msgs diagnostic_msgs message_generation)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_library(OPENBLAS_LIBRARY NAMES openblas REQUIRED)
# libxsmm (Debian's libxsmm-dev, static only): the bf16 products.
find_library(XSMM_LIBRARY NAMES xsmm REQUIRED)
find_path(XSMM_INCLUDE_DIR libxsmm.h REQUIRED)
find_package(mujoco REQUIRED)
# The nodelets: nodelet (only opac_nodelets and the ROS bench link it).
find_package(nodelet REQUIRED)
# Debian's pluginlib and class_loader are their ament builds, without catkin
# configurations: the headers the plugin registration needs, found directly.
find_path(PLUGINLIB_INCLUDE_DIR pluginlib/class_list_macros.hpp PATH_SUFFIXES pluginlib REQUIRED)
find_path(CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp PATH_SUFFIXES class_loader REQUIRED)
find_path(RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils REQUIRED)
find_path(RCUTILS_INCLUDE_DIR rcutils/types.h PATH_SUFFIXES rcutils REQUIRED)
find_library(CLASS_LOADER_LIBRARY NAMES class_loader REQUIRED)

# The Python package opac (python/opac, see setup.py); the generated opac.msg
# and opac.srv modules join it.
catkin_python_setup()

add_message_files(FILES Observation.msg Status.msg)
add_service_files(FILES Reset.srv GetTaskInfo.srv Train.srv Evaluate.srv SaveCheckpoint.srv LoadCheckpoint.srv)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES opac_core opac_ros
  CATKIN_DEPENDS roscpp std_msgs std_srvs sensor_msgs geometry_msgs visualization_msgs
                 rosgraph_msgs tf2 tf2_ros tf2_msgs diagnostic_msgs message_runtime
)

# ---------------------------------------------------------------------------
# opac_core: the ROS-free learning and simulation library, and the headless
# trainer opac_train over it (cmake/opac_core.cmake, shared with the
# sanitizer build in test/sanitize/).
# ---------------------------------------------------------------------------
set(OPAC_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
include(cmake/opac_core.cmake)
opac_add_core_library()

# ---------------------------------------------------------------------------
# opac_ros: the nodes' plumbing (messages, topics, services, parameters) over
# the core. No learning or physics logic lives here.
# ---------------------------------------------------------------------------
add_library(opac_ros
  src/ros/scene_messages.cpp
  src/ros/task_messages.cpp
  src/ros/mujoco_sim_node.cpp
  src/ros/ros_environment.cpp
  src/ros/config_params.cpp
  src/ros/agent_node_config.cpp
  src/ros/agent_node.cpp
  src/ros/ros_task.cpp
  src/ros/policy_node_config.cpp
  src/ros/policy_node.cpp
  src/ros/settings_docs.cpp
)
target_include_directories(opac_ros PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(opac_ros PUBLIC opac_core ${catkin_LIBRARIES})
add_dependencies(opac_ros ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})

# The same two nodes as nodelets (nodelet_plugins.xml): a plugin library.
add_library(opac_nodelets SHARED
  src/ros/mujoco_sim_nodelet.cpp
  src/ros/agent_nodelet.cpp
  src/ros/policy_nodelet.cpp
)
target_include_directories(opac_nodelets PRIVATE ${nodelet_INCLUDE_DIRS}
  ${PLUGINLIB_INCLUDE_DIR} ${CLASS_LOADER_INCLUDE_DIR} ${RCPPUTILS_INCLUDE_DIR} ${RCUTILS_INCLUDE_DIR})
target_link_libraries(opac_nodelets opac_ros ${nodelet_LIBRARIES} ${CLASS_LOADER_LIBRARY})

add_executable(mujoco_sim src/ros/mujoco_sim_main.cpp)
target_link_libraries(mujoco_sim opac_ros)
add_executable(opac_agent src/ros/opac_agent_main.cpp)
target_link_libraries(opac_agent opac_ros)
add_executable(opac_policy src/ros/policy_main.cpp)
target_link_libraries(opac_policy opac_ros)

# The command line client of the agent (python/opac/cli.py). In the devel
# space rosrun runs scripts/opac_cli itself: a catkin relay script beside it
# would make the name ambiguous to rosrun, which also searches the
# workspace .ws/ inside this checkout.
install(PROGRAMS scripts/opac_cli DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---------------------------------------------------------------------------
# Developer tool: compares one of our models with a reference MJCF file
# (masses, inertias, joints, actuators, and trajectories under one control
# sequence), see README "Checking the models against the reference".
# ---------------------------------------------------------------------------
# The docs' tables of settings, from the settings' one description.
add_executable(opac_settings_docs src/tools/opac_settings_docs.cpp)
target_link_libraries(opac_settings_docs opac_ros)

# How robust checkpoints' policies are (./opac robustness).
add_executable(opac_robustness src/tools/opac_robustness.cpp)
target_link_libraries(opac_robustness opac_core)

# Developer tool: which of bf16's roundings bends the update, on a
# checkpoint (docs/performance.md).
add_executable(opac_bf16_rounding src/tools/bf16_rounding.cpp)
target_link_libraries(opac_bf16_rounding opac_core)
add_executable(opac_compare_models src/tools/compare_models.cpp)
target_link_libraries(opac_compare_models mujoco::mujoco)
target_include_directories(opac_compare_models PRIVATE include)

# ---------------------------------------------------------------------------
# Benchmarks (not tests): ./opac bench ...
# ---------------------------------------------------------------------------
add_executable(opac_bench_learner bench/bench_learner.cpp)
target_link_libraries(opac_bench_learner opac_core)
add_executable(opac_bench_env bench/bench_env.cpp)
target_link_libraries(opac_bench_env opac_core)
add_executable(opac_bench_randomization bench/bench_randomization.cpp)
target_link_libraries(opac_bench_randomization opac_core)
add_executable(opac_bench_gemm bench/bench_gemm_bf16.cpp)
target_link_libraries(opac_bench_gemm opac_core)
add_executable(opac_bench_ros bench/bench_ros.cpp)
target_include_directories(opac_bench_ros PRIVATE ${nodelet_INCLUDE_DIRS})
target_link_libraries(opac_bench_ros opac_ros ${nodelet_LIBRARIES})
add_dependencies(opac_bench_ros opac_nodelets)  # the plugin it loads

install(TARGETS opac_core opac_ros opac_nodelets mujoco_sim opac_agent opac_policy opac_train opac_robustness opac_bench_learner opac_bench_env opac_bench_randomization opac_bench_gemm opac_bench_ros opac_bf16_rounding opac_compare_models opac_settings_docs
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/opac/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config models launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------------------
# Tests: gtest for the core (no master needed).
# ---------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  foreach(name ${OPAC_CORE_TESTS})
    catkin_add_gtest(${name} test/${name}.cpp)
    opac_configure_core_test(${name})
  endforeach()

  # The ROS library's own pieces that need no master.
  catkin_add_gtest(test_inline_callback_queue test/test_inline_callback_queue.cpp)
  target_link_libraries(test_inline_callback_queue opac_ros gtest_main)
  catkin_add_gtest(test_settings_docs test/test_settings_docs.cpp)
  target_link_libraries(test_settings_docs opac_ros gtest_main)
  target_compile_definitions(test_settings_docs PRIVATE OPAC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  catkin_add_gtest(test_task_messages test/test_task_messages.cpp)
  target_link_libraries(test_task_messages opac_ros gtest_main)
  catkin_add_gtest(test_node_configs test/test_node_configs.cpp)
  target_link_libraries(test_node_configs opac_ros gtest_main)

  # Python: the results summariser and its statistics, the multi-run driver,
  # and the repository's own checks (no path outside it, no broken link).
  catkin_add_nosetests(test/test_plot_results.py DEPENDENCIES opac_train)
  catkin_add_nosetests(test/test_opac_train_options.py DEPENDENCIES opac_train)
  catkin_add_nosetests(test/test_rl_statistics.py)
  catkin_add_nosetests(test/test_run_experiments.py)
  # The driver's SLURM sweeps on a real single-node SLURM the test starts.
  catkin_add_nosetests(test/test_slurm_sweep.py DEPENDENCIES opac_train)
  catkin_add_nosetests(test/test_repository.py)
  catkin_add_nosetests(test/test_count_test_results.py)
  catkin_add_nosetests(test/test_time_default_launch.py)
  catkin_add_nosetests(test/test_joint_state_report.py)

  # rostest: the nodes, each .test file starting the nodes and a gtest node.
  find_package(rostest REQUIRED)
  add_rostest_gtest(test_sim_node test/sim_node.test test/test_sim_node.cpp)
  target_link_libraries(test_sim_node opac_ros)
  add_rostest_gtest(test_agent_node test/agent_node.test test/test_agent_node.cpp)
  target_link_libraries(test_agent_node opac_ros)
  add_rostest_gtest(test_agent_reliability test/agent_reliability.test test/test_agent_reliability.cpp)
  target_link_libraries(test_agent_reliability opac_ros)
  add_rostest_gtest(test_agent_sim_restart test/agent_sim_restart.test test/test_agent_sim_restart.cpp)
  target_link_libraries(test_agent_sim_restart opac_ros)
  add_rostest_gtest(test_agent_signals test/agent_signals.test test/test_agent_signals.cpp)
  target_link_libraries(test_agent_signals opac_ros)
  add_rostest_gtest(test_agent_learning test/agent_learning.test test/test_agent_learning.cpp)
  target_link_libraries(test_agent_learning opac_ros)
  # The sim and agent rostests again with the sims and agents as nodelets of
  # one manager (each wrapper includes its .test file with nodelets:=true).
  add_rostest(test/sim_node_nodelets.test DEPENDENCIES test_sim_node opac_nodelets)
  add_rostest(test/agent_node_nodelets.test DEPENDENCIES test_agent_node opac_nodelets)
  add_rostest(test/agent_reliability_nodelets.test DEPENDENCIES test_agent_reliability opac_nodelets)
  add_rostest(test/agent_sim_restart_nodelets.test DEPENDENCIES test_agent_sim_restart opac_nodelets)
  add_rostest(test/agent_learning_nodelets.test DEPENDENCIES test_agent_learning opac_nodelets)
  find_package(rosbag REQUIRED)
  add_rostest_gtest(test_record_bag test/record_bag.test test/test_record_bag.cpp)
  target_include_directories(test_record_bag PRIVATE ${rosbag_INCLUDE_DIRS})
  target_link_libraries(test_record_bag opac_ros ${rosbag_LIBRARIES})

  # Python: the package opac without a master, then rostests whose test
  # nodes are Python unittests (test/test_*.py) against running nodes.
  catkin_add_nosetests(test/test_python_package.py)
  # Helper of test_sim_env.py: the in-process task's trajectory.
  add_executable(opac_print_trajectory test/print_trajectory.cpp)
  target_link_libraries(opac_print_trajectory opac_core)
  add_rostest(test/sim_env.test DEPENDENCIES mujoco_sim opac_print_trajectory)
  add_rostest(test/agent_client.test DEPENDENCIES mujoco_sim opac_agent)
  add_rostest(test/log_lines.test DEPENDENCIES mujoco_sim opac_agent)
  add_rostest(test/launch_config.test DEPENDENCIES mujoco_sim opac_agent opac_train)
  add_rostest(test/policy_node.test DEPENDENCIES mujoco_sim opac_policy opac_train)
endif()
