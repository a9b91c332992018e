#!/usr/bin/env bash
# Build msgs/ (pacman_msgs) with plain CMake against the ROS 2 wheels in a venv, installing into it.
# Usage: tools/build_msgs.sh VENV
# The venv is both the dependency prefix and the install prefix, so nothing is sourced at run time.
set -euo pipefail
venv=$(cd "${1:?usage: build_msgs.sh VENV}" && pwd)
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build/pacman_msgs"
py="$venv/bin/python"
export AMENT_PREFIX_PATH="$venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export PATH="$venv/bin:$PATH"
# The wheels' exported targets name include paths of the machine that built them; the injected
# file points them at this venv's Python and numpy.
py_include=$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
np_include=$("$py" -c 'import numpy; print(numpy.get_include())')
mkdir -p "$build"
cmake -S "$root/msgs" -B "$build" -DCMAKE_INSTALL_PREFIX="$venv" -DBUILD_TESTING=OFF \
  -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE="$py" \
  -DCMAKE_PROJECT_INCLUDE="$root/tools/fix_wheel_targets.cmake" \
  -DPACMAN_PY_INCLUDE="$py_include" -DPACMAN_NUMPY_INCLUDE="$np_include" > "$build/configure.log" 2>&1 \
  || { tail -40 "$build/configure.log" >&2; exit 1; }
cmake --build "$build" -j "$(nproc)" > "$build/build.log" 2>&1 || { tail -60 "$build/build.log" >&2; exit 1; }
cmake --install "$build" > "$build/install.log" 2>&1 || { tail -20 "$build/install.log" >&2; exit 1; }
"$py" -c 'from pacman_msgs.msg import TaskDescriptor, CommitteeSelection, Observation, Action, EpisodeResult' \
  || { echo "pacman_msgs built but does not import" >&2; exit 1; }
echo "pacman_msgs built into $venv"
