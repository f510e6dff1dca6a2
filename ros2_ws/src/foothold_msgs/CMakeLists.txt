cmake_minimum_required(VERSION 3.8)
project(foothold_msgs)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/FootState.msg"
  "msg/QuadrupedState.msg"
  "msg/SimGrant.msg"
  "msg/SwingTarget.msg"
  "srv/StartRecording.srv"
  "srv/StopRecording.srv"
  "srv/ResetRobot.srv"
  "srv/ScoreFootholds.srv"
  DEPENDENCIES std_msgs geometry_msgs
)

# The PyPI ROS wheels export include paths of the machine they were built on
# (/opt/python/...). On a normal ROS install every path exists and this is a no-op.
include(cmake/drop_missing_include_dirs.cmake)
foothold_drop_missing_include_dirs()

# foothold_msgs_py: a struct-based CDR codec of QuadrupedState for the hot paths.
ament_python_install_package(foothold_msgs_py)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
