# Injected with -DCMAKE_PROJECT_INCLUDE by tools/build_msgs.sh.
# The ROS 2 PyPI wheels export CMake targets whose INTERFACE_INCLUDE_DIRECTORIES name the
# Python and numpy include folders of the machine that built the wheels (/opt/python/...).
# Once the project's CMakeLists.txt has found its packages, this rewrites those paths on every
# imported target to this venv's folders, so a standard CMakeLists.txt builds unchanged.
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

if(PACMAN_PY_INCLUDE AND PACMAN_NUMPY_INCLUDE)
  cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL pacman_fix_wheel_include_paths)
endif()
