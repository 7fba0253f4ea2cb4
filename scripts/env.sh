# Source this (bash): `source scripts/env.sh`. It gives the shell what a ROS 2 user expects after
# sourcing a workspace: the project venv activated (ROS 2 Jazzy from PyPI, python, colcon, eneat)
# and install/setup.bash sourced (eneat_ros and eneat_interfaces on AMENT_PREFIX_PATH, PYTHONPATH,
# LD_LIBRARY_PATH). Run `bash scripts/setup.sh` first. Details: shared/notes/ros-jazzy-from-pypi.md.

_eneat_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -x "$_eneat_root/.venv/bin/python" ] || [ ! -f "$_eneat_root/install/setup.bash" ]; then
    echo "scripts/env.sh: run 'bash scripts/setup.sh' first" >&2
    unset _eneat_root
    return 1
fi

# rclpy.init fails with 'Failed to get logging directory' when HOME is unset (pitfall 6).
if [ -z "${HOME:-}" ] && [ -z "${ROS_LOG_DIR:-}" ]; then
    export ROS_LOG_DIR="$_eneat_root/log/ros"
fi

source "$_eneat_root/.venv/bin/activate"

# The venv is a ROS prefix: put it on AMENT_PREFIX_PATH before sourcing, or install/setup.bash
# drops it (pitfall 4).
case ":${AMENT_PREFIX_PATH:-}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac

# colcon's setup.bash reads unset variables: under `set -u` it fails (pitfall 5). Turn -u off
# around it and restore the caller's setting.
case $- in
    *u*) set +u; source "$_eneat_root/install/setup.bash"; set -u ;;
    *) source "$_eneat_root/install/setup.bash" ;;
esac
unset _eneat_root
