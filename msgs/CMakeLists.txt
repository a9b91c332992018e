cmake_minimum_required(VERSION 3.8)
project(pacman_msgs)

# Built as a Python wheel (msgs/pyproject.toml): find the ROS 2 packages in the PyPI wheels of the build.
if(SKBUILD)
  include(cmake/pypi_wheels.cmake)
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TaskDescriptor.msg"
  "msg/CommitteeSelection.msg"
  "msg/Observation.msg"
  "msg/Action.msg"
  "msg/EpisodeResult.msg"
  "msg/GrowRequest.msg"
  "srv/SelectTask.srv"
  "srv/Grow.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
