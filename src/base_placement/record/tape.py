"""What a run hands the recorder: plain data, stamped on the run's own clock.

A :class:`RunTape` holds what one run saw and did, each part with its time ``t`` in seconds on
the run's clock (the simulator's time for the simulated demo and experiment, ROS time for a bag
or a node, 0 for files): the map, the head camera's frame, the cloud the planner used, the
detections, the operator's hands, the plan and its ranking, each navigation (route and the base's
poses while driving), each look from a stand point, each grasp and the outcome. Every field is optional; the recorder writes
what is there. Map frame, metres, radians; images in pixels.

Backends build tapes from their own objects (:mod:`base_placement.sim.recording`, the CLI's
``plan``); :class:`~base_placement.record.recorder.Recorder` turns them into Foxglove messages.
Nothing here imports a backend or a viewer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.grid import OccupancyGrid
from base_placement.core.planner import PlacementPlan
from base_placement.core.pose import Pose2D


@dataclass(frozen=True, eq=False)
class CameraShot:
    """One RGB-D frame at time ``t``: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) metres (0/NaN
    invalid), the intrinsics and ``T_map_camera`` (4, 4), the optical frame in ``map``."""

    t: float
    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray


@dataclass(frozen=True, eq=False)
class Box3D:
    """A detected object: ``id``, centre ``position`` (3,) and ``size`` (x, y, z extents, m) in
    ``map``, and its ``bbox`` (u0, v0, u1, v1) in the camera image (pixels), if known."""

    id: int
    position: np.ndarray
    size: tuple[float, float, float]
    bbox: tuple[int, int, int, int] | None = None
    label: str = ""


@dataclass(frozen=True, eq=False)
class Hand:
    """An operator's hand in the camera image at ``t``: 21 ``landmarks`` (21, 2) pixels, its
    ``label`` (scan, point, stop, none) and, when pointing, the ray's image ``ray_origin`` (2,)
    and unit ``ray_direction`` (2,)."""

    t: float
    landmarks: np.ndarray
    label: str
    ray_origin: np.ndarray | None = None
    ray_direction: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Ranked:
    """A stand point in the order the executor tries it, with its cost (m; None if unranked)."""

    pose: Pose2D
    cost: float | None = None


@dataclass(frozen=True, eq=False)
class Drive:
    """One navigation: started at ``t`` towards ``goal``; ``route`` (N, 2) the planned path (None
    if none was planned), ``poses`` (M, 4) rows of (t, x, y, yaw) of the base while it drove
    (true pose, from the robot), whether it arrived and why not."""

    t: float
    goal: Pose2D
    route: np.ndarray | None
    poses: np.ndarray
    arrived: bool
    reason: str | None = None


@dataclass(frozen=True, eq=False)
class Grasp:
    """One pickup at ``t`` at ``position`` (3,) (where the arm aimed, map), its kind (top, side or
    None), whether it held the object and why not."""

    t: float
    position: np.ndarray
    kind: str | None
    success: bool
    reason: str | None = None


@dataclass(frozen=True, eq=False)
class Look:
    """One look at the target from a stand point at ``t``: where it was ``expected`` (3,) and
    where it was found again (``remeasured`` (3,) and ``size`` (w, d, h), None when lost), how
    (``found_by``), the correction (horizontal m, bearing rad) and the verdict (``ok``,
    ``object_lost`` or ``unreachable``)."""

    t: float
    expected: np.ndarray
    remeasured: np.ndarray | None
    size: tuple[float, float, float] | None
    found_by: str | None
    correction_m: float | None
    correction_rad: float | None
    verdict: str


@dataclass(frozen=True, eq=False)
class RunTape:
    """One run, or a part of one, as plain data (see the module). ``start_pose`` is the base's
    pose at ``t0``; ``plan_t`` when the plan was made; ``outcome_t`` when the run ended."""

    t0: float = 0.0
    grid: OccupancyGrid | None = None
    start_pose: Pose2D | None = None
    camera: CameraShot | None = None
    cloud: np.ndarray | None = None
    detections: tuple[Box3D, ...] = ()
    target: Box3D | None = None
    hands: tuple[Hand, ...] = ()
    plan: PlacementPlan | None = None
    plan_t: float = 0.0
    ranking: tuple[Ranked, ...] = ()
    drives: tuple[Drive, ...] = ()
    grasps: tuple[Grasp, ...] = ()
    looks: tuple[Look, ...] = ()
    success: bool | None = None
    failure_reason: str | None = None
    outcome_t: float = 0.0
    #: Where (map, m) the outcome is shown when this part holds neither the target nor the plan
    #: (a run written in parts: they came earlier).
    outcome_at: np.ndarray | None = None
    notes: tuple[tuple[float, str], ...] = field(default=())
    #: The number of the first of ``drives`` in the run (a run written in parts: earlier drives
    #: were in an earlier part), so that routes keep their ids.
    first_drive: int = 0
