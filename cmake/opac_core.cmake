# The ROS-free core, its headless trainer and its gtests, shared by the
# catkin build (CMakeLists.txt) and the sanitizer build (test/sanitize/),
# so that both build the same files the same way.
#
# Needs Eigen3::Eigen, OPENBLAS_LIBRARY, XSMM_LIBRARY, XSMM_INCLUDE_DIR and
# mujoco::mujoco, yaml-cpp and tinyxml2 found first (opac_find_core_dependencies),
# and OPAC_ROOT set to the repository root.

set(OPAC_CORE_SOURCES
  src/util/random.cpp
  src/util/printable.cpp
  src/util/stop_signals.cpp
  src/util/line_buffered_stdio.cpp
  src/util/settings.cpp
  src/nn/mlp.cpp
  src/nn/avg_l1_norm.cpp
  src/nn/adam.cpp
  src/nn/precision.cpp
  src/nn/gemm_bf16_xsmm.cpp
  src/nn/gemm_bf16_avx512.cpp
  src/nn/update_avx512.cpp
  src/nn/activation_avx512.cpp
  src/learner/actors.cpp
  src/learner/critic_ensemble.cpp
  src/learner/sale.cpp
  src/learner/sale_model.cpp
  src/learner/replay_buffer.cpp
  src/learner/priority_tree.cpp
  src/learner/learner_config.cpp
  src/learner/learner.cpp
  src/learner/update_rule.cpp
  src/learner/learner_state.cpp
  src/learner/gradient_steps_fp32.cpp
  src/learner/gradient_steps_bf16.cpp
  src/learner/policy.cpp
  src/training/trainer_config.cpp
  src/training/evaluation.cpp
  src/training/policy_checkpoints.cpp
  src/training/run_state.cpp
  src/training/run_defaults.cpp
  src/training/checkpoint_description.cpp
  src/training/training_state.cpp
  src/training/trainer.cpp
  src/training/trainer_evaluation.cpp
  src/training/trainer_checkpoints.cpp
  src/training/run_log.cpp
  src/training/progress_line.cpp
  src/training/value_diagnostics.cpp
  src/deployment/policy_controller.cpp
  src/deployment/robustness.cpp
  src/io/durable_file.cpp
  src/io/checkpoint_generations.cpp
  src/io/checkpoint_file.cpp
  src/io/checkpoint_sandbox.cpp
  src/io/random_bytes.cpp
  src/util/blas_threads.cpp
  src/util/state_watchdog.cpp
  src/util/fork_join.cpp
  src/sim/environment.cpp
  src/sim/task_spec.cpp
  src/sim/spec_yaml.cpp
  src/sim/spec_model.cpp
  src/sim/task_terms.cpp
  src/sim/randomization.cpp
  src/sim/observation_history.cpp
  src/sim/perturbed_spec.cpp
  src/sim/mujoco_task.cpp
  src/sim/task_registry.cpp
)

# The core's gtests: each test/<name>.cpp, linked with opac_core and gtest_main.
set(OPAC_CORE_TESTS
  test_random
  test_settings
  test_layers
  test_adam
  test_update_kernels
  test_target_rules
  test_gradients
  test_lap
  test_sale
  test_sale_learner
  test_activation_kernels
  test_replay_buffer
  test_priority_tree
  test_learner
  test_learning
  test_learner_threads
  test_bf16
  test_trainer
  test_policy_checkpoints
  test_trainer_interruptions
  test_training_state
  test_checkpoint_sandbox
  test_checkpoint_files
  test_trainer_stops
  test_stop_signals
  test_checkpoint_kills
  test_full_disk
  test_checkpoint_fuzz
  test_value_diagnostics
  test_tasks
  test_task_specs
  test_randomization
  test_robustness
  test_policy_controller
  test_models
  test_models_3d
  test_opac_train
)

# The task specs' YAML (yaml-cpp) and URDF (tinyxml2) readers.
macro(opac_find_spec_dependencies)
  find_package(yaml-cpp REQUIRED)
  if(NOT YAML_CPP_LIBRARIES)
    set(YAML_CPP_LIBRARIES yaml-cpp)
  endif()
  find_library(TINYXML2_LIBRARY NAMES tinyxml2 REQUIRED)
  find_path(TINYXML2_INCLUDE_DIR tinyxml2.h REQUIRED)
