"""Algorithm 2 as a ROS action, whichever ROS serves it: plan, then the cheapest stand point to the
navigation server, re-ranked from tf after a failure, then the pickup server; feedback per step.

:func:`pick_object` runs :func:`base_placement.core.executor.pick_with_fallback` over
:class:`ActionRobot`, the executor's robot protocol over two action clients the adapter supplies
through :class:`PickClients` (ROS 1: actionlib's ``move_base``; ROS 2: Nav2's
``navigate_to_pose``). Every wait polls for cancellation of the pick and then cancels the running
goal. The outcome is a :class:`PickReply` of plain data the adapter copies into its result.

The loop is closed at the stand point unless ``open_loop`` is set (:class:`CloudLook`): after
every arrival the node waits (``look_timeout``) for a cloud taken after it, finds the object
again in it near where it was expected (:func:`~base_placement.reobserve.locate_in_cloud`) and
sends the pickup the re-measured position; not found there: the attempt fails ``object_lost``
and the next stand point is tried; no cloud in time: the pickup gets the expected position.

When the plan finds no stand point for an object seen from afar, the node looks again nearer it
before it gives up with ``no_candidates`` (``second_look``: drives to viewpoints with feedback
``searching``, plans again on the new look; :mod:`base_placement.ros.node_core.second_look`) and
goes on with Algorithm 2 on the new plan. Poses are in the map frame (x, y in m, yaw in rad).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from base_placement.core.errors import BasePlacementError
from base_placement.core.executor import Attempt, Sighting, pick_with_fallback
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import travel_and_reach_cost
from base_placement.ros.node_core.parameters import NodeSettings
from base_placement.ros.node_core.planning import Planner, RequestFailed
from base_placement.ros.node_core.second_look import SecondLook, look_closer

#: How often (s) a wait checks for cancellation.
POLL_S = 0.05


class Preempted(Exception):
    """The pick was cancelled (or the node is shutting down)."""


class ServerUnavailable(RequestFailed):
    """The navigation or pickup action server does not answer."""


class RobotPoseUnknown(RequestFailed):
    """tf has no ``map -> base_link`` transform, so candidates cannot be ranked."""


class GoalHandle(Protocol):
    """A goal sent to an action server."""

    def wait(self, timeout: float) -> bool:
        """Block up to ``timeout`` s; True once the goal has finished (in any state)."""

    def succeeded(self) -> bool:
        """Whether it finished in the succeeded state."""

    def result(self) -> Any:
        """The action's result message (None if there is none)."""

    def cancel(self) -> None:
        """Ask the server to cancel the goal."""


class PickClients(Protocol):
    """What one pick needs from its ROS: the two action clients, feedback, cancellation."""

    def wait_for_servers(self, timeout: float) -> str | None:
        """Wait for both servers; the name of one that did not come, or None."""

    def navigate(self, goal: Pose2D, frame: str) -> GoalHandle:
        """Send a navigation goal (map frame)."""

    def pickup(self, position: np.ndarray, frame: str, width: float, height: float) -> GoalHandle:
        """Send the pickup goal for the object at ``position`` (map frame, m)."""

    def feedback(self, feedback: PickFeedback) -> None:
        """Publish the pick action's feedback."""

    def cancel_requested(self) -> bool:
        """Whether the pick has been cancelled (or the node is shutting down)."""


@dataclass(frozen=True)
class PickFeedback:
    """One step of the pick: ``attempt`` (1-based), candidates ``remaining``, the attempt's goal,
    its cost from where the robot stood (m, NaN if unknown) and the ``state`` (navigating,
    navigation_failed, picking, pickup_failed; for a second look's viewpoint ``searching`` and
    ``searching_failed``, ``attempt`` the viewpoint's number, ``remaining`` 0 and ``cost`` the
    straight distance to it)."""

    attempt: int
    remaining: int
    goal: Pose2D
    cost: float
    state: str


@dataclass(frozen=True)
class PickReply:
    """The pick's outcome: ``status`` is succeeded, aborted or preempted; ``failure_reason`` is
    "" on success; ``stand_point`` is where the pickup ran (None if it never did);
    ``second_look`` the account of the look nearer the object (None if the plan needed none)."""

    status: str
    success: bool
    failure_reason: str
    attempts: int
    message: str
    frame: str = "map"
    stand_point: Pose2D | None = None
    second_look: SecondLook | None = None


