"""The pickup behaviour: from where the base stands, turn in place, reach, grasp, lift, carry.

One behaviour for every approach (planner stand points and the baseline's fixed goal alike), so
the comparison is fair:

1. **Turn, and at most a bounded shuffle.** The base turns in place to put the arm plane through
   the object (yaw = bearing - asin(0.078 / D)), by at most ``max_turn_rad`` (20 deg). A larger
   turn means the stand point was not meant for this object: ``unreachable``. With
   ``base_slack_m`` > 0 (default 0: the base never drives), when no grasp is clear from where the
   base stands, the base may also move up to that far towards or away from the object (in 2 cm
   steps, nearest first), as a whole-body controller such as the real HSR's moves the base along
   with the arm: the base at the new place and the whole arm motion from there are checked
   statically, and the drive itself is watched for contacts like every other motion. The head
   is pointed at the object.
2. **Plan statically.** Top grasps are tried first (approach pitch 90 deg down to 45 deg: the
   real HSR's preferred grasp for small objects), then side grasps (pitch 0 to 30 deg). Each
   candidate is solved in closed form (:mod:`.kinematics`) for pre-grasp (8 cm back along the
   approach), grasp, lift (+10 cm) and carry poses, and every pose *and* every interpolated step
   between them is checked on a scratch copy of the model: grasp-site error within 1 cm and no
   robot geom closer than ``clearance_m`` to a non-object world geom (table, legs, walls,
   chairs, clutter). The robot plans only with the *given* object position and size: object
   geoms (``object_*``) are invisible to the check, as a real robot only knows the object through
   perception. If no candidate passes: ``unreachable``.
3. **Execute in physics.** Joint-space interpolation on the position actuators (Cartesian straight
   lines for approach and lift, sampled every centimetre); open, approach, close (15 N per pad),
   lift 10 cm, retract to a carry pose keeping the hand's pitch, hold 1 s. Every physics step,
   ``data.contact`` is scanned: a robot geom penetrating (dist < 0) a non-object world geom is a
   ``collision`` (the pair is reported, the arm stops where it is). A segment that does not
   converge within its settle time, or a total simulated time above the budget, is ``timeout``.
4. **Judge honestly.** The object actually lifted is found in the model (the ``object_*`` geom
   nearest the given position). Success iff after the hold both finger pads touch it (or its
   centre lies in the gripper's closing region) and it is at least 5 cm above where it rested
   (``lift_height_m``); otherwise ``dropped``.

``seed`` drives the only random element, an optional per-joint calibration offset
(``joint_noise_std``, default 0): the same seed gives the same result; MuJoCo is deterministic.

``world`` needs only ``.model`` (``mujoco.MjModel``) and ``.data`` (``mujoco.MjData``) holding the
robot of :mod:`.hsr`; an optional ``.spec`` that is an :class:`~.hsr.HSRSpec` is used if present.
Frames: map == MuJoCo world frame, SI units, z up.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Literal, Protocol

import mujoco
import numpy as np

from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.sim import hsr
from base_placement.sim.kinematics import (
    PlaneTarget,
    StaticChecker,
    arm_plane_yaw,
    plane_ik,
    robot_world_pairs,
    to_base_frame,
)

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
class _Context:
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


class _Abort(Exception):
    def __init__(self, reason: Reason, detail: str, contact: tuple[str, str] | None = None):
        super().__init__(detail)
        self.reason, self.detail, self.contact = reason, detail, contact


def pickup(
    world: PickupWorld,
    object_position: np.ndarray,
    *,
    object_size: np.ndarray | tuple[float, ...] | None = None,
    seed: int = 0,
    params: PickupParams | None = None,
    grasp: Literal["auto", "top", "side"] = "auto",
    check_collisions: bool = True,
    spec: hsr.HSRSpec | None = None,
    on_step: Callable[[mujoco.MjData], Any] | None = None,
    object_yaw: float | None = None,
) -> PickupResult:
    """Pick up the object at ``object_position`` (map frame, its centre, metres) from where the base is.

    ``object_size`` is (w, d, h) or (width, height) in metres (default 0.05 x 0.05 x 0.10). With
    ``object_yaw`` (rad, map) it is the footprint's (length, width, height), the length side
    along ``object_yaw``: a top grasp then turns the wrist so that the fingers close across the
    footprint's narrow side, and a side grasp closes on the footprint's extent across its
    approach (see :func:`closing`). Without it, the fingers close on the smaller of w and d.
    ``grasp`` restricts the grasp kinds tried. ``check_collisions=False`` skips the static
    collision check of the plan (for testing the run-time collision detection; contacts are always
    watched during execution). ``on_step`` is called with ``data`` every control tick (10 ms), e.g.
    to record frames. Steps ``world.data`` forward; drives the base only within
    ``params.base_slack_m`` (default 0: never).
    """
    params = params or PickupParams()
    rng = np.random.default_rng(seed)
    offsets = rng.normal(0.0, params.joint_noise_std, 5) if params.joint_noise_std > 0 else np.zeros(5)
    ctx, target, size = _prepare(world, object_position, object_size, params, grasp, spec, offsets, on_step,
                                 object_yaw)
    model, data, spec = ctx.model, ctx.data, ctx.spec
    body, rest_z = _match_object(ctx, target)
    kinds: tuple[GraspKind, ...] = ("top", "side") if grasp == "auto" else (grasp,)
    turn, plan, shift = 0.0, None, 0.0
    try:
        _check_contacts(ctx)
        start = hsr.base_pose(model, data)
        yaw = arm_plane_yaw(start.xy, target[:2], spec)
        turn = wrap_angle(yaw - start.yaw)
        if abs(turn) > params.max_turn_rad:
            raise _Abort("unreachable", f"facing the object needs a {math.degrees(turn):.1f} deg turn "
                                        f"(max {math.degrees(params.max_turn_rad):.0f})")
        try:
            plan = plan_grasp(ctx, Pose2D(start.x, start.y, yaw), target, size, kinds, check_collisions)
        except _Abort as stuck:
            if stuck.reason != "unreachable" or params.base_slack_m <= 0:
                raise
            plan, shifted = _plan_with_slack(ctx, start, target, size, kinds, check_collisions, stuck)
            yaw, shift = shifted.yaw, math.hypot(shifted.x - start.x, shifted.y - start.y)
            turn = wrap_angle(yaw - start.yaw)
            _shift_base(ctx, shifted)
        _point_head(ctx, target, yaw)
        _turn_base(ctx, yaw)
        # Re-plan from the pose actually reached (a fraction of a degree off) so the hand is exact.
        plan = plan_grasp(ctx, hsr.base_pose(model, data), target, size, (plan.kind,), check_collisions)
        _execute(ctx, plan)
    except _Abort as abort:
        _freeze_arm(ctx)
        return PickupResult(False, abort.reason, plan.kind if plan else None, _lift(ctx, body, rest_z),
                            _elapsed(ctx), abort.detail, turn, abort.contact, shift)
    return replace(_judge(ctx, plan, body, rest_z, turn), base_shift_m=shift)


def _prepare(world: PickupWorld, object_position, object_size, params: PickupParams, grasp: str,
             spec: hsr.HSRSpec | None, offsets: np.ndarray,
             on_step: Callable[[mujoco.MjData], Any] | None,
             object_yaw: float | None = None) -> tuple[_Context, np.ndarray, np.ndarray]:
    """Validate a pickup request and build its context: ``(ctx, target (3,), size (3,))``.

    Object geoms (``object_*``) are invisible to the static checks: the robot knows the object
    only through the given position and size.
    """
    target = _validated_position(object_position)
    size = _validated_size(object_size)
    if grasp not in ("auto", "top", "side"):
        raise InvalidParameterError(f"grasp must be 'auto', 'top' or 'side', got {grasp!r}")
    if object_yaw is not None and not (isinstance(object_yaw, (int, float)) and math.isfinite(object_yaw)):
        raise InvalidInputError(f"object_yaw must be a finite angle in radians, got {object_yaw!r}")
    model, data = world.model, world.data
    spec = spec or (world.spec if isinstance(getattr(world, "spec", None), hsr.HSRSpec) else hsr.HSRSpec())
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(model.ngeom)]
    ignore = np.array([n.startswith("object_") for n in names], dtype=bool)
    ctx = _Context(model, data, spec, hsr.robot_index(model), params, ignore, offsets, on_step,
                   float(data.time), names, None if object_yaw is None else float(object_yaw))
    return ctx, target, size


def _plan_with_slack(ctx: _Context, start: Pose2D, target: np.ndarray, size: np.ndarray,
                     kinds: tuple[GraspKind, ...], check_collisions: bool, stuck: _Abort
                     ) -> tuple[GraspPlan, Pose2D]:
    """A clear grasp from a base moved at most ``base_slack_m`` along the line to the object
    (nearest offsets first), and the base pose it needs; re-raises ``stuck`` if there is none."""
    params, spec = ctx.params, ctx.spec
    towards = target[:2] - np.asarray(start.xy)
    dist = float(np.linalg.norm(towards))
    if dist < 1e-6:
        raise stuck
    unit = towards / dist
    n = int(math.floor(params.base_slack_m / params.base_slack_step_m + 1e-9))
    offsets = sorted((k * params.base_slack_step_m for k in range(-n, n + 1) if k), key=lambda d: (abs(d), -d))
    checker = StaticChecker(ctx.model, ctx.data, ctx.index, params.clearance_m)
    arm_now = ctx.data.qpos[ctx.index.arm_qpos].copy()
    finger_now = float(ctx.data.qpos[ctx.index.finger_qpos[0]])
    for offset in offsets:  # a loop over <= 50 base placements, each checked statically
        xy = np.asarray(start.xy) + offset * unit
        yaw = arm_plane_yaw(xy, target[:2], spec)
        if abs(wrap_angle(yaw - start.yaw)) > params.max_turn_rad:
            continue
        if not checker.check(start.yaw, arm_now, finger_now, ctx.ignore, base_xy=xy).clear:
            continue  # the base itself would touch something there
        pose = Pose2D(float(xy[0]), float(xy[1]), yaw)
        try:
            return plan_grasp(ctx, pose, target, size, kinds, check_collisions), pose
        except _Abort:
            continue
    raise _Abort("unreachable", f"{stuck.detail}; no clear grasp within the {params.base_slack_m:.2f} m base slack either")


def _shift_base(ctx: _Context, goal: Pose2D) -> None:
    """Drive the base (x/y velocity actuators, heading held) to ``goal``'s position, contacts watched."""
    idx = ctx.index
    limit = 0.2
    for _ in range(int(6.0 / ctx.params.control_dt)):
        err = np.array([goal.x, goal.y]) - ctx.data.qpos[idx.base_qpos[:2]]
        speed = np.linalg.norm(ctx.data.qvel[idx.base_dof[:2]])
        if np.linalg.norm(err) < 0.003 and speed < 0.01:
            ctx.data.ctrl[idx.base_ctrl[:2]] = 0.0
            return
        cmd = 3.0 * err
        norm = np.linalg.norm(cmd)
        ctx.data.ctrl[idx.base_ctrl[:2]] = cmd * (min(norm, limit) / norm if norm > 0 else 0.0)
        _step(ctx)
    ctx.data.ctrl[idx.base_ctrl[:2]] = 0.0
    raise _Abort("timeout", "base did not reach the shifted grasp position")


