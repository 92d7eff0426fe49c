<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pr_singularity_monitor_msgs</name>
  <version>0.1.0</version>
  <description>Message types of pr-singularity-monitor: the Type II singularity indices and stop state of the 3UPS+RPU knee-rehabilitation parallel robot (SingularityStatus) and the limits in force (SingularityLimits).</description>
  <maintainer email="maintainers@pr-singularity-monitor.org">pr-singularity-monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the project's name as a web address, not yet a live site: no public repository or bug
       tracker exists yet; add url type="repository" and type="bugtracker" when they do -->
  <url type="website">https://pr-singularity-monitor.org/</url>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <!-- ament_lint_auto with Jazzy's ament_lint_common set, when CMake finds it (CMakeLists.txt) -->
  <test_depend>ament_lint_auto</test_depend>
  <test_depend>ament_lint_common</test_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
