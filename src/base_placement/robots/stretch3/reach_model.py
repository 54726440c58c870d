"""Stretch 3's :class:`~base_placement.core.reachability.ReachabilityMap`, from its URDF model.

For every grid cell (surface height, object height, gap to the surface edge, base distance) and
grasp kind, the robot of :mod:`.model` stands at the origin; its arm reaches along -y (arm frame
``s = -y``, left of the reach direction ``+x``), so the object is placed on the gripper's line
at ``(offset_y, -sqrt(D^2 - offset_y^2))``, and the supporting surface is a 3 cm slab whose top is
at the surface height and whose near edge lies ``gap`` from the base origin along the arm
direction (``y = -gap``), square to it. The static check then follows the pickup's motion of
:mod:`base_placement.core.telescoping` (raise folded, unfold, pitch, extend, approach, lift,
retract), solving lift and extension for each pose from ``link_grasp_center``'s
``mj_kinematics`` position (fixed-point iterations; the four arm segments share the extension
equally; wrist yaw 0, roll 0, pitch 0 for side grasps and the lower limit -1.57, gripper down,
for top grasps). A cell is infeasible when a pose needs a joint outside its range (lift 0-1.1,
extension 0-0.52), when the slab's edge is nearer than the base's side (plus the clearance), or
when at any pose or interpolated step (2 cm, 0.1 rad) a robot geom comes within
:data:`CLEARANCE` of the slab (``mj_collision`` with the robot geoms' margins at the clearance).
The object is not a geom. The slab is moved, not recompiled, between (surface, gap) rows.

Measured (see :func:`measure_arm`; arm frame, metres): gripper plane ``offset_y`` -0.0213; mast
``s`` -0.135; wrist pitch axis at ``s`` 0.145 + extension, ``z`` 0.1337 + lift; grasp centre
0.2698 along the gripper and 0.0238 below its axis (pitch 0: ``s`` 0.415 + ext, ``z`` 0.110 +
lift; gripper down: ``s`` 0.121 + ext, ``z`` lift - 0.136); so side grasps reach the grasp
centre out to ``s`` 0.935 and heights 0.11-1.21, top grasps ``s`` 0.121-0.641 and heights up to
0.964. Fingers open to 0.3 rad for the check (fingertip gap ~0.10 m; the hand then spans
±0.093 across the plane). Stowed (lift 0.23, wrist yaw 3.4, Stretch's ``stow`` pose) the hand
lies over the base, ``s`` -0.13..0.19, up to 0.43 m. The base's collision mesh reaches
``s`` 0.1805 on the arm side.

The shipped model (``reach.npz``, :func:`main`: ``python -m base_placement.robots.stretch3.reach_model``)
takes about 50 s on two cores (18144 cells, ~2 ms per cell and kind): top grasps feasible in 5040
cells (distances 0.20-0.64 m, surfaces up to 0.84 m), side grasps in 6356 (0.50-0.93 m, all
surfaces); none with the gap 0.19 m (the folded hand, out to ``s`` 0.194, meets the edge on the
way up), nor with any nearer edge, the slab over the base or not (the check run down to a gap of
-0.10 m, surfaces 0.54-0.84 m: every pickup's raise meets it), so the gap axis starts at 0.19 m. A
table top may still reach over the base beside the arm's lane (a corner, an edge askew): the
planner's body check holds the base only up to its upper body (the profile's ``upper_body``), and
the lane's own gap decides the reach.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco
import numpy as np

from base_placement.core.reachability import AXES, KINDS, ReachabilityMap, signed_margin
from base_placement.core.telescoping import TelescopingArm
from base_placement.robots.stretch3 import model as stretch

#: Surface heights as the HSR's (0.44-1.04 m), the scene's object heights, gaps from just outside
#: the base's side (0.1805 m) to beyond reach, distances every 1 cm over the arm's reach.
DEFAULT_AXES = (
    np.round(np.arange(0.44, 1.041, 0.10), 3),
    np.array([0.05, 0.10, 0.15, 0.25]),
    np.array([0.19, 0.20, 0.22, 0.25, 0.30, 0.40, 0.60, 0.80]),
    np.round(np.arange(0.20, 1.001, 0.01), 3),
)
#: The widest object of the scene's kinds (the 6.6 cm can), as the HSR's model assumes.
DEFAULT_OBJECT_WIDTH = 0.066
SLAB_THICKNESS = 0.03
CLEARANCE = 0.005
#: Finger joint angle (rad) of the open gripper during the check.
FINGER_OPEN = 0.3
#: Stretch's stow pose (``stretch_body`` parameters for ``eoa_wrist_dw3_tool_sg3``).
STOW_LIFT, STOW_YAW = 0.23, 3.4
#: Interpolation steps (m for the lift and arm, rad for the wrist).
STEP_M, STEP_RAD = 0.02, 0.1
#: Grasp pitch (approach below horizontal, rad) per kind and the stored value.
PITCH = {"top": math.pi / 2, "side": 0.0}


class CheckRobot:
    """The compiled model with a slab, its joint addresses, and a pose/collision helper."""

    def __init__(self) -> None:
        self.model = stretch.compile_model(
            f'<geom name="surface" type="box" size="1 1 {SLAB_THICKNESS / 2:.6g}" pos="0 -5 0"/>')
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.slab = m.geom("surface").id
        robot = np.ones(m.ngeom, bool)
        robot[self.slab] = False
        m.geom_margin[robot] = CLEARANCE
        self.lift = stretch.qpos_address(m, stretch.LIFT)
        self.arm = [stretch.qpos_address(m, j) for j in stretch.ARM_SEGMENTS]
        self.yaw = stretch.qpos_address(m, stretch.WRIST_YAW)
        self.pitch = stretch.qpos_address(m, stretch.WRIST_PITCH)
        self.fingers = [stretch.qpos_address(m, j) for j in stretch.FINGERS]
        self.grasp = m.body(stretch.GRASP_CENTER).id
        self.pitch_range = tuple(m.jnt_range[m.joint(stretch.WRIST_PITCH).id])
        self.lift_range = tuple(m.jnt_range[m.joint(stretch.LIFT).id])
        self.max_extension = float(sum(m.jnt_range[m.joint(j).id][1] for j in stretch.ARM_SEGMENTS))

    def place_slab(self, surface_height: float, gap: float) -> None:
        """Slab top at ``surface_height``, near edge ``gap`` along -y, 2 m deep and wide."""
        self.model.geom_pos[self.slab] = (0.0, -(gap + 1.0), surface_height - SLAB_THICKNESS / 2.0)

    def pose(self, lift: float, ext: float, yaw: float = 0.0, pitch: float = 0.0, finger: float = 0.0) -> None:
        d = self.data
        d.qpos[:] = 0.0
        d.qpos[self.lift] = lift
        d.qpos[self.arm] = ext / len(self.arm)
        d.qpos[self.yaw], d.qpos[self.pitch] = yaw, pitch
        d.qpos[self.fingers] = finger
        mujoco.mj_kinematics(self.model, d)

    def grasp_sz(self) -> tuple[float, float]:
        """The grasp centre in the arm frame (s, z) of the current pose."""
        p = self.data.xpos[self.grasp]
        return -float(p[1]), float(p[2])

    def solve(self, s: float, z: float, pitch: float, iterations: int = 4) -> tuple[float, float]:
        """(lift, extension) putting the grasp centre at (s, z) with wrist ``pitch`` (joint
        value): fixed-point iterations on ``mj_kinematics`` (exact after one: both joints are
        prismatic along the arm frame's axes; the rest confirms it)."""
        lift, ext = 0.0, 0.0
        for _ in range(iterations):
            self.pose(lift, ext, pitch=pitch)
            gs, gz = self.grasp_sz()
            if abs(gs - s) < 1e-6 and abs(gz - z) < 1e-6:
                break
            lift, ext = lift + (z - gz), ext + (s - gs)
        return lift, ext

    def clear(self, q: tuple[float, ...]) -> bool:
        """No robot geom within the clearance of the slab at pose ``q`` (lift, ext, yaw, pitch, finger)."""
        self.pose(*q)
        mujoco.mj_collision(self.model, self.data)
        return self.data.ncon == 0


def _steps(a: tuple[float, ...], b: tuple[float, ...]) -> list[tuple[float, ...]]:
    """Poses from ``a`` to ``b`` (both included), at most :data:`STEP_M` / :data:`STEP_RAD` apart."""
    scale = (STEP_M, STEP_M, STEP_RAD, STEP_RAD, STEP_RAD)
    n = max(1, int(math.ceil(max(abs(y - x) / s for x, y, s in zip(a, b, scale)) - 1e-9)))
    return [tuple(x + (y - x) * k / n for x, y in zip(a, b)) for k in range(n + 1)]


def motion(stow: tuple[float, float], pre: tuple[float, float], grasp: tuple[float, float],
           pitch: float, lift_distance: float) -> list[tuple[float, ...]]:
    """Every pose of the pickup (lift, ext, yaw, pitch, finger): ``stow`` = (lift, yaw) and
    ``pre``, ``grasp`` = (lift, ext); raise folded, unfold, pitch (opening the fingers),
    extend, approach, lift, retract."""
    (l_s, y_s), (l_p, e_p), (l_g, e_g) = stow, pre, grasp
    l_up = l_g + lift_distance
    way = [(l_s, 0.0, y_s, 0.0, 0.0), (l_p, 0.0, y_s, 0.0, 0.0), (l_p, 0.0, 0.0, 0.0, 0.0),
           (l_p, 0.0, 0.0, pitch, FINGER_OPEN), (l_p, e_p, 0.0, pitch, FINGER_OPEN),
           (l_g, e_g, 0.0, pitch, FINGER_OPEN), (l_up, e_g, 0.0, pitch, FINGER_OPEN),
           (l_up, 0.0, 0.0, pitch, FINGER_OPEN)]
    poses = [way[0]]
    for a, b in zip(way[:-1], way[1:]):
        poses.extend(_steps(a, b)[1:])
    return poses


def hull_points(robot: CheckRobot, bodies: Sequence[int]) -> np.ndarray:
    """Vertices (N, 3) of the mesh geoms of ``bodies`` at the current pose, base frame."""
    m, d = robot.model, robot.data
    pts = []
    for g in np.flatnonzero(np.isin(m.geom_bodyid, bodies) & (m.geom_type == mujoco.mjtGeom.mjGEOM_MESH)):
        mid = m.geom_dataid[g]
        v = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
        pts.append(v @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g])
    return np.concatenate(pts)


