"""The volume the arm sweeps through the whole pickup, as oriented boxes (the cloud points inside
them: :mod:`base_placement.core.box_counts`).

For a stand point, the arm plane passes through the object (base yaw ``bearing - asin(off / D)``,
:meth:`~base_placement.core.reachability.ReachabilityMap.arm_plane_yaw`). In plane coordinates
(``s`` forward from the base centre, ``z`` up; :mod:`base_placement.core.reachability`) the
grasp site sits at the object (``s_o``, the pickup's grasp height) with pitch ``beta``.

* **Approach** (:func:`approach_boxes`): the hand moves ``pregrasp_distance`` along its own
  axis, so it sweeps one box along that axis, from the wrist at pre-grasp to the fingertips at
  grasp (``2 hand_half_width`` across the plane: the open fingers). The arm link runs from the
  shoulder (on the lift, at ``s = flex_x``) to the wrist; it is taken at pre-grasp, half-way and
  at grasp, a box of ``arm_radius`` half-thickness each. The pickup reaches the pre-grasp pose
  in whichever of its ways is clear; one is always to raise the lift to the top, swing and come
  down onto it, so the hand at pre-grasp, swept up to the top of the lift stroke, is the last
  boxes (a clear column there leaves the pickup a way in): one column over each third of the
  hand, from that third's lowest point up, since a tilted hand's wrist comes down no lower
  than where it ends.
* **Lift and retract** (:func:`lift_retract_boxes`): the hand half-way up and at the top of the
  ``lift_distance`` lift, then the arm link and the hand half-way to and in the carry pose.
* **Stow** (:func:`stowed_hand_box`): the stowed hand, across the arm plane at the top of the
  upright arm (0.69 m up on the HSR, reaching past the base centre), where it rests while the
  base parks. It can meet a table top the base has parked under: the camera sees only the top's
  upper face, which is the supporting surface and so never an obstacle point, hence
  :func:`~base_placement.core.surface.under_surface` takes the surface as a slab of some depth
  below its top.

Every box keeps :data:`CLEARANCE` to obstacles. Boxes are returned in ``map`` (metres):
``centre`` (..., B, 3), ``axes`` (..., B, 3, 3) whose rows are the box's unit axes and
``half`` (..., B, 3) the half extents along them.

Points belonging to the object (within ``own_r`` of it horizontally) and to its supporting
surface (at most ``surface_clearance`` above the support and over the surface's region,
:func:`~base_placement.core.surface.supporting_surface`) are not obstacles
(:func:`~base_placement.core.surface.obstacle_mask`): the reachability model
already keeps the arm clear of the surface, and the fingers close around the object. Anything
else counts, whatever its height: an item below the table top's height in front of the table is
an obstacle if the arm link swings through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core.planar_arm import ArmGeometry

#: Arm-link samples along the approach (fractions from pre-grasp to grasp).
LINK_SAMPLES = (0.0, 0.5, 1.0)
#: The descent onto the pre-grasp pose is swept as this many columns, one over each equal piece
#: of the hand from wrist to tip, each from that piece's lowest point up: a tilted hand's wrist
#: comes down no lower than it ends.
COLUMN_PIECES = 3
#: The hand's approach, the arm link at each sample, and the descent onto the pre-grasp pose.
BOXES = 1 + len(LINK_SAMPLES) + COLUMN_PIECES
#: After the grasp: the hand half-way up and at the top of the lift, then the arm link and the
#: hand half-way to and in the carry pose.
AFTER_BOXES = 2 + 2 * 2
#: The pickup's carry pose keeps the wrist this far (rad) inside its lower limit.
CARRY_WRIST_MARGIN = 0.05
#: Every box is this much (m) larger than the part it stands for: the clearance the pickup's
#: static check keeps between the robot and the world (``PickupParams.clearance_m``).
CLEARANCE = 0.005


@dataclass(frozen=True)
class SweptBoxes:
    """Oriented boxes in ``map``: ``centre`` (..., B, 3), ``axes`` (..., B, 3, 3), ``half`` (..., B, 3)."""

    centre: np.ndarray
    axes: np.ndarray
    half: np.ndarray

    def corners_xy(self) -> np.ndarray:
        """Footprints (..., B, 4, 2) of the boxes projected on the floor (the convex hull of the
        projected corners is the outline; these four are the extreme corners along the first axis
        and the lateral axis, enough for a figure)."""
        signs = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], float)
        # first axis (along the link/hand) and the second (across the arm plane)
        a0 = self.axes[..., 0, :] * self.half[..., 0:1]
        a1 = self.axes[..., 1, :] * self.half[..., 1:2]
        pts = (self.centre[..., None, :] + signs[:, 0, None] * a0[..., None, :]
               + signs[:, 1, None] * a1[..., None, :])
        return pts[..., :2]


def _box(p0: np.ndarray, p1: np.ndarray, lateral: np.ndarray, half_w: float, half_t: float,
         pad: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box around segment p0 -> p1 (..., 3): axis 0 along it (extended by ``pad`` at both
    ends), axis 1 ``lateral`` (..., 3), axis 2 their cross product."""
    seg = p1 - p0
    length = np.linalg.norm(seg, axis=-1, keepdims=True)
    u = seg / np.maximum(length, 1e-9)
    w = _cross(u, lateral)
    axes = np.stack([u, lateral, w], axis=-2)
    half = np.concatenate([length / 2.0 + pad, np.full_like(length, half_w), np.full_like(length, half_t)], axis=-1)
    return (p0 + p1) / 2.0, axes, half


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of (..., 3) arrays, component by component (the same products and
    differences, without ``np.cross``'s axis handling, which costs more than the arithmetic on a
    plan's few hundred boxes)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


@dataclass(frozen=True)
class _ArmPlane:
    """The arm plane of each stand point (T of them, map frame): forward unit ``f`` (T, 3),
    ``lateral`` unit (T, 3) (left), the plane's origin on the floor (T, 3), the object's
    forward distance ``s_obj`` (T,) and the grasp site's height ``z_site`` (T,)."""

    f: np.ndarray
    lateral: np.ndarray
    origin: np.ndarray
    s_obj: np.ndarray
    z_site: np.ndarray

    def at(self, s: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Map points (T, 3) at plane coordinates ``s`` forward, ``z`` up (T,)."""
        return self.origin + s[:, None] * self.f + z[:, None] * np.array([0.0, 0.0, 1.0])


def _arm_plane(arm: ArmGeometry, base: np.ndarray, obj: np.ndarray, object_height: float,
               top: np.ndarray) -> _ArmPlane:
    support = obj[2] - object_height / 2.0
    delta = obj[:2] - base
    dist = np.hypot(delta[:, 0], delta[:, 1])
    yaw = np.arctan2(delta[:, 1], delta[:, 0]) - np.arcsin(np.minimum(arm.offset_y / np.maximum(dist, 1e-9), 1.0))
    f = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)
    lateral = np.stack([-np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], axis=-1)
    origin = np.column_stack([base, np.zeros(len(base))]) + arm.offset_y * lateral
    s_obj = np.sqrt(np.maximum(dist * dist - arm.offset_y ** 2, 0.0))
    z_site = np.where(top, arm.grasp_height("top", support, object_height),
                      arm.grasp_height("side", support, object_height))
    return _ArmPlane(f, lateral, origin, s_obj, z_site)


def _shoulder_z(arm: ArmGeometry, ws: np.ndarray, wz: np.ndarray, up_branch: np.ndarray) -> np.ndarray:
    """Height of the shoulder (the flex axis, at ``s = flex_x``) for the wrist at (ws, wz)."""
    k = np.clip((ws - arm.flex_x) / arm.arm_length, -1.0, 1.0)
    rise = arm.arm_length * np.sqrt(1.0 - k * k)
    return np.where(up_branch, wz + rise, wz - rise)


def _columns(plane: _ArmPlane, arm: ArmGeometry, ws, wz, ts, tz, climb) -> list[tuple[np.ndarray, ...]]:
    """The hand (its axis from the wrist (ws, wz) to the tip (ts, tz) in the plane) swept
    ``climb`` up from where it is: :data:`COLUMN_PIECES` boxes, each over one piece of the axis
    (``hand_half_thickness`` about it), from that piece's lowest point to the top of the sweep."""
    pad = arm.hand_half_thickness + CLEARANCE
    z_top = np.maximum(wz, tz) + pad + climb
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), plane.f.shape)
    axes = np.stack([plane.f, plane.lateral, up], axis=-2)
    out = []
    for k in range(COLUMN_PIECES):
        a, b = k / COLUMN_PIECES, (k + 1) / COLUMN_PIECES
        sa, sb = ws + a * (ts - ws), ws + b * (ts - ws)
        za, zb = wz + a * (tz - wz), wz + b * (tz - wz)
        s_lo, s_hi = np.minimum(sa, sb) - pad, np.maximum(sa, sb) + pad
        z_lo = np.minimum(za, zb) - pad
        out.append((plane.at((s_lo + s_hi) / 2.0, (z_lo + z_top) / 2.0), axes,
                    np.stack([(s_hi - s_lo) / 2.0, np.full_like(s_lo, arm.hand_half_width + CLEARANCE),
                              (z_top - z_lo) / 2.0], axis=-1)))
    return out


