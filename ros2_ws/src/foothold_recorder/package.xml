<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>foothold_recorder</name>
  <version>0.1.0</version>
  <description>Recorder node (JSON + MCAP per run) and MCAP bag player.</description>
  <maintainer email="foothold@example.com">Foothold developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>foothold_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- mcap (the bag writer) has no rosdep key: the README installs it with pip. -->
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <!-- the terrain reader, for the /terrain cloud of the viewer topics (upstream: allowed) -->
  <exec_depend>foothold_sim</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
