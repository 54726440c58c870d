"""The ROS 1 node (rospy): planning service, pick action, markers. Needs Debian's or catkin's rospy."""
