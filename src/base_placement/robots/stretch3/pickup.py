"""Stretch 3's pickup in the simulator: turn in place, check statically, then reach, grasp, lift.

The same behaviour, contract and reasons as the HSR-like robot's
(:mod:`base_placement.sim.pickup`: :class:`~base_placement.sim.pickup.PickupResult`,
:class:`~base_placement.sim.pickup.PickupParams`), for the lift-and-telescoping arm of
:mod:`.sim_model`:

1. **Turn.** The arm reaches along base -y and the gripper works in the plane x = -0.0213 m of
   ``base_link`` (``stretch_base``): the base turns in place (``base_yaw_vel``) so that plane
   passes through the object, by at most ``params.max_turn_rad`` (else ``unreachable``).
2. **Check statically** with the reach model's own check
   (:func:`base_placement.robots.stretch3.reach_model.cell_grasp`, top grasps first, then side),
   run on a scratch copy of the world's model: the world's real geoms (table, legs, chairs,
   clutter, walls) instead of the reach model's slab; object geoms (``object_*``) and the floor
   are invisible to it. None clear: ``unreachable``.
3. **Execute** on the position actuators, the phases of
   :mod:`base_placement.core.telescoping`: raise the lift with the wrist folded, unfold the wrist
   (yaw 0), pitch (opening the fingers), extend to the pre-grasp, approach, close (about 15 N per
   finger), lift ``lift_distance``, retract, hold ``hold_s``. Joint-space interpolation, one
   command per ``control_dt``; every physics step a robot geom penetrating (dist < 0) a
   non-object world geom is a ``collision`` (the pair is reported, the arm stops); a segment not
   converged ``settle_s`` after its last command, or a run over ``time_budget_s``, a ``timeout``.
4. **Judge.** Success iff after the hold the object (the body of the ``object_*`` geom nearest
   the given position) touches both fingers or has its centre at the grasp centre (within
   ``HELD_RADIUS``), and is at least ``success_lift_m`` above where it rested; else ``dropped``.

Frames and units: map == MuJoCo world frame, SI units (m, rad, s), z up. Arm frame as in
:mod:`base_placement.core.telescoping` (``s`` along the reach direction from the base origin,
``z`` up from the floor). ``seed`` drives only the optional per-joint calibration offsets
(``params.joint_noise_std``); MuJoCo is deterministic, so a seed gives one result.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import mujoco
import numpy as np

from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.core.telescoping import TelescopingArm
from base_placement.robots.stretch3 import model as stretch
from base_placement.robots.stretch3 import reach_model as reach
from base_placement.robots.stretch3 import sim_model as sim
from base_placement.sim.pickup.contract import (
    PickupAbort,
    PickupParams,
    PickupResult,
    match_object,
    step_watched,
    validated_position,
    validated_size,
)

#: The object counts as held when its centre is this near the grasp centre (m).
HELD_RADIUS = 0.04
#: Gripper command while squeezing (rad; beyond contact, so the force limit sets the grip).
FINGER_SQUEEZE = -0.3
#: Convergence tolerance per command (lift, extension, wrist yaw, pitch, finger).
TOLERANCE = np.array([0.004, 0.006, 0.03, 0.03, 0.05])
#: Joints of a motion row (lift, extension, wrist yaw, pitch, finger); extension is split over the segments.
ROW_JOINTS = (stretch.LIFT, "extension", stretch.WRIST_YAW, stretch.WRIST_PITCH, stretch.FINGERS[1])


@lru_cache(maxsize=1)
def telescoping_arm() -> TelescopingArm:
    """Stretch 3's measured arm (:func:`~base_placement.robots.stretch3.reach_model.measure_arm`)."""
    return reach.measure_arm()


