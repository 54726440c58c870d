"""``SimRobot``: the executor's robot protocol on top of the MuJoCo world.

It composes the world (:mod:`.world`), the map (:mod:`.mapping`), navigation
(:mod:`.navigation`), the head camera (:mod:`.camera`) and the robot owner's pickup behaviour
(:func:`base_placement.sim.pickup.pickup`) behind ``current_pose()``, ``navigate(goal)``,
``pickup(object_position)`` and ``capture()``, and keeps a trace of what happened.

Localisation model (optional, seeded): with ``localization_noise=(std_xy_m, std_yaw_rad)`` every
navigation draws an error e = (dx, dy, dyaw) ~ N(0, std) and drives the base, in truth, to
goal + e while the robot *believes* it stands exactly at the goal. From then on everything the
robot reports or is told goes through that belief: ``current_pose()`` is the true pose minus e,
an object position handed to ``pickup`` is mapped from the believed frame into the true one
(as the arm would aim at it: same position relative to the robot), and a capture's
``T_map_camera`` is expressed in the believed map frame. With zero noise belief == truth.

Frames: ``map`` (== MuJoCo world), metres, radians.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from base_placement.core.errors import InvalidParameterError
from base_placement.core.footprint import Footprint
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import DEFAULT_FOOTPRINT_PADDING, DEFAULT_ROBOT_RADIUS
from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.sim import camera as sim_camera
from base_placement.depth_noise import DepthNoise
from base_placement.sim.diff_drive import footprint_free, navigate_differential
from base_placement.sim.mapping import occupancy_grid, overhead_grid
from base_placement.sim.navigation import DriveLimits, NavResult, goal_free, navigate
from base_placement.sim.robot_models import sim_robot
from base_placement.sim.world import World


#: Captures draw their sensor noise from their own stream of the robot's seed, so that turning
#: the noise on or off leaves the localisation errors of a trial unchanged.
CAPTURE_STREAM = 7
#: Injected navigation faults draw from their own stream too.
NAV_FAULT_STREAM = 11


def _se2(pose: Pose2D) -> np.ndarray:
    """3x3 homogeneous transform of a planar pose (map <- pose frame)."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return np.array([[c, -s, pose.x], [s, c, pose.y], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class TraceEvent:
    """One thing the robot did: ``kind`` ('navigate' | 'pickup' | 'capture'), simulated time at
    the start, real seconds spent, what was asked (in the believed frame) and the result."""

    kind: str
    sim_time: float
    wall_s: float
    request: dict
    result: Any


