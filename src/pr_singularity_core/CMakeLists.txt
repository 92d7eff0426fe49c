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

cmake_minimum_required(VERSION 3.16)
project(pr_singularity_core CXX)

# The per-sample math of the singularity monitor: a header-only C++17 library (standard library
# only), its Python bindings (pybind11, from the project's pinned wheel), a self-test binary.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(ament_cmake REQUIRED)

add_library(${PROJECT_NAME} INTERFACE)
add_library(${PROJECT_NAME}::${PROJECT_NAME} ALIAS ${PROJECT_NAME})
target_include_directories(${PROJECT_NAME} INTERFACE
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
  "$<INSTALL_INTERFACE:include/${PROJECT_NAME}>")
target_compile_features(${PROJECT_NAME} INTERFACE cxx_std_17)

install(DIRECTORY include/ DESTINATION include/${PROJECT_NAME})
install(TARGETS ${PROJECT_NAME} EXPORT export_${PROJECT_NAME})
ament_export_targets(export_${PROJECT_NAME})
ament_export_include_directories("include/${PROJECT_NAME}")

# No fused multiply-add: the same rounding as the Python reference (CPython never fuses), so
# that the equivalence test can hold both to 1e-12.
set(PSC_STRICT_FP "$<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-ffp-contract=off;-fno-math-errno>")

# Self-test (independent checks: adjugate identity, finite differences, round trips), installed
# so that the Python suite runs it; also registered with CTest.
add_executable(core_selftest test/selftest.cpp)
target_link_libraries(core_selftest PRIVATE ${PROJECT_NAME})
target_compile_options(core_selftest PRIVATE ${PSC_STRICT_FP})
install(TARGETS core_selftest DESTINATION lib/${PROJECT_NAME})
if(BUILD_TESTING)
  enable_testing()
  add_test(NAME core_selftest COMMAND core_selftest)
endif()

# Python bindings, installed where colcon's setup puts Python modules on PYTHONPATH. pybind11
# through its CMake config first (ROS's pybind11_vendor, Debian's pybind11-dev, a prefix on
# CMAKE_PREFIX_PATH or -Dpybind11_DIR=...), else the pip wheel of this interpreter
# (python -m pybind11 --cmakedir: the pinned wheel that make setup installs in the venv).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11_vendor QUIET)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -m pybind11 --cmakedir
    OUTPUT_VARIABLE _pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "pybind11 not found: no CMake config (pybind11_vendor, pybind11-dev, "
      "-Dpybind11_DIR=...) and no pybind11 module for ${Python3_EXECUTABLE} (make setup "
      "installs the pinned wheel)")
  endif()
  find_package(pybind11 CONFIG REQUIRED PATHS "${_pybind11_dir}" NO_DEFAULT_PATH)
endif()
message(STATUS "pybind11 ${pybind11_VERSION}: ${pybind11_DIR}")
find_package(ament_cmake_python REQUIRED)
_ament_cmake_python_get_python_install_dir()

pybind11_add_module(${PROJECT_NAME}_python MODULE src/bindings.cpp)
set_target_properties(${PROJECT_NAME}_python PROPERTIES OUTPUT_NAME ${PROJECT_NAME})
find_package(Threads REQUIRED)
target_link_libraries(${PROJECT_NAME}_python PRIVATE ${PROJECT_NAME} Threads::Threads)
target_compile_options(${PROJECT_NAME}_python PRIVATE ${PSC_STRICT_FP})
install(TARGETS ${PROJECT_NAME}_python LIBRARY DESTINATION "${PYTHON_INSTALL_DIR}")

install(FILES LICENSE DESTINATION share/${PROJECT_NAME})

# Jazzy's ament_lint_common linters (copyright, cppcheck, cpplint, flake8, lint_cmake, pep257,
# uncrustify, xmllint) as a ROS install runs them. The ROS wheels on PyPI have no
# ament_lint_auto: there the suite runs the same linters (test/test_lint.py).
if(BUILD_TESTING)
  find_package(ament_lint_auto QUIET)
  if(ament_lint_auto_FOUND)
    ament_lint_auto_find_test_dependencies()
  else()
    message(STATUS "ament_lint_auto not found: no linter tests here (test/test_lint.py)")
  endif()
endif()

ament_package()
