# Source this: the environment for running GBC from this checkout (venv + ROS + install/).
# `source scripts/env.sh --no-install` skips the workspace overlay (used before building).
_gbc_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_gbc_venv="${GBC_VENV:-$_gbc_root/.venv}"
set +u
if [ -f /opt/ros/jazzy/setup.bash ]; then
  source /opt/ros/jazzy/setup.bash
fi
source "$_gbc_venv/bin/activate"
if [ ! -f /opt/ros/jazzy/setup.bash ]; then
  # The venv is the ROS install prefix when ROS comes from wheels.
  export AMENT_PREFIX_PATH="$_gbc_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$_gbc_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
  export LD_LIBRARY_PATH="$_gbc_venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  # The wheels' bootstrapper (a .pth file) re-executes every Python start with these
  # library folders on LD_LIBRARY_PATH unless told they are there: add them once here.
  for _gbc_libs in "$_gbc_venv"/lib/python3*/site-packages/ros_*.libs; do
    [ -d "$_gbc_libs" ] && LD_LIBRARY_PATH="$_gbc_libs:$LD_LIBRARY_PATH"
  done
  export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
  unset _gbc_libs
fi
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# A Ray head's Ray Client proxy forks a server per client while gRPC threads run; with
# grpcio's fork support on, those children died before they started (ray://HOST:PORT).
export GRPC_ENABLE_FORK_SUPPORT="${GRPC_ENABLE_FORK_SUPPORT:-0}"
if [ "${1:-}" != "--no-install" ] && [ -f "$_gbc_root/install/setup.bash" ]; then
  COLCON_CURRENT_PREFIX="$_gbc_root/install" source "$_gbc_root/install/setup.bash"
fi
set -u 2>/dev/null || true
unset _gbc_root _gbc_venv