@dataclass
class _Ctx:
    """One pickup's model, data, masks and state."""

    model: mujoco.MjModel
    data: mujoco.MjData
    params: PickupParams
    robot: np.ndarray  # (ngeom,) bool: robot geoms
    ignore: np.ndarray  # (ngeom,) bool: object geoms
    offsets: np.ndarray  # (5,) calibration offsets added to the commands
    on_step: Callable[[mujoco.MjData], Any] | None
    t0: float

    def qadr(self, joint: str) -> int:
        return int(self.model.jnt_qposadr[self.model.joint(joint).id])

    def elapsed(self) -> float:
        return float(self.data.time) - self.t0


def _context(world, params: PickupParams, seed: int, on_step) -> _Ctx:
    m, d = world.model, world.data
    base = m.body(sim.BASE_BODY).id
    robot = m.body_rootid[m.geom_bodyid] == m.body_rootid[base]
    ignore = np.array([m.geom(i).name.startswith("object_") for i in range(m.ngeom)])
    rng = np.random.default_rng(seed)
    offsets = rng.normal(0.0, params.joint_noise_std, 5) if params.joint_noise_std > 0 else np.zeros(5)
    offsets[4] = 0.0  # no offset on the gripper
    return _Ctx(m, d, params, robot, ignore, offsets, on_step, float(d.time))


# -- step 1: the turn ---------------------------------------------------------------------------
def base_pose(ctx: _Ctx) -> Pose2D:
    x, y, yaw = (float(ctx.data.qpos[ctx.qadr(j)]) for j in sim.BASE_JOINTS)
    return Pose2D(x, y, wrap_angle(yaw))


def plane_yaw(base_xy, target, offset_y: float) -> float:
    """Base yaw (rad, map) that puts the gripper plane (x = ``offset_y`` in the base frame, arm
    along -y) through ``target``; raises ``unreachable`` inside the offset."""
    dx, dy = float(target[0] - base_xy[0]), float(target[1] - base_xy[1])
    dist = math.hypot(dx, dy)
    if dist <= abs(offset_y) + 1e-6:
        raise PickupAbort("unreachable", f"the object is {dist:.3f} m from the base centre")
    s = math.sqrt(dist * dist - offset_y * offset_y)
    return wrap_angle(math.atan2(dy, dx) - math.atan2(-s, offset_y))


# -- step 2: the static check on the world's geoms -------------------------------------------------
class WorldCheckRobot:
    """:class:`~base_placement.robots.stretch3.reach_model.CheckRobot`'s interface on a scratch
    copy of the world's model, the base at ``pose``: ``pose``, ``grasp_sz`` (arm frame),
    ``solve``, ``clear`` (no robot geom within ``clearance`` of a non-object, non-floor geom)."""

    def __init__(self, ctx: _Ctx, pose: Pose2D, clearance: float) -> None:
        m = self.model = copy.deepcopy(ctx.model)
        hidden = ctx.ignore | (np.arange(m.ngeom) == m.geom("floor").id)
        m.geom_contype[hidden], m.geom_conaffinity[hidden] = 0, 0
        m.geom_margin[ctx.robot] = clearance
        self.robot_geoms = ctx.robot
        self.data = mujoco.MjData(m)
        self.data.qpos[:] = ctx.data.qpos
        self.base = pose
        for joint, value in zip(sim.BASE_JOINTS, (pose.x, pose.y, pose.yaw)):
            self.data.qpos[ctx.qadr(joint)] = value
        self.lift, self.yaw, self.pitch = (ctx.qadr(j) for j in (stretch.LIFT, stretch.WRIST_YAW, stretch.WRIST_PITCH))
        self.arm = [ctx.qadr(j) for j in stretch.ARM_SEGMENTS]
        self.fingers = [ctx.qadr(j) for j in stretch.FINGERS]
        self.grasp = m.body(stretch.GRASP_CENTER).id
        self.pitch_range = tuple(m.jnt_range[m.joint(stretch.WRIST_PITCH).id])
        self.lift_range = tuple(m.jnt_range[m.joint(stretch.LIFT).id])
        self.max_extension = float(sum(m.jnt_range[m.joint(j).id][1] for j in stretch.ARM_SEGMENTS))

    def pose(self, lift: float, ext: float, yaw: float = 0.0, pitch: float = 0.0, finger: float = 0.0) -> None:
        d = self.data
        d.qpos[self.lift], d.qpos[self.arm] = lift, ext / len(self.arm)
        d.qpos[self.yaw], d.qpos[self.pitch], d.qpos[self.fingers] = yaw, pitch, finger
        mujoco.mj_kinematics(self.model, d)

    def grasp_sz(self) -> tuple[float, float]:
        p = self.data.xpos[self.grasp]
        c, s = math.cos(self.base.yaw), math.sin(self.base.yaw)
        dx, dy = p[0] - self.base.x, p[1] - self.base.y
        return -float(-s * dx + c * dy), float(p[2])

    solve = reach.CheckRobot.solve

    def clear(self, q: tuple[float, ...]) -> bool:
        self.pose(*q)
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        geom = np.asarray(self.data.contact.geom[:n], dtype=int).reshape(-1, 2)
        return not bool(self.robot_geoms[geom].any())


