<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>foothold_supervisor</name>
  <version>0.1.0</version>
  <description>Robot supervisor node: places, commands and resets runs, calls the recorder.</description>
  <maintainer email="foothold@example.com">Foothold developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>foothold_msgs</exec_depend>
  <!-- foothold_sim.terrain.load_terrain: the one terrain loader (docs/architecture.md) -->
  <exec_depend>foothold_sim</exec_depend>
  <!-- collection_graph runs the simulator, this node and the recorder in one process. -->
  <exec_depend>foothold_recorder</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>rosgraph_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
