# nav2_msgs/action/NavigateToPose as Nav2 (Jazzy) defines it, so the node talks to a real
# bt_navigator. Only the action the node needs; the PyPI wheels do not publish nav2_msgs.
cmake_minimum_required(VERSION 3.8)
project(nav2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME} "action/NavigateToPose.action"
  DEPENDENCIES builtin_interfaces geometry_msgs action_msgs)

include(${BASE_PLACEMENT_CMAKE_DIR}/wheel_targets.cmake)
base_placement_point_wheel_targets_here()
ament_export_dependencies(rosidl_default_runtime)
ament_package()
