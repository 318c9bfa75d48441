# The bond interfaces a lifecycle manager and its servers exchange, built from the official definitions (see SOURCES.md).
cmake_minimum_required(VERSION 3.16)
project(bond)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
include("${CMAKE_CURRENT_SOURCE_DIR}/../python_only.cmake")
find_package(std_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Constants.msg"
  "msg/Status.msg"
  DEPENDENCIES std_msgs
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
