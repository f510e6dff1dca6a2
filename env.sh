# Source this file (bash or zsh) to use Foothold from this checkout:
#   source env.sh
# It activates .venv, sources the colcon install and selects the project's DDS profile.
# Run `make demo` or `make test` once first: they create .venv and the install.

_foothold_root="$(cd "$(dirname "${BASH_SOURCE[0]:-${(%):-%x}}")" && pwd)"
if [ ! -f "$_foothold_root/ros2_ws/install/setup.bash" ]; then
  echo "Foothold is not set up yet: run 'make test' or 'make setup' in $_foothold_root first." >&2
  return 1 2>/dev/null || exit 1
fi
. "$_foothold_root/.venv/bin/activate"
# The PyPI ROS wheels live in the venv; colcon and ament look them up through these.
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
. "$_foothold_root/ros2_ws/install/setup.bash"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# DDS stays on loopback and shared memory unless FOOTHOLD_DDS_PROFILE names another profile
# (for example one for your robot network); process_supervisor/ros_environment.py decides.
FASTRTPS_DEFAULT_PROFILES_FILE="$(python -m process_supervisor.dds_profile_cli)" || {
  echo "Foothold: no usable Fast DDS profile (see the message above)." >&2
  return 1 2>/dev/null || exit 1
}
export FASTRTPS_DEFAULT_PROFILES_FILE
# Node executables, as `ros2 run <package> <executable>` would find them.
for _foothold_lib in "$_foothold_root"/ros2_ws/install/foothold_*/lib/foothold_*; do
  [ -d "$_foothold_lib" ] && PATH="$_foothold_lib:$PATH"
done
export PATH
unset _foothold_root _foothold_lib