def static_grasp(
    world: PickupWorld,
    object_position: np.ndarray,
    *,
    object_size: np.ndarray | tuple[float, ...] | None = None,
    params: PickupParams | None = None,
    grasp: Literal["auto", "top", "side"] = "auto",
    spec: hsr.HSRSpec | None = None,
    object_yaw: float | None = None,
) -> tuple[GraspPlan | None, str]:
    """The pickup's static feasibility check alone: from where the base stands now, would
    :func:`pickup` find a clear grasp? Nothing is simulated; ``world.data`` is not changed.

    The same rules as :func:`pickup` up to its first plan: the turn in place (at most
    ``max_turn_rad``), then :func:`plan_grasp` from the turned pose with the collision check.
    Returns ``(plan, "")`` for the grasp the pickup would choose, or ``(None, why)``.
    """
    params = params or PickupParams()
    ctx, target, size = _prepare(world, object_position, object_size, params, grasp, spec, np.zeros(5), None,
                                 object_yaw)
    model, data, spec = ctx.model, ctx.data, ctx.spec
    kinds: tuple[GraspKind, ...] = ("top", "side") if grasp == "auto" else (grasp,)
    start = hsr.base_pose(model, data)
    try:
        yaw = arm_plane_yaw(start.xy, target[:2], spec)
    except InvalidInputError as exc:
        return None, str(exc)
    turn = wrap_angle(yaw - start.yaw)
    if abs(turn) > params.max_turn_rad:
        return None, (f"facing the object needs a {math.degrees(turn):.1f} deg turn "
                      f"(max {math.degrees(params.max_turn_rad):.0f})")
    try:
        return plan_grasp(ctx, Pose2D(start.x, start.y, yaw), target, size, kinds, True), ""
    except _Abort as abort:
        return None, abort.detail


