# The nav2_msgs interfaces the tests and the simulated stack use, built from its official definition (see SOURCES.md).
cmake_minimum_required(VERSION 3.16)
project(nav2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(action_msgs REQUIRED)
find_package(std_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "action/ComputePathThroughPoses.action"
  "action/ComputePathToPose.action"
  "action/NavigateToPose.action"
  "srv/ClearEntireCostmap.srv"
  "srv/IsPathValid.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs nav_msgs action_msgs std_msgs
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