@dataclass(frozen=True)
class StretchPlan:
    """A statically clear grasp: its kind, the base yaw, and the waypoints (lift, extension,
    wrist yaw, pitch, finger) of raise, unfold, pitch, extend, approach, lift, retract."""

    kind: str
    yaw: float
    pitch: float
    waypoints: tuple[tuple[float, ...], ...]


def _waypoints(start: tuple[float, float], pre: tuple[float, float], grasp: tuple[float, float], pitch: float,
               lift_distance: float) -> tuple[tuple[float, ...], ...]:
    """The pickup's waypoints (as :func:`~base_placement.robots.stretch3.reach_model.motion`),
    the fingers squeezing from the grasp on."""
    (l_s, y_s), (l_p, e_p), (l_g, e_g) = start, pre, grasp
    op, sq, l_up = reach.FINGER_OPEN, FINGER_SQUEEZE, l_g + lift_distance
    return ((l_p, 0.0, y_s, 0.0, 0.0), (l_p, 0.0, 0.0, 0.0, 0.0), (l_p, 0.0, 0.0, pitch, op),
            (l_p, e_p, 0.0, pitch, op), (l_g, e_g, 0.0, pitch, op), (l_g, e_g, 0.0, pitch, sq),
            (l_up, e_g, 0.0, pitch, sq), (l_up, 0.0, 0.0, pitch, sq))


def plan(ctx: _Ctx, pose: Pose2D, target: np.ndarray, size: np.ndarray, kinds: tuple[str, ...]) -> StretchPlan:
    """The first kind whose whole motion passes the reach model's check from ``pose``, or
    ``unreachable`` (the reasons of every kind in the detail)."""
    arm = telescoping_arm()
    robot = WorldCheckRobot(ctx, pose, reach.CLEARANCE)
    dist = math.hypot(target[0] - pose.x, target[1] - pose.y)
    support, height = float(target[2] - size[2] / 2.0), float(size[2])
    why = []
    for kind in kinds:
        ok, reason = reach.cell_grasp(robot, arm, support, height, dist, kind)
        if ok:
            return StretchPlan(kind, pose.yaw, *_joint_plan(ctx, robot, arm, dist, support, height, kind))
        why.append(f"{kind}: {reason}")
    raise PickupAbort("unreachable", f"no clear grasp at {dist:.3f} m ({'; '.join(why)})")