def _validated_position(position: np.ndarray) -> np.ndarray:
    p = np.asarray(position, dtype=float).reshape(-1)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise InvalidInputError(f"object_position must be 3 finite numbers (x, y, z), got {position!r}")
    return p


def _validated_size(size: np.ndarray | tuple[float, ...] | None) -> np.ndarray:
    if size is None:
        return np.array(DEFAULT_OBJECT_SIZE)
    s = np.asarray(size, dtype=float).reshape(-1)
    if s.shape == (2,):
        s = np.array([s[0], s[0], s[1]])
    if s.shape != (3,) or not np.isfinite(s).all() or (s <= 0).any():
        raise InvalidInputError(f"object_size must be (w, d, h) or (width, height), positive metres, got {size!r}")
    return s


def _match_object(ctx: _Context, target: np.ndarray) -> tuple[int | None, float]:
    """The body of the ``object_*`` geom nearest ``target`` (within the match radius) and its z."""
    ids = np.nonzero(ctx.ignore)[0]
    if ids.size == 0:
        return None, 0.0
    dist = np.linalg.norm(ctx.data.geom_xpos[ids] - target, axis=1)
    best = int(np.argmin(dist))
    if dist[best] > ctx.params.object_match_radius:
        return None, 0.0
    body = int(ctx.model.geom_bodyid[ids[best]])
    return body, float(ctx.data.xpos[body][2])


