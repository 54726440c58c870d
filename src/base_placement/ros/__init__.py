"""ROS adapters: message conversions, bags without ROS (``rosbags``), and a ROS 1 node.

Nothing here is imported by the core. :mod:`base_placement.ros.convert`, :mod:`.tf` and
:mod:`.bag` need no ROS installation (they work on duck-typed message objects: rospy messages
and ``rosbags``' deserialised messages alike); :mod:`base_placement.ros.ros1` needs ``rospy``.
"""