def _joint_plan(ctx: _Ctx, robot: WorldCheckRobot, arm: TelescopingArm, dist: float, support: float,
                height: float, kind: str) -> tuple[float, tuple[tuple[float, ...], ...]]:
    """(joint pitch, waypoints) of a grasp that passed the check (as ``cell_grasp`` solves it)."""
    s = math.sqrt(dist * dist - arm.offset_y ** 2)
    z = float(arm.grasp_height(kind, support, height))
    beta = reach.PITCH[kind]
    pitch = max(-beta, robot.pitch_range[0])
    us, uz, p = math.cos(beta), -math.sin(beta), arm.pregrasp_distance
    grasp = robot.solve(s, z, pitch)
    pre = robot.solve(s - p * us, z - p * uz, pitch)
    q = ctx.data.qpos
    start = (float(q[ctx.qadr(stretch.LIFT)]), float(q[ctx.qadr(stretch.WRIST_YAW)]))
    return pitch, _waypoints(start, pre, grasp, pitch, arm.lift_distance)


# -- step 3: execution in physics ----------------------------------------------------------------
def _check_contacts(ctx: _Ctx) -> None:
    d = ctx.data
    n = d.ncon
    geom = np.asarray(d.contact.geom[:n], dtype=int).reshape(-1, 2)
    dist = np.asarray(d.contact.dist[:n], dtype=float)
    r = ctx.robot[geom]
    robot, other = np.where(r[:, 0], geom[:, 0], geom[:, 1]), np.where(r[:, 0], geom[:, 1], geom[:, 0])
    hit = (r[:, 0] ^ r[:, 1]) & ~ctx.ignore[other] & (dist < 0.0)
    if hit.any():
        k = int(np.flatnonzero(hit)[np.argmin(dist[hit])])
        pair = (ctx.model.geom(int(robot[k])).name, ctx.model.geom(int(other[k])).name)
        raise PickupAbort("collision", f"{pair[0]} hit {pair[1]} ({-dist[k] * 1000:.1f} mm deep) "
                                       f"at t={ctx.elapsed():.2f} s", pair)


def _step(ctx: _Ctx, ticks: int = 1) -> None:
    """Advance ``ticks`` control ticks, checking contacts after every physics step."""
    step_watched(ctx.model, ctx.data, ctx.params, ticks, lambda: _check_contacts(ctx), ctx.on_step, ctx.elapsed)


def _command(ctx: _Ctx, row: np.ndarray) -> None:
    row = np.asarray(row, float) + ctx.offsets
    m, d = ctx.model, ctx.data
    values = {"lift": row[0], **{a: row[1] / len(sim.ARM_ACTUATORS) for a in sim.ARM_ACTUATORS},
              "wrist_yaw": row[2], "wrist_pitch": row[3], "wrist_roll": 0.0, "gripper": row[4]}
    for name, value in values.items():
        i = m.actuator(name).id
        d.ctrl[i] = np.clip(value, *m.actuator_ctrlrange[i])


def _joints(ctx: _Ctx) -> np.ndarray:
    q = ctx.data.qpos
    ext = sum(q[ctx.qadr(j)] for j in stretch.ARM_SEGMENTS)
    return np.array([q[ctx.qadr(stretch.LIFT)], ext, q[ctx.qadr(stretch.WRIST_YAW)],
                     q[ctx.qadr(stretch.WRIST_PITCH)], q[ctx.qadr(stretch.FINGERS[1])]])


def _duration(ctx: _Ctx, a: np.ndarray, b: np.ndarray, cartesian: bool) -> float:
    p = ctx.params
    linear = p.cartesian_speed if cartesian else p.lift_speed
    return max(float(np.max(np.abs(b[:2] - a[:2]))) / linear, float(np.max(np.abs(b[2:4] - a[2:4]))) / p.joint_speed,
               float(abs(b[4] - a[4])) / p.joint_speed, p.control_dt)


