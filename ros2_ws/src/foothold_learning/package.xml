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
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>foothold_sim</exec_depend>
  <exec_depend>foothold_supervisor</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- Third-party Python: rosdep keys of ros/rosdistro rosdep/python.yaml. -->
  <exec_depend>python3-h5py</exec_depend>
  <exec_depend>python3-joblib</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- pip: torch and torchvision, latest; README: the pinned CPU build instead. -->
  <exec_depend>python3-pytorch-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