def grasp_targets(kind: GraspKind, s: float, target: np.ndarray, size: np.ndarray, params: PickupParams,
                  spec: hsr.HSRSpec) -> list[PlaneTarget]:
    """Candidate grasp-site poses in the arm plane for the object centre at forward distance ``s``.

    Top: the site ``top_grasp_depth`` below the object's top, kept high enough that the fingertips
    stay 1 cm above the support. Side: at ``side_grasp_height`` of the object's height.
    """
    support = target[2] - size[2] / 2
    top = target[2] + size[2] / 2
    if kind == "top":
        z = max(top - params.top_grasp_depth, support + spec.pad_half_length + 0.01)
        pitches = params.top_pitches_deg
    else:
        z = support + params.side_grasp_height * size[2]
        pitches = params.side_pitches_deg
    return [PlaneTarget(s, z, math.radians(b)) for b in pitches]


def closing(kind: GraspKind, size: np.ndarray, base_yaw: float, object_yaw: float | None,
            spec: hsr.HSRSpec) -> tuple[float, float]:
    """``(width the fingers close on (m), wrist roll (rad))`` for a grasp of ``kind`` from a base
    at ``base_yaw`` (the arm plane's direction, map).

    The fingers close across the arm plane (wrist roll 0), so a side grasp closes on the
    footprint's extent across its approach. A top grasp turns the wrist so that they close across
    the footprint's narrow side: closing direction ``base_yaw - pi/2 - roll`` (map), so ``roll =
    base_yaw - object_yaw``, modulo pi (the fingers are symmetric), brought into the joint's
    range. ``size`` is the footprint's (length, width, height) with its length side along
    ``object_yaw``; with ``object_yaw`` None, (w, d, h) seen from anywhere: the smaller of w and
    d, roll 0.
    """
    if object_yaw is None:
        return float(min(size[0], size[1])), 0.0
    length, width = float(max(size[0], size[1])), float(min(size[0], size[1]))
    axis = object_yaw if size[0] >= size[1] else object_yaw + math.pi / 2
    if kind == "side":
        delta = axis - base_yaw
        return length * abs(math.sin(delta)) + width * abs(math.cos(delta)), 0.0
    roll = (base_yaw - axis + math.pi / 2) % math.pi - math.pi / 2
    lo, hi = spec.wrist_roll_range
    for candidate in (roll, roll + math.pi, roll - math.pi):
        if lo + 0.01 <= candidate <= hi - 0.01:
            return width, candidate
    return width, 0.0


def _footprint_half_extents(size: np.ndarray, object_yaw: float | None) -> tuple[float, float]:
    """Half extents along map x and y of the footprint (its (length, width) of ``size`` along
    ``object_yaw``); with the yaw unknown, of the square any yaw of it could cover."""
    if object_yaw is None:
        half = max(size[0], size[1]) / 2
        return half, half
    c, s = abs(math.cos(object_yaw)), abs(math.sin(object_yaw))
    return (size[0] * c + size[1] * s) / 2, (size[0] * s + size[1] * c) / 2


