<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pr_singularity_monitor</name>
  <version>0.1.0</version>
  <description>Type II singularity monitor for the 3UPS+RPU knee-rehabilitation parallel robot: |J_D|, Omega_ij indices, latched stop flag, MCAP replay and calibration tools.</description>
  <maintainer email="maintainers@pr-singularity-monitor.org">pr-singularity-monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the project's name as a web address, not yet a live site: no public repository or bug
       tracker exists yet; add url type="repository" and type="bugtracker" when they do -->
  <url type="website">https://pr-singularity-monitor.org/</url>

  <!-- Every import of the installed code (test_packaging.py checks this list against an AST
       scan of the package). python3-rosbags-pip is a pip-only rosdep key. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>pr_msgs</exec_depend>
  <exec_depend>pr_singularity_monitor_msgs</exec_depend>
  <!-- the compiled core's Python module (imported by name, importlib); colcon builds it first
       and puts it on the path of this package's tests only when it is declared -->
  <exec_depend>pr_singularity_core</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <!-- The suite (the repository's test/) and its linters. mcap-ros2-support is a pip-only key
       and brings the Python mcap package (which has no key of its own). -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-selenium</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <!-- the rest of Jazzy's ament_lint_common set, run on the whole repository (test_lint.py) -->
  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_cpplint</test_depend>
  <test_depend>ament_uncrustify</test_depend>
  <test_depend>ament_cppcheck</test_depend>
  <test_depend>ament_lint_cmake</test_depend>
  <test_depend>ament_xmllint</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <!-- the suite runs its program (test_core_cpp.py): the example consumer of the C++ core -->
  <test_depend>pr_singularity_core_example</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