def subtree(m: mujoco.MjModel, root: str) -> list[int]:
    top = m.body(root).id
    out = []
    for b in range(m.nbody):
        a = b
        while a > 0 and a != top:
            a = m.body_parentid[a]
        if a == top:
            out.append(b)
    return out


def _box_of(pts: np.ndarray, lift: float = 0.0) -> tuple[float, ...]:
    """(s_lo, s_hi, y_lo, y_hi, dz_lo, dz_hi) of base-frame points (arm frame: s = -y, y = x)."""
    s, y, z = -pts[:, 1], pts[:, 0], pts[:, 2] - lift
    return tuple(round(float(v), 4) for v in (s.min(), s.max(), y.min(), y.max(), z.min(), z.max()))


def finger_split(along: np.ndarray, normal: np.ndarray, step: float = 0.005) -> tuple[float, tuple[float, float]]:
    """Where the hand (its points' coordinates along the gripper axis and its normal, m) is
    covered tightest by two boxes, the wrist's (full thickness) up to the split and the fingers'
    beyond it: ``(finger_from, (normal_lo, normal_hi))`` of the fingers' box, the split on a
    ``step`` grid (the least summed area in the plane of the two)."""
    t_lo, t_hi = float(along.min()), float(along.max())
    n_lo, n_hi = float(normal.min()), float(normal.max())
    best = (math.inf, 0.0, (n_lo, n_hi))
    for t in np.arange(math.ceil(max(t_lo, 0.0) / step) * step, t_hi, step):
        tip = normal[along >= t]
        if len(tip) == 0:
            continue
        area = (t - t_lo) * (n_hi - n_lo) + (t_hi - t) * float(tip.max() - tip.min())
        if area < best[0] - 1e-12:
            best = (area, round(float(t), 4), (round(float(tip.min()), 4), round(float(tip.max()), 4)))
    return best[1], best[2]