def plan_grasp(ctx: _Context, pose: Pose2D, target: np.ndarray, size: np.ndarray,
               kinds: tuple[GraspKind, ...], check_collisions: bool) -> GraspPlan:
    """The first candidate (top before side, steepest pitch first) whose whole motion is clear."""
    spec, params = ctx.spec, ctx.params
    local = to_base_frame(pose, target)
    fits = {kind: closing(kind, size, pose.yaw, ctx.object_yaw, spec) for kind in kinds}
    fits = {kind: f for kind, f in fits.items() if f[0] <= spec.max_opening - 0.02}
    if not fits:
        width = min(closing(kind, size, pose.yaw, ctx.object_yaw, spec)[0] for kind in kinds)
        raise _Abort("unreachable", f"object {width:.3f} m wide does not fit the {spec.max_opening:.3f} m gripper")
    keepout = (target, np.array([*_footprint_half_extents(size, ctx.object_yaw), size[2] / 2]))
    checker = StaticChecker(ctx.model, ctx.data, ctx.index, params.clearance_m)
    reasons: list[str] = []
    for kind, (width, roll) in fits.items():
        closed = max(0.0, width / 2 - spec.pad_gap_closed - 0.004)
        for goal in grasp_targets(kind, float(local[0]), target, size, params, spec):
            plan = _plan_candidate(ctx, checker, pose, kind, goal, closed, keepout, check_collisions, reasons,
                                   roll)
            if plan is not None:
                return plan
    why = "; ".join(dict.fromkeys(reasons)) or "no inverse kinematics solution"
    raise _Abort("unreachable", f"no clear grasp from {math.hypot(local[0], local[1]):.3f} m: {why}")


def _plan_candidate(ctx: _Context, checker: StaticChecker, pose: Pose2D, kind: GraspKind, goal: PlaneTarget,
                    closed: float, keepout: tuple[np.ndarray, np.ndarray], check_collisions: bool,
                    reasons: list[str], roll: float = 0.0) -> GraspPlan | None:
    spec, params = ctx.spec, ctx.params
    pre = goal.backed_off(params.pregrasp_distance)
    for q_grasp in plane_ik(spec, goal):
        branch = q_grasp[1]
        q_pre = _same_branch(spec, pre, branch)
        # Lift the full distance if the lift stroke allows, else as much as it does (>= 6 cm).
        lifts = [dz for dz in (params.lift_distance, 0.8 * params.lift_distance, 0.6 * params.lift_distance)
                 if _same_branch(spec, goal.shifted(dz=dz), branch) is not None]
        if q_pre is None or not lifts:
            reasons.append(f"{kind}: pre-grasp or lift out of reach")
            continue
        up = goal.shifted(dz=lifts[0])
        q_up = _same_branch(spec, up, branch)
        approach = _cartesian(spec, pre, goal, branch, params)
        lift = _cartesian(spec, goal, up, branch, params)
        if approach is None or lift is None:
            reasons.append(f"{kind}: straight approach leaves the workspace")
            continue
        if roll:  # the wrist turned for the whole reach, grasp and lift (roll does not move the grasp site)
            q_pre, q_up = _rolled(q_pre, roll), _rolled(q_up, roll)
            approach, lift = _rolled(approach, roll), _rolled(lift, roll)
        open_ = spec.finger_stroke
        start = np.append(ctx.data.qpos[ctx.index.arm_qpos], ctx.data.qpos[ctx.index.finger_qpos[0]])
        for mode in ("direct", "staged", "raised"):
            to_pre = _to_pregrasp(spec, params, start, np.append(q_pre, open_), mode)
            retract = _interpolate(np.append(q_up, closed),
                                   np.append(_rolled(_carry(spec, q_up, goal.beta), roll), closed), params)
            plan = GraspPlan(kind, goal.beta, pose.yaw, to_pre, _with_finger(approach, open_),
                             _with_finger(lift, closed), retract, closed)
            problem = _verify(ctx, checker, pose, plan, goal, check_collisions, keepout)
            if problem is None:
                return plan
            reasons.append(f"{kind}: {problem}")
    if not plane_ik(spec, goal):
        reasons.append(f"{kind}: out of reach")
    return None


def _same_branch(spec: hsr.HSRSpec, target: PlaneTarget, flex: float) -> np.ndarray | None:
    sols = plane_ik(spec, target)
    if not sols:
        return None
    return min(sols, key=lambda q: abs(q[1] - flex))