def _segment(ctx: _Ctx, a: np.ndarray, b: np.ndarray, name: str, cartesian: bool = False) -> None:
    """Interpolate the commands from ``a`` to ``b``, then wait for the joints to settle on ``b``
    (the finger only when it is not squeezing: an object stops it)."""
    n = max(1, int(math.ceil(_duration(ctx, a, b, cartesian) / ctx.params.control_dt)))
    for k in range(1, n + 1):
        _command(ctx, a + (b - a) * k / n)
        _step(ctx)
    check = np.array([True, True, True, True, b[4] > FINGER_SQUEEZE])
    for _ in range(int(ctx.params.settle_s / ctx.params.control_dt)):
        if np.all((np.abs(_joints(ctx) - (b + ctx.offsets)) < TOLERANCE)[check]):
            return
        _step(ctx)
    err = np.abs(_joints(ctx) - (b + ctx.offsets))
    raise PickupAbort("timeout", f"{name} did not converge (errors {np.round(err, 3).tolist()})")


SEGMENTS = ("raise", "unfold", "pitch", "extend", "approach", "close", "lift", "retract")


def _execute(ctx: _Ctx, grasp: StretchPlan) -> None:
    current = _joints(ctx)
    current[4] = 0.0
    for name, goal in zip(SEGMENTS, grasp.waypoints):
        goal = np.array(goal, float)
        if name == "close":
            _close(ctx, goal)
        else:
            _segment(ctx, current, goal, name, cartesian=name in ("approach", "lift"))
        current = goal
    _step(ctx, int(round(ctx.params.hold_s / ctx.params.control_dt)))


def _close(ctx: _Ctx, goal: np.ndarray) -> None:
    """Squeeze: the gripper command beyond contact, until the fingers stop (0.2..1 s)."""
    _command(ctx, goal)
    finger = ctx.model.joint(stretch.FINGERS[1]).dofadr[0]
    for tick in range(int(1.0 / ctx.params.control_dt)):
        _step(ctx)
        if tick > 20 and abs(ctx.data.qvel[finger]) < 0.005:
            break
    _step(ctx, 20)


def _turn(ctx: _Ctx, yaw: float) -> None:
    """Turn in place to ``yaw`` with ``base_yaw_vel`` (the x/y commands stay 0)."""
    d, m = ctx.data, ctx.model
    act = [m.actuator(n).id for n in ("base_x_vel", "base_y_vel", "base_yaw_vel")]
    d.ctrl[act] = 0.0
    q, v = ctx.qadr("base_yaw"), m.joint("base_yaw").dofadr[0]
    for _ in range(int(4.0 / ctx.params.control_dt)):
        err = wrap_angle(yaw - d.qpos[q])
        if abs(err) < 0.002 and abs(d.qvel[v]) < 0.01:
            d.ctrl[act[2]] = 0.0
            return
        d.ctrl[act[2]] = float(np.clip(6.0 * err, -1.0, 1.0))
        _step(ctx)
    d.ctrl[act[2]] = 0.0
    raise PickupAbort("timeout", "base did not reach the grasp heading")


def _freeze(ctx: _Ctx) -> None:
    """Hold every position actuator where its joint is (after an abort) and stop the base."""
    m, d = ctx.model, ctx.data
    for name, joint in sim.POSITION_ACTUATORS.items():
        if name != "gripper":
            d.ctrl[m.actuator(name).id] = d.qpos[ctx.qadr(joint)]
    for name in ("base_x_vel", "base_y_vel", "base_yaw_vel"):
        d.ctrl[m.actuator(name).id] = 0.0


# -- step 4: the verdict --------------------------------------------------------------------------
def _match_object(ctx: _Ctx, target: np.ndarray) -> tuple[int | None, float]:
    """The body of the ``object_*`` geom nearest ``target`` (within the match radius) and its z."""
    return match_object(ctx.model, ctx.data, ctx.ignore, target, ctx.params.object_match_radius)


