"""The volume the arm sweeps through the whole pickup, as oriented boxes, and the cloud points
inside it.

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
  :func:`under_surface` takes the surface as a slab of some depth below its top.

Every box keeps :data:`CLEARANCE` to obstacles. Boxes are returned in ``map`` (metres):
``centre`` (..., B, 3), ``axes`` (..., B, 3, 3) whose rows are the box's unit axes and
``half`` (..., B, 3) the half extents along them.

Points belonging to the object (within ``own_r`` of it horizontally) and to its supporting
surface (at most ``surface_clearance`` above the support and over the surface's region,
:func:`supporting_surface`) are not obstacles (:func:`obstacle_mask`): the reachability model
already keeps the arm clear of the surface, and the fingers close around the object. Anything
else counts, whatever its height: an item below the table top's height in front of the table is
an obstacle if the arm link swings through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
# at import, not at the first plan: the reach strategy rasterises every plan's supporting
# surface with it, and its import (~0.2 s) would otherwise be the first plan's
from scipy import ndimage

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
#: :func:`voxel_centroids` counts points in a dense array of cubes (one linear index per point,
#: no sort) while the points' bounding box holds at most this many cubes ...
MAX_DENSE_CUBES = 1 << 21
#: ... and at most this many cubes per point (beyond, sorting the few points' keys is cheaper).
DENSE_CUBES_PER_POINT = 8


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
    ``2 hand_half_thickness`` high. Boxes (T, 1, ...)."""
    base = np.asarray(base_xy, float).reshape(-1, 2)
    yaw = np.asarray(yaw, float).reshape(-1)
    f = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)
    lateral = np.stack([-np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], axis=-1)
    z = arm.lift_base_height + arm.lift_range[0] + arm.arm_length
    wrist = np.column_stack([base, np.full(len(base), z)]) + arm.flex_x * f + arm.offset_y * lateral
    root = wrist + arm.arm_radius * lateral
    tips = wrist - (arm.hand_length + arm.tip_beyond_site) * lateral
    return _stack([_box(root, tips, f, arm.stowed_half_width + CLEARANCE, arm.hand_half_thickness + CLEARANCE)])


