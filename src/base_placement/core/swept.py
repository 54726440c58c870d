"""The volume the arm sweeps on its approach (pre-grasp to grasp), as oriented boxes, and the
cloud points inside it.

For a stand point, the arm plane passes through the object (base yaw ``bearing - asin(off / D)``,
:meth:`~base_placement.core.reachability.ReachabilityMap.arm_plane_yaw`). In plane coordinates
(``s`` forward from the base centre, ``z`` up; :mod:`base_placement.core.reachability`) the
grasp site sits at the object (``s_o``, the pickup's grasp height) with pitch ``beta``; the
approach moves the hand ``pregrasp_distance`` along its own axis, so the hand sweeps one box
along that axis, from the wrist at pre-grasp to the fingertips at grasp (``2 hand_half_width``
across the plane: the open fingers). The arm link runs from the shoulder (on the lift, at
``s = flex_x``) to the wrist; it is taken at pre-grasp, half-way and at grasp, a box of
``arm_radius`` half-thickness each. The pickup reaches the pre-grasp pose in whichever of its
ways is clear; one is always to raise the lift to the top, swing and come down onto it, so the
hand's footprint at pre-grasp, swept up to the top of the lift stroke, is the last box (a clear
column there leaves the pickup a way in). Every box keeps :data:`CLEARANCE` to obstacles. Boxes are returned in ``map`` (metres):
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

from base_placement.core.reachability import ArmGeometry

#: Arm-link samples along the approach (fractions from pre-grasp to grasp).
LINK_SAMPLES = (0.0, 0.5, 1.0)
#: The hand's approach, the arm link at each sample, and the descent onto the pre-grasp pose.
BOXES = 1 + len(LINK_SAMPLES) + 1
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
    w = np.cross(u, lateral)
    axes = np.stack([u, lateral, w], axis=-2)
    half = np.concatenate([length / 2.0 + pad, np.full_like(length, half_w), np.full_like(length, half_t)], axis=-1)
    return (p0 + p1) / 2.0, axes, half


def approach_boxes(arm: ArmGeometry, base_xy: np.ndarray, object_position: np.ndarray,
                   object_height: float, pitch: np.ndarray, branch: np.ndarray,
                   kind: np.ndarray) -> SweptBoxes:
    """Swept boxes of the approach for stand points ``base_xy`` (T, 2), map frame.

    ``object_position`` (3,) is the object's centre, ``object_height`` its height (m); ``pitch``
    (T,) rad, ``branch`` (T,) 0/1 and ``kind`` (T,) bool, True for top grasps, per stand point.
    Returns boxes of shape (T, :data:`BOXES`, ...).
    """
    base = np.asarray(base_xy, float).reshape(-1, 2)
    obj = np.asarray(object_position, float)
    beta = np.asarray(pitch, float).reshape(-1)
    up_branch = np.asarray(branch).reshape(-1) == 1
    top = np.asarray(kind, bool).reshape(-1)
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
    # unit approach direction in the plane (ds, dz) and the hand axis, wrist -> tip
    ds, dz = np.cos(beta), -np.sin(beta)

    def plane(s: np.ndarray, z: np.ndarray) -> np.ndarray:
        return origin + s[:, None] * f + z[:, None] * np.array([0.0, 0.0, 1.0])

    def wrist(back: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wrist (s, z) when the site is ``back`` metres back along the approach from the grasp."""
        s_site, z_s = s_obj - back * ds, z_site - back * dz
        return s_site - arm.hand_length * ds, z_s - arm.hand_length * dz

    p = arm.pregrasp_distance
    ws_pre, wz_pre = wrist(p)
    tip_s = s_obj + arm.tip_beyond_site * ds
    tip_z = z_site + arm.tip_beyond_site * dz
    boxes = [_box(plane(ws_pre, wz_pre), plane(tip_s, tip_z), lateral, arm.hand_half_width + CLEARANCE,
                  arm.hand_half_thickness + CLEARANCE)]
    shoulder_pre = None
    for frac in LINK_SAMPLES:
        ws, wz = wrist((1.0 - frac) * p)
        k = np.clip((ws - arm.flex_x) / arm.arm_length, -1.0, 1.0)
        rise = arm.arm_length * np.sqrt(1.0 - k * k)
        shoulder_z = np.where(up_branch, wz + rise, wz - rise)
        shoulder_pre = shoulder_z if shoulder_pre is None else shoulder_pre
        shoulder = plane(np.full_like(ws, arm.flex_x), shoulder_z)
        boxes.append(_box(shoulder, plane(ws, wz), lateral, arm.arm_radius + CLEARANCE,
                          arm.arm_radius + CLEARANCE, pad=arm.arm_radius + CLEARANCE))
    # the way into the pre-grasp pose that is always open to the pickup: down from the top of
    # the lift stroke, the hand keeping its pre-grasp pose (its footprint, swept vertically)
    site_s, site_z = s_obj - p * ds, z_site - p * dz
    tip_pre_s, tip_pre_z = site_s + arm.tip_beyond_site * ds, site_z + arm.tip_beyond_site * dz
    climb = np.maximum(arm.lift_range[1] - (shoulder_pre - arm.lift_base_height), 0.0)
    pad = arm.hand_half_thickness + CLEARANCE
    s_lo, s_hi = np.minimum(ws_pre, tip_pre_s) - pad, np.maximum(ws_pre, tip_pre_s) + pad
    z_lo, z_hi = np.minimum(wz_pre, tip_pre_z) - pad, np.maximum(wz_pre, tip_pre_z) + pad + climb
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), f.shape)
    boxes.append((plane((s_lo + s_hi) / 2.0, (z_lo + z_hi) / 2.0), np.stack([f, lateral, up], axis=-2),
                  np.stack([(s_hi - s_lo) / 2.0, np.full_like(s_lo, arm.hand_half_width + CLEARANCE),
                            (z_hi - z_lo) / 2.0], axis=-1)))
    return SweptBoxes(np.stack([b[0] for b in boxes], axis=1), np.stack([b[1] for b in boxes], axis=1),
                      np.stack([b[2] for b in boxes], axis=1))


def voxel_centroids(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin ``points`` (N, 3) into cubes of ``size`` metres: each occupied cube's centroid (M, 3)
    and how many points it holds (M,). A dense cloud shrinks by the points per cube."""
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) == 0:
        return pts, np.zeros(0, dtype=np.int64)
    low = pts.min(axis=0)
    cols = [((pts[:, c] - low[c]) * (1.0 / size)).astype(np.int64) for c in range(3)]
    key = (cols[0] * (int(cols[1].max()) + 1) + cols[1]) * (int(cols[2].max()) + 1) + cols[2]
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    centroids = np.stack([np.bincount(inverse, weights=pts[:, c]) for c in range(3)], axis=1)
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
    local = axes @ pts.T - offset                                       # (T B 3, N), one GEMM
    inside = np.abs(local) <= boxes.half.reshape(-1, 1)
    inside = inside.reshape(t, b, 3, len(pts)).all(axis=2).any(axis=1)  # (T, N)
    if weights is None:
        return np.count_nonzero(inside, axis=-1)
    return inside.astype(np.int64) @ np.asarray(weights, np.int64)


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


def supporting_surface(points: np.ndarray, object_position: np.ndarray, support: float,
                       radius: float, cell: float = 0.01, tolerance: float = 0.02) -> SupportingSurface:
    """Rasterise the points within ``tolerance`` of the ``support`` height and ``radius`` of the
    object (map frame, metres) and keep the connected region under the object
    (see :class:`SupportingSurface`)."""
    from scipy import ndimage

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