def _held(ctx: _Ctx, body: int) -> tuple[bool, str]:
    """Both fingers touch the object, or its centre is within :data:`HELD_RADIUS` of the grasp centre."""
    m, d = ctx.model, ctx.data
    geom = np.asarray(d.contact.geom[:d.ncon], dtype=int).reshape(-1, 2)
    names = np.array([m.body(int(b)).name for b in m.geom_bodyid[geom].ravel()]).reshape(-1, 2) if len(geom) else \
        np.zeros((0, 2), str)
    on_body = (m.geom_bodyid[geom] == body).any(axis=1)
    sides = [bool(np.any(on_body & np.char.startswith(names, f"link_gripper_finger{s}").any(axis=1)
                         | on_body & np.char.startswith(names, f"link_gripper_fingertip{s}").any(axis=1)))
             for s in ("_left", "_right")]
    gap = float(np.linalg.norm(d.xpos[body] - d.xpos[m.body(stretch.GRASP_CENTER).id]))
    if all(sides):
        return True, "both fingers touch it"
    return gap <= HELD_RADIUS, f"fingers touching {sides}, centre {gap:.3f} m from the grasp centre"


def _judge(ctx: _Ctx, grasp: StretchPlan, body: int | None, rest_z: float, turn: float) -> PickupResult:
    head = f"{grasp.kind} grasp (pitch {math.degrees(-grasp.pitch):.0f} deg, turned {math.degrees(turn):+.1f} deg)"
    if body is None:
        why = f"{head}: no object within {ctx.params.object_match_radius:.2f} m of the given position"
        return PickupResult(False, "dropped", grasp.kind, 0.0, ctx.elapsed(), why, turn)
    lift = float(ctx.data.xpos[body][2] - rest_z)
    held, how = _held(ctx, body)
    ok = held and lift >= ctx.params.success_lift_m
    return PickupResult(ok, None if ok else "dropped", grasp.kind, lift, ctx.elapsed(),
                        f"{head}: {'held' if held else 'not held'} ({how}), lifted {lift:.3f} m", turn)


def pickup(world, object_position, *, object_size=(0.05, 0.05, 0.10), params: PickupParams | None = None,
           seed: int = 0, grasp: str = "auto", on_step: Callable[[mujoco.MjData], Any] | None = None,
           **ignored) -> PickupResult:
    """Pick up the object at ``object_position`` (map, its centre, m; ``object_size`` (w, d, h)
    or (width, height)) from where the base stands; see the module docstring. ``grasp``
    ("auto", "top", "side") restricts the kinds tried; ``on_step(data)`` is called every control
    tick. Other keywords of the HSR's pickup are accepted and ignored. Steps ``world.data``."""
    params = params or PickupParams()
    target, size = validated_position(object_position), validated_size(object_size)
    kinds = ("top", "side") if grasp == "auto" else (grasp,)
    ctx = _context(world, params, seed, on_step)
    body, rest_z = _match_object(ctx, target)
    turn, chosen = 0.0, None
    try:
        _check_contacts(ctx)
        start = base_pose(ctx)
        yaw = plane_yaw(start.xy, target, telescoping_arm().offset_y)
        turn = wrap_angle(yaw - start.yaw)
        if abs(turn) > params.max_turn_rad:
            raise PickupAbort("unreachable", f"facing the object needs a {math.degrees(turn):.1f} deg turn "
                                             f"(max {math.degrees(params.max_turn_rad):.0f})")
        chosen = plan(ctx, Pose2D(start.x, start.y, yaw), target, size, kinds)
        _turn(ctx, yaw)
        now = base_pose(ctx)  # re-plan from the heading actually reached
        chosen = plan(ctx, now, target, size, (chosen.kind,))
        _execute(ctx, chosen)
    except PickupAbort as abort:
        _freeze(ctx)
        lift = 0.0 if body is None else float(ctx.data.xpos[body][2] - rest_z)
        return PickupResult(False, abort.reason, chosen.kind if chosen else None, lift, ctx.elapsed(),
                            abort.detail, turn, abort.contact)
    return _judge(ctx, chosen, body, rest_z, turn)


__all__ = ["HELD_RADIUS", "StretchPlan", "WorldCheckRobot", "pickup", "plan", "plane_yaw", "telescoping_arm"]