def under_surface(boxes: SweptBoxes, surface: SupportingSurface, support: float, thickness: float,
                  beyond: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Per stand point (boxes (T, B, ...) whose third axis is vertical), whether some box meets
    the supporting surface taken as a slab ``thickness`` metres deep below ``support``: its
    height range overlaps the slab's and some point of its footprint (sampled every half
    surface cell) lies over the surface. (T,) bool. The camera sees only the surface's top, so
    the points of :func:`obstacle_mask` never stand for it.

    ``beyond`` = (origin (2,) or (T, 2), direction (T, 2) unit vectors, edge (T,) m) counts
    only the surface whose coordinate along the direction from the origin exceeds the edge by
    two cells: the part the reachability model does not know. The planner passes each stand
    point's base centre, minus its heading and minus its gap, so that the surface ahead of the
    model's slab edge (a straight edge square to the heading, ``gap`` ahead) is left to the
    model, and what lies nearer (a wing of the table beside the base, a corner, an edge
    running askew) is found here.
    """
    t, b = boxes.centre.shape[:2]
    z_lo = boxes.centre[..., 2] - boxes.half[..., 2]
    z_hi = boxes.centre[..., 2] + boxes.half[..., 2]
    level = (z_hi >= support - thickness) & (z_lo <= support)                  # (T, B)
    step = surface.cell / 2.0
    n0 = int(np.ceil(2.0 * boxes.half[..., 0].max() / step)) + 1 if boxes.half.size else 1
    n1 = int(np.ceil(2.0 * boxes.half[..., 1].max() / step)) + 1 if boxes.half.size else 1
    u = np.linspace(-1.0, 1.0, n0)
    v = np.linspace(-1.0, 1.0, n1)
    a0 = boxes.axes[..., 0, :2] * boxes.half[..., 0:1]                         # (T, B, 2)
    a1 = boxes.axes[..., 1, :2] * boxes.half[..., 1:2]
    out = np.zeros(t, dtype=bool)
    if not level.any() or not surface.mask.any():
        return out
    # Only the boxes that may decide are sampled: at the slab's level, their footprint's bounding
    # box near the surface's cells and (with ``beyond``) reaching past the edge. The bounds keep
    # a cell of slack, so that the pruning never drops a sample that would have counted.
    centre = boxes.centre[..., :2]
    spread = np.abs(a0) + np.abs(a1)                                           # (T, B, 2)
    rows, cols = np.nonzero(surface.mask)
    lo = surface.origin + (np.array([cols.min(), rows.min()]) - 1.0) * surface.cell
    hi = surface.origin + (np.array([cols.max(), rows.max()]) + 2.0) * surface.cell
    near = level & ((centre + spread >= lo) & (centre - spread <= hi)).all(axis=-1)
    if beyond is not None:
        origin, direction, edge = (np.asarray(v, float) for v in beyond)
        origin = np.broadcast_to(origin.reshape(-1, 2)[..., :2], (t, 2))
        direction = direction.reshape(t, 2)
        threshold = edge.reshape(t) + 2.0 * surface.cell
        ahead = np.einsum("tbc,tc->tb", centre - origin[:, None, :], direction)
        reach = np.abs(np.einsum("tbc,tc->tb", a0, direction)) + np.abs(np.einsum("tbc,tc->tb", a1, direction))
        near &= ahead + reach + surface.cell > threshold[:, None]
    ti, bi = np.nonzero(near)
    if len(ti) == 0:
        return out
    xy = (centre[ti, bi][:, None, None, :] + u[:, None, None] * a0[ti, bi][:, None, None, :]
          + v[None, :, None] * a1[ti, bi][:, None, None, :])                  # (K, n0, n1, 2)
    over = surface.contains(xy)
    if beyond is not None:
        along = np.einsum("kuvc,kc->kuv", xy - origin[ti][:, None, None, :], direction[ti])
        over &= along > threshold[ti][:, None, None]
    out[ti[over.reshape(len(ti), -1).any(axis=-1)]] = True
    return out


def voxel_centroids(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin ``points`` (N, 3) into cubes of ``size`` metres: each occupied cube's centroid (M, 3)
    and how many points it holds (M,). A dense cloud shrinks by the points per cube."""
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) == 0:
        return pts, np.zeros(0, dtype=np.int64)
    low = [pts[:, c].min() for c in range(3)]  # column by column: ~20x faster than along axis 0
    cols = [((pts[:, c] - low[c]) * (1.0 / size)).astype(np.int64) for c in range(3)]
    spans = [int(c.max()) + 1 for c in cols]
    key = (cols[0] * spans[1] + cols[1]) * spans[2] + cols[2]
    cubes = spans[0] * spans[1] * spans[2]
    if cubes > min(MAX_DENSE_CUBES, DENSE_CUBES_PER_POINT * len(pts)):  # sparse: sort the keys
        _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
        centroids = np.stack([np.bincount(inverse, weights=pts[:, c]) for c in range(3)], axis=1)
        return centroids / counts[:, None], counts
    # cubes in ascending key order (as np.unique orders them); each sum adds in the points' order
    counts = np.bincount(key, minlength=cubes)
    occupied = np.flatnonzero(counts > 0)
    centroids = np.stack([np.bincount(key, weights=pts[:, c], minlength=cubes)[occupied]
                          for c in range(3)], axis=1)
    counts = counts[occupied]
    return centroids / counts[:, None], counts