@dataclass(eq=False)
class SimRobot:
    """A simulated robot (the HSR-like one, or another of :mod:`base_placement.sim.robot_models`)
    behind the executor's protocol.

    Args:
        world: the :class:`World` to act in.
        grid: the map navigation plans on and goals are checked against (default: the laser
            map of the world as built, :func:`~base_placement.sim.mapping.occupancy_grid`).
        seed: seeds the localisation error and the pickup.
        localization_noise: (std of x and y in m, std of yaw in rad) of the pose error after each
            navigation (see the module docstring). Default: no error.
        robot_radius: disc radius used for planning and goal checks (default: the base radius
            plus :data:`~base_placement.core.params.DEFAULT_FOOTPRINT_PADDING`, 0.03 m; pass the
            planner's :attr:`~base_placement.core.params.PlannerParams.navigation_radius` so
            that the planner and the navigation check the same disc).
        overhead: grid of obstacles above the laser plane (default:
            :func:`~base_placement.sim.mapping.overhead_grid` of the world as built, as the
            robot's 3D obstacle layer would see it; ``False`` for none), used as a path cost and
            to reject goals that put the torso under an overhead obstacle (a table top).
        overhead_footprint: (x, y, r) disc in the base frame checked against ``overhead`` at the
            goal (default: the torso from the robot spec, radius + 0.02 m).
        limits: navigation controller limits and tolerances.
        nav_timeout_s: simulated time budget per navigation (default: from the path length).
        pickup_kwargs: extra keyword arguments for :func:`base_placement.sim.pickup.pickup`.
        depth_noise: sensor model applied to every capture's depth (default: perfect depth),
            seeded from ``seed`` and the capture's index.
        nav_failure_rate: probability that a navigation goal fails outright (reason
            ``injected``, the base does not move), drawn from its own stream of ``seed`` per
            navigation, so that runs with the same seed see the same faults.
        footprint: the base's padded polygon footprint (a
            :class:`~base_placement.core.footprint.Footprint`) for a differential-drive base:
            its navigation is :func:`~base_placement.sim.diff_drive.navigate_differential`
            (goals checked with the turned footprint, turns only where the base may turn);
            None: the round base's disc of ``robot_radius`` and the omnidirectional drive.
    """

    world: World
    grid: OccupancyGrid | None = None
    seed: int = 0
    localization_noise: tuple[float, float] = (0.0, 0.0)
    robot_radius: float | None = None
    overhead: OccupancyGrid | bool | None = None
    overhead_footprint: tuple[float, float, float] | None = None
    limits: DriveLimits | None = None
    nav_timeout_s: float | None = None
    pickup_kwargs: dict = field(default_factory=dict)
    depth_noise: DepthNoise | None = None
    nav_failure_rate: float = 0.0
    footprint: Footprint | None = None
    last_nav: NavResult | None = field(default=None, init=False)
    last_pickup: Any = field(default=None, init=False)
    trace: list[TraceEvent] = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        std = tuple(float(v) for v in self.localization_noise)
        if len(std) != 2 or not all(math.isfinite(v) and v >= 0 for v in std):
            raise InvalidParameterError(
                f"localization_noise must be (std_xy_m, std_yaw_rad) >= 0, got {self.localization_noise!r}")
        self.localization_noise = std
        if not (math.isfinite(self.nav_failure_rate) and 0.0 <= self.nav_failure_rate <= 1.0):
            raise InvalidParameterError(
                f"nav_failure_rate must be a probability in [0, 1], got {self.nav_failure_rate!r}")
        self._faults = np.random.default_rng([self.seed, NAV_FAULT_STREAM])
        if self.grid is None:
            self.grid = occupancy_grid(self.world)
        if self.robot_radius is None:
            base = getattr(self.world.spec, "base_radius", DEFAULT_ROBOT_RADIUS)
            self.robot_radius = float(base) + DEFAULT_FOOTPRINT_PADDING
        if self.overhead is None or self.overhead is True:
            self.overhead = overhead_grid(self.world, like=self.grid)
        elif self.overhead is False:
            self.overhead = None
        if self.overhead_footprint is None:
            self.overhead_footprint = sim_robot(self.world.robot).overhead_footprint
        if self.overhead_footprint is None:
            spec = self.world.spec
            self.overhead_footprint = (float(getattr(spec, "torso_x", -0.05)), 0.0,
                                       float(getattr(spec, "torso_radius", 0.075)) + 0.02)
        self._rng = np.random.default_rng(self.seed)
        self._error = Pose2D(0.0, 0.0, 0.0)  # true pose - believed pose (map frame)
        self._pickups = 0
        self._captures = 0

    # -- belief ----------------------------------------------------------------------------
    def _believed(self, true_pose: Pose2D) -> Pose2D:
        e = self._error
        return Pose2D(true_pose.x - e.x, true_pose.y - e.y, wrap_angle(true_pose.yaw - e.yaw))

    def _true_of(self, believed: Pose2D) -> Pose2D:
        e = self._error
        return Pose2D(believed.x + e.x, believed.y + e.y, wrap_angle(believed.yaw + e.yaw))

    def believed_to_true(self) -> np.ndarray:
        """4x4 transform taking believed-map points to true-map points (rigid: the same position
        relative to the robot). Identity without localisation error."""
        true = self.world.base_pose()
        T2 = _se2(true) @ np.linalg.inv(_se2(self._believed(true)))
        T = np.eye(4)
        T[:2, :2], T[:2, 3] = T2[:2, :2], T2[:2, 2]
        return T

    # -- protocol --------------------------------------------------------------------------
    def current_pose(self) -> Pose2D:
        """Where the robot believes its base is (map frame): the physics pose minus the
        localisation error of the last navigation."""
        return self._believed(self.world.base_pose())

    def navigate(self, goal: Pose2D) -> bool:
        """Plan on the map and drive to ``goal`` (believed map frame); True on arrival.

        False when the goal disc is not free in the map, no path exists, the base is blocked, or
        it does not arrive within tolerance and time (see :attr:`last_nav` for the reason).
        """
        t0, wall0 = self.world.time, time.perf_counter()
        if self._faults.random() < self.nav_failure_rate:
            result = NavResult(False, "injected", self.current_pose(), 0.0, 0.0,
                               detail=f"injected navigation failure (rate {self.nav_failure_rate:g})")
        elif not self._goal_free(goal):
            result = NavResult(False, "goal_not_free", self.current_pose(), 0.0, 0.0,
                               detail=f"goal ({goal.x:.2f}, {goal.y:.2f}) is not free in the map")
        else:
            sx, syaw = self.localization_noise
            noise = self._rng.normal(0.0, 1.0, size=3) * np.array([sx, sx, syaw])
            belief_error = Pose2D(*noise) if (sx > 0 or syaw > 0) else Pose2D(0.0, 0.0, 0.0)
            true_goal = Pose2D(goal.x + belief_error.x, goal.y + belief_error.y,
                               wrap_angle(goal.yaw + belief_error.yaw))
            if self.footprint is not None:
                result = navigate_differential(self.world, self.grid, true_goal, self.footprint,
                                               overhead=self.overhead, overhead_footprint=self.overhead_footprint,
                                               limits=self.limits, timeout_s=self.nav_timeout_s)
            else:
                result = navigate(self.world, self.grid, true_goal, self.robot_radius, overhead=self.overhead,
                                  limits=self.limits, timeout_s=self.nav_timeout_s)
            if result.success:
                self._error = belief_error
        self.last_nav = result
        self.trace.append(TraceEvent("navigate", t0, time.perf_counter() - wall0,
                                     {"goal": goal.as_dict()}, result))
        return result.success

    def _goal_free(self, goal: Pose2D) -> bool:
        """Is the base's footprint (the polygon turned to the goal's heading, or the disc) free
        at ``goal``, its overhead disc clear of overhead obstacles?"""
        if self.footprint is not None:
            return footprint_free(self.grid, goal, self.footprint, False, self.overhead, self.overhead_footprint)
        return goal_free(self.grid, goal, self.robot_radius, False, self.overhead, self.overhead_footprint)

    def pickup(self, object_position: np.ndarray, object_size=None, **kwargs):
        """Pick up the object at ``object_position`` (3,) (believed map frame, its centre) with the
        robot owner's behaviour from where the base stands; returns its ``PickupResult``
        (truthy on success). ``object_size`` (w, d, h) m is passed on when given."""
        sim_pickup = sim_robot(self.world.robot).pickup
        p = np.asarray(object_position, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidParameterError(f"object_position must be 3 finite numbers, got {object_position!r}")
        t0, wall0 = self.world.time, time.perf_counter()
        p_true = (self.believed_to_true() @ np.append(p, 1.0))[:3]
        options = {**self.pickup_kwargs, **kwargs}
        if object_size is not None:
            options["object_size"] = object_size
        if options.get("object_yaw") is not None:  # believed map frame -> true
            R = self.believed_to_true()
            options["object_yaw"] = float(options["object_yaw"]) + math.atan2(R[1, 0], R[0, 0])
        options.setdefault("seed", self.seed * 1000 + self._pickups)
        self._pickups += 1
        result = sim_pickup(self.world, p_true, **options)
        self.last_pickup = result
        self.trace.append(TraceEvent("pickup", t0, time.perf_counter() - wall0,
                                     {"object_position": p.tolist()}, result))
        return result

    def capture(self, camera: str = sim_camera.HEAD_CAMERA) -> sim_camera.Capture:
        """An RGB-D frame from the head camera; ``T_map_camera`` in the believed map frame."""
        rng = np.random.default_rng([self.seed, CAPTURE_STREAM, self._captures])
        self._captures += 1
        cap = sim_camera.capture(self.world, camera, noise=self.depth_noise, rng=rng)
        if self._error != Pose2D(0.0, 0.0, 0.0):
            cap = cap.replace(T_map_camera=np.linalg.inv(self.believed_to_true()) @ cap.T_map_camera)
        return cap

    def look_at(self, point) -> np.ndarray:
        """Point the head camera at ``point`` (3,) in the believed map frame; returns (pan, tilt)."""
        p = np.asarray(point, dtype=float).reshape(3)
        return sim_camera.look_at(self.world, (self.believed_to_true() @ np.append(p, 1.0))[:3])

