"""The ROS 2 (Jazzy) node (rclpy) over Nav2, its overlay prefix and the interface build."""
