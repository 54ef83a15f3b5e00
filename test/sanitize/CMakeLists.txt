# The core and its gtests built with AddressSanitizer and UBSan, in plain
# CMake (no catkin, no ROS): ./opac test --sanitize configures it into
# .ws-sanitize/ and runs every test. The sources and the test list are the
# catkin build's (cmake/opac_core.cmake).
cmake_minimum_required(VERSION 3.16)
project(opac_sanitize LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
get_filename_component(OPAC_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

# Every error stops the test it happens in (no recovery), with a stack that
# names the line.
add_compile_options(-Wall -Wextra -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_link_options(-fsanitize=address,undefined)
add_compile_definitions(OPAC_SANITIZE=1)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_library(OPENBLAS_LIBRARY NAMES openblas REQUIRED)
find_library(XSMM_LIBRARY NAMES xsmm REQUIRED)
find_path(XSMM_INCLUDE_DIR libxsmm.h REQUIRED)
find_package(mujoco REQUIRED)

include(${OPAC_ROOT}/cmake/opac_core.cmake)
opac_add_core_library()

# googletest from source, built with the same flags (Debian's googletest).
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)

foreach(name ${OPAC_CORE_TESTS})
  add_executable(${name} ${OPAC_ROOT}/test/${name}.cpp)
  opac_configure_core_test(${name})
endforeach()
# The list the runner goes through, one name a line.
list(JOIN OPAC_CORE_TESTS "\n" test_lines)
file(WRITE ${CMAKE_BINARY_DIR}/core_tests.txt "${test_lines}\n")
