"""The pickup's contract: its world, tunables, result and grasp plan, and one request's context.

:func:`prepare` validates a request (the object's centre and size, map frame, metres; the grasp
kinds; the footprint's yaw) and builds the :class:`PickupContext` that planning
(:mod:`.planning`) and execution (:mod:`.execution`) share. Object geoms (``object_*``) are
invisible to the static checks: the robot knows the object only through the given position and
size. Frames: map == MuJoCo world frame, SI units, z up.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import mujoco
import numpy as np

from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.sim import hsr


Reason = Literal["unreachable", "collision", "dropped", "timeout"]
GraspKind = Literal["top", "side"]
DEFAULT_OBJECT_SIZE = (0.05, 0.05, 0.10)  # (w, d, h) metres, the contract's default box


class PickupWorld(Protocol):
    """What :func:`pickup` needs from a world: a model and its data, robot included."""

    model: mujoco.MjModel
    data: mujoco.MjData


@dataclass(frozen=True)
class PickupResult:
    """Outcome of one pickup. Truthy iff ``success``.

    ``reason`` is None on success, else "unreachable", "collision", "dropped" or "timeout";
    ``grasp`` the grasp tried ("top"/"side", None if none was planned); ``lift_height_m`` how far
    the object's centre rose (m); ``duration_s`` simulated seconds spent; ``contact`` the
    (robot geom, world geom) pair of a collision; ``base_shift_m`` how far the base moved within
    its slack (0 without).
    """

    success: bool
    reason: Reason | None
    grasp: GraspKind | None
    lift_height_m: float
    duration_s: float
    detail: str
    turn_rad: float = 0.0
    contact: tuple[str, str] | None = None
    base_shift_m: float = 0.0

    def __bool__(self) -> bool:
        return self.success


@dataclass(frozen=True)
class PickupParams:
    """Tunables of the behaviour (metres, radians, seconds, m/s, rad/s)."""

    max_turn_rad: float = math.radians(20.0)
    top_pitches_deg: tuple[float, ...] = (90, 85, 80, 75, 70, 65, 60, 55, 50, 45)
    side_pitches_deg: tuple[float, ...] = (0, 10, 20, 30)
    top_grasp_depth: float = 0.035  # grasp site below the object's top
    side_grasp_height: float = 0.6  # grasp site height as a fraction of the object's height
    pregrasp_distance: float = 0.08
    lift_distance: float = 0.10
    success_lift_m: float = 0.05
    hold_s: float = 1.0
    clearance_m: float = 0.005  # static check: robot to non-object world geoms
    site_tolerance_m: float = 0.01
    joint_speed: float = 0.8
    lift_speed: float = 0.2
    cartesian_speed: float = 0.10
    settle_s: float = 1.5  # per segment, after the last command
    time_budget_s: float = 30.0
    object_match_radius: float = 0.10
    joint_noise_std: float = 0.0  # per-joint calibration offset (rad or m), drawn from the seed
    control_dt: float = 0.01
    base_slack_m: float = 0.0  # how far the base may move towards/away from the object (0: never)
    base_slack_step_m: float = 0.02

    def __post_init__(self) -> None:
        positive = ("pregrasp_distance", "lift_distance", "hold_s", "site_tolerance_m", "joint_speed",
                    "lift_speed", "cartesian_speed", "settle_s", "time_budget_s", "control_dt")
        for name in positive:
            if not getattr(self, name) > 0:
                raise InvalidParameterError(f"PickupParams.{name} must be > 0, got {getattr(self, name)!r}")
        if not 0 <= self.max_turn_rad <= math.pi:
            raise InvalidParameterError(f"PickupParams.max_turn_rad must be in [0, pi], got {self.max_turn_rad!r}")
        if self.clearance_m < 0 or self.joint_noise_std < 0:
            raise InvalidParameterError("PickupParams.clearance_m and joint_noise_std must be >= 0")
        if not (math.isfinite(self.base_slack_m) and 0.0 <= self.base_slack_m <= 0.5):
            raise InvalidParameterError(f"base slack must be in 0..0.5 m, got {self.base_slack_m!r}")
        if not (math.isfinite(self.base_slack_step_m) and self.base_slack_step_m > 0.001):
            raise InvalidParameterError(
                f"PickupParams.base_slack_step_m must be > 1 mm, got {self.base_slack_step_m!r}")


@dataclass(frozen=True)
class GraspPlan:
    """A statically verified grasp: yaw to turn to and joint paths (each (K, 6): 5 arm + finger)."""

    kind: GraspKind
    pitch: float
    yaw: float
    to_pregrasp: np.ndarray
    approach: np.ndarray
    lift: np.ndarray
    retract: np.ndarray
    closed_finger: float


@dataclass
class PickupContext:
    """One pickup request's model, robot, tunables and state (built by :func:`prepare`)."""

    model: mujoco.MjModel
    data: mujoco.MjData
    spec: hsr.HSRSpec
    index: hsr.RobotIndex
    params: PickupParams
    ignore: np.ndarray  # world geoms that never count as collisions (objects)
    offsets: np.ndarray  # (5,) calibration offsets added to arm commands
    on_step: Callable[[mujoco.MjData], Any] | None
    t0: float
    names: list[str] = field(default_factory=list)
    object_yaw: float | None = None  # the footprint's length side (rad, map), when known