def _cartesian(spec: hsr.HSRSpec, a: PlaneTarget, b: PlaneTarget, flex: float, params: PickupParams) -> np.ndarray | None:
    """Joint path (K, 5) along the straight line a -> b, IK every ~1 cm, densified for control."""
    n = max(2, int(math.ceil(math.hypot(b.s - a.s, b.z - a.z) / 0.01)) + 1)
    qs = []
    for t in np.linspace(0.0, 1.0, n):
        q = _same_branch(spec, PlaneTarget(a.s + t * (b.s - a.s), a.z + t * (b.z - a.z), a.beta), flex)
        if q is None or (qs and abs(q[1] - flex) > 0.35):  # out of reach, or a jump to the other branch
            return None
        qs.append(q)
        flex = q[1]
    step = 0.01 / params.cartesian_speed  # seconds per centimetre
    return np.concatenate([_interpolate(p, q, params, min_duration=step) for p, q in zip(qs[:-1], qs[1:])])


def _rolled(q: np.ndarray, roll: float) -> np.ndarray:
    """Arm joints (5,) or a path of them (K, 5) with the wrist roll set to ``roll`` (rad)."""
    q = np.array(q, dtype=float)
    q[..., 4] = roll
    return q


def _with_finger(path: np.ndarray, finger: float) -> np.ndarray:
    return np.column_stack([path, np.full(len(path), finger)])


def _carry(spec: hsr.HSRSpec, q_up: np.ndarray, beta: float) -> np.ndarray:
    """Arm as upright as the wrist limit allows while the hand keeps pitch ``beta`` (same lift)."""
    theta_up = -q_up[1]
    theta = min(theta_up, max(0.0, math.pi / 2 + beta + spec.wrist_flex_range[0] + 0.05))
    return np.array([q_up[0], -theta, 0.0, theta - math.pi / 2 - beta, 0.0])


def _to_pregrasp(spec: hsr.HSRSpec, params: PickupParams, start: np.ndarray, goal: np.ndarray,
                 mode: Literal["direct", "staged", "raised"]) -> np.ndarray:
    """Joint path from the current arm pose to pre-grasp; rows are (5 arm joints, finger).

    ``direct``: one joint-space line (fastest). ``staged``: lift first, then swing the arm.
    ``raised``: lift to the top of the stroke, swing there, then come down (for when the others
    would sweep the hand through the table). The static check picks the first that is clear.
    """
    if mode == "direct":
        return _interpolate(start, goal, params)
    top = spec.arm_lift_range[1] - 0.005
    high = top if mode == "raised" else max(start[0], goal[0])
    a = start.copy()
    a[0] = high
    b = goal.copy()
    b[0] = high
    return np.concatenate([_interpolate(start, a, params), _interpolate(a, b, params), _interpolate(b, goal, params)])


def _interpolate(a: np.ndarray, b: np.ndarray, params: PickupParams, min_duration: float = 0.0) -> np.ndarray:
    """Rows from a (excluded) to b (included), one per control tick, at the joint speed limits."""
    speed = np.full(len(a), params.joint_speed)
    speed[0] = params.lift_speed
    if len(a) == 6:
        speed[5] = 0.1  # finger, m/s
    duration = max(float(np.max(np.abs(b - a) / speed)), min_duration)
    n = max(1, int(math.ceil(duration / params.control_dt)))
    t = np.arange(1, n + 1)[:, None] / n
    return a + t * (b - a)


def _verify(ctx: _Context, checker: StaticChecker, pose: Pose2D, plan: GraspPlan, goal: PlaneTarget,
            check_collisions: bool, keepout: tuple[np.ndarray, np.ndarray]) -> str | None:
    """None if the plan is clear, else what is wrong with it.

    Every other row of every path is checked against the non-object world geoms; the reach path
    (stow to pre-grasp) must also keep the robot's bounding spheres off the perceived object box.
    """
    expected = _site_in_map(ctx.spec, pose, goal)
    q_grasp = plan.approach[-1]
    base = np.array([pose.x, pose.y])
    site = checker.check(pose.yaw, q_grasp[:5], q_grasp[5], ctx.ignore, expected, base_xy=base)
    if site.site_error > ctx.params.site_tolerance_m:
        return f"grasp site off by {site.site_error:.3f} m"
    if not check_collisions:
        return None
    for name, path in (("reach", plan.to_pregrasp), ("approach", plan.approach), ("lift", plan.lift),
                       ("retract", plan.retract)):
        box = keepout if name == "reach" else None
        for row in np.vstack([path[::2], path[-1:]]):
            result = checker.check(pose.yaw, row[:5], row[5], ctx.ignore, keepout=box, base_xy=base)
            if not result.clear:
                return f"{name} brings {result.robot_geom} too close to {result.world_geom}"
    return None


