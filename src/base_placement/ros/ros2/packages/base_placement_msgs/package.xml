<?xml version="1.0"?>
<package format="3">
  <name>base_placement_msgs</name>
  <version>0.1.0</version>
  <description>Messages, services and actions of the base-placement ROS 2 node: stand-point
    planning (Algorithm 1), the pick with fallback (Algorithm 2) and the pickup action a robot
    integrator implements.</description>
  <maintainer email="base-placement@example.org">base-placement</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <depend>action_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
