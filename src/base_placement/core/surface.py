"""The supporting surface under the object, found in the cloud and rasterised on the floor
plane (:func:`supporting_surface`, :class:`SupportingSurface`): where the surface begins in the
arm's lane (:func:`lane_gaps`), which cloud points are obstacles to the arm rather than the
surface or the object (:func:`obstacle_mask`), and whether a box (the stowed hand) meets the
surface taken as a slab (:func:`under_surface`). Map frame, metres."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
# at import, not at the first plan: the reach strategy rasterises every plan's supporting
# surface with it, and its import (~0.2 s) would otherwise be the first plan's
from scipy import ndimage

from base_placement.core.carving import DepthView, seen_past
from base_placement.core.swept import SweptBoxes

#: Depth (m) below the support at which a part of the surface the looks did not see is probed:
#: inside the thinnest table top, so that a camera that saw past that point saw past the top.
HIDDEN_PROBE = 0.015
#: :func:`under_surface` counts a rim point this far (m) short of the model's edge ahead and
#: nearer: a point on the model's own straight edge (at the gap) is the model's.
RIM_SLACK = 0.005


def grow(mask: np.ndarray) -> np.ndarray:
    """``mask`` (H, W) bool dilated by one cell in all eight directions (beyond the border:
    empty), as ``ndimage.binary_dilation`` with a 3 x 3 square does, by shifted ORs."""
    out = mask.copy()
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    rows = out.copy()
    out[:, 1:] |= rows[:, :-1]
    out[:, :-1] |= rows[:, 1:]
    return out


def shrink(mask: np.ndarray) -> np.ndarray:
    """``mask`` (H, W) bool eroded by one cell in all eight directions, the cells beyond the
    border empty (so the border's cells go), as ``ndimage.binary_erosion`` with a 3 x 3 square
    and ``border_value=0`` does, by shifted ANDs."""
    out = mask.copy()
    out[1:] &= mask[:-1]
    out[:-1] &= mask[1:]
    out[0] = out[-1] = False
    rows = out.copy()
    out[:, 1:] &= rows[:, :-1]
    out[:, :-1] &= rows[:, 1:]
    out[:, 0] = out[:, -1] = False
    return out


def fill_holes(mask: np.ndarray) -> np.ndarray:
    """``mask`` (H, W) bool with every hole filled: the empty cells not joined to the border
    through empty cells sharing a side (as ``ndimage.binary_fill_holes`` does, by labelling the
    empty cells once instead of growing the outside until it stops)."""
    labels, count = ndimage.label(~mask)
    if count == 0:
        return mask.copy()
    outside = np.zeros(count + 1, dtype=bool)
    for edge in (labels[0], labels[-1], labels[:, 0], labels[:, -1]):
        outside[edge] = True
    outside[0] = False
    return ~outside[labels]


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
    #: (H, W) bool, the region before it was grown (None: not known, the mask's one cell in)
    core: np.ndarray | None = None
    #: (H, W) bool, the cells that hold points near the support height (None: not known)
    seen: np.ndarray | None = None

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Whether each (..., 2) map point lies over the surface."""
        return self._over(self.mask, xy)

    def _over(self, raster: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Whether each (..., 2) map point lies over a set cell of ``raster`` (the surface's
        grid: ``origin``, ``cell``); False off the grid."""
        ij = np.floor((np.asarray(xy, float) - self.origin) / self.cell).astype(np.int64)
        h, w = raster.shape
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < w) & (ij[..., 1] >= 0) & (ij[..., 1] < h)
        # the raster read at every point by flat index (off the grid: cell 0, then masked out),
        # not by boolean indexing, which is several times slower on scattered masks
        flat = np.where(inside, ij[..., 1] * w + ij[..., 0], 0)
        return np.take(raster.ravel(), flat) & inside

    @cached_property
    def bays(self) -> np.ndarray:
        """(H, W) bool: the cells within the convex hull of the surface's cells but off them, in
        pieces at least three cells across (an opening: the stair steps a raster puts along a
        turned edge are not bays): where a table top the camera saw in parts (a clutter item
        hiding a piece of its edge) may go on unseen. Empty for a region too small or too thin
        to have a hull."""
        # only plans given looks ask for bays: a plan on a cloud alone does not import qhull
        from scipy.spatial import ConvexHull, QhullError

        rows, cols = np.nonzero(self.mask & ~shrink(self.mask))
        out = np.zeros(self.mask.shape, dtype=bool)
        if len(rows) == 0:
            return out
        corners = np.stack([cols, rows], axis=1)[:, None, :] + np.array([[0, 0], [1, 0], [0, 1], [1, 1]])
        try:
            hull = ConvexHull(corners.reshape(-1, 2).astype(float)).equations
        except (QhullError, ValueError):
            return out
        h, w = self.mask.shape
        centres = np.stack(np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5), axis=-1)  # (H, W, 2) cells
        inside = (centres @ hull[:, :2].T + hull[:, 2] <= 1e-9).all(axis=-1)
        return grow(shrink(inside & ~self.mask))

    @cached_property
    def solid(self) -> np.ndarray:
        """(H, W) bool: the cells surely over the surface without looking at its points: those
        of the region (before it was grown) whose every neighbour is in it too, and those of it
        that hold no point (a hole filled, the object's footprint, a gap closed: taken as
        surface, not seen). Its border cells that hold points are left to the points (the rim:
        :meth:`rim_points`). Without :attr:`core` and :attr:`seen` (a surface made by hand):
        the whole mask."""
        if self.core is None or self.seen is None:
            return self.mask
        return (self.core & ~self.seen) | shrink(self.core)

    def over_solid(self, xy: np.ndarray) -> np.ndarray:
        """Whether each (..., 2) map point lies over one of the :attr:`solid` cells."""
        return self._over(self.solid, xy)

    def in_bay(self, xy: np.ndarray) -> np.ndarray:
        """Whether each (..., 2) map point lies over one of the surface's :attr:`bays`."""
        return self._over(self.bays, xy)

    def rim_points(self, points: np.ndarray, support: float, tolerance: float = 0.02,
                   depth: int = 2) -> np.ndarray:
        """The ``points`` (N, 3) that lie at the surface's height (within ``tolerance`` of
        ``support``) over its rim, the cells within ``depth`` cells of the region's border:
        their map xy (M, 2). The region is grown by a cell, so the true edge's points lie a
        cell inside its border; where the surface ends is then known to the points' spacing,
        not to the raster's cells."""
        pts = np.asarray(points, float).reshape(-1, 3)
        # rows gathered with np.take and the raster read by flat index: the same points as
        # boolean and fancy indexing of the (N, 2) arrays, ~2x faster
        band = np.take(pts, np.flatnonzero(np.abs(pts[:, 2] - support) <= tolerance), axis=0)[:, :2]
        inner = self.mask
        for _ in range(depth):
            inner = shrink(inner)
        rim = self.mask & ~inner
        ij = np.floor((band - self.origin) / self.cell).astype(np.int64)
        h, w = self.mask.shape
        ok = (ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)
        ok[ok] = rim.ravel()[(ij[:, 1] * w + ij[:, 0])[ok]]
        return np.take(band, np.flatnonzero(ok), axis=0)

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
    pts = np.asarray(points, float)
    obj = np.asarray(object_position, float)[:2]
    origin = obj - radius
    n = int(math.ceil(2.0 * radius / cell))
    band = np.compress(np.abs(pts[:, 2] - support) <= tolerance, pts, axis=0)
    ij = np.floor((band[:, :2] - origin) / cell).astype(np.int64)
    ok = (ij >= 0).all(axis=1) & (ij < n).all(axis=1)
    seen = np.zeros((n, n), dtype=bool)
    seen[ij[ok, 1], ij[ok, 0]] = True
    mask = shrink(grow(seen)) | seen  # closed
    mask = fill_holes(mask)
    labels, count = ndimage.label(mask, structure=np.ones((3, 3), bool))
    centre = np.floor((obj - origin) / cell).astype(np.int64)
    if count == 0:
        return SupportingSurface(origin, cell, mask, mask, seen)
    label = labels[centre[1], centre[0]]
    if label == 0:  # the object's footprint opens onto the surface's edge: its nearest surface cell
        label = _nearest_label(labels, centre)
    core = labels == label
    return SupportingSurface(origin, cell, grow(core), core, seen)


def _nearest_label(labels: np.ndarray, centre: np.ndarray) -> int:
    """The label of the labelled cell nearest the cell ``centre`` (column, row) of ``labels``
    (H, W; 0 unlabelled, some cell labelled): measured over the labelled cells directly; only
    where cells of two labels tie for nearest, the one ``ndimage.distance_transform_edt``'s
    nearest-feature indices pick (the raster's full transform, ~10x slower)."""
    rows, cols = np.nonzero(labels)
    d2 = (rows - centre[1]) ** 2 + (cols - centre[0]) ** 2
    nearest = np.flatnonzero(d2 == d2.min())
    found = labels[rows[nearest], cols[nearest]]
    if (found == found[0]).all():
        return int(found[0])
    _, (ri, ci) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
    return int(labels[ri[centre[1], centre[0]], ci[centre[1], centre[0]]])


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
    keep[low] = ~surface.contains(np.compress(low, pts[:, :2], axis=0))
    return keep


def under_surface(boxes: SweptBoxes, surface: SupportingSurface, support: float, thickness: float,
                  beyond: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                  views: Sequence[DepthView] = (), rim: np.ndarray | None = None) -> np.ndarray:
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

    With ``views`` (the looks the cloud came from), a sample off the raster but over one of its
    bays (within the convex hull of the surface's cells) counts as surface too unless some look
    saw past the point :data:`HIDDEN_PROBE` below the support there (:func:`~base_placement.core.carving.seen_past`):
    a piece of the table top hidden behind clutter is not free space. Without views (a cloud
    alone) only the raster counts.

    With ``rim`` (the surface's rim points (M, 2), map: :meth:`SupportingSurface.rim_points`) and
    ``views``, the surface's border is its points', not its raster's (grown by a cell and
    sampled every half cell: up to two cells too large, a margin that was the raster's, not a
    chosen one): a box meets the surface where a rim point lies in its footprint (with
    ``beyond``: nearer than the model's edge by :data:`RIM_SLACK`, not two cells), or a sample of
    it over the raster lies over a :attr:`~SupportingSurface.solid` cell (the interior, and
    what the camera did not see) or over the border where no look saw past the point
    :data:`HIDDEN_PROBE` under the top (an edge the camera saw short of the table's: the raster's
    cell of growth is kept there). Without views the raster counts, as above.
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
    exact = rim is not None and bool(views)
    if beyond is not None:
        origin, direction, edge = (np.asarray(v, float) for v in beyond)
        origin = np.broadcast_to(origin.reshape(-1, 2)[..., :2], (t, 2))
        direction = direction.reshape(t, 2)
        threshold = edge.reshape(t) + 2.0 * surface.cell
        rim_threshold = edge.reshape(t) + RIM_SLACK
        ahead = np.einsum("tbc,tc->tb", centre - origin[:, None, :], direction)
        reach = np.abs(np.einsum("tbc,tc->tb", a0, direction)) + np.abs(np.einsum("tbc,tc->tb", a1, direction))
        near &= ahead + reach + surface.cell > (rim_threshold if exact else threshold)[:, None]
    ti, bi = np.nonzero(near)
    if len(ti) == 0:
        return out
    xy = (centre[ti, bi][:, None, None, :] + u[:, None, None] * a0[ti, bi][:, None, None, :]
          + v[None, :, None] * a1[ti, bi][:, None, None, :])                  # (K, n0, n1, 2)
    raster = surface.contains(xy)
    over = raster
    if exact:  # the border where some look saw past it is left to the rim's points
        border = raster & ~surface.over_solid(xy)
        over = raster & ~border
        over[border] = ~_seen_past_top(xy[border], support, views)
    if views:
        over = over | _hidden(xy, raster, surface, support, views)
    if beyond is not None:
        along = np.einsum("kuvc,kc->kuv", xy - origin[ti][:, None, None, :], direction[ti])
        over &= along > threshold[ti][:, None, None]
    hit = over.reshape(len(ti), -1).any(axis=-1)
    if exact:
        hit |= _rim_in_footprints(np.asarray(rim, float).reshape(-1, 2), centre[ti, bi], a0[ti, bi], a1[ti, bi],
                                  None if beyond is None else (origin[ti], direction[ti], rim_threshold[ti]),
                                  surface)
    out[ti[hit]] = True
    return out


def _rim_in_footprints(rim: np.ndarray, centre: np.ndarray, a0: np.ndarray, a1: np.ndarray,
                       beyond: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
                       surface: SupportingSurface) -> np.ndarray:
    """Per footprint (K of them: ``centre`` (K, 2) plus ``u a0 + v a1`` for ``|u|, |v| <= 1``, the
    half-axes (K, 2) at right angles, map), whether some of the ``rim`` points (M, 2, over the
    ``surface``'s grid) lies in it (and, with ``beyond`` = (origin, direction, threshold) per
    footprint, past the threshold along the direction, as :func:`under_surface` counts the
    surface). Only the points in the grid cells under some footprint's bounding box are
    measured. (K,) bool."""
    spread = np.abs(a0) + np.abs(a1)
    h, w = surface.mask.shape
    first = np.clip(np.floor((centre - spread - surface.origin) / surface.cell).astype(np.int64), 0, [w - 1, h - 1])
    last = np.clip(np.floor((centre + spread - surface.origin) / surface.cell).astype(np.int64), 0, [w - 1, h - 1])
    under = np.zeros((h, w), dtype=bool)
    for (c0, r0), (c1, r1) in zip(first.tolist(), last.tolist()):  # a few boxes' cells
        under[r0:r1 + 1, c0:c1 + 1] = True
    ij = np.clip(np.floor((rim - surface.origin) / surface.cell).astype(np.int64), 0, [w - 1, h - 1])
    rim = np.compress(under[ij[:, 1], ij[:, 0]], rim, axis=0)
    if len(rim) == 0:
        return np.zeros(len(centre), dtype=bool)
    rel = rim[None, :, :] - centre[:, None, :]                                  # (K, M, 2)
    u = np.einsum("kmc,kc->km", rel, a0) / np.einsum("kc,kc->k", a0, a0)[:, None]
    v = np.einsum("kmc,kc->km", rel, a1) / np.einsum("kc,kc->k", a1, a1)[:, None]
    inside = (np.abs(u) <= 1.0) & (np.abs(v) <= 1.0)
    if beyond is not None:
        origin, direction, threshold = beyond
        along = np.einsum("kmc,kc->km", rim[None, :, :] - origin[:, None, :], direction)
        inside &= along > threshold[:, None]
    return inside.any(axis=1)


def _hidden(xy: np.ndarray, over: np.ndarray, surface: SupportingSurface, support: float,
            views: Sequence[DepthView]) -> np.ndarray:
    """Which samples ``xy`` (..., 2, map) off the surface's raster (``over`` False) lie over
    its bays (:attr:`SupportingSurface.bays`) where no look saw past :data:`HIDDEN_PROBE` below
    the ``support``."""
    hidden = ~over & surface.in_bay(xy)
    if hidden.any():
        hidden[hidden] = ~_seen_past_top(xy[hidden], support, views)
    return hidden


def _seen_past_top(xy: np.ndarray, support: float, views: Sequence[DepthView]) -> np.ndarray:
    """(N,) bool: where some look saw past the point :data:`HIDDEN_PROBE` under the ``support``
    at each of ``xy`` (N, 2, map): no surface top there, as far as the looks know."""
    if len(xy) == 0:
        return np.zeros(0, dtype=bool)
    return seen_past(np.concatenate([xy, np.full((len(xy), 1), support - HIDDEN_PROBE)], axis=1), views)
