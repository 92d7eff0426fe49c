# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.16)
project(pr_singularity_core_example CXX)

# A C++ consumer of pr_singularity_core as a builders' node would use it: find_package, link the
# exported target, include one header.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(ament_cmake REQUIRED)
find_package(pr_singularity_core REQUIRED)

add_executable(singularity_example src/example.cpp)
target_link_libraries(singularity_example PRIVATE pr_singularity_core::pr_singularity_core)
install(TARGETS singularity_example DESTINATION lib/${PROJECT_NAME})

ament_package()
