"""The second look: move to a viewpoint and look again before giving up, a step of the one pipeline.

Two things end a pick before the robot has driven anywhere, and both may be the first view's
fault rather than the scene's:

* **the target is hidden** (``hidden``): perception did not find it from where the robot stands
  (something in front of it, or too little of it in view). If the selector knows where the target
  should be (its ``expected`` place: the cell's object, the pointed-at place), the robot drives
  to a viewpoint that sees that place past everything seen so far, aims its head there, looks,
  and selects again;
* **the target is partly hidden** (``partly_seen``): perception found it, but something in
  front of it hides more than ``partly`` of it in that look
  (:func:`~base_placement.core.occlusion.box_occlusion`: its box, grown by ``partly_grow``, from
  the supporting plane to its top), so its centre, height and footprint are those of the visible
  part. The robot drives to a viewpoint that sees the target past everything seen so far, finds
  it again there (:func:`~base_placement.reobserve.find_again`) and goes on with that
  measurement if that look hides less of it, planning on the looks fused;
* **no stand point was found** (``closer``): the target was seen from farther than
  ``closer_than`` metres, where depth noise puts specks in the volume the arm sweeps. The robot
  drives to a viewpoint nearer the target, finds it again there
  (:func:`~base_placement.reobserve.find_again`), and the planner plans again on the two looks
  fused (:func:`~base_placement.core.carving.fuse_looks`: what the near look sees through is
  gone, what it does not see stays).

Viewpoints are planned with the map and the cloud like stand points
(:func:`~base_placement.core.viewpoints.plan_viewpoints`); up to ``max_views`` are driven to in
turn until one is reached. The account of every second look is a :class:`ViewRecord`. Each runs
inside the pipeline's ``stage("searching")``. Map frame,
metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from base_placement.core import validate
from base_placement.core.carving import CARVE_MARGIN
from base_placement.core.occlusion import box_occlusion
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.viewpoints import Viewpoint, ViewpointParams, plan_viewpoints
from base_placement.observation import Frame, Target

#: The pipeline's stage while the robot looks for a better view (its time in ``timings_s``).
SEARCHING = "searching"
HIDDEN, PARTLY, CLOSER = "hidden", "partly_seen", "closer"
#: The kinds of second look, in the order the pipeline may take them.
KINDS = (HIDDEN, PARTLY, CLOSER)


@dataclass(frozen=True)
class SecondLookParams:
    """When and how the robot looks again (metres).

    ``hidden``: look for a target perception did not find (needs a selector that knows where it
    should be); ``partly``: look again when more than this share of the target's box is hidden
    behind something nearer (0: never), the box grown by ``partly_grow`` (m) about the measured
    footprint (the hidden part lies beside the visible one); ``closer``: look nearer when no stand
    point was found and the target was seen from farther than ``closer_than`` (horizontally
    from the camera); ``viewpoints`` where to look from; ``carve_margin`` the fusion's margin
    (:mod:`base_placement.core.carving`).
    """

    hidden: bool = True
    closer: bool = True
    closer_than: float = 1.3
    partly: float = 0.5
    partly_grow: float = 0.03
    viewpoints: ViewpointParams = field(default_factory=ViewpointParams)
    carve_margin: float = CARVE_MARGIN

    def __post_init__(self) -> None:
        validate.real(self.partly, "second look's partly (share hidden)", minimum=0.0, maximum=1.0)
        validate.real(self.partly_grow, "second look's partly_grow (m)", minimum=0.0, maximum=1.0)


@dataclass(frozen=True)
class ViewRecord:
    """One second look's account (plain data for reports): ``why`` (one of :data:`KINDS`),
    the ``place`` looked at (3,), how many viewpoints were planned and driven to, the pose looked
    from (None if none was reached), the camera's horizontal range to the place before and after
    (m), whether the target was found there, and (``closer``) how many stand points the plan on
    the fused looks has; ``registration``: the new look registered onto the earlier ones
    (:meth:`~base_placement.registration.Registration.as_dict`; None when nothing was seen);
    ``hidden_share`` (``partly_seen``): the share of the target hidden in the first look and in
    the new one (None if it was not found there)."""

    why: str
    place: tuple[float, float, float]
    planned: int
    driven: int
    pose: dict | None
    range_before: float
    range_after: float | None
    found: bool
    candidates: int | None = None
    registration: dict | None = None
    hidden_share: tuple[float, float | None] | None = None

    def as_dict(self) -> dict:
        return {"why": self.why, "place": [round(v, 4) for v in self.place], "planned": self.planned,
                "driven": self.driven, "pose": self.pose, "range_before_m": round(self.range_before, 4),
                "range_after_m": None if self.range_after is None else round(self.range_after, 4),
                "found": self.found, "candidates": self.candidates, "registration": self.registration,
                "hidden_share": None if self.hidden_share is None else
                [None if v is None else round(v, 3) for v in self.hidden_share]}

    def with_candidates(self, n: int) -> ViewRecord:
        return replace(self, candidates=n)


def hidden_share(frame: Frame, target: Target, grow: float) -> float:
    """The share of ``target`` that something nearer hides in ``frame``
    (:func:`~base_placement.core.occlusion.box_occlusion`): its box from the supporting plane to
    its top, the footprint's rectangle (or a square of its larger side, facing the map's axes)
    ``grow`` metres wider on every side."""
    if target.footprint is not None:
        length, width, yaw = target.footprint
    else:
        length = width = max(float(target.size[0]), float(target.size[1]))
        yaw = 0.0
    size = (length + 2.0 * grow, width + 2.0 * grow, float(target.size[2]))
    return box_occlusion(frame.depth, frame.intrinsics, frame.T_map_camera, target.position, size, yaw).hidden_share


def camera_range(frame: Frame, place: np.ndarray) -> float:
    """Horizontal distance (m) from ``frame``'s camera to ``place`` (map)."""
    eye = np.asarray(frame.T_map_camera, float)[:3, 3]
    return float(math.hypot(place[0] - eye[0], place[1] - eye[1]))


