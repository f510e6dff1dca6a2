<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>foothold_learning</name>
  <version>0.1.0</version>
  <description>Offline learning: recordings to HDF5, SVR and CNN scorers, score maps, report.</description>
  <maintainer email="foothold@example.com">Foothold developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>foothold_msgs</exec_depend>
  <exec_depend>foothold_recorder</exec_depend>
  <exec_depend>foothold_sim</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
