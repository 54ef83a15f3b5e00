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
  rosgraph_msgs tf2 tf2_ros tf2_msgs message_generation)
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

add_message_files(FILES Observation.msg Status.msg)
add_service_files(FILES Reset.srv GetTaskInfo.srv Train.srv Evaluate.srv SaveCheckpoint.srv LoadCheckpoint.srv)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES opac_core opac_ros
  CATKIN_DEPENDS roscpp std_msgs std_srvs sensor_msgs geometry_msgs visualization_msgs
                 rosgraph_msgs tf2 tf2_ros tf2_msgs message_runtime
)

# ---------------------------------------------------------------------------
# opac_core: the ROS-free learning (and, later, simulation) library.
# Eigen's matrix products go to OpenBLAS (EIGEN_USE_BLAS); the definition is
# PUBLIC because every translation unit including Eigen must agree on it.
# ---------------------------------------------------------------------------
add_library(opac_core
  src/util/random.cpp
  src/nn/mlp.cpp
  src/nn/adam.cpp
  src/nn/precision.cpp
  src/nn/gemm_bf16_xsmm.cpp
  src/nn/gemm_bf16_avx512.cpp
  src/rl/actors.cpp
  src/rl/critic_ensemble.cpp
  src/rl/replay_buffer.cpp
  src/rl/learner_config.cpp
  src/rl/learner.cpp
  src/rl/policy.cpp
  src/rl/trainer.cpp
  src/rl/progress_line.cpp
  src/rl/value_diagnostics.cpp
  src/io/checkpoint_file.cpp
  src/io/checkpoint_sandbox.cpp
  src/util/printable.cpp
  src/util/blas_threads.cpp
  src/util/fork_join.cpp
  src/sim/mujoco_task.cpp
  src/sim/tasks.cpp
  src/sim/task_registry.cpp
)
target_include_directories(opac_core PUBLIC include)
target_compile_definitions(opac_core PUBLIC EIGEN_USE_BLAS)
target_link_libraries(opac_core PUBLIC Eigen3::Eigen ${OPENBLAS_LIBRARY} mujoco::mujoco
                      PRIVATE ${XSMM_LIBRARY} ${CMAKE_DL_LIBS} rt pthread)
target_include_directories(opac_core PRIVATE ${XSMM_INCLUDE_DIR})
# The bf16 kernels of our own use AVX-512 BF16; they only run after the CPU
# check (bf16::require_support), which lives in a file built without it.
set_source_files_properties(src/nn/gemm_bf16_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512bf16;-Wno-maybe-uninitialized")
target_compile_definitions(opac_core PRIVATE
  OPAC_DEFAULT_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")
# The code version is taken at every build, not at configure time, so that a
# run's config.yaml names the commit its binary was built from.
set(OPAC_CODE_VERSION_CPP ${CMAKE_CURRENT_BINARY_DIR}/code_version.cpp)
add_custom_target(opac_code_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DOUTPUT=${OPAC_CODE_VERSION_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/write_code_version.cmake
  BYPRODUCTS ${OPAC_CODE_VERSION_CPP}
  COMMENT "opac code version")
target_sources(opac_core PRIVATE ${OPAC_CODE_VERSION_CPP})
add_dependencies(opac_core opac_code_version)

# ---------------------------------------------------------------------------
# opac_ros: the nodes' plumbing (messages, topics, services, parameters) over
# the core. No learning or physics logic lives here.
# ---------------------------------------------------------------------------
add_library(opac_ros
  src/ros/scene_messages.cpp
  src/ros/mujoco_sim_node.cpp
  src/ros/ros_environment.cpp
  src/ros/config_params.cpp
  src/ros/agent_node.cpp
)
target_include_directories(opac_ros PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(opac_ros PUBLIC opac_core ${catkin_LIBRARIES})
add_dependencies(opac_ros ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})

# The same two nodes as nodelets (nodelet_plugins.xml): a plugin library.
add_library(opac_nodelets SHARED
  src/ros/mujoco_sim_nodelet.cpp
  src/ros/agent_nodelet.cpp
)
target_include_directories(opac_nodelets PRIVATE ${nodelet_INCLUDE_DIRS}
  ${PLUGINLIB_INCLUDE_DIR} ${CLASS_LOADER_INCLUDE_DIR} ${RCPPUTILS_INCLUDE_DIR} ${RCUTILS_INCLUDE_DIR})
target_link_libraries(opac_nodelets opac_ros ${nodelet_LIBRARIES} ${CLASS_LOADER_LIBRARY})

add_executable(mujoco_sim src/ros/mujoco_sim_main.cpp)
target_link_libraries(mujoco_sim opac_ros)
add_executable(opac_agent src/ros/opac_agent_main.cpp)
target_link_libraries(opac_agent opac_ros)

# The headless trainer: the trainer loop over the in-process tasks, no ROS.
add_executable(opac_train src/tools/opac_train.cpp)
target_link_libraries(opac_train opac_core)

# ---------------------------------------------------------------------------
# Developer tool: compares one of our models with a reference MJCF file
# (masses, inertias, joints, actuators, and trajectories under one control
# sequence), see README "Checking the models against the reference".
# ---------------------------------------------------------------------------
add_executable(opac_compare_models src/tools/compare_models.cpp)
target_link_libraries(opac_compare_models mujoco::mujoco)

# ---------------------------------------------------------------------------
# Benchmarks (not tests): ./opac bench ...
# ---------------------------------------------------------------------------
add_executable(opac_bench_learner bench/bench_learner.cpp)
target_link_libraries(opac_bench_learner opac_core)
add_executable(opac_bench_env bench/bench_env.cpp)
target_link_libraries(opac_bench_env opac_core)
add_executable(opac_bench_ros bench/bench_ros.cpp)
target_include_directories(opac_bench_ros PRIVATE ${nodelet_INCLUDE_DIRS})
target_link_libraries(opac_bench_ros opac_ros ${nodelet_LIBRARIES})
add_dependencies(opac_bench_ros opac_nodelets)  # the plugin it loads

install(TARGETS opac_core opac_ros opac_nodelets mujoco_sim opac_agent opac_train opac_bench_learner opac_bench_env opac_bench_ros opac_compare_models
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
  set(OPAC_CORE_TESTS
    test_random
    test_layers
    test_adam
    test_target_rules
    test_gradients
    test_replay_buffer
    test_learner
    test_learning
    test_learner_threads
    test_bf16
    test_trainer
    test_value_diagnostics
    test_checkpoint_sandbox
    test_trainer_interruptions
    test_tasks
  )
  foreach(name ${OPAC_CORE_TESTS})
    catkin_add_gtest(${name} test/${name}.cpp)
    target_link_libraries(${name} opac_core gtest_main)
  endforeach()
  foreach(name test_models test_models_3d)
    catkin_add_gtest(${name} test/${name}.cpp)
    target_link_libraries(${name} opac_core gtest_main mujoco::mujoco)
    target_compile_definitions(${name} PRIVATE OPAC_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")
  endforeach()

  # Python: the results summariser and the multi-run driver.
  catkin_add_nosetests(test/test_plot_results.py)
  catkin_add_nosetests(test/test_run_experiments.py)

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
endif()