def _site_in_map(spec: hsr.HSRSpec, pose: Pose2D, goal: PlaneTarget) -> np.ndarray:
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return np.array([pose.x + c * goal.s - s * spec.arm_offset_y, pose.y + s * goal.s + c * spec.arm_offset_y, goal.z])


# --- execution in physics ----------------------------------------------------------------------

def _elapsed(ctx: _Context) -> float:
    return float(ctx.data.time) - ctx.t0


def _check_contacts(ctx: _Context) -> None:
    pairs = robot_world_pairs(ctx.data, ctx.index.robot_geoms, ctx.ignore)
    hits = pairs[pairs[:, 2] < 0.0]
    if len(hits):
        worst = hits[int(np.argmin(hits[:, 2]))]
        robot, other = ctx.names[int(worst[0])], ctx.names[int(worst[1])]
        raise _Abort("collision", f"{robot} hit {other} ({worst[2] * 1000:.1f} mm deep) at t={_elapsed(ctx):.2f} s",
                     (robot, other))


def _step(ctx: _Context, ticks: int = 1) -> None:
    """Advance ``ticks`` control ticks, checking contacts after every physics step."""
    substeps = max(1, int(round(ctx.params.control_dt / ctx.model.opt.timestep)))
    for _ in range(ticks):
        for _ in range(substeps):
            mujoco.mj_step(ctx.model, ctx.data)
            if ctx.data.ncon:
                _check_contacts(ctx)
        if ctx.on_step is not None:
            ctx.on_step(ctx.data)
        if _elapsed(ctx) > ctx.params.time_budget_s:
            raise _Abort("timeout", f"pickup exceeded its {ctx.params.time_budget_s:.0f} s budget")


def _command(ctx: _Context, row: np.ndarray) -> None:
    idx = ctx.index
    arm = row[:5] + ctx.offsets
    lim = np.array([ctx.model.actuator_ctrlrange[i] for i in idx.arm_ctrl])
    ctx.data.ctrl[idx.arm_ctrl] = np.clip(arm, lim[:, 0], lim[:, 1])
    ctx.data.ctrl[idx.gripper_ctrl] = row[5]


def _track(ctx: _Context, path: np.ndarray, name: str) -> None:
    """Command ``path`` one row per tick, then wait for the arm to settle on its last row."""
    for row in path:
        _command(ctx, row)
        _step(ctx)
    goal = path[-1, :5] + ctx.offsets
    tol = np.array([0.003, 0.02, 0.02, 0.02, 0.02])
    ticks = int(ctx.params.settle_s / ctx.params.control_dt)
    for _ in range(ticks):
        err = np.abs(ctx.data.qpos[ctx.index.arm_qpos] - goal)
        if np.all(err < tol):
            return
        _step(ctx)
    err = np.abs(ctx.data.qpos[ctx.index.arm_qpos] - goal)
    raise _Abort("timeout", f"{name} did not converge (joint errors {np.round(err, 3).tolist()})")


def _point_head(ctx: _Context, target: np.ndarray, yaw: float) -> None:
    spec, idx = ctx.spec, ctx.index
    pose = hsr.base_pose(ctx.model, ctx.data)
    local = to_base_frame(Pose2D(pose.x, pose.y, yaw), target)
    pan = math.atan2(local[1], local[0])
    tilt = -math.atan2(spec.camera_height_at_zero_tilt - local[2], math.hypot(local[0], local[1]))
    ctx.data.ctrl[idx.head_ctrl] = np.clip([pan, tilt], [spec.head_pan_range[0], spec.head_tilt_range[0]],
                                           [spec.head_pan_range[1], spec.head_tilt_range[1]])


