"""Closed-form inverse kinematics of the HSR-like arm and a static collision check on MuJoCo.

Why analytic and not ``mink``: with ``arm_roll = wrist_roll = 0`` the three joints that place the
hand (``arm_lift`` slide, ``arm_flex`` and ``wrist_flex`` hinges about the lateral axis) form a
planar chain in the arm's vertical plane (base-frame ``y = arm_offset_y``). A grasp asks for three
numbers in that plane (forward distance ``s``, height ``z``, approach pitch ``beta``), so the chain
has at most two exact solutions (elbow branches) and no redundancy to optimise; differential IK
would only approximate them iteratively. Lateral placement is the base yaw's job (see
:func:`arm_plane_yaw`). Every solution is still verified on the MuJoCo model itself
(:class:`StaticChecker`: ``mj_kinematics`` for the grasp-site error, ``mj_collision`` for contacts).

Plane coordinates (base frame ``hsr_base``, REP 103): ``s`` forward from the base centre, ``z``
up from the floor; ``beta`` is the hand's approach direction below horizontal (0 = pointing
forward, pi/2 = pointing straight down). Joint conventions: ``arm_flex = -theta`` with ``theta``
the arm's angle from vertical (0 = up, pi/2 = forward); ``wrist_flex = theta - pi/2 - beta``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from base_placement.core.errors import InvalidInputError
from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.sim.hsr import HSRSpec, RobotIndex


@dataclass(frozen=True)
class PlaneTarget:
    """A hand pose in the arm plane: grasp site at (s, z) metres, approach pitch beta (rad)."""

    s: float
    z: float
    beta: float

    def shifted(self, ds: float = 0.0, dz: float = 0.0) -> PlaneTarget:
        return PlaneTarget(self.s + ds, self.z + dz, self.beta)

    def backed_off(self, distance: float) -> PlaneTarget:
        """The same pitch, ``distance`` metres back along the approach direction."""
        return PlaneTarget(self.s - distance * math.cos(self.beta), self.z + distance * math.sin(self.beta), self.beta)


def arm_plane_yaw(base_xy: np.ndarray, target_xy: np.ndarray, spec: HSRSpec) -> float:
    """Base yaw (rad, map) putting the arm plane through ``target_xy``: bearing - asin(off / D).

    Raises ``InvalidInputError`` if the target is closer than the arm offset.
    """
    delta = np.asarray(target_xy, float)[:2] - np.asarray(base_xy, float)[:2]
    dist = float(np.hypot(*delta))
    if dist <= spec.arm_offset_y:
        raise InvalidInputError(f"target {dist:.3f} m from the base centre is inside the arm offset")
    return wrap_angle(math.atan2(delta[1], delta[0]) - math.asin(spec.arm_offset_y / dist))


def to_base_frame(pose: Pose2D, point: np.ndarray) -> np.ndarray:
    """A map-frame point (3,) in the base frame (x forward, y left, z up from the floor)."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    dx, dy = point[0] - pose.x, point[1] - pose.y
    return np.array([c * dx + s * dy, -s * dx + c * dy, point[2]])


def plane_ik(spec: HSRSpec, target: PlaneTarget, margin: float = 0.005) -> list[np.ndarray]:
    """Arm joint solutions (each (5,), ARM_JOINTS order) reaching ``target`` exactly.

    Up to two (elbow branches, the lower lift first); solutions breaking a joint limit (shrunk by
    ``margin``) are dropped, so an empty list means out of reach.
    """
    ws = target.s - spec.hand_length * math.cos(target.beta) - spec.arm_flex_x
    wz = target.z + spec.hand_length * math.sin(target.beta) - spec.arm_lift_base_height
    k = ws / spec.arm_length
    if not 0.0 <= k <= 1.0:
        return []
    first = math.asin(k)
    solutions = []
    for theta in (first, math.pi - first):
        q = np.array([wz - spec.arm_length * math.cos(theta), -theta, 0.0, theta - math.pi / 2 - target.beta, 0.0])
        if _within_limits(spec, q, margin):
            solutions.append(q)
    solutions.sort(key=lambda q: q[0])
    return solutions


def plane_fk(spec: HSRSpec, q: np.ndarray) -> PlaneTarget:
    """Forward kinematics of the planar chain (inverse of :func:`plane_ik`, roll joints ignored)."""
    theta = -q[1]
    beta = theta - math.pi / 2 - q[3]
    s = spec.arm_flex_x + spec.arm_length * math.sin(theta) + spec.hand_length * math.cos(beta)
    z = spec.arm_lift_base_height + q[0] + spec.arm_length * math.cos(theta) - spec.hand_length * math.sin(beta)
    return PlaneTarget(s, z, beta)


def joint_limits(spec: HSRSpec) -> np.ndarray:
    """(5, 2) lower/upper limits of ARM_JOINTS (m or rad)."""
    return np.array([spec.arm_lift_range, spec.arm_flex_range, spec.arm_roll_range, spec.wrist_flex_range, spec.wrist_roll_range])


