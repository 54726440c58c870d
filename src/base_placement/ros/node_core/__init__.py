"""The planner node's logic, written once for both ROS versions (imports neither rospy nor rclpy).

:mod:`.parameters` (the parameter table), :mod:`.planning` (request -> plan -> reply),
:mod:`.pick` (Algorithm 2 over a navigation and a pickup action client) and :mod:`.markers`
(the plan's RViz markers, built through a message factory). The ROS 1 node
(:mod:`base_placement.ros.ros1.node`) and the ROS 2 node (:mod:`base_placement.ros.ros2.node`) are
adapters: they subscribe, serve, publish and turn these plain results into their messages.
"""