def measure_arm(robot: CheckRobot | None = None) -> TelescopingArm:
    """The :class:`TelescopingArm` of Stretch 3, measured on the MuJoCo model (see the module)."""
    r = robot or CheckRobot()
    m = r.model
    hand = subtree(m, "link_wrist_yaw")
    tube = [m.body(n).id for n in ("link_arm_l4", "link_arm_l3", "link_arm_l2", "link_arm_l1", "link_arm_l0")]
    r.pose(0.0, 0.0)
    offset, (g_s, g_z) = float(r.data.xpos[r.grasp][0]), r.grasp_sz()
    axis = r.data.xpos[m.body("link_wrist_pitch").id]
    a_s, a_z = -float(axis[1]), float(axis[2])
    mast_s = -float(r.data.xpos[m.body("link_lift").id][1])
    t = hull_points(r, tube)
    tube_box = _box_of(t)
    # the hand in its own frame (t along the gripper, w its normal), straight and pointing down
    along, normal, across = [], [], []
    for pitch, beta in ((0.0, 0.0), (r.pitch_range[0], -r.pitch_range[0])):
        r.pose(0.0, 0.0, pitch=pitch, finger=FINGER_OPEN)
        p = hull_points(r, hand)
        ds, dz = -p[:, 1] - a_s, p[:, 2] - a_z
        along.append(ds * math.cos(beta) - dz * math.sin(beta))
        normal.append(ds * math.sin(beta) + dz * math.cos(beta))
        across.append(p[:, 0] - offset)
    along, normal, across = (np.concatenate(v) for v in (along, normal, across))
    hand_length = g_s - a_s
    finger_from, finger_normal = finger_split(along, normal)
    r.pose(0.0, 0.0, yaw=STOW_YAW)
    stow_box = _box_of(hull_points(r, hand))
    swing = []
    for yaw in np.linspace(0.0, STOW_YAW, 35):
        r.pose(0.0, 0.0, yaw=float(yaw))
        swing.append(hull_points(r, hand))
    unfold_box = _box_of(np.concatenate(swing))
    return TelescopingArm(
        direction=-math.pi / 2, offset_y=round(offset, 4), mast_s=round(mast_s, 4),
        lift_base_height=round(a_z, 4), lift_range=tuple(float(v) for v in r.lift_range),
        max_extension=round(r.max_extension, 4), wrist_s=round(a_s, 4), hand_length=round(hand_length, 4),
        hand_drop=round(a_z - g_z, 4), hand_back=round(float(-along.min()), 4),
        tip_beyond_site=round(float(along.max() - hand_length), 4),
        hand_half_width=round(float(np.abs(across).max()), 4),
        hand_half_thickness=round(float(np.abs(normal).max()), 4),
        tube_y=round((tube_box[2] + tube_box[3]) / 2.0, 4), tube_z=round((tube_box[4] + tube_box[5]) / 2.0, 4),
        tube_front_s=tube_box[1], arm_radius=round((tube_box[3] - tube_box[2]) / 2.0, 4),
        tube_half_height=round((tube_box[5] - tube_box[4]) / 2.0, 4),
        stow_lift=STOW_LIFT, stow_yaw=STOW_YAW, stow_box=stow_box, unfold_box=unfold_box,
        max_turn=0.35, finger_from=finger_from, finger_normal=finger_normal)


