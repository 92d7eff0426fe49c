<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pr_msgs</name>
  <version>0.1.0</version>
  <description>Message types of pr-singularity-monitor (Type II singularity indices and stop state of the 3UPS+RPU knee-rehabilitation parallel robot), and the robot builders' pr_4dof interfaces, wire-compatible, so that one pr_msgs serves both stacks.</description>
  <maintainer email="maintainers@pr-singularity-monitor.org">pr-singularity-monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <url type="website">https://pr-singularity-monitor.org/</url>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>
  <depend>builtin_interfaces</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