@dataclass(frozen=True)
class View:
    """Where the robot went to look and what it saw: the ``frame`` captured there (None if no
    viewpoint was reached), the viewpoints planned and how many were driven to."""

    frame: Frame | None
    viewpoint: Viewpoint | None
    planned: int
    driven: int


def go_and_look(camera: Any, robot: Any, grid: OccupancyGrid, params: PlannerParams, place: np.ndarray,
                cloud: np.ndarray, eye_height: float, view: ViewpointParams,
                sight: np.ndarray | None = None) -> View:
    """Drive to the best reachable viewpoint of ``place`` (see the module), aim the head there
    (if the robot can: ``look_at``) and capture. The line of sight must reach ``sight`` (default
    ``place``; the target's top when its size is known: a camera looks down at it). ``robot``
    reports its pose and navigates."""
    at = place if sight is None else np.asarray(sight, dtype=float).reshape(3)
    points = plan_viewpoints(at, grid, params, robot.current_pose(), cloud, eye_height, view)
    for k, vp in enumerate(points, start=1):
        if not robot.navigate(vp.pose):
            continue
        if hasattr(robot, "look_at"):
            robot.look_at(place)
        return View(camera.capture(), vp, len(points), k)
    return View(None, None, len(points), len(points))


def record(why: str, place: np.ndarray, seen: View, range_before: float, found: bool) -> ViewRecord:
    """The :class:`ViewRecord` of a second look that went as ``seen`` says."""
    pose = None if seen.viewpoint is None else {k: round(v, 4) for k, v in seen.viewpoint.pose.as_dict().items()}
    after = None if seen.frame is None else camera_range(seen.frame, place)
    return ViewRecord(why, tuple(float(v) for v in place), seen.planned, seen.driven, pose, range_before,
                      after, found)
