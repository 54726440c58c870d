"""Re-observation at the stand point: the closed-loop step of the one pipeline.

After a drive the robot stands a few centimetres and degrees off from where it believes it is,
so an object measured once, from the start pose, is off by as much in the robot's own frame.
:class:`StandPointLook` looks again from the stand point, before the pickup:

1. point the head at the target's expected centre (if the robot can: ``look_at``), capture;
2. find the target again: the detection whose footprint centre lies horizontally nearest the
   expected one, within ``match_radius``; failing that (perception finds no plane, or nothing
   near), :func:`~base_placement.perception.localize_in_bbox` on the expected box projected into
   the image, accepted within the same bound;
3. not found: one more capture with the head re-aimed (at a point ``reaim_beyond`` metres
   beyond the expected centre, away from the robot: more of the supporting surface in view)
   and a bound ``reaim_factor`` times wider; still not found: ``object_lost``;
4. found: the re-measured position and size replace the old ones (the pickup gets them). A
   stand point no longer good for the new position must not be grasped from: a robot may offer
   a grasp check (``grasp_check(position, size) -> why not | None``) that the look asks, and a
   refusal fails the attempt with ``unreachable``; a pickup that checks its grasp itself before
   it moves (the simulated one: its static check, then its base slack) fails with
   ``unreachable`` without moving the arm. Either way, in the closed loop Algorithm 2 then moves
   on to the next stand point, ranked from the re-measured position (:data:`MOVE_ON`).

Everything is measured through the robot's camera in the robot's believed map frame (as the
frame's ``T_map_camera`` says); nothing the simulator knows is used. Map frame, metres, radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from base_placement.core.camera import PinholeCamera
from base_placement.core.errors import PerceptionError
from base_placement.core.executor import Sighting
from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.observation import Frame, Target
from base_placement.perception import DetectedObject, DetectionParams, detect_objects, localize_in_bbox

#: Failure reason of an attempt whose look did not find the target again.
OBJECT_LOST = "object_lost"
#: Failure reason of an attempt whose stand point is no good for the re-measured object.
STAND_POINT_BAD = "unreachable"
#: Pickup failures after which the closed loop goes on to the next stand point: no clear grasp
#: from here for the re-measured object (the arm never moved).
MOVE_ON = frozenset({STAND_POINT_BAD})


@dataclass(frozen=True)
class LookParams:
    """How the look searches (metres).

    ``match_radius``: the re-found footprint centre may lie this far (horizontally) from the
    expected one (2 cm / 0.02 rad localisation error and a few cm of jitter stay well inside);
    ``reaim_beyond``: the second capture aims this far beyond the expected centre, away from
    the robot; ``reaim_factor``: the second capture's bound is this many times wider;
    ``bbox_margin``: the expected box is grown by this much before it is projected;
    ``window``: perception runs only on the pixels of the expected box grown by this much
    (enough of the supporting surface for its plane, a fraction of the frame's cost).
    """

    match_radius: float = 0.08
    reaim_beyond: float = 0.15
    reaim_factor: float = 1.5
    bbox_margin: float = 0.03
    window: float = 0.10


@dataclass(frozen=True)
class LookRecord:
    """One look's account (plain data for reports): ``captures`` made (1 or 2), how the target
    was found (``detection`` | ``bbox`` | None), the expected and re-measured centre (3,) and
    size (w, d, h), the correction (horizontal distance m and change of bearing from the base,
    rad) and the stand point's verdict (``ok`` | ``object_lost`` | ``unreachable``). Its wall time
    goes to the pipeline's ``reobserve`` stage."""

    captures: int
    found_by: str | None
    expected: tuple[float, float, float]
    remeasured: tuple[float, float, float] | None
    size: tuple[float, float, float] | None
    correction_m: float | None
    correction_rad: float | None
    verdict: str

    def as_dict(self) -> dict:
        return {"captures": self.captures, "found_by": self.found_by,
                "expected": [round(v, 5) for v in self.expected],
                "remeasured": None if self.remeasured is None else [round(v, 5) for v in self.remeasured],
                "size": None if self.size is None else [round(v, 5) for v in self.size],
                "correction_m": None if self.correction_m is None else round(self.correction_m, 5),
                "correction_rad": None if self.correction_rad is None else round(self.correction_rad, 5),
                "verdict": self.verdict}


@contextmanager
def _no_stage(name: str) -> Iterator[None]:
    yield


def bearing_change(base: Pose2D, a: np.ndarray, b: np.ndarray) -> float:
    """Change (rad) of the bearing from ``base`` to ``b`` against the bearing to ``a``."""
    ta = math.atan2(a[1] - base.y, a[0] - base.x)
    tb = math.atan2(b[1] - base.y, b[0] - base.x)
    return wrap_angle(tb - ta)


class StandPointLook:
    """The look from the stand point (see the module), callable as the executor's ``look``.

    ``camera`` captures frames as the head points now; ``robot`` reports its pose and may offer
    ``look_at(point)`` (aim the head) and ``grasp_check(position, size)`` (None when a grasp is
    clear from where it stands, else why not). ``target`` is the object as measured before the
    drive; :attr:`target` is the latest measurement (what the pickup is told), made from the
    re-found detection by ``as_target`` (the pipeline's ``Target.from_detection``). Every look
    runs inside ``stage("reobserve")``; ``on_look`` (optional) gets each look's last frame and
    its :class:`LookRecord` (a recording shows them).
    """

    def __init__(self, camera: Any, robot: Any, target: Target,
                 as_target: Callable[[DetectedObject], Target], *,
                 detection: DetectionParams | None = None, look: LookParams | None = None,
                 stage: Callable[[str], AbstractContextManager] = _no_stage,
                 on_look: Callable[[Frame, LookRecord], None] | None = None) -> None:
        self.camera, self.robot, self.target, self.as_target = camera, robot, target, as_target
        self.on_look = on_look
        self.detection = detection
        self.look = look or LookParams()
        self.stage = stage
        self.records: list[LookRecord] = []
        #: The latest frame the target was found in (None before): what a re-plan adds.
        self.seen: Frame | None = None

    def __call__(self, expected: np.ndarray) -> Sighting:
        with self.stage("reobserve"):
            return self._look(np.asarray(expected, dtype=float).reshape(3))

    # -- the step -----------------------------------------------------------------------------
    def _look(self, expected: np.ndarray) -> Sighting:
        base = self.robot.current_pose()
        aims = ((expected, self.look.match_radius),
                (self._reaimed(base, expected), self.look.match_radius * self.look.reaim_factor))
        found, how, captures = None, None, 0
        for aim, radius in aims:
            if hasattr(self.robot, "look_at"):
                self.robot.look_at(aim)
            frame = self.camera.capture()
            captures += 1
            found, how = self._find(frame, expected, radius)
            if found is not None:
                break
        exp = tuple(float(v) for v in expected)
        if found is None:
            record = LookRecord(captures, None, exp, None, None, None, None, OBJECT_LOST)
            self._keep(frame, record)
            return Sighting(None, OBJECT_LOST, f"the target was not found again within "
                            f"{aims[-1][1]:.2f} m of where it was expected", record)
        new = self.as_target(found)
        self.target, self.seen = new, frame
        why = self._stand_problem(base, new)
        record = LookRecord(
            captures, how, exp, tuple(float(v) for v in new.position), tuple(float(v) for v in new.size),
            float(np.hypot(*(new.position[:2] - expected[:2]))), bearing_change(base, expected, new.position),
            "ok" if why is None else STAND_POINT_BAD)
        self._keep(frame, record)
        if why is not None:
            return Sighting(new.position, STAND_POINT_BAD, f"stand point no good for the re-measured object: {why}",
                            record)
        return Sighting(new.position, None, "re-measured", record)

    def _keep(self, frame: Frame, record: LookRecord) -> None:
        self.records.append(record)
        if self.on_look is not None:
            self.on_look(frame, record)

    def _reaimed(self, base: Pose2D, expected: np.ndarray) -> np.ndarray:
        away = expected[:2] - np.array([base.x, base.y])
        n = float(np.linalg.norm(away))
        shift = away / n * self.look.reaim_beyond if n > 1e-6 else np.zeros(2)
        return np.array([expected[0] + shift[0], expected[1] + shift[1], expected[2]])

    def _find(self, frame: Frame, expected: np.ndarray, radius: float
              ) -> tuple[DetectedObject | None, str | None]:
        """The target in ``frame`` near ``expected`` (:func:`find_again`)."""
        return find_again(frame, expected, self.target.size, radius, self.detection, self.look)

    def _stand_problem(self, base: Pose2D, target: Target) -> str | None:
        """Why the stand point is no good for ``target``, if the robot can tell (None if it is)."""
        check = getattr(self.robot, "grasp_check", None)
        return None if check is None else check(target.position, target.size)


def find_again(frame: Frame, expected: np.ndarray, size: Sequence[float], radius: float,
               detection: DetectionParams | None = None, look: LookParams | None = None
               ) -> tuple[DetectedObject | None, str | None]:
    """An object of about ``size`` (w, d, h) expected at ``expected`` (3,), found in ``frame``:
    the detection nearest ``expected`` within ``radius`` (m, horizontally), perception run on
    the expected box's pixels grown by ``look.window`` plus ``radius``; else the object measured
    inside the expected box's projection, if within ``radius``. Returns it and how it was found
    (``detection`` | ``bbox``), or ``(None, None)``. Map frame, metres."""
    look = look or LookParams()
    camera = PinholeCamera(frame.intrinsics, frame.T_map_camera)
    h, w = camera.shape
    u0, v0, u1, v1 = projected_box(camera, expected, size, look.window + radius, look.bbox_margin) or (0, 0, w - 1, h - 1)
    depth = np.full(frame.depth.shape, np.nan)
    depth[v0:v1 + 1, u0:u1 + 1] = frame.depth[v0:v1 + 1, u0:u1 + 1]
    try:
        near = detect_objects(frame.rgb, depth, camera, detection).nearest(expected)
    except PerceptionError:
        near = None
    if near is not None and _horizontal(near.position, expected) <= radius:
        return near, "detection"
    bbox = projected_box(camera, expected, size, look.bbox_margin, look.bbox_margin)
    if bbox is None:
        return None, None
    try:
        inside = localize_in_bbox(bbox, frame.rgb, depth, camera, detection)
    except PerceptionError:
        return None, None
    if _horizontal(inside.position, expected) <= radius:
        return inside, "bbox"
    return None, None


def projected_box(camera: PinholeCamera, expected: np.ndarray, size: Sequence[float], margin: float,
                  bbox_margin: float) -> tuple[int, int, int, int] | None:
    """Pixel box (u0, v0, u1, v1) of the box of ``size`` (w, d, h) at ``expected`` grown by
    ``margin`` (m) horizontally and ``bbox_margin`` vertically, or None when part of it lies
    behind the camera or all of it outside the image."""
    half = np.array(size, float) / 2.0 + bbox_margin
    half[:2] = max(half[0], half[1]) + margin - bbox_margin  # heading unknown: square
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    uv = camera.project(expected + signs * half)
    if not np.isfinite(uv).all():
        return None
    h, w = camera.shape
    u0, v0 = np.floor(uv.min(axis=0))
    u1, v1 = np.ceil(uv.max(axis=0))
    if u1 < 0 or v1 < 0 or u0 > w - 1 or v0 > h - 1:
        return None
    return (int(max(u0, 0)), int(max(v0, 0)), int(min(u1, w - 1)), int(min(v1, h - 1)))


def _horizontal(a: Sequence[float], b: Sequence[float]) -> float:
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


def locate_in_cloud(points: np.ndarray, expected: np.ndarray, size: Sequence[float],
                    radius: float, cell: float = 0.02, min_points: int = 10
                    ) -> tuple[np.ndarray, tuple[float, float, float]] | None:
    """The target found again in a point cloud (map frame, (N, 3)) taken from the stand point,
    for robots that publish clouds rather than RGB-D frames (the ROS nodes).

    The points between 1 cm above the expected support (``expected`` z less half the height) and
    5 cm above its expected top, within ``radius`` plus the footprint's half-diagonal of the
    expected centre, are rasterised on the floor every ``cell`` metres; of their connected parts
    (gaps of up to two cells bridged),
    the one nearest the expected centre is the target if it holds ``min_points`` points and its
    centre lies within ``radius``. Its centre is the middle of the footprint of its points near
    its top (the top face, which a head camera sees whole), at mid-height above the expected
    support; its size is that footprint's extent (w, d) and its height. None: not found.
    """
    from scipy import ndimage

    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    exp = np.asarray(expected, dtype=float).reshape(3)
    w, d, h = (float(v) for v in size)
    support = exp[2] - h / 2.0
    reach = radius + math.hypot(w, d) / 2.0
    near = pts[(np.hypot(pts[:, 0] - exp[0], pts[:, 1] - exp[1]) <= reach)
               & (pts[:, 2] > support + 0.01) & (pts[:, 2] < support + h + 0.05)]
    if len(near) < min_points:
        return None
    ij = np.floor((near[:, :2] - (exp[:2] - reach)) / cell).astype(np.int64)
    n = int(math.ceil(2.0 * reach / cell)) + 1
    mask = np.zeros((n, n), dtype=bool)
    mask[ij[:, 0], ij[:, 1]] = True
    grown = ndimage.binary_dilation(mask, structure=np.ones((3, 3), bool))  # bridge sparse rows
    labels, count = ndimage.label(grown, structure=np.ones((3, 3), bool))
    part = labels[ij[:, 0], ij[:, 1]]
    best = None
    for k in range(1, count + 1):  # a loop over the few connected parts, not over points
        mine = near[part == k]
        if len(mine) < min_points:
            continue
        top = float(np.percentile(mine[:, 2], 98))
        face = mine[mine[:, 2] >= top - 0.02, :2]
        lo, hi = face.min(axis=0), face.max(axis=0)
        centre = (lo + hi) / 2.0
        gap = float(np.hypot(*(centre - exp[:2])))
        if gap <= radius and (best is None or gap < best[0]):
            best = (gap, np.array([centre[0], centre[1], (support + top) / 2.0]),
                    (float(hi[0] - lo[0]), float(hi[1] - lo[1]), top - support))
    return None if best is None else (best[1], best[2])
