# The nav2_msgs interfaces the tests, the simulated stack and Nav2's BasicNavigator (nav2_simple_commander, which imports
# all of these) use, built from their official definitions (see SOURCES.md).
cmake_minimum_required(VERSION 3.16)
project(nav2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(action_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geographic_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Costmap.msg"
  "msg/CostmapMetaData.msg"
  "msg/Route.msg"
  "msg/RouteEdge.msg"
  "msg/RouteNode.msg"
  "msg/WaypointStatus.msg"
  "srv/ClearCostmapAroundRobot.srv"
  "srv/ClearCostmapExceptRegion.srv"
  "srv/ClearEntireCostmap.srv"
  "srv/GetCostmap.srv"
  "srv/IsPathValid.srv"
  "srv/LoadMap.srv"
  "srv/ManageLifecycleNodes.srv"
  "action/AssistedTeleop.action"
  "action/BackUp.action"
  "action/ComputeAndTrackRoute.action"
  "action/ComputePathThroughPoses.action"
  "action/ComputePathToPose.action"
  "action/ComputeRoute.action"
  "action/DockRobot.action"
  "action/DriveOnHeading.action"
  "action/FollowGPSWaypoints.action"
  "action/FollowPath.action"
  "action/FollowWaypoints.action"
  "action/NavigateThroughPoses.action"
  "action/NavigateToPose.action"
  "action/SmoothPath.action"
  "action/Spin.action"
  "action/UndockRobot.action"
  DEPENDENCIES builtin_interfaces geometry_msgs nav_msgs action_msgs std_msgs geographic_msgs
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
