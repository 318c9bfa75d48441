<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>geographic_msgs</name>
  <version>0.1.0</version>
  <description>Subset of geographic_msgs (geographic_info, ROS 2): GeoPoint and GeoPose, which nav2_msgs' FollowGPSWaypoints uses, for the tests</description>
  <maintainer email="maintainers@tql-planner.invalid">tql_planner maintainers</maintainer>
  <license>BSD</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