def base_side(robot: CheckRobot) -> float:
    """How far (m) the base's collision geoms reach along the arm direction (-y)."""
    m = robot.model
    robot.pose(0.0, 0.0)
    base = m.body(stretch.BASE).id
    reach = 0.0
    for g in np.flatnonzero(m.geom_bodyid == base):
        centre = robot.data.geom_xpos[g] + robot.data.geom_xmat[g].reshape(3, 3) @ m.geom_aabb[g][:3]
        half = np.abs(robot.data.geom_xmat[g].reshape(3, 3)) @ m.geom_aabb[g][3:]
        reach = max(reach, float(-(centre[1] - half[1])))
    return reach


def cell_grasp(robot: CheckRobot, arm: TelescopingArm, surface_height: float, object_height: float,
               distance: float, kind: str) -> tuple[bool, str]:
    """The static check of one cell and kind with the slab already placed: ``(feasible, why)``."""
    if distance <= abs(arm.offset_y):
        return False, "inside the arm offset"
    s = math.sqrt(distance * distance - arm.offset_y ** 2)
    z = float(arm.grasp_height(kind, surface_height, object_height))
    beta = PITCH[kind]
    joint_pitch = max(-beta, robot.pitch_range[0])
    us, uz = math.cos(beta), -math.sin(beta)
    p = arm.pregrasp_distance
    l_g, e_g = robot.solve(s, z, joint_pitch)
    l_p, e_p = robot.solve(s - p * us, z - p * uz, joint_pitch)
    lo, hi = robot.lift_range
    for lift in (l_g, l_p, l_g + arm.lift_distance):
        if not lo - 1e-9 <= lift <= hi + 1e-9:
            return False, f"lift {lift:.3f} outside {lo:g}..{hi:g}"
    for ext in (e_g, e_p):
        if not -1e-9 <= ext <= robot.max_extension + 1e-9:
            return False, f"extension {ext:.3f} outside 0..{robot.max_extension:g}"
    for q in motion((arm.stow_lift, arm.stow_yaw), (l_p, e_p), (l_g, e_g), joint_pitch, arm.lift_distance):
        if not robot.clear(q):
            return False, "the arm meets the surface"
    return True, ""