endmacro()

# opac_core: the ROS-free learning and simulation library. Eigen's matrix
# products go to OpenBLAS (EIGEN_USE_BLAS); the definition is PUBLIC because
# every translation unit including Eigen must agree on it.
function(opac_add_core_library)
  opac_find_spec_dependencies()
  list(TRANSFORM OPAC_CORE_SOURCES PREPEND ${OPAC_ROOT}/)
  add_library(opac_core ${OPAC_CORE_SOURCES})
  target_include_directories(opac_core PUBLIC ${OPAC_ROOT}/include)
  target_compile_definitions(opac_core PUBLIC EIGEN_USE_BLAS)
  target_link_libraries(opac_core PUBLIC Eigen3::Eigen ${OPENBLAS_LIBRARY} mujoco::mujoco
                        PRIVATE ${XSMM_LIBRARY} ${YAML_CPP_LIBRARIES} ${TINYXML2_LIBRARY} ${CMAKE_DL_LIBS} rt pthread)
  target_include_directories(opac_core PRIVATE ${YAML_CPP_INCLUDE_DIR} ${TINYXML2_INCLUDE_DIR})
  target_include_directories(opac_core PRIVATE ${XSMM_INCLUDE_DIR})
  # The bf16 kernels of our own use AVX-512 BF16; they only run after the CPU
  # check (bf16::require_support), which lives in a file built without it.
  set_source_files_properties(${OPAC_ROOT}/src/nn/gemm_bf16_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512bf16;-Wno-uninitialized;-Wno-maybe-uninitialized")
  # The fused update passes: AVX-512F, and no fused multiply-adds, so that
  # they round as the Eigen expressions they replace (update_kernels.hpp).
  set_source_files_properties(${OPAC_ROOT}/src/nn/update_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-ffp-contract=off;-Wno-uninitialized;-Wno-maybe-uninitialized")
  # SALE's elementwise passes (activation_kernels.hpp): AVX-512F, after the check.
  set_source_files_properties(${OPAC_ROOT}/src/nn/activation_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-Wno-uninitialized;-Wno-maybe-uninitialized")
  target_compile_definitions(opac_core PRIVATE OPAC_DEFAULT_MODEL_DIR="${OPAC_ROOT}/models"
                             OPAC_DEFAULT_TASK_DIR="${OPAC_ROOT}/config/tasks")
  # The code version is taken at every build, not at configure time, so that
  # a run's config.yaml names the commit its binary was built from.
  set(version_cpp ${CMAKE_CURRENT_BINARY_DIR}/code_version.cpp)
  add_custom_target(opac_code_version
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${OPAC_ROOT} -DOUTPUT=${version_cpp}
            -P ${OPAC_ROOT}/cmake/write_code_version.cmake
    BYPRODUCTS ${version_cpp}
    COMMENT "opac code version")
  target_sources(opac_core PRIVATE ${version_cpp})
  add_dependencies(opac_core opac_code_version)

  # The headless trainer: the trainer loop over the in-process tasks, no ROS.
  add_executable(opac_train ${OPAC_ROOT}/src/tools/opac_train.cpp)
  target_link_libraries(opac_train opac_core)
endfunction()

# What a core test needs beyond opac_core and gtest_main, once its target
# `name` exists.
function(opac_configure_core_test name)
  target_link_libraries(${name} opac_core gtest_main)
  target_include_directories(${name} PRIVATE ${OPAC_ROOT}/test)
  target_compile_definitions(${name} PRIVATE OPAC_TEST_DATA_DIR="${OPAC_ROOT}/test/data")
  if(name MATCHES "^test_models")
    target_link_libraries(${name} mujoco::mujoco)
    target_compile_definitions(${name} PRIVATE OPAC_MODEL_DIR="${OPAC_ROOT}/models")
  elseif(name STREQUAL "test_task_specs")
    target_sources(${name} PRIVATE ${OPAC_ROOT}/test/gym_reference_tasks.cpp)
  elseif(name STREQUAL "test_opac_train")
    target_compile_definitions(${name} PRIVATE OPAC_TRAIN_BINARY="$<TARGET_FILE:opac_train>")
    add_dependencies(${name} opac_train)
  endif()
endfunction()
