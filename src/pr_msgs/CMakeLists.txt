# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.8)
project(pr_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SingularityStatus.msg"
  "msg/SingularityLimits.msg"
  # The builders' (pr_4dof) interfaces, wire-compatible (same type hashes; see docs/rehab-stack.md)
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

ament_export_dependencies(rosidl_default_runtime)
ament_package()