def _stack(boxes: list[tuple[np.ndarray, ...]]) -> SweptBoxes:
    return SweptBoxes(np.stack([b[0] for b in boxes], axis=1), np.stack([b[1] for b in boxes], axis=1),
                      np.stack([b[2] for b in boxes], axis=1))


def _inputs(base_xy, object_position, pitch, branch, kind):
    base = np.asarray(base_xy, float).reshape(-1, 2)
    return (base, np.asarray(object_position, float), np.asarray(pitch, float).reshape(-1),
            np.asarray(branch).reshape(-1) == 1, np.asarray(kind, bool).reshape(-1))


def approach_boxes(arm: ArmGeometry, base_xy: np.ndarray, object_position: np.ndarray,
                   object_height: float, pitch: np.ndarray, branch: np.ndarray,
                   kind: np.ndarray) -> SweptBoxes:
    """Swept boxes of the approach for stand points ``base_xy`` (T, 2), map frame.

    ``object_position`` (3,) is the object's centre, ``object_height`` its height (m); ``pitch``
    (T,) rad, ``branch`` (T,) 0/1 and ``kind`` (T,) bool, True for top grasps, per stand point.
    Returns boxes of shape (T, :data:`BOXES`, ...).
    """
    base, obj, beta, up_branch, top = _inputs(base_xy, object_position, pitch, branch, kind)
    plane = _arm_plane(arm, base, obj, object_height, top)
    s_obj, z_site, lateral = plane.s_obj, plane.z_site, plane.lateral
    # unit approach direction in the plane (ds, dz) and the hand axis, wrist -> tip
    ds, dz = np.cos(beta), -np.sin(beta)

    def wrist(back: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wrist (s, z) when the site is ``back`` metres back along the approach from the grasp."""
        s_site, z_s = s_obj - back * ds, z_site - back * dz
        return s_site - arm.hand_length * ds, z_s - arm.hand_length * dz

    p = arm.pregrasp_distance
    ws_pre, wz_pre = wrist(p)
    tip_s = s_obj + arm.tip_beyond_site * ds
    tip_z = z_site + arm.tip_beyond_site * dz
    boxes = [_box(plane.at(ws_pre, wz_pre), plane.at(tip_s, tip_z), lateral, arm.hand_half_width + CLEARANCE,
                  arm.hand_half_thickness + CLEARANCE)]
    shoulder_pre = None
    for frac in LINK_SAMPLES:
        ws, wz = wrist((1.0 - frac) * p)
        shoulder_z = _shoulder_z(arm, ws, wz, up_branch)
        shoulder_pre = shoulder_z if shoulder_pre is None else shoulder_pre
        boxes.append(_box(plane.at(np.full_like(ws, arm.flex_x), shoulder_z), plane.at(ws, wz), lateral,
                          arm.arm_radius + CLEARANCE, arm.arm_radius + CLEARANCE, pad=arm.arm_radius + CLEARANCE))
    # the way into the pre-grasp pose that is always open to the pickup: down from the top of
    # the lift stroke, the hand keeping its pre-grasp pose (its footprint, swept vertically)
    site_s, site_z = s_obj - p * ds, z_site - p * dz
    tip_pre_s, tip_pre_z = site_s + arm.tip_beyond_site * ds, site_z + arm.tip_beyond_site * dz
    climb = np.maximum(arm.lift_range[1] - (shoulder_pre - arm.lift_base_height), 0.0)
    boxes.extend(_columns(plane, arm, ws_pre, wz_pre, tip_pre_s, tip_pre_z, climb))
    return _stack(boxes)


def carry_angle(arm: ArmGeometry, theta_up: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """The arm's angle from upright (rad, forward positive) in the pickup's carry pose: as upright
    as the wrist's lower limit allows with the hand keeping ``pitch``, never further out than
    ``theta_up`` (the lifted pose's)."""
    return np.minimum(theta_up, np.maximum(0.0, math.pi / 2 + pitch + arm.wrist_flex_min + CARRY_WRIST_MARGIN))


def lift_retract_boxes(arm: ArmGeometry, base_xy: np.ndarray, object_position: np.ndarray,
                       object_height: float, pitch: np.ndarray, branch: np.ndarray,
                       kind: np.ndarray) -> SweptBoxes:
    """Swept boxes of what follows the grasp, for stand points ``base_xy`` (T, 2), map frame
    (arguments as :func:`approach_boxes`): the hand half-way up and at the top of the lift
    (``lift_distance`` straight up; with the hand at the grasp, which the approach's box holds,
    they cover the lift), then the arm link and the hand half-way to and in the carry pose (the
    retract, :func:`carry_angle`). Returns boxes of shape (T, :data:`AFTER_BOXES`, ...).
    """
    base, obj, beta, up_branch, top = _inputs(base_xy, object_position, pitch, branch, kind)
    plane = _arm_plane(arm, base, obj, object_height, top)
    ds, dz = np.cos(beta), -np.sin(beta)
    reach = arm.hand_length + arm.tip_beyond_site
    ws, wz = plane.s_obj - arm.hand_length * ds, plane.z_site - arm.hand_length * dz
    tip_s, tip_z = plane.s_obj + arm.tip_beyond_site * ds, plane.z_site + arm.tip_beyond_site * dz
    boxes = [_box(plane.at(ws, wz + dh), plane.at(tip_s, tip_z + dh), plane.lateral,
                  arm.hand_half_width + CLEARANCE, arm.hand_half_thickness + CLEARANCE)
             for dh in (arm.lift_distance / 2.0, arm.lift_distance)]  # with the grasp's, the lift
    wz_up = wz + arm.lift_distance
    shoulder = _shoulder_z(arm, ws, wz_up, up_branch)
    theta_up = np.arctan2(ws - arm.flex_x, wz_up - shoulder)
    theta_c = carry_angle(arm, theta_up, beta)
    for theta in ((theta_up + theta_c) / 2.0, theta_c):
        w_s, w_z = arm.flex_x + arm.arm_length * np.sin(theta), shoulder + arm.arm_length * np.cos(theta)
        wrist = plane.at(w_s, w_z)
        boxes.append(_box(plane.at(np.full_like(w_s, arm.flex_x), shoulder), wrist, plane.lateral,
                          arm.arm_radius + CLEARANCE, arm.arm_radius + CLEARANCE, pad=arm.arm_radius + CLEARANCE))
        boxes.append(_box(wrist, plane.at(w_s + reach * ds, w_z + reach * dz), plane.lateral,
                          arm.hand_half_width + CLEARANCE, arm.hand_half_thickness + CLEARANCE))
    return _stack(boxes)


def lane(arm: ArmGeometry, boxes: SweptBoxes, object_position: np.ndarray, c: float, sn: float
         ) -> tuple[float, float, float]:
    """The lane about a direction (unit ``(c, sn)``, map, from the object at ``object_position``)
    in which obstacle points are tested against the planar arm's swept ``boxes``:
    ``(s_min, t_min, t_max)`` (m; along the direction from the object, across it), the arm plane's
    offset plus the open hand's half-width plus the link's radius either side, from
    ``hand_half_width`` beyond the object. ``boxes`` are not looked at. (The stowed hand's tips,
    across the plane, can reach a few millimetres past this lane; the shipped model and the
    experiments were made with it.)"""
    half = abs(arm.offset_y) + arm.hand_half_width + arm.arm_radius
    return -arm.hand_half_width, -half, half


def stowed_hand_box(arm: ArmGeometry, base_xy: np.ndarray, yaw: np.ndarray) -> SweptBoxes:
    """The stowed hand of stand points ``base_xy`` (T, 2) at headings ``yaw`` (T,) (map frame),
    where it rests while the base drives, parks and turns: the arm upright at the bottom of the
    lift, the hand across the arm plane from the wrist (``arm_radius`` left of the plane) to its
    fingertips (``hand_length + tip_beyond_site`` right of the wrist, past the base centre),
    the closed hand's width along the heading (``stowed_half_width`` either side) and
    ``2 hand_half_thickness`` high: boxes (T, 1, ...). When the arm knows its closed fingers
    (:attr:`~base_placement.core.planar_arm.ArmGeometry.fingers_known`) the hand is two boxes
    (T, 2, ...): the palm's to the palm's face, then the fingers' (``finger_length`` to the tips,
    ``closed_finger_half_width`` along the heading, ``2 finger_half_thickness`` high)."""
    base = np.asarray(base_xy, float).reshape(-1, 2)
    yaw = np.asarray(yaw, float).reshape(-1)
    f = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)
    lateral = np.stack([-np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], axis=-1)
    z = arm.lift_base_height + arm.lift_range[0] + arm.arm_length
    wrist = np.column_stack([base, np.full(len(base), z)]) + arm.flex_x * f + arm.offset_y * lateral
    root = wrist + arm.arm_radius * lateral
    tips = wrist - (arm.hand_length + arm.tip_beyond_site) * lateral
    if not arm.fingers_known:
        return _stack([_box(root, tips, f, arm.stowed_half_width + CLEARANCE, arm.hand_half_thickness + CLEARANCE)])
    face = tips + arm.finger_length * lateral
    return _stack([_box(root, face, f, arm.stowed_half_width + CLEARANCE, arm.hand_half_thickness + CLEARANCE),
                   _box(face, tips, f, arm.closed_finger_half_width + CLEARANCE, arm.finger_half_thickness + CLEARANCE)])
