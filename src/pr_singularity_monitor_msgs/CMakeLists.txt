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
project(pr_singularity_monitor_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SingularityStatus.msg"
  "msg/SingularityLimits.msg"
  "msg/GovernorStatus.msg"
  DEPENDENCIES std_msgs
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
