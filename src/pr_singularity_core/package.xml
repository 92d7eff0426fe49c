<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pr_singularity_core</name>
  <version>0.1.0</version>
  <description>Per-sample math of the 3UPS+RPU Type II singularity monitor as a header-only C++17 library (pose conversion, inverse kinematics, closed-form |J_D| and Omega_ij indices, branch tracking, escape direction, approach slopes) with Python bindings.</description>
  <maintainer email="maintainers@pr-singularity-monitor.org">pr-singularity-monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>ament_cmake_python</buildtool_depend>

  <!-- the Python bindings: pybind11 (ROS's vendor package; here the pinned wheel) and the
       interpreter's C headers (Python.h) -->
  <build_depend>pybind11_vendor</build_depend>
  <build_depend>python3-dev</build_depend>

  <!-- ament_lint_auto with Jazzy's ament_lint_common set, when CMake finds it (CMakeLists.txt) -->
  <test_depend>ament_lint_auto</test_depend>
  <test_depend>ament_lint_common</test_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
