"""Step 2 of the pickup, static: a grasp whose whole motion is clear, planned before anything moves.

Top grasps first (approach pitch 90 deg down to 45 deg), then side grasps (0 to 30 deg); each
candidate solved in closed form (:mod:`base_placement.sim.kinematics`) for pre-grasp, grasp,
lift and carry, and every pose and interpolated step checked on a scratch copy of the model
(:class:`~base_placement.sim.kinematics.StaticChecker`): the grasp site within
``site_tolerance_m`` and no robot geom closer than ``clearance_m`` to a non-object world geom.
:func:`static_grasp` is that check alone, from where the base stands (the reach model and the
oracle use it); :func:`plan_grasp` is what :func:`~base_placement.sim.pickup.execution.pickup`
runs. Map frame, metres, radians; joint paths one row per control tick (5 arm joints, finger).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from base_placement.core.errors import InvalidInputError
from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.sim import hsr
from base_placement.sim.kinematics import PlaneTarget, StaticChecker, arm_plane_yaw, plane_ik, to_base_frame
from base_placement.sim.pickup.contract import (
    GraspKind,
    GraspPlan,
    PickupAbort,
    PickupContext,
    PickupParams,
    PickupWorld,
    prepare,
)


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
    ctx, target, size = prepare(world, object_position, object_size, params, grasp, spec, np.zeros(5), None,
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
    except PickupAbort as abort:
        return None, abort.detail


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


def footprint_half_extents(size: np.ndarray, object_yaw: float | None) -> tuple[float, float]:
    """Half extents along map x and y of the footprint (its (length, width) of ``size`` along
    ``object_yaw``); with the yaw unknown, of the square any yaw of it could cover."""
    if object_yaw is None:
        half = max(size[0], size[1]) / 2
        return half, half
    c, s = abs(math.cos(object_yaw)), abs(math.sin(object_yaw))
    return (size[0] * c + size[1] * s) / 2, (size[0] * s + size[1] * c) / 2


def plan_grasp(ctx: PickupContext, pose: Pose2D, target: np.ndarray, size: np.ndarray,
               kinds: tuple[GraspKind, ...], check_collisions: bool) -> GraspPlan:
    """The first candidate (top before side, steepest pitch first) whose whole motion is clear."""
    spec, params = ctx.spec, ctx.params
    local = to_base_frame(pose, target)
    fits = {kind: closing(kind, size, pose.yaw, ctx.object_yaw, spec) for kind in kinds}
    fits = {kind: f for kind, f in fits.items() if f[0] <= spec.max_opening - 0.02}
    if not fits:
        width = min(closing(kind, size, pose.yaw, ctx.object_yaw, spec)[0] for kind in kinds)
        raise PickupAbort("unreachable", f"object {width:.3f} m wide does not fit the {spec.max_opening:.3f} m gripper")
    keepout = (target, np.array([*footprint_half_extents(size, ctx.object_yaw), size[2] / 2]))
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
    raise PickupAbort("unreachable", f"no clear grasp from {math.hypot(local[0], local[1]):.3f} m: {why}")


def _plan_candidate(ctx: PickupContext, checker: StaticChecker, pose: Pose2D, kind: GraspKind, goal: PlaneTarget,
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


def _verify(ctx: PickupContext, checker: StaticChecker, pose: Pose2D, plan: GraspPlan, goal: PlaneTarget,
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