class PickupAbort(Exception):
    """Ends a pickup (or a plan) with ``reason``, ``detail`` in words and the colliding pair."""

    def __init__(self, reason: Reason, detail: str, contact: tuple[str, str] | None = None):
        super().__init__(detail)
        self.reason, self.detail, self.contact = reason, detail, contact


def match_object(model: mujoco.MjModel, data: mujoco.MjData, objects: np.ndarray, target: np.ndarray,
                 radius: float) -> tuple[int | None, float]:
    """The body of the object geom (``objects``: (ngeom,) bool) nearest ``target`` (3,), map,
    within ``radius`` (m), and its body's height (m); ``(None, 0.0)`` if none is that near."""
    ids = np.flatnonzero(objects)
    if ids.size == 0:
        return None, 0.0
    dist = np.linalg.norm(data.geom_xpos[ids] - target, axis=1)
    best = int(np.argmin(dist))
    if dist[best] > radius:
        return None, 0.0
    body = int(model.geom_bodyid[ids[best]])
    return body, float(data.xpos[body][2])


def step_watched(model: mujoco.MjModel, data: mujoco.MjData, params: PickupParams, ticks: int,
                 check_contacts: Callable[[], None], on_step: Callable[[mujoco.MjData], Any] | None,
                 elapsed: Callable[[], float]) -> None:
    """Advance ``ticks`` control ticks (``params.control_dt`` each) through physics, calling
    ``check_contacts`` after every physics step that has contacts (it raises ``collision``) and
    ``on_step`` after every tick; past ``params.time_budget_s`` of ``elapsed()`` simulated
    seconds: ``timeout``. Every robot's pickup moves its arm through this one watch."""
    substeps = max(1, int(round(params.control_dt / model.opt.timestep)))
    for _ in range(ticks):
        for _ in range(substeps):
            mujoco.mj_step(model, data)
            if data.ncon:
                check_contacts()
        if on_step is not None:
            on_step(data)
        if elapsed() > params.time_budget_s:
            raise PickupAbort("timeout", f"pickup exceeded its {params.time_budget_s:.0f} s budget")


def prepare(world: PickupWorld, object_position, object_size, params: PickupParams, grasp: str,
             spec: hsr.HSRSpec | None, offsets: np.ndarray,
             on_step: Callable[[mujoco.MjData], Any] | None,
             object_yaw: float | None = None) -> tuple[PickupContext, np.ndarray, np.ndarray]:
    """Validate a pickup request and build its context: ``(ctx, target (3,), size (3,))``.

    Object geoms (``object_*``) are invisible to the static checks: the robot knows the object
    only through the given position and size.
    """
    target = validated_position(object_position)
    size = validated_size(object_size)
    if grasp not in ("auto", "top", "side"):
        raise InvalidParameterError(f"grasp must be 'auto', 'top' or 'side', got {grasp!r}")
    if object_yaw is not None and not (isinstance(object_yaw, (int, float)) and math.isfinite(object_yaw)):
        raise InvalidInputError(f"object_yaw must be a finite angle in radians, got {object_yaw!r}")
    model, data = world.model, world.data
    spec = spec or (world.spec if isinstance(getattr(world, "spec", None), hsr.HSRSpec) else hsr.HSRSpec())
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(model.ngeom)]
    ignore = np.array([n.startswith("object_") for n in names], dtype=bool)
    ctx = PickupContext(model, data, spec, hsr.robot_index(model), params, ignore, offsets, on_step,
                   float(data.time), names, None if object_yaw is None else float(object_yaw))
    return ctx, target, size


def validated_position(position: np.ndarray) -> np.ndarray:
    """``position`` as 3 finite floats (map, m), or :class:`InvalidInputError`."""
    p = np.asarray(position, dtype=float).reshape(-1)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise InvalidInputError(f"object_position must be 3 finite numbers (x, y, z), got {position!r}")
    return p


def validated_size(size: np.ndarray | tuple[float, ...] | None) -> np.ndarray:
    """``size`` as (w, d, h) positive metres ((width, height): w = d; None: the default box)."""
    if size is None:
        return np.array(DEFAULT_OBJECT_SIZE)
    s = np.asarray(size, dtype=float).reshape(-1)
    if s.shape == (2,):
        s = np.array([s[0], s[0], s[1]])
    if s.shape != (3,) or not np.isfinite(s).all() or (s <= 0).any():
        raise InvalidInputError(f"object_size must be (w, d, h) or (width, height), positive metres, got {size!r}")
    return s