def points_in_boxes(points: np.ndarray, boxes: SweptBoxes, weights: np.ndarray | None = None) -> np.ndarray:
    """Per stand point, how many of ``points`` (N, 3) lie in any of its boxes: (T,) int.

    ``boxes`` has shape (T, B, ...); each point is counted once per stand point however many of
    its boxes hold it, ``weights`` (N,) times (e.g. the point counts of :func:`voxel_centroids`).
    Vectorised over points and boxes (memory T x B x 3 x N booleans, so callers hand in the
    points of one direction's lane at a time).
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) == 0 or boxes.centre.size == 0:
        return np.zeros(boxes.centre.shape[0], dtype=np.int64)
    t, b = boxes.centre.shape[:2]
    axes = boxes.axes.reshape(t * b * 3, 3)
    offset = np.einsum("tbkc,tbc->tbk", boxes.axes, boxes.centre).reshape(-1, 1)
    local = axes @ pts.T                                                # (T B 3, N), one GEMM
    local -= offset
    np.abs(local, out=local)
    within = (local <= boxes.half.reshape(-1, 1)).reshape(t, b, 3, len(pts))
    inside = np.logical_or.reduce(within[:, :, 0] & within[:, :, 1] & within[:, :, 2], axis=1)  # (T, N)
    if weights is None:
        return np.count_nonzero(inside, axis=-1)
    return np.where(inside, np.asarray(weights, np.int64), 0).sum(axis=1)


@dataclass(frozen=True)
class SupportingSurface:
    """The supporting surface around the object, rasterised on the floor plane (map frame).

    ``mask`` (H, W) marks the cells (``cell`` metres, cell (0, 0) with its lower-left corner at
    ``origin``, rows along y) of the connected region of points near the support height that
    holds the object, with holes filled (the object's own footprint and the shadows objects cast
    on the surface for the camera) and grown by one cell (the surface's front face).
    """

    origin: np.ndarray
    cell: float
    mask: np.ndarray

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Whether each (..., 2) map point lies over the surface."""
        ij = np.floor((np.asarray(xy, float) - self.origin) / self.cell).astype(np.int64)
        h, w = self.mask.shape
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < w) & (ij[..., 1] >= 0) & (ij[..., 1] < h)
        out = np.zeros(inside.shape, dtype=bool)
        out[inside] = self.mask[ij[..., 1][inside], ij[..., 0][inside]]
        return out

    def rim_points(self, points: np.ndarray, support: float, tolerance: float = 0.02,
                   depth: int = 2) -> np.ndarray:
        """The ``points`` (N, 3) that lie at the surface's height (within ``tolerance`` of
        ``support``) over its rim, the cells within ``depth`` cells of the region's border:
        their map xy (M, 2). The region is grown by a cell, so the true edge's points lie a
        cell inside its border; where the surface ends is then known to the points' spacing,
        not to the raster's cells."""
        pts = np.asarray(points, float).reshape(-1, 3)
        band = pts[np.abs(pts[:, 2] - support) <= tolerance, :2]
        inner = ndimage.binary_erosion(self.mask, structure=np.ones((3, 3), bool), iterations=depth,
                                       border_value=0)
        rim = self.mask & ~inner
        ij = np.floor((band - self.origin) / self.cell).astype(np.int64)
        h, w = self.mask.shape
        ok = (ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)
        ok[ok] = rim[ij[ok, 1], ij[ok, 0]]
        return band[ok]

    def edges(self, object_xy: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray, s_max: float,
              lane: float = 0.10) -> np.ndarray:
        """Per direction (unit vectors ``cos_a``, ``sin_a``), the surface's near edge: the largest
        along-ray distance (m from the object, at most ``s_max``) at which some point of the lane
        ``|t| <= lane`` lies over the surface; 0 where none does."""
        s = np.arange(0.0, s_max + self.cell, self.cell / 2.0)
        t = np.linspace(-lane, lane, 5)
        c, n = np.asarray(cos_a, float)[:, None, None], np.asarray(sin_a, float)[:, None, None]
        ox, oy = np.asarray(object_xy, float)[:2]
        x = ox + s[None, :, None] * c - t[None, None, :] * n
        y = oy + s[None, :, None] * n + t[None, None, :] * c
        over = self.contains(np.stack([x, y], axis=-1)).any(axis=-1)       # (dirs, s)
        last = np.where(over, s[None, :], 0.0)
        return last.max(axis=1)


