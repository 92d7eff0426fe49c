<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pr_singularity_core_example</name>
  <version>0.1.0</version>
  <description>Example CMake consumer of pr_singularity_core: the indices of a short trajectory from the installed headers, as a C++ node would compute them.</description>
  <maintainer email="maintainers@pr-singularity-monitor.org">pr-singularity-monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <depend>pr_singularity_core</depend>

  <!-- ament_lint_auto with Jazzy's ament_lint_common set, when CMake finds it (CMakeLists.txt) -->
  <test_depend>ament_lint_auto</test_depend>
  <test_depend>ament_lint_common</test_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
