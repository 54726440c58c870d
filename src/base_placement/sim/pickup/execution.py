"""Steps 1, 3 and 4 of the pickup, in physics: turn (and shuffle within the slack), execute the
plan on the position actuators with every contact watched, and judge whether the object is held.

See :mod:`base_placement.sim.pickup` for the behaviour as a whole. ``world.data`` is stepped
forward; a robot geom penetrating a non-object world geom is a ``collision``, a segment that does
not settle or a run over its time budget a ``timeout``. Map frame, SI units, z up.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any, Literal

import mujoco
import numpy as np

from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.sim import hsr
from base_placement.sim.kinematics import StaticChecker, arm_plane_yaw, robot_world_pairs, to_base_frame
from base_placement.sim.pickup.contract import (
    GraspKind,
    GraspPlan,
    PickupAbort,
    PickupContext,
    PickupParams,
    PickupResult,
    PickupWorld,
    match_object,
    prepare,
    step_watched,
)
from base_placement.sim.pickup.planning import plan_grasp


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
    ctx, target, size = prepare(world, object_position, object_size, params, grasp, spec, offsets, on_step,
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
            raise PickupAbort("unreachable", f"facing the object needs a {math.degrees(turn):.1f} deg turn "
                                        f"(max {math.degrees(params.max_turn_rad):.0f})")
        try:
            plan = plan_grasp(ctx, Pose2D(start.x, start.y, yaw), target, size, kinds, check_collisions)
        except PickupAbort as stuck:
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
    except PickupAbort as abort:
        _freeze_arm(ctx)
        return PickupResult(False, abort.reason, plan.kind if plan else None, _lift(ctx, body, rest_z),
                            _elapsed(ctx), abort.detail, turn, abort.contact, shift)
    return replace(_judge(ctx, plan, body, rest_z, turn), base_shift_m=shift)


def _plan_with_slack(ctx: PickupContext, start: Pose2D, target: np.ndarray, size: np.ndarray,
                     kinds: tuple[GraspKind, ...], check_collisions: bool, stuck: PickupAbort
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
        except PickupAbort:
            continue
    raise PickupAbort("unreachable", f"{stuck.detail}; no clear grasp within the {params.base_slack_m:.2f} m base slack either")


def _shift_base(ctx: PickupContext, goal: Pose2D) -> None:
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
    raise PickupAbort("timeout", "base did not reach the shifted grasp position")


def _match_object(ctx: PickupContext, target: np.ndarray) -> tuple[int | None, float]:
    """The body of the ``object_*`` geom nearest ``target`` (within the match radius) and its z."""
    return match_object(ctx.model, ctx.data, ctx.ignore, target, ctx.params.object_match_radius)


def _elapsed(ctx: PickupContext) -> float:
    return float(ctx.data.time) - ctx.t0


def _check_contacts(ctx: PickupContext) -> None:
    pairs = robot_world_pairs(ctx.data, ctx.index.robot_geoms, ctx.ignore)
    hits = pairs[pairs[:, 2] < 0.0]
    if len(hits):
        worst = hits[int(np.argmin(hits[:, 2]))]
        robot, other = ctx.names[int(worst[0])], ctx.names[int(worst[1])]
        raise PickupAbort("collision", f"{robot} hit {other} ({worst[2] * 1000:.1f} mm deep) at t={_elapsed(ctx):.2f} s",
                     (robot, other))


def _step(ctx: PickupContext, ticks: int = 1) -> None:
    """Advance ``ticks`` control ticks, checking contacts after every physics step."""
    step_watched(ctx.model, ctx.data, ctx.params, ticks, lambda: _check_contacts(ctx), ctx.on_step,
                 lambda: _elapsed(ctx))


def _command(ctx: PickupContext, row: np.ndarray) -> None:
    idx = ctx.index
    arm = row[:5] + ctx.offsets
    lim = np.array([ctx.model.actuator_ctrlrange[i] for i in idx.arm_ctrl])
    ctx.data.ctrl[idx.arm_ctrl] = np.clip(arm, lim[:, 0], lim[:, 1])
    ctx.data.ctrl[idx.gripper_ctrl] = row[5]


def _track(ctx: PickupContext, path: np.ndarray, name: str) -> None:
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
    raise PickupAbort("timeout", f"{name} did not converge (joint errors {np.round(err, 3).tolist()})")


def _point_head(ctx: PickupContext, target: np.ndarray, yaw: float) -> None:
    spec, idx = ctx.spec, ctx.index
    pose = hsr.base_pose(ctx.model, ctx.data)
    local = to_base_frame(Pose2D(pose.x, pose.y, yaw), target)
    pan = math.atan2(local[1], local[0])
    tilt = -math.atan2(spec.camera_height_at_zero_tilt - local[2], math.hypot(local[0], local[1]))
    ctx.data.ctrl[idx.head_ctrl] = np.clip([pan, tilt], [spec.head_pan_range[0], spec.head_tilt_range[0]],
                                           [spec.head_pan_range[1], spec.head_tilt_range[1]])


def _turn_base(ctx: PickupContext, yaw: float) -> None:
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
    raise PickupAbort("timeout", "base did not reach the grasp heading")


def _close_gripper(ctx: PickupContext) -> None:
    idx = ctx.index
    ctx.data.ctrl[idx.gripper_ctrl] = 0.0
    for tick in range(int(1.0 / ctx.params.control_dt)):
        _step(ctx)
        if tick > 15 and abs(ctx.data.qvel[idx.finger_dof[0]]) < 0.002:
            break
    _step(ctx, 10)  # let the grip settle
    ctx.data.ctrl[idx.gripper_ctrl] = 0.0


def _execute(ctx: PickupContext, plan: GraspPlan) -> None:
    _track(ctx, plan.to_pregrasp, "reach")
    _track(ctx, plan.approach, "approach")
    _close_gripper(ctx)
    closing = np.column_stack([plan.lift[:, :5], np.zeros(len(plan.lift))])  # keep squeezing
    _track(ctx, closing, "lift")
    retract = np.column_stack([plan.retract[:, :5], np.zeros(len(plan.retract))])
    _track(ctx, retract, "retract")
    _step(ctx, int(round(ctx.params.hold_s / ctx.params.control_dt)))


def _freeze_arm(ctx: PickupContext) -> None:
    """Hold the arm where it is (after an abort) and stop the base."""
    idx = ctx.index
    ctx.data.ctrl[idx.arm_ctrl] = ctx.data.qpos[idx.arm_qpos]
    ctx.data.ctrl[idx.base_ctrl] = 0.0


def _lift(ctx: PickupContext, body: int | None, rest_z: float) -> float:
    return 0.0 if body is None else float(ctx.data.xpos[body][2] - rest_z)


def _judge(ctx: PickupContext, plan: GraspPlan, body: int | None, rest_z: float, turn: float) -> PickupResult:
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


def _held(ctx: PickupContext, body: int) -> tuple[bool, str]:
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