def lane_gaps(rim_xy: np.ndarray, base_xy: np.ndarray, yaw: np.ndarray, offset: float,
              half_width: float, reach: np.ndarray) -> np.ndarray:
    """Per stand point, how far ahead of the base centre (m, along its heading ``yaw``) the
    surface begins in the arm's lane: the smallest forward distance, between 0 and ``reach``
    (the object's), of the ``rim_xy`` points (M, 2; :meth:`SupportingSurface.rim_points`) lying
    within ``half_width`` of the arm plane (``offset`` to the base's left). This is the
    reachability model's gap as it was computed (a straight edge square to the heading, ahead
    of the whole arm), measured where the arm goes: at a corner or an edge running askew the
    arm meets the surface there, not where a lane about the approach first does. ``base_xy``
    (..., 2), ``yaw`` and ``reach`` (...,); inf where no rim point lies in the lane."""
    base = np.asarray(base_xy, float)
    shape = base.shape[:-1]
    base = base.reshape(-1, 2)
    yaw = np.asarray(yaw, float).reshape(-1)
    reach = np.broadcast_to(np.asarray(reach, float), shape).reshape(-1)
    out = np.full(len(base), np.inf)
    rim = np.asarray(rim_xy, float).reshape(-1, 2)
    if len(rim) == 0 or len(base) == 0:
        return out.reshape(shape)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    rx = rim[None, :, 0] - base[:, 0:1]
    ry = rim[None, :, 1] - base[:, 1:2]
    ahead = rx * c + ry * s                                  # (T, M) forward of the base centre
    left = ry * c - rx * s                                   # to its left
    lane = (np.abs(left - offset) <= half_width) & (ahead >= 0.0) & (ahead <= reach[:, None])
    gaps = np.where(lane, ahead, np.inf).min(axis=1)
    return gaps.reshape(shape)


def supporting_surface(points: np.ndarray, object_position: np.ndarray, support: float,
                       radius: float, cell: float = 0.01, tolerance: float = 0.02) -> SupportingSurface:
    """Rasterise the points within ``tolerance`` of the ``support`` height and ``radius`` of the
    object (map frame, metres) and keep the connected region under the object
    (see :class:`SupportingSurface`)."""
    pts = np.asarray(points, float)
    obj = np.asarray(object_position, float)[:2]
    origin = obj - radius
    n = int(math.ceil(2.0 * radius / cell))
    band = pts[np.abs(pts[:, 2] - support) <= tolerance]
    ij = np.floor((band[:, :2] - origin) / cell).astype(np.int64)
    ok = (ij >= 0).all(axis=1) & (ij < n).all(axis=1)
    mask = np.zeros((n, n), dtype=bool)
    mask[ij[ok, 1], ij[ok, 0]] = True
    mask = ndimage.binary_closing(mask, structure=np.ones((3, 3), bool), border_value=0) | mask
    mask = ndimage.binary_fill_holes(mask)
    labels, count = ndimage.label(mask, structure=np.ones((3, 3), bool))
    centre = np.floor((obj - origin) / cell).astype(np.int64)
    if count == 0:
        return SupportingSurface(origin, cell, mask)
    label = labels[centre[1], centre[0]]
    if label == 0:  # the object's footprint opens onto the surface's edge: its nearest surface cell
        _, (ri, ci) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
        label = labels[ri[centre[1], centre[0]], ci[centre[1], centre[0]]]
    region = ndimage.binary_dilation(labels == label, structure=np.ones((3, 3), bool))
    return SupportingSurface(origin, cell, region)


def obstacle_mask(points: np.ndarray, object_position: np.ndarray, own_r: float, support: float,
                  surface: SupportingSurface, surface_clearance: float, floor_clearance: float) -> np.ndarray:
    """Boolean mask (N,) of the points that are obstacles to the arm: not the object's own
    (horizontally within ``own_r`` of its centre), not the floor (z above ``floor_clearance``),
    and not the supporting surface or anything under it (at most ``surface_clearance`` above the
    support, over the surface: the model keeps the arm clear of the surface there)."""
    pts = np.asarray(points, float)
    d = pts[:, :2] - np.asarray(object_position, float)[:2]
    keep = (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] > own_r * own_r) & (pts[:, 2] > floor_clearance)
    low = keep & (pts[:, 2] <= support + surface_clearance)
    keep[low] = ~surface.contains(pts[low, :2])
    return keep
