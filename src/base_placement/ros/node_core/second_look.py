"""The nodes' second look: before ``pick_object`` gives up with ``no_candidates``, look nearer.

The pipeline's ``closer`` second look (:mod:`base_placement.second_look`) over the node's topics
and action clients. When the plan finds no stand point and the camera saw the object from farther
than ``second_look_closer_than`` metres (horizontally; the camera is ``camera_frame``, or the
cloud's own frame, at the cloud's stamp in tf), where depth noise puts specks in the volume the
arm sweeps, :func:`~base_placement.second_look.go_and_look` plans viewpoints nearer the object
with the map and the cloud (:func:`~base_placement.core.viewpoints.plan_viewpoints`) and drives to
them in turn, up to ``second_look_max_views``, until one is reached (feedback ``searching``, then
``searching_failed`` for one not reached). There the node waits up to ``look_timeout`` for a cloud
taken after the arrival, finds the object again in it near where it was expected
(:func:`~base_placement.reobserve.locate_in_cloud`, within the pipeline's widened bound) and plans
again for the object found, on

* the two looks fused by the carving rule (:func:`~base_placement.core.carving.fuse_looks`: what
  the new look sees through is gone, what it does not see stays) when the new cloud is organised
  and its pixels are a pinhole camera's (its look, :mod:`~base_placement.ros.node_core.organised`,
  kept with the cloud): ``fused``, planned with both looks' free-space evidence (those of them
  that are organised: ``plan_placements(views=...)``);
* otherwise the new look alone (the old look's specks cannot be told from what the new look does
  not see, so none of the old look is kept; the map still holds what the navigation sees):
  ``new_look``, planned without a look (the new cloud is not a camera's image).

Anything else ends the look with the reason (``no_viewpoint``, ``viewpoint_unreached``,
``no_cloud``, ``object_not_found``); a :class:`SecondLook` is the account. The head is not aimed
(the nodes have no head interface): a viewpoint faces the object. Map frame, metres, radians.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from base_placement.core.carving import DepthView, fuse_looks
from base_placement.core.cloud import transform_points
from base_placement.core.errors import BasePlacementError
from base_placement.core.planner import PlacementPlan, plan_placements
from base_placement.core.pose import Pose2D
from base_placement.core.viewpoints import ViewpointParams
from base_placement.registration import Registration, register_look
from base_placement.reobserve import LookParams, locate_in_cloud
from base_placement.ros.node_core.parameters import NodeSettings
from base_placement.ros.node_core.planning import KeptCloud, Planner
from base_placement.second_look import SecondLookParams, go_and_look



class ActionRobot(Protocol):
    """What the second look needs of the pick's robot (:class:`~base_placement.ros.node_core.pick.ActionRobot`):
    its pose, a drive to a viewpoint (not an attempt of Algorithm 2) and how many clouds had
    come before its latest arrival."""

    clouds_before_arrival: int

    def current_pose(self) -> Pose2D: ...

    def search(self, goal: Pose2D) -> bool: ...

#: How a second look went (the result's ``second_look``; "" when none was made).
FUSED, NEW_LOOK = "fused", "new_look"
NO_VIEWPOINT, UNREACHED, NO_CLOUD, NOT_FOUND = "no_viewpoint", "viewpoint_unreached", "no_cloud", "object_not_found"
OUTCOMES = (FUSED, NEW_LOOK, NO_VIEWPOINT, UNREACHED, NO_CLOUD, NOT_FOUND)
#: How far (m, horizontally) from the first look's estimate the object is accepted: the
#: pipeline's bound for its closer look (the stand-point look's, widened).
FIND_RADIUS = LookParams().match_radius * LookParams().reaim_factor


@dataclass(frozen=True, eq=False)
class SecondLook:
    """One second look's account: ``outcome`` (one of :data:`OUTCOMES`, "" when none was made),
    ``note`` (why, in words), the viewpoints planned and driven to, the viewpoint looked from
    (None if none was reached), the camera's horizontal range (m) to the object at the first look
    and at the second (NaN if unknown), and, when the object was found again, the ``plan`` made
    on the new look and the object's re-measured ``position`` (3,); ``registration``: the new look
    registered onto the first (:meth:`~base_placement.registration.Registration.as_dict`)."""

    outcome: str
    note: str
    planned: int = 0
    driven: int = 0
    viewpoint: Pose2D | None = None
    range_before: float = math.nan
    range_after: float = math.nan
    plan: PlacementPlan | None = None
    position: np.ndarray | None = None
    registration: dict | None = None


def second_look_params(settings: NodeSettings) -> SecondLookParams:
    """The pipeline's second-look parameters the node settings give (only ``closer`` applies:
    the node is given its object, it does not detect one, so it is neither hidden nor partly
    seen to the node)."""
    return SecondLookParams(hidden=False, closer=settings.second_look, partly=0.0,
                            closer_than=settings.second_look_closer_than,
                            viewpoints=ViewpointParams(max_views=settings.second_look_max_views))


def camera_pose(planner: Planner, settings: NodeSettings, kept: KeptCloud) -> np.ndarray | None:
    """``T_map_camera`` (4x4) of the camera that took ``kept``: ``camera_frame`` at the cloud's
    stamp, or the cloud's own frame; None when tf does not know it or the cloud's frame is the
    map itself (a cloud published in the map says nothing of where it was seen from)."""
    if settings.camera_frame:
        try:
            return np.asarray(planner.lookup(kept.map_frame, settings.camera_frame, kept.stamp_ns), float)
        except BasePlacementError:
            return None
    return None if kept.frame == kept.map_frame else np.asarray(kept.T, float)


def horizontal_range(T_map_camera: np.ndarray, place: np.ndarray) -> float:
    """Horizontal distance (m) from the camera of ``T_map_camera`` to ``place`` (map)."""
    eye = np.asarray(T_map_camera, float)[:3, 3]
    return float(math.hypot(place[0] - eye[0], place[1] - eye[1]))


def _finite(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts[np.isfinite(pts).all(axis=1)]


@dataclass(frozen=True)
class CloudSeen:
    """What the camera saw from a viewpoint: the cloud and the camera's pose (what
    :func:`~base_placement.second_look.go_and_look` returns as its frame)."""

    kept: KeptCloud
    T_map_camera: np.ndarray


class _Camera:
    """The capture at a viewpoint: the first cloud taken after the arrival."""

    def __init__(self, planner: Planner, robot: ActionRobot, settings: NodeSettings) -> None:
        self.planner, self.robot, self.settings = planner, robot, settings

    def capture(self) -> CloudSeen | None:
        kept = self.planner.kept_after(self.robot.clouds_before_arrival, self.settings.look_timeout)
        T = None if kept is None else camera_pose(self.planner, self.settings, kept)
        return None if T is None else CloudSeen(kept, T)


class _Searching:
    """The robot as the viewpoints see it: its pose, and drives to viewpoints (not attempts)."""

    def __init__(self, robot: ActionRobot) -> None:
        self.robot = robot

    def current_pose(self) -> Pose2D:
        return self.robot.current_pose()

    def navigate(self, goal: Pose2D) -> bool:
        return self.robot.search(goal)


def planning_cloud(old: KeptCloud, new: KeptCloud, margin: float) -> tuple[np.ndarray, str, tuple[DepthView, ...]]:
    """The cloud to plan on after the second look (map frame), how it was made and the looks it
    came from: the looks fused (``fused``; both looks, those that are organised) when ``new``
    is an organised pinhole camera's cloud (its :attr:`KeptCloud.view`), else ``new`` alone
    (``new_look``, no look)."""
    view = new.view
    fresh = _finite(new.points)
    if view is None:
        return fresh, NEW_LOOK, ()
    cloud, _ = fuse_looks(_finite(old.points), fresh, view.depth, view.intrinsics, view.T_map_camera, margin)
    return cloud, FUSED, old.views + new.views


def registered_cloud(old: KeptCloud, new: KeptCloud, place: np.ndarray) -> tuple[KeptCloud, Registration]:
    """``new`` registered onto ``old`` around ``place`` (:func:`~base_placement.registration.register_look`:
    the drive's localisation error between the looks): its points, transform and look corrected
    when the registration is accepted, as they were otherwise; and the registration."""
    registration = register_look(_finite(old.points), _finite(new.points), place)
    if not registration.accepted:
        return new, registration
    C = registration.T
    view = None if new.view is None else dataclasses.replace(new.view, T_map_camera=C @ new.view.T_map_camera)
    points = transform_points(new.points, C)
    points.setflags(write=False)
    return dataclasses.replace(new, points=points, T=C @ new.T, view=view), registration


def look_closer(planner: Planner, robot: ActionRobot, settings: NodeSettings, plan: PlacementPlan,
                frame: str, width: float, height: float, ready: Callable[[], Any]) -> SecondLook:
    """The second look for ``plan`` (no stand point) of an object ``width`` x ``height`` (m), see
    the module. ``ready()`` is called before the first drive (it raises when the navigation server
    is missing); the robot's waits raise when the pick is cancelled."""
    look = second_look_params(settings)
    first = planner.kept_cloud()
    position = np.asarray(plan.object_position, dtype=float)
    T0 = None if first is None else camera_pose(planner, settings, first)
    if T0 is None:
        return SecondLook("", "the camera's pose is unknown (the cloud is in the map frame and no "
                              "camera_frame is set, or tf does not know it): no second look")
    before = horizontal_range(T0, position)
    if before <= look.closer_than:
        return SecondLook("", f"seen from {before:.2f} m, not farther than second_look_closer_than "
                              f"({look.closer_than:g} m): no second look", range_before=before)
    ready()
    top = position + np.array([0.0, 0.0, float(height) / 2.0])
    seen = go_and_look(_Camera(planner, robot, settings), _Searching(robot), planner.grid, planner.params,
                       position, _finite(first.points), float(T0[2, 3]), look.viewpoints, sight=top)
    base = {"planned": seen.planned, "driven": seen.driven, "range_before": before,
            "viewpoint": None if seen.viewpoint is None else seen.viewpoint.pose}
    if seen.planned == 0:
        return SecondLook(NO_VIEWPOINT, "no viewpoint nearer the object: none free in the map, with a "
                                        "route from the robot and a clear line of sight", **base)
    if seen.viewpoint is None:
        return SecondLook(UNREACHED, f"none of the {seen.planned} viewpoint(s) was reached", **base)
    if seen.frame is None:
        return SecondLook(NO_CLOUD, f"no cloud (with the camera's pose in tf) within look_timeout "
                                    f"({settings.look_timeout:g} s) after the arrival at the viewpoint", **base)
    new: CloudSeen = seen.frame
    kept, registration = registered_cloud(first, new.kept, position)
    base["registration"] = registration.as_dict()
    base["range_after"] = horizontal_range(registration.T @ new.T_map_camera, position)
    found = locate_in_cloud(_finite(kept.points), position, (width, width, height), FIND_RADIUS)
    if found is None:
        return SecondLook(NOT_FOUND, f"the object was not found again from the viewpoint (within "
                                     f"{FIND_RADIUS:g} m of where it was expected)", **base)
    position = np.asarray(found[0], dtype=float)
    cloud, how, views = planning_cloud(first, kept, look.carve_margin)
    again = plan_placements(object_position=position, object_size=(width, height), cloud=cloud,
                            grid=planner.grid, params=planner.params, start=robot.current_pose(),
                            reach_map=planner.reach_map, views=views)
    if planner.on_plan is not None:
        planner.on_plan(again, frame)
    on = "both looks fused" if how == FUSED else "the new look alone"
    return SecondLook(how, f"seen again from {base['range_after']:.2f} m: {len(again.candidates)} stand "
                           f"point(s) on {on}", **base, plan=again, position=position)