def compute_map(
    *, axes: Sequence[np.ndarray] = DEFAULT_AXES, object_width: float = DEFAULT_OBJECT_WIDTH,
    on_cell: Callable[[int, int], None] | None = None,
) -> ReachabilityMap:
    """Run the static check on every cell and kind; ``on_cell(done, total)`` reports progress."""
    robot = CheckRobot()
    arm = measure_arm(robot)
    side = base_side(robot)
    axes = tuple(np.asarray(a, np.float64) for a in axes)
    shape = tuple(len(a) for a in axes)
    feasible = {k: np.zeros(shape, bool) for k in KINDS}
    total, done = int(np.prod(shape)), 0
    for i, hs in enumerate(axes[0]):
        for k, gap in enumerate(axes[2]):
            robot.place_slab(float(hs), float(gap))
            for j, ho in enumerate(axes[1]):
                for n, d in enumerate(axes[3]):
                    for kind in KINDS:
                        if gap >= side + CLEARANCE:
                            feasible[kind][i, j, k, n] = cell_grasp(robot, arm, float(hs), float(ho), float(d),
                                                                    kind)[0]
                    done += 1
                    if on_cell is not None:
                        on_cell(done, total)
    step = float(np.min(np.diff(axes[3])))
    margin = {k: signed_margin(feasible[k], step).astype(np.float32) for k in KINDS}
    pitch = {k: np.where(feasible[k], PITCH[k], np.nan).astype(np.float32) for k in KINDS}
    branch = {k: np.where(feasible[k], 0, -1).astype(np.int8) for k in KINDS}
    source = (f"base_placement.robots.stretch3.reach_model: static check on Stretch 3 "
              f"(stretch_urdf SE3 {stretch.URDF}), object width {object_width:g} m, axes {', '.join(AXES)}")
    return ReachabilityMap("stretch3", axes, margin, pitch, branch, arm, float(object_width), source)


#: Where the shipped model lives (beside this module).
SHIPPED_FILE = Path(__file__).with_name("reach.npz")


def main(path: Path = SHIPPED_FILE) -> None:
    """Compute the model on the default axes and write it to ``path`` (the shipped file)."""
    start = time.perf_counter()
    last = [0.0]

    def progress(done: int, total: int) -> None:
        if time.perf_counter() - last[0] > 10.0 or done == total:
            last[0] = time.perf_counter()
            print(f"{done}/{total} cells, {last[0] - start:.0f} s", file=sys.stderr)

    reach = compute_map(on_cell=progress)
    reach.save(path)
    counts = ", ".join(f"{k} {int((reach.margin[k] > 0).sum())}" for k in KINDS)
    print(f"wrote {path} in {time.perf_counter() - start:.1f} s: {int(np.prod(reach.shape))} cells, feasible {counts}")


if __name__ == "__main__":
    main()
