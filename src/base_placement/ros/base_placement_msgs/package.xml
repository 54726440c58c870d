<?xml version="1.0"?>
<package format="2">
  <name>base_placement_msgs</name>
  <version>0.1.0</version>
  <description>Messages, services and actions of the base-placement ROS node: stand-point
    planning (Algorithm 1), the pick with fallback (Algorithm 2) and the pickup action a robot
    integrator implements.</description>
  <maintainer email="base-placement@example.org">base-placement</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
