"""A lift-and-telescoping arm (Hello Robot's Stretch) as data, and the volume it sweeps.

Arm frame: ``s`` (m) along the arm's reach direction from the base origin (the reach direction
is ``direction`` rad in ``base_link``: -pi/2 for Stretch, whose arm reaches to the base's right),
``y`` (m) to the LEFT of the reach direction, ``z`` (m) up from the floor. The gripper works in
the vertical plane ``y = offset_y``; the telescoping tube runs along ``s`` at ``y = tube_y``,
``z = tube_z + lift`` (``arm_radius`` either side across, ``tube_half_height`` up and down).
The wrist pitch axis (which, for this arm, is also where the wrist yaw
axis meets the plane) sits at ``s = wrist_s + extension``, ``z = lift_base_height + lift``.
At pitch ``beta`` (the approach direction below horizontal, rad: ``pi/2`` points the gripper
down, 0 along ``s``) the gripper's axis is ``u = (cos beta, -sin beta)`` in (s, z) and its
normal ``w = (sin beta, cos beta)``; the grasp centre is ``hand_length`` along ``u`` and
``hand_drop`` against ``w`` from the pitch axis; the hand spans ``-hand_back`` to
``hand_length + tip_beyond_site`` along ``u``, ``hand_half_thickness`` either side of the axis
line along ``w`` and ``hand_half_width`` across the plane (open fingers). Beyond ``finger_from``
along ``u`` the hand is its fingers alone, ``finger_normal`` = (lo, hi) along ``w``: each of the
hand's boxes is two, the wrist's and the fingers' (``finger_from`` 0: the hand is one box, as
models written before these fields existed load).

The pickup's motion, which :func:`approach_boxes` and :func:`lift_retract_boxes` cover with
oriented boxes (each :data:`~base_placement.core.swept.CLEARANCE` larger than the part):

1. *raise*: from the stowed pose (lift ``stow_lift``, arm retracted, wrist folded over the base
   at yaw ``stow_yaw``: the hand inside ``stow_box``) the lift rises to the pre-grasp height;
2. *unfold*: the wrist yaws out to 0 there (the hand inside ``unfold_box``, raised with the lift);
3. *pitch*: the retracted hand turns from horizontal to the grasp pitch about its pitch axis;
4. *extend*: the arm extends to the pre-grasp pose (``pregrasp_distance`` back along ``u``);
5. *approach*: along ``u`` to the grasp (top grasps: down by the lift; side grasps: out by the
   arm); the tube, from the mast (``s = mast_s``) to its front end (``tube_front_s +
   extension``), at the pre-grasp and grasp heights;
6. *lift* ``lift_distance`` straight up, then *retract* the arm at that height.

``stow_box`` and ``unfold_box`` are ``(s_lo, s_hi, y_lo, y_hi, dz_lo, dz_hi)``: arm-frame extents
(m) of the hand, heights relative to the lift (``z = lift + dz``). Stretch 3's values, measured
on its URDF model (:func:`base_placement.robots.stretch3.reach_model.measure_arm`): ``offset_y``
-0.0213, ``mast_s`` -0.135, ``wrist_s`` 0.145, ``lift_base_height`` 0.1337, lift 0-1.1,
extension 0-0.52, ``hand_length`` 0.270, ``hand_drop`` 0.024, hand ±0.093 across and ±0.071
thick, tube at ``y`` -0.071 (±0.071, taking in the wrist mount), ``z`` 0.195 (±0.038). Pure NumPy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core.planar_arm import grasp_height
from base_placement.core.swept import CLEARANCE, SweptBoxes, _arm_plane, _ArmPlane, _box

#: Boxes of :func:`approach_boxes`: raise, unfold, pitch, extend (wrist, fingers), approach
#: (wrist, fingers), tube.
APPROACH_BOXES = 8
#: Boxes of :func:`lift_retract_boxes`: the hand lifted and the hand retracted (each wrist,
#: fingers), the tube.
AFTER_BOXES = 5


@dataclass(frozen=True)
class TelescopingArm:
    """A lift, a telescoping arm, a wrist and a gripper (lengths m, angles rad, arm frame as in
    the module docstring). ``lift_range`` and ``max_extension`` are the joints' strokes;
    ``pregrasp_distance``, ``lift_distance``, ``top_grasp_depth``, ``top_min_height`` and
    ``side_grasp_height`` are the pickup's grasp rules, as in
    :class:`~base_placement.core.planar_arm.ArmGeometry`; ``max_turn`` the pickup's turn limit."""

    direction: float
    offset_y: float
    mast_s: float
    lift_base_height: float
    lift_range: tuple[float, float]
    max_extension: float
    wrist_s: float
    hand_length: float
    hand_drop: float
    hand_back: float
    tip_beyond_site: float
    hand_half_width: float
    hand_half_thickness: float
    tube_y: float
    tube_z: float
    tube_front_s: float
    arm_radius: float
    tube_half_height: float
    stow_lift: float
    stow_yaw: float
    stow_box: tuple[float, float, float, float, float, float]
    unfold_box: tuple[float, float, float, float, float, float]
    pregrasp_distance: float = 0.08
    lift_distance: float = 0.10
    top_grasp_depth: float = 0.035
    top_min_height: float = 0.018
    side_grasp_height: float = 0.6
    max_turn: float = 0.35
    finger_from: float = 0.0
    finger_normal: tuple[float, float] = (0.0, 0.0)

    kind = "telescoping"

    def top_height(self) -> float:
        """The highest point (m above the floor) the arm reaches in the pickup: the top of the
        tube, the hand or the folded wrist with the lift at the top."""
        return self.lift_range[1] + max(self.tube_z + self.tube_half_height,
                                        self.lift_base_height + self.hand_half_thickness,
                                        self.stow_box[5], self.unfold_box[5])

    def grasp_height(self, kind: str, support: np.ndarray, object_height: np.ndarray) -> np.ndarray:
        """Height (m above the floor) of the grasp centre for objects on ``support`` (arrays broadcast)."""
        return grasp_height(self, kind, support, object_height)

    def wrist_at(self, s: np.ndarray, z: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pitch axis (s, z) that puts the grasp centre at (``s``, ``z``) with ``pitch``."""
        us, uz, ws, wz = _hand_axes(pitch)
        return s - self.hand_length * us + self.hand_drop * ws, z - self.hand_length * uz + self.hand_drop * wz

    def joints(self, s: np.ndarray, z: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lift, extension) (m) that put the grasp centre at (``s``, ``z``) with ``pitch``
        (unclipped: outside the strokes where the arm cannot)."""
        a_s, a_z = self.wrist_at(s, z, pitch)
        return a_z - self.lift_base_height, a_s - self.wrist_s


def _hand_axes(pitch) -> tuple[np.ndarray, ...]:
    """The gripper axis ``u`` and normal ``w`` in (s, z): (u_s, u_z, w_s, w_z)."""
    b = np.asarray(pitch, float)
    return np.cos(b), -np.sin(b), np.sin(b), np.cos(b)


def _up(plane: _ArmPlane) -> np.ndarray:
    return np.broadcast_to(np.array([0.0, 0.0, 1.0]), plane.f.shape)


def _aligned(plane: _ArmPlane, arm: TelescopingArm, s_lo, s_hi, y_lo, y_hi, z_lo, z_hi) -> tuple[np.ndarray, ...]:
    """A box square to the arm frame (axes: reach direction, left, up) over the given arm-frame
    ranges (``y`` from the base origin, like ``offset_y``), grown by the clearance."""
    s_lo, s_hi, z_lo, z_hi = (np.broadcast_to(np.asarray(v, float), plane.s_obj.shape)
                              for v in (s_lo, s_hi, z_lo, z_hi))
    y_mid = (y_lo + y_hi) / 2.0 - arm.offset_y
    centre = plane.at((s_lo + s_hi) / 2.0, (z_lo + z_hi) / 2.0) + y_mid * plane.lateral
    axes = np.stack([plane.f, plane.lateral, _up(plane)], axis=-2)
    half = np.stack([(s_hi - s_lo) / 2.0, np.full_like(s_lo, (y_hi - y_lo) / 2.0), (z_hi - z_lo) / 2.0], axis=-1)
    return centre, axes, half + CLEARANCE


def _hand(plane: _ArmPlane, arm: TelescopingArm, a_s, a_z, pitch, move_s=0.0, move_z=0.0
          ) -> list[tuple[np.ndarray, ...]]:
    """The hand with its pitch axis at (``a_s``, ``a_z``) and ``pitch``, swept by a straight
    move of (``move_s``, ``move_z``) (m in the plane): two boxes along the gripper axis (axis 0),
    across the plane (axis 1) and along its normal (axis 2), the wrist's (from ``-hand_back`` to
    ``finger_from``, ``hand_half_thickness`` either side) and the fingers' (from ``finger_from``
    to the tips, over ``finger_normal``); with no ``finger_from``, the whole hand twice."""
    us, uz, ws, wz = _hand_axes(pitch)
    move_s, move_z = np.broadcast_arrays(np.asarray(move_s, float), np.asarray(move_z, float))
    along = move_s * us + move_z * uz
    normal = move_s * ws + move_z * wz
    tip = arm.hand_length + arm.tip_beyond_site
    split = arm.finger_from if arm.finger_from > 0.0 else tip
    fingers = arm.finger_normal if arm.finger_from > 0.0 else (-arm.hand_half_thickness, arm.hand_half_thickness)
    parts = ((-arm.hand_back, split, (-arm.hand_half_thickness, arm.hand_half_thickness)),
             (split if arm.finger_from > 0.0 else -arm.hand_back, tip, fingers))
    boxes = []
    for lo, hi, (n_lo, n_hi) in parts:
        t0 = lo + np.minimum(along, 0.0)
        t1 = hi + np.maximum(along, 0.0)
        mid = (n_lo + n_hi) / 2.0 + normal / 2.0  # the part's middle along w, swept by the move
        c_s, c_z = a_s + mid * ws, a_z + mid * wz
        boxes.append(_box(plane.at(c_s + t0 * us, c_z + t0 * uz), plane.at(c_s + t1 * us, c_z + t1 * uz),
                          plane.lateral, arm.hand_half_width + CLEARANCE,
                          ((n_hi - n_lo) / 2.0 + np.abs(normal) / 2.0 + CLEARANCE)[:, None], pad=CLEARANCE))
    return boxes


def _pitch_sector(plane: _ArmPlane, arm: TelescopingArm, a_s, a_z, pitch) -> tuple[np.ndarray, ...]:
    """The hand turning from horizontal to ``pitch`` (0..pi/2) about its axis at (a_s, a_z):
    the bounding box (square to the arm frame) of the quarter annulus it sweeps."""
    reach = arm.hand_length + arm.tip_beyond_site
    rho = math.hypot(arm.hand_back, arm.hand_half_thickness)
    b = np.clip(np.asarray(pitch, float), 0.0, math.pi / 2)
    return _aligned(plane, arm, a_s - rho, a_s + reach, arm.offset_y - arm.hand_half_width,
                    arm.offset_y + arm.hand_half_width,
                    a_z - reach * np.sin(b) - arm.hand_half_thickness, a_z + rho)


def _tube(plane: _ArmPlane, arm: TelescopingArm, extension, lift_lo, lift_hi) -> tuple[np.ndarray, ...]:
    """The tube from the mast to its front end at ``extension``, over lifts ``lift_lo..lift_hi``."""
    return _aligned(plane, arm, arm.mast_s, arm.tube_front_s + extension, arm.tube_y - arm.arm_radius,
                    arm.tube_y + arm.arm_radius, lift_lo + arm.tube_z - arm.tube_half_height,
                    lift_hi + arm.tube_z + arm.tube_half_height)


@dataclass(frozen=True)
class _Grasp:
    """Per stand point (T,): the plane, the pitch, and the pitch axis / lift / extension at the
    pre-grasp pose and at the grasp."""

    plane: _ArmPlane
    pitch: np.ndarray
    pre_s: np.ndarray
    pre_z: np.ndarray
    grasp_s: np.ndarray
    grasp_z: np.ndarray

    def lift(self, arm: TelescopingArm, z: np.ndarray) -> np.ndarray:
        return z - arm.lift_base_height

    def extension(self, arm: TelescopingArm, s: np.ndarray) -> np.ndarray:
        return s - arm.wrist_s


def _grasp(arm: TelescopingArm, base_xy, object_position, object_height, pitch, kind) -> _Grasp:
    base = np.asarray(base_xy, float).reshape(-1, 2)
    obj = np.asarray(object_position, float)
    beta = np.asarray(pitch, float).reshape(-1)
    top = np.asarray(kind, bool).reshape(-1)
    plane = _arm_plane(arm, base, obj, object_height, top)
    g_s, g_z = arm.wrist_at(plane.s_obj, plane.z_site, beta)
    us, uz, _, _ = _hand_axes(beta)
    p = arm.pregrasp_distance
    return _Grasp(plane, beta, g_s - p * us, g_z - p * uz, g_s, g_z)


def _stack(boxes: list[tuple[np.ndarray, ...]]) -> SweptBoxes:
    return SweptBoxes(*(np.stack([b[i] for b in boxes], axis=1) for i in range(3)))


def approach_boxes(arm: TelescopingArm, base_xy: np.ndarray, object_position: np.ndarray,
                   object_height: float, pitch: np.ndarray, branch: np.ndarray,
                   kind: np.ndarray) -> SweptBoxes:
    """Swept boxes of the way to the grasp for stand points ``base_xy`` (T, 2), map frame:
    raise, unfold, pitch, extend, approach and the tube (see the module docstring).

    ``object_position`` (3,) is the object's centre, ``object_height`` its height (m); ``pitch``
    (T,) rad, ``branch`` (T,) (ignored: this arm has one), ``kind`` (T,) bool, True for top
    grasps. Returns boxes of shape (T, :data:`APPROACH_BOXES`, ...).
    """
    g = _grasp(arm, base_xy, object_position, object_height, pitch, kind)
    plane = g.plane
    lift_pre, lift_g = g.lift(arm, g.pre_z), g.lift(arm, g.grasp_z)
    ext_pre, ext_g = g.extension(arm, g.pre_s), g.extension(arm, g.grasp_s)
    s0, s1, y0, y1, dz0, dz1 = arm.stow_box
    r, h = arm.arm_radius, arm.tube_half_height
    raise_ = _aligned(plane, arm, min(s0, arm.mast_s), max(s1, arm.tube_front_s),
                      min(y0, arm.tube_y - r), max(y1, arm.tube_y + r),
                      np.minimum(arm.stow_lift, lift_pre) + min(dz0, arm.tube_z - h),
                      np.maximum(arm.stow_lift, lift_pre) + max(dz1, arm.tube_z + h))
    u0, u1, v0, v1, ez0, ez1 = arm.unfold_box
    unfold = _aligned(plane, arm, u0, u1, v0, v1, lift_pre + ez0, lift_pre + ez1)
    sector = _pitch_sector(plane, arm, np.full_like(g.pre_s, arm.wrist_s), g.pre_z, g.pitch)
    extend = _hand(plane, arm, np.full_like(g.pre_s, arm.wrist_s), g.pre_z, g.pitch, ext_pre, 0.0)
    approach = _hand(plane, arm, g.pre_s, g.pre_z, g.pitch, g.grasp_s - g.pre_s, g.grasp_z - g.pre_z)
    tube = _tube(plane, arm, np.maximum(ext_pre, ext_g), np.minimum(lift_pre, lift_g), np.maximum(lift_pre, lift_g))
    return _stack([raise_, unfold, sector, *extend, *approach, tube])


def lift_retract_boxes(arm: TelescopingArm, base_xy: np.ndarray, object_position: np.ndarray,
                       object_height: float, pitch: np.ndarray, branch: np.ndarray,
                       kind: np.ndarray) -> SweptBoxes:
    """Swept boxes of what follows the grasp (arguments as :func:`approach_boxes`): the hand
    lifted ``lift_distance`` straight up, the hand retracted at that height to the mast side,
    and the tube over the lift (grasp height to lifted). Boxes (T, :data:`AFTER_BOXES`, ...)."""
    g = _grasp(arm, base_xy, object_position, object_height, pitch, kind)
    plane, up = g.plane, arm.lift_distance
    ext_g, lift_g = g.extension(arm, g.grasp_s), g.lift(arm, g.grasp_z)
    lifted = _hand(plane, arm, g.grasp_s, g.grasp_z, g.pitch, 0.0, up)
    retract = _hand(plane, arm, g.grasp_s, g.grasp_z + up, g.pitch, -ext_g, 0.0)
    tube = _tube(plane, arm, ext_g, lift_g, lift_g + up)
    return _stack([*lifted, *retract, tube])


def stowed_hand_box(arm: TelescopingArm, base_xy: np.ndarray, arm_yaw: np.ndarray) -> SweptBoxes:
    """The stowed hand (wrist folded over the base at the stow lift, ``stow_box``) of stand
    points ``base_xy`` (T, 2) whose arm reaches along heading ``arm_yaw`` (T,) (map, rad: the
    base's yaw plus ``direction``), where it rests while the base drives, parks and turns.
    Boxes (T, 1, ...), third axis vertical."""
    base = np.asarray(base_xy, float).reshape(-1, 2)
    yaw = np.asarray(arm_yaw, float).reshape(-1)
    f = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)
    lateral = np.stack([-np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], axis=-1)
    s0, s1, y0, y1, dz0, dz1 = arm.stow_box
    z0, z1 = arm.stow_lift + dz0, arm.stow_lift + dz1
    centre = (np.column_stack([base, np.full(len(base), (z0 + z1) / 2.0)]) + (s0 + s1) / 2.0 * f
              + (y0 + y1) / 2.0 * lateral)
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), f.shape)
    half = np.broadcast_to(np.array([(s1 - s0) / 2.0, (y1 - y0) / 2.0, (z1 - z0) / 2.0]) + CLEARANCE, f.shape)
    return SweptBoxes(centre[:, None], np.stack([f, lateral, up], axis=-2)[:, None], half[:, None].copy())


def lane(arm: TelescopingArm, boxes: SweptBoxes, object_position: np.ndarray, c: float, sn: float
         ) -> tuple[float, float, float]:
    """The lane about a direction (unit ``(c, sn)``, map, from the object at ``object_position``)
    that holds every one of ``boxes`` (T, B, ...): ``(s_min, t_min, t_max)`` (m; along the
    direction from the object, across it), from the boxes' own corners, so that a point outside
    it lies in none of them (the wrist unfolds well to the side of the arm's plane)."""
    centre = boxes.centre[..., :2] - np.asarray(object_position, float)[:2]
    bounds = []
    for u in (np.array([c, sn]), np.array([-sn, c])):
        mid = centre @ u
        reach = (boxes.half * np.abs(boxes.axes[..., :2] @ u)).sum(axis=-1)
        bounds.append((float((mid - reach).min()) - 1e-6, float((mid + reach).max()) + 1e-6))
    return bounds[0][0], bounds[1][0], bounds[1][1]