def result_fields(reply: PickReply, pose_stamped: Callable[[Pose2D, str], Any]) -> dict[str, Any]:
    """The ``PickObject`` result's fields for ``reply`` (``pose_stamped(pose, frame)`` builds a
    ``geometry_msgs/PoseStamped``; a pose that is None is left out: the message's zero pose)."""
    look = reply.second_look
    fields: dict[str, Any] = {
        "success": reply.success, "failure_reason": reply.failure_reason, "attempts": reply.attempts,
        "second_look": look.outcome if look is not None else "",
        "viewpoints_planned": look.planned if look is not None else 0,
        "viewpoints_driven": look.driven if look is not None else 0,
        "range_before": float(look.range_before) if look is not None else float("nan"),
        "range_after": float(look.range_after) if look is not None else float("nan")}
    if reply.stand_point is not None:
        fields["stand_point"] = pose_stamped(reply.stand_point, reply.frame)
    if look is not None and look.viewpoint is not None:
        fields["viewpoint"] = pose_stamped(look.viewpoint, reply.frame)
    return fields


@dataclass(frozen=True)
class PickupOutcome:
    """What the pickup action returned; truthy on success (what the executor expects)."""

    success: bool
    reason: str | None

    def __bool__(self) -> bool:
        return self.success


class ActionRobot:
    """The executor's robot protocol over :class:`PickClients`: tf for the pose, the navigation
    and pickup actions for the rest, feedback after every step."""

    def __init__(self, planner: Planner, clients: PickClients, settings: NodeSettings, frame: str,
                 object_position: np.ndarray, width: float, height: float, total: int) -> None:
        self.planner, self.clients, self.settings = planner, clients, settings
        self.frame, self.width, self.height, self.total = frame, width, height, total
        self.attempts = 0
        self._last_pose: Pose2D | None = None
        self._object = np.asarray(object_position, dtype=float)
        self._goal, self._cost = Pose2D(0.0, 0.0), float("nan")  # the current navigation goal
        self.clouds_before_arrival = 0  # clouds received when the last navigation ended
        self.views = 0  # viewpoints driven to (a second look's)

    def retarget(self, object_position: np.ndarray, total: int) -> None:
        """The object re-measured (map, m) and the new plan's number of candidates."""
        self._object, self.total = np.asarray(object_position, dtype=float), total

    def current_pose(self) -> Pose2D:
        pose = self.planner.robot_pose()
        if pose is None:
            raise RobotPoseUnknown(f"no transform {self.planner.base_frame} -> {self.frame}: "
                                   "the robot's pose is unknown")
        self._last_pose = pose
        return pose

    def _feedback(self, goal: Pose2D, cost: float, state: str) -> None:
        self.clients.feedback(PickFeedback(self.attempts, self.total - self.attempts, goal, float(cost), state))

    def _wait(self, handle: GoalHandle, timeout: float) -> bool | None:
        """True/False: the goal finished, succeeded or not; None: it timed out (and was cancelled)."""
        deadline = time.monotonic() + timeout
        while not handle.wait(POLL_S):
            if self.clients.cancel_requested():
                handle.cancel()
                raise Preempted()
            if time.monotonic() > deadline:
                handle.cancel()
                return None
        return handle.succeeded()

    def navigate(self, goal: Pose2D) -> bool:
        self.attempts += 1
        cost = (travel_and_reach_cost(goal, self._object, self._last_pose)
                if self._last_pose is not None else float("nan"))
        self._goal, self._cost = goal, cost
        self._feedback(goal, cost, "navigating")
        handle = self.clients.navigate(goal, self.frame)
        arrived = bool(self._wait(handle, self.settings.navigation_timeout))
        self.clouds_before_arrival = self.planner.clouds_received
        return arrived

    def search(self, goal: Pose2D) -> bool:
        """Drive to a second look's viewpoint ``goal`` (feedback ``searching``, then
        ``searching_failed`` if it is not reached); not an attempt of Algorithm 2."""
        self.views += 1
        last = self._last_pose
        cost = math.hypot(goal.x - last.x, goal.y - last.y) if last is not None else float("nan")
        self.clients.feedback(PickFeedback(self.views, 0, goal, cost, "searching"))
        handle = self.clients.navigate(goal, self.frame)
        arrived = bool(self._wait(handle, self.settings.navigation_timeout))
        self.clouds_before_arrival = self.planner.clouds_received
        if not arrived:
            self.clients.feedback(PickFeedback(self.views, 0, goal, cost, "searching_failed"))
        return arrived

    def pickup(self, object_position: np.ndarray) -> PickupOutcome:
        self._feedback(self._goal, self._cost, "picking")
        handle = self.clients.pickup(np.asarray(object_position, dtype=float), self.frame,
                                     self.width, self.height)
        state = self._wait(handle, self.settings.pickup_timeout)
        result = handle.result()
        if not state or result is None:
            reason = (getattr(result, "reason", "") if result is not None else "") or (
                "pickup_timeout" if state is None else "pickup_failed")
            return PickupOutcome(False, reason)
        success = bool(result.success)
        return PickupOutcome(success, None if success else (result.reason or "pickup_failed"))

    def report(self, attempt: Attempt) -> None:
        """Feedback after a failed attempt (the executor's ``on_attempt``). A successful pickup is
        reported by the action's result alone (ROS 1's actionlib drops feedback that comes after it)."""
        if not attempt.navigated:
            self._feedback(attempt.goal, attempt.cost, "navigation_failed")
        elif not attempt.pickup_result:
            self._feedback(attempt.goal, attempt.cost, "pickup_failed")


