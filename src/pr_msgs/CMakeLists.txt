# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

cmake_minimum_required(VERSION 3.8)
project(pr_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  # The builders' (pr_4dof) interfaces only, wire-compatible (same type hashes; see
  # docs/rehab-stack.md); this project's own messages are in pr_singularity_monitor_msgs
  "msg/PRArray.msg"
  "msg/PRArrayH.msg"
  "msg/PRBoolH.msg"
  "msg/PRFloatH.msg"
  "msg/PRForceState.msg"
  "msg/PRMat.msg"
  "msg/PRMatH.msg"
  "msg/PRMocap.msg"
  "msg/PROTS.msg"
  "msg/PRState.msg"
  "srv/Trajectory.srv"
  DEPENDENCIES std_msgs builtin_interfaces
)

install(FILES LICENSE DESTINATION share/${PROJECT_NAME})

# Jazzy's ament_lint_common linters (copyright, cppcheck, cpplint, flake8, lint_cmake, pep257,
# uncrustify, xmllint) as a ROS install runs them (colcon.meta builds this package with
# BUILD_TESTING=OFF). The ROS wheels on PyPI have no ament_lint_auto: there the suite runs the
# same linters (test/test_lint.py).
if(BUILD_TESTING)
  find_package(ament_lint_auto QUIET)
  if(ament_lint_auto_FOUND)
    ament_lint_auto_find_test_dependencies()
  else()
    message(STATUS "ament_lint_auto not found: no linter tests here (test/test_lint.py)")
  endif()
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
