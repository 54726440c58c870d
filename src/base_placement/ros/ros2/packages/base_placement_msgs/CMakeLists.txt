# Our interfaces for ROS 2 (the .msg/.srv/.action files are the ROS 1 package's, copied beside
# this file when the build tree is staged: one definition for both ROS versions).
cmake_minimum_required(VERSION 3.8)
project(base_placement_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PlacementTry.msg"
  "srv/PlanStandPoints.srv"
  "action/PickObject.action"
  "action/Pickup.action"
  DEPENDENCIES geometry_msgs action_msgs)

include(${BASE_PLACEMENT_CMAKE_DIR}/wheel_targets.cmake)
base_placement_point_wheel_targets_here()
ament_export_dependencies(rosidl_default_runtime)
ament_package()
