# tf2_msgs/TFMessage as upstream (geometry2) defines it: /tf and /tf_static carry it. Only the
# message the node needs; the PyPI wheels do not publish tf2_msgs.
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME} "msg/TFMessage.msg" DEPENDENCIES geometry_msgs)

include(${BASE_PLACEMENT_CMAKE_DIR}/wheel_targets.cmake)
base_placement_point_wheel_targets_here()
ament_export_dependencies(rosidl_default_runtime)
ament_package()