def _within_limits(spec: HSRSpec, q: np.ndarray, margin: float) -> bool:
    lim = joint_limits(spec)
    return bool(np.all(q >= lim[:, 0] + margin) and np.all(q <= lim[:, 1] - margin))


@dataclass(frozen=True)
class StaticCheck:
    """Outcome of one static check: the worst robot-vs-world penetration and the site error."""

    clear: bool
    min_dist: float  # smallest signed distance found (m), +inf if no pair within the clearance
    robot_geom: str | None  # the pair with that distance
    world_geom: str | None
    site_error: float  # |grasp_site - expected| (m), 0 if no expectation was given


class StaticChecker:
    """Pose the robot on a scratch ``MjData`` and look for robot-vs-world contacts.

    The live ``data`` is never written: the check copies its ``qpos`` (so objects and the base are
    where they are now), overrides the robot joints, then runs ``mj_kinematics`` + ``mj_collision``.
    A pair counts when its distance is below ``clearance`` (robot geom margins are raised to the
    clearance for the check and restored afterwards). ``ignore`` is a boolean (ngeom,) mask of world
    geoms the check skips (e.g. the object being lifted, which moves with the hand).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, index: RobotIndex, clearance: float = 0.005):
        self.model = model
        self.live = data
        self.scratch = mujoco.MjData(model)
        self.index = index
        self.clearance = float(clearance)

    def check(
        self,
        base_yaw: float,
        arm_q: np.ndarray,
        finger_q: float,
        ignore: np.ndarray,
        expected_site: np.ndarray | None = None,
        keepout: tuple[np.ndarray, np.ndarray] | None = None,
        base_xy: np.ndarray | None = None,
    ) -> StaticCheck:
        """Check one robot configuration (base yaw rad, arm joints (5,), finger opening m).

        ``keepout`` = (centre (3,), half sizes (3,)), an axis-aligned map-frame box (the perceived
        object) that every robot geom's bounding sphere must stay ``clearance`` away from; it
        stands for an object the model's geoms are not allowed to reveal. ``base_xy`` (map,
        metres) puts the base somewhere else than where it stands (default: where it is).
        """
        m, d, idx = self.model, self.scratch, self.index
        d.qpos[:] = self.live.qpos
        if base_xy is not None:
            d.qpos[idx.base_qpos[:2]] = base_xy
        d.qpos[idx.base_qpos[2]] = base_yaw
        d.qpos[idx.arm_qpos] = arm_q
        d.qpos[idx.finger_qpos] = finger_q
        saved = m.geom_margin.copy()
        try:
            m.geom_margin[idx.robot_geoms] = np.maximum(saved[idx.robot_geoms], self.clearance)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
        finally:
            m.geom_margin[:] = saved
        site_error = 0.0 if expected_site is None else float(np.linalg.norm(d.site_xpos[idx.grasp_site] - expected_site))
        pair = robot_world_pairs(d, idx.robot_geoms, ignore)
        if keepout is not None:
            gap = box_sphere_distance(keepout[0], keepout[1], d.geom_xpos[idx.robot_geoms], m.geom_rbound[idx.robot_geoms])
            worst = int(np.argmin(gap))
            if gap[worst] < self.clearance:
                geom = int(np.nonzero(idx.robot_geoms)[0][worst])
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, geom)
                return StaticCheck(False, float(gap[worst]), name, "perceived object", site_error)
        if pair.size == 0:
            return StaticCheck(True, math.inf, None, None, site_error)
        dist = pair[:, 2]
        worst = int(np.argmin(dist))
        clear = bool(dist[worst] >= self.clearance)
        name = lambda g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g))
        return StaticCheck(clear, float(dist[worst]), name(pair[worst, 0]), name(pair[worst, 1]), site_error)


def robot_world_pairs(data: mujoco.MjData, robot_geoms: np.ndarray, ignore: np.ndarray) -> np.ndarray:
    """(K, 3) float rows ``(robot_geom, world_geom, dist)`` for current robot-vs-world contacts.

    ``robot_geoms`` and ``ignore`` are boolean (ngeom,) masks; world geoms flagged in ``ignore``
    are skipped. Vectorised over ``data.contact``.
    """
    n = data.ncon
    if n == 0:
        return np.zeros((0, 3))
    geom = np.asarray(data.contact.geom[:n], dtype=int)
    dist = np.asarray(data.contact.dist[:n], dtype=float)
    r = robot_geoms[geom]
    one_robot = r[:, 0] ^ r[:, 1]
    robot = np.where(r[:, 0], geom[:, 0], geom[:, 1])
    other = np.where(r[:, 0], geom[:, 1], geom[:, 0])
    keep = one_robot & ~ignore[other]
    return np.column_stack([robot[keep], other[keep], dist[keep]]).astype(float)


def box_sphere_distance(centre: np.ndarray, half: np.ndarray, points: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Signed gaps (N,) between spheres (points (N, 3), radii (N,)) and an axis-aligned box (m)."""
    outside = np.maximum(np.abs(points - centre) - half, 0.0)
    return np.linalg.norm(outside, axis=1) - radii
