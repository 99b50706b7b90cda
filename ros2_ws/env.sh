# shellcheck shell=bash
# Environment of the msl workspace. Source it: `. ros2_ws/env.sh`.
#
# - Puts the workspace's virtual environment (ROS 2 Jazzy wheels from PyPI)
#   first on PATH and sets the library path the wheels need. Setting it here
#   (and _ROS_WHEELS_BOOTSTRAP_COMPLETE) stops the wheels' bootstrapper from
#   re-executing the interpreter on `import rclpy`, which would otherwise
#   restart whatever process imported it (pytest included).
# - Sources the colcon install space when it exists.
# - Keeps all DDS traffic on loopback (project rule, no exceptions).
MSL_WS="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
MSL_ROOT="$(dirname "$MSL_WS")"
MSL_VENV="$MSL_WS/venv"
export MSL_WS MSL_ROOT MSL_VENV

export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-0}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DISTRO=jazzy
export PYTHONUNBUFFERED=1

if [ -d "$MSL_VENV" ]; then
  export VIRTUAL_ENV="$MSL_VENV"
  case ":$PATH:" in *":$MSL_VENV/bin:"*) ;; *) PATH="$MSL_VENV/bin:$PATH" ;; esac
  _msl_site="$MSL_VENV/lib/python3.11/site-packages"
  _msl_ld="$MSL_VENV/lib"
  for _d in "$_msl_site"/ros_*.libs; do
    [ -d "$_d" ] && _msl_ld="$_msl_ld:$_d"
  done
  case ":${LD_LIBRARY_PATH:-}:" in
    *":$MSL_VENV/lib:"*) ;;
    *) LD_LIBRARY_PATH="$_msl_ld${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ;;
  esac
  export LD_LIBRARY_PATH PATH
  export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
  # The venv root is an ament prefix (share/<pkg>, lib/, ament_index).
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":$MSL_VENV:"*) ;;
    *) export AMENT_PREFIX_PATH="$MSL_VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
  esac
  case ":${CMAKE_PREFIX_PATH:-}:" in
    *":$MSL_VENV:"*) ;;
    *) export CMAKE_PREFIX_PATH="$MSL_VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;;
  esac
  unset _msl_site _msl_ld _d
fi

if [ -f "$MSL_WS/install/local_setup.bash" ] && [ -n "${BASH_VERSION:-}" ]; then
  # colcon's script sets AMENT_PREFIX_PATH, PYTHONPATH and PATH for our packages.
  # colcon's scripts read unset variables: relax `set -u` while sourcing.
  case $- in *u*) _msl_u=1; set +u ;; *) _msl_u=0 ;; esac
  # shellcheck disable=SC1091
  . "$MSL_WS/install/local_setup.bash"
  [ "$_msl_u" = 1 ] && set -u
  unset _msl_u
fi
