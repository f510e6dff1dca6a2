<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>foothold_bringup</name>
  <version>0.1.0</version>
  <description>The collection graph (simulator, robot supervisor, recorder) in one process.</description>
  <maintainer email="foothold@example.com">Foothold developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Composes the three node packages; none of them depends on this one. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>foothold_sim</exec_depend>
  <exec_depend>foothold_supervisor</exec_depend>
  <exec_depend>foothold_recorder</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
