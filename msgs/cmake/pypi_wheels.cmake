# Included by CMakeLists.txt only when scikit-build-core drives the build (pip install ./msgs, pip wheel ./msgs):
# the ROS 2 packages then come from PyPI wheels in the Python environment of the build, not from a sourced
# workspace. A colcon build never reads this file.

# The prefix the wheels installed into (their share/, lib/, include/ sit beside lib/python3.x/site-packages):
# in an isolated build that is pip's build environment, else the venv.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c [=[
from importlib.metadata import distribution
import numpy, sysconfig
dist = distribution("ros-ament-cmake-core")
config = next(f for f in dist.files if str(f).endswith("ament_cmake_core/cmake/ament_cmake_coreConfig.cmake"))
print(dist.locate_file(config).resolve().parents[3], sysconfig.get_paths()["include"], numpy.get_include(), sep=";")
]=]
  OUTPUT_VARIABLE _pacman_paths OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _pacman_result)
if(NOT _pacman_result EQUAL 0)
  message(FATAL_ERROR "pacman_msgs: the ROS 2 build wheels are not in ${Python_EXECUTABLE}'s environment "
    "(msgs/pyproject.toml's build-system.requires lists them)")
endif()
list(GET _pacman_paths 0 PACMAN_ROS_PREFIX)
list(GET _pacman_paths 1 PACMAN_PY_INCLUDE)
list(GET _pacman_paths 2 PACMAN_NUMPY_INCLUDE)
list(PREPEND CMAKE_PREFIX_PATH "${PACMAN_ROS_PREFIX}")
set(ENV{AMENT_PREFIX_PATH} "${PACMAN_ROS_PREFIX}")
set(Python3_EXECUTABLE "${Python_EXECUTABLE}")
set(BUILD_TESTING OFF)
message(STATUS "pacman_msgs: ROS 2 wheels at ${PACMAN_ROS_PREFIX}")

# The wheels' exported CMake targets name the Python and numpy include folders of the machine that built them
# (/opt/python/...). Once CMakeLists.txt has found its packages, point those paths on every imported target at
# this build's own folders, so the standard CMakeLists.txt builds unchanged.
function(pacman_fix_wheel_include_paths)
  get_property(targets DIRECTORY "${CMAKE_SOURCE_DIR}" PROPERTY IMPORTED_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT dirs)
      continue()
    endif()
    set(fixed "")
    foreach(dir IN LISTS dirs)
      if(dir MATCHES "^/opt/python/[^/]+/include/python")
        set(dir "${PACMAN_PY_INCLUDE}")
      elseif(dir MATCHES "^/opt/python/.*/numpy/(_core|core)/include$")
        set(dir "${PACMAN_NUMPY_INCLUDE}")
      endif()
      list(APPEND fixed "${dir}")
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${fixed}")
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL pacman_fix_wheel_include_paths)
