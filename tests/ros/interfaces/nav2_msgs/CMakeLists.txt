# The nav2_msgs interfaces the tests, the simulated stack and Nav2's BasicNavigator (nav2_simple_commander, which imports
# all of these) use, built from their official definitions (see SOURCES.md). The simulated stack needs only the
# planner's and navigator's; the rest, for BasicNavigator's test, is built with -DTQL_BASIC_NAVIGATOR=ON
# (launch_scripts/setup_interfaces.sh --all, as test.sh runs it): they take most of the build's time.
cmake_minimum_required(VERSION 3.16)
project(nav2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
include("${CMAKE_CURRENT_SOURCE_DIR}/../python_only.cmake")
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(action_msgs REQUIRED)
find_package(std_msgs REQUIRED)
option(TQL_BASIC_NAVIGATOR "also the interfaces nav2_simple_commander imports" OFF)
set(interfaces
  "msg/Costmap.msg"
  "msg/CostmapMetaData.msg"
  "srv/ClearEntireCostmap.srv"
  "srv/IsPathValid.srv"
  "action/ComputePathThroughPoses.action"
  "action/ComputePathToPose.action"
  "action/NavigateToPose.action"
)
set(dependencies builtin_interfaces geometry_msgs nav_msgs action_msgs std_msgs)
if(TQL_BASIC_NAVIGATOR)
  find_package(geographic_msgs REQUIRED)
  list(APPEND interfaces
    "msg/Route.msg"
    "msg/RouteEdge.msg"
    "msg/RouteNode.msg"
    "msg/WaypointStatus.msg"
    "srv/ClearCostmapAroundRobot.srv"
    "srv/ClearCostmapExceptRegion.srv"
    "srv/GetCostmap.srv"
    "srv/LoadMap.srv"
    "srv/ManageLifecycleNodes.srv"
    "action/AssistedTeleop.action"
    "action/BackUp.action"
    "action/ComputeAndTrackRoute.action"
    "action/ComputeRoute.action"
    "action/DockRobot.action"
    "action/DriveOnHeading.action"
    "action/FollowGPSWaypoints.action"
    "action/FollowPath.action"
    "action/FollowWaypoints.action"
    "action/NavigateThroughPoses.action"
    "action/SmoothPath.action"
    "action/Spin.action"
    "action/UndockRobot.action"
  )
  list(APPEND dependencies geographic_msgs)
endif()
rosidl_generate_interfaces(${PROJECT_NAME}
  ${interfaces}
  DEPENDENCIES ${dependencies}
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