class CloudLook:
    """The look from the stand point over the node's cloud topic (the executor's ``look``)."""

    def __init__(self, planner: Planner, robot: ActionRobot, settings: NodeSettings) -> None:
        self.planner, self.robot, self.settings = planner, robot, settings

    def __call__(self, expected: np.ndarray) -> Sighting:
        from base_placement.reobserve import OBJECT_LOST, LookParams, locate_in_cloud

        cloud = self.planner.cloud_after(self.robot.clouds_before_arrival, self.settings.look_timeout)
        if cloud is None:
            return Sighting(expected, None, "no cloud after the arrival: the expected position")
        size = (self.robot.width, self.robot.width, self.robot.height)
        found = locate_in_cloud(cloud, expected, size, LookParams().match_radius)
        if found is None:
            return Sighting(None, OBJECT_LOST, "the object was not found again from the stand point")
        return Sighting(found[0], None, "re-measured")


def pick_object(planner: Planner, clients: PickClients, settings: NodeSettings, obj: Any,
                width: float, height: float) -> PickReply:
    """The whole ``pick_object`` goal: plan for ``obj`` (a PointStamped), then Algorithm 2."""
    try:
        plan, frame = planner.plan(obj, width, height)
    except BasePlacementError as exc:
        return PickReply("aborted", False, "planning_failed", 0, str(exc), planner.map_frame)
    robot = ActionRobot(planner, clients, settings, frame, np.array(plan.object_position), width, height,
                        len(plan.candidates))
    position, look = np.array(plan.object_position), None

    def servers() -> None:
        missing = clients.wait_for_servers(settings.server_timeout)
        if missing is not None:
            raise ServerUnavailable(f"action server {missing!r} is not available")

    try:
        if not plan.candidates and settings.second_look:
            look = look_closer(planner, robot, settings, plan, frame, width, height, servers)
            if look.plan is not None:
                plan, position = look.plan, look.position
                robot.retarget(position, len(plan.candidates))
        if plan.candidates:
            servers()
        outcome = pick_with_fallback(plan.candidates, position, robot,
                                     retry_pickup_reasons=frozenset(settings.retry_pickup_reasons),
                                     on_attempt=robot.report,
                                     look=None if settings.open_loop else CloudLook(planner, robot, settings))
    except Preempted:
        return PickReply("preempted", False, "preempted", robot.attempts, "preempted", frame, None, look)
    except BasePlacementError as exc:
        reason = ("no_robot_pose" if isinstance(exc, RobotPoseUnknown)
                  else "server_unavailable" if isinstance(exc, ServerUnavailable) else "planning_failed")
        return PickReply("aborted", False, reason, robot.attempts, str(exc), frame, None, look)
    picked = [a for a in outcome.attempts if a.navigated]
    reason = outcome.failure_reason or ""
    message = (reason or "picked") + (f"; second look: {look.note}" if look is not None else "")
    return PickReply("succeeded" if outcome.success else "aborted", outcome.success, reason,
                     len(outcome.attempts), message, frame, picked[-1].goal if picked else None, look)