def _turn_base(ctx: _Context, yaw: float) -> None:
    """Turn in place to ``yaw`` with the yaw velocity actuator (x/y velocity commands stay 0)."""
    idx = ctx.index
    ctx.data.ctrl[idx.base_ctrl] = 0.0
    limit = ctx.model.actuator_ctrlrange[idx.base_ctrl[2], 1]
    for _ in range(int(4.0 / ctx.params.control_dt)):
        err = wrap_angle(yaw - ctx.data.qpos[idx.base_qpos[2]])
        rate = ctx.data.qvel[idx.base_dof[2]]
        if abs(err) < 0.002 and abs(rate) < 0.01:
            ctx.data.ctrl[idx.base_ctrl[2]] = 0.0
            return
        ctx.data.ctrl[idx.base_ctrl[2]] = float(np.clip(6.0 * err, -min(1.0, limit), min(1.0, limit)))
        _step(ctx)
    ctx.data.ctrl[idx.base_ctrl[2]] = 0.0
    raise _Abort("timeout", "base did not reach the grasp heading")


def _close_gripper(ctx: _Context) -> None:
    idx = ctx.index
    ctx.data.ctrl[idx.gripper_ctrl] = 0.0
    for tick in range(int(1.0 / ctx.params.control_dt)):
        _step(ctx)
        if tick > 15 and abs(ctx.data.qvel[idx.finger_dof[0]]) < 0.002:
            break
    _step(ctx, 10)  # let the grip settle
    ctx.data.ctrl[idx.gripper_ctrl] = 0.0


def _execute(ctx: _Context, plan: GraspPlan) -> None:
    _track(ctx, plan.to_pregrasp, "reach")
    _track(ctx, plan.approach, "approach")
    _close_gripper(ctx)
    closing = np.column_stack([plan.lift[:, :5], np.zeros(len(plan.lift))])  # keep squeezing
    _track(ctx, closing, "lift")
    retract = np.column_stack([plan.retract[:, :5], np.zeros(len(plan.retract))])
    _track(ctx, retract, "retract")
    _step(ctx, int(round(ctx.params.hold_s / ctx.params.control_dt)))


def _freeze_arm(ctx: _Context) -> None:
    """Hold the arm where it is (after an abort) and stop the base."""
    idx = ctx.index
    ctx.data.ctrl[idx.arm_ctrl] = ctx.data.qpos[idx.arm_qpos]
    ctx.data.ctrl[idx.base_ctrl] = 0.0


def _lift(ctx: _Context, body: int | None, rest_z: float) -> float:
    return 0.0 if body is None else float(ctx.data.xpos[body][2] - rest_z)


def _judge(ctx: _Context, plan: GraspPlan, body: int | None, rest_z: float, turn: float) -> PickupResult:
    kind, elapsed = plan.kind, _elapsed(ctx)
    head = f"{kind} grasp (pitch {math.degrees(plan.pitch):.0f} deg, turned {math.degrees(turn):+.1f} deg)"
    if body is None:
        return PickupResult(False, "dropped", kind, 0.0, elapsed,
                            f"{head}: no object within {ctx.params.object_match_radius:.2f} m of the given position", turn)
    lift = _lift(ctx, body, rest_z)
    held, how = _held(ctx, body)
    if held and lift >= ctx.params.success_lift_m:
        return PickupResult(True, None, kind, lift, elapsed, f"{head}: lifted {lift:.3f} m, {how}", turn)
    return PickupResult(False, "dropped", kind, lift, elapsed,
                        f"{head}: object {'held' if held else 'not in the gripper'} ({how}), lifted {lift:.3f} m", turn)


def _held(ctx: _Context, body: int) -> tuple[bool, str]:
    """Whether the object ``body`` is between the fingers: both pads touch it, or its centre lies
    in the closing region (hand frame: within the pads' extent, between their inner faces)."""
    m, d, idx = ctx.model, ctx.data, ctx.index
    n = d.ncon
    geom = np.asarray(d.contact.geom[:n], dtype=int).reshape(-1, 2)
    on_body = m.geom_bodyid[geom] == body
    touching = [bool(np.any((geom == pad).any(axis=1) & on_body.any(axis=1))) for pad in idx.pad_geoms]
    if all(touching):
        return True, "both pads touch it"
    site = idx.grasp_site
    local = d.site_xmat[site].reshape(3, 3).T @ (d.xpos[body] - d.site_xpos[site])
    spec = ctx.spec
    half_open = spec.pad_gap_closed + float(d.qpos[idx.finger_qpos[0]])
    inside = (abs(local[0]) <= spec.finger_half_width + 0.01 and abs(local[1]) <= half_open
              and abs(local[2]) <= spec.pad_half_length + 0.01)
    return inside, "centre between the pads" if inside else f"pads touching: {touching}"
