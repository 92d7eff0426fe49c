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

# Python bindings, installed where colcon's setup puts Python modules on PYTHONPATH.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT pybind11_DIR)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -m pybind11 --cmakedir
    OUTPUT_VARIABLE _pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "pybind11 not found for ${Python3_EXECUTABLE}: install the pinned "
      "wheel (make setup) or pass -Dpybind11_DIR=$(python -m pybind11 --cmakedir)")
  endif()
  set(pybind11_DIR "${_pybind11_dir}")
endif()
find_package(pybind11 CONFIG REQUIRED)
find_package(ament_cmake_python REQUIRED)
_ament_cmake_python_get_python_install_dir()

pybind11_add_module(${PROJECT_NAME}_python MODULE src/bindings.cpp)
set_target_properties(${PROJECT_NAME}_python PROPERTIES OUTPUT_NAME ${PROJECT_NAME})
find_package(Threads REQUIRED)
target_link_libraries(${PROJECT_NAME}_python PRIVATE ${PROJECT_NAME} Threads::Threads)
target_compile_options(${PROJECT_NAME}_python PRIVATE ${PSC_STRICT_FP})
install(TARGETS ${PROJECT_NAME}_python LIBRARY DESTINATION "${PYTHON_INSTALL_DIR}")

ament_package()
