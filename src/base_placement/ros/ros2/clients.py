"""The ROS 2 node's action clients for one pick: Nav2's ``navigate_to_pose`` and the robot's
pickup, behind :mod:`base_placement.ros.node_core.pick`'s client protocols, and the pick's
feedback."""

from __future__ import annotations

import threading

import numpy as np

from base_placement.core.pose import Pose2D
from base_placement.ros.node_core.pick import PickFeedback


class RclpyGoal:
    """A goal sent with an rclpy ``ActionClient`` (:class:`~base_placement.ros.node_core.pick.GoalHandle`)."""

    def __init__(self, client, goal) -> None:
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._handle = None
        self._cancel = False
        self._status: int | None = None
        self._result = None
        client.send_goal_async(goal).add_done_callback(self._on_response)

    def _on_response(self, future) -> None:
        handle = future.result()
        if handle is None or not handle.accepted:
            self._done.set()  # rejected: finished, not succeeded
            return
        with self._lock:
            self._handle = handle
            cancel = self._cancel
        handle.get_result_async().add_done_callback(self._on_result)
        if cancel:
            handle.cancel_goal_async()

    def _on_result(self, future) -> None:
        response = future.result()
        if response is not None:
            self._status, self._result = response.status, response.result
        self._done.set()

    def wait(self, timeout: float) -> bool:
        return self._done.wait(timeout)

    def succeeded(self) -> bool:
        from action_msgs.msg import GoalStatus

        return self._status == GoalStatus.STATUS_SUCCEEDED

    def result(self):
        return self._result

    def cancel(self) -> None:
        with self._lock:
            self._cancel = True
            handle = self._handle
        if handle is not None:
            handle.cancel_goal_async()


class RclpyClients:
    """Nav2's navigate_to_pose, our pickup action and the pick's feedback for one pick
    (:class:`~base_placement.ros.node_core.pick.PickClients`)."""

    def __init__(self, node, goal_handle) -> None:
        """``node``: the ROS 2 node's :class:`~base_placement.ros.ros2.node.PlannerNode`
        (its action clients, settings, factory and planner); ``goal_handle`` the pick's."""
        self.node, self.goal_handle = node, goal_handle

    def wait_for_servers(self, timeout: float) -> str | None:
        n = self.node
        for client, name in ((n.navigation, n.settings.navigation_action), (n.pickup, n.settings.pickup_action)):
            if not client.wait_for_server(timeout_sec=timeout):
                return name
        return None

    def navigate(self, goal: Pose2D, frame: str) -> RclpyGoal:
        n = self.node
        return RclpyGoal(n.navigation, n.NavigateToPose.Goal(pose=n.pose_stamped(goal, frame)))

    def pickup(self, position: np.ndarray, frame: str, width: float, height: float) -> RclpyGoal:
        n, f = self.node, self.node.factory
        x, y, z = (float(v) for v in position)
        obj = f.new("geometry_msgs/PointStamped", header=f.header(frame, 0),
                    point=f.new("geometry_msgs/Point", x=x, y=y, z=z))
        return RclpyGoal(n.pickup, n.Pickup.Goal(object=obj, width=float(width), height=float(height)))

    def feedback(self, fb: PickFeedback) -> None:
        n = self.node
        self.goal_handle.publish_feedback(n.PickObject.Feedback(
            attempt=fb.attempt, remaining=fb.remaining, goal=n.pose_stamped(fb.goal, n.planner.map_frame),
            cost=float(fb.cost), state=fb.state))

    def cancel_requested(self) -> bool:
        return (self.goal_handle.is_cancel_requested or self.node._preempt.is_set()
                or not self.node.rclpy.ok())
