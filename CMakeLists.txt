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
  rosgraph_msgs tf2 tf2_ros message_generation)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_library(OPENBLAS_LIBRARY NAMES openblas REQUIRED)
find_package(mujoco REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES opac_core
  CATKIN_DEPENDS roscpp std_msgs std_srvs sensor_msgs geometry_msgs visualization_msgs
                 rosgraph_msgs tf2 tf2_ros message_runtime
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
  src/rl/actors.cpp
  src/rl/critic_ensemble.cpp
  src/rl/replay_buffer.cpp
  src/rl/learner_config.cpp
  src/rl/learner.cpp
  src/util/blas_threads.cpp
  src/util/fork_join.cpp
  src/sim/mujoco_task.cpp
  src/sim/tasks.cpp
  src/sim/task_registry.cpp
)
target_include_directories(opac_core PUBLIC include)
target_compile_definitions(opac_core PUBLIC EIGEN_USE_BLAS)
target_link_libraries(opac_core PUBLIC Eigen3::Eigen ${OPENBLAS_LIBRARY} mujoco::mujoco)
target_compile_definitions(opac_core PRIVATE OPAC_DEFAULT_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")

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

install(TARGETS opac_core opac_bench_learner opac_compare_models
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/opac/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config models DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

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
endif()
