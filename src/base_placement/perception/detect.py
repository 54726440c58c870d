"""Objects standing on the supporting surface in one RGB-D frame (Open3D for the plane).

:func:`detect_objects`: back-project the depth image into ``map`` (invalid pixels dropped and
counted), find the supporting plane (:mod:`.plane`), keep the pixels standing above it inside its
footprint, split them into objects by connectivity in the image (neighbouring pixels whose depths
are close join; a depth jump or a gap where the surface shows through separates), merge parts
that lie on top of one another, drop the parts too small to be objects, and measure each
(:mod:`.measure`). :func:`localize_in_bbox` does the same measurement for one object given only
its 2D box (from any detector). Neither uses colour: ``rgb`` is checked for size only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from base_placement.core.camera import PinholeCamera, depth_to_points
from base_placement.core.errors import InvalidInputError, PerceptionError
from base_placement.perception.measure import measure_object
from base_placement.perception.params import DetectionParams
from base_placement.perception.types import DetectedObject, Detections, SupportPlane

_GROW_STEPS = 3  # pixels a depth-edge pixel may lie from its object's core


@dataclass(frozen=True, eq=False)
class _Frame:
    """A frame's valid pixels: map-frame ``points`` (N, 3), their flat pixel indices, the depth
    image (invalid = 0) and the number of invalid pixels dropped."""

    camera: PinholeCamera
    depth: np.ndarray
    points: np.ndarray
    pixels: np.ndarray
    dropped: int


def _prepare(rgb: np.ndarray | None, depth: np.ndarray, camera: PinholeCamera) -> _Frame:
    if not isinstance(camera, PinholeCamera):
        raise InvalidInputError(f"camera must be a PinholeCamera, got {type(camera).__name__}")
    depth = np.asarray(depth)
    want = camera.shape
    if depth.ndim != 2 or depth.shape != want:
        raise InvalidInputError(f"depth image is {depth.shape[::-1]} (w x h) but the camera is "
                                f"{want[1]} x {want[0]}")
    if not np.issubdtype(depth.dtype, np.number):
        raise InvalidInputError(f"depth image must be numeric metres, got dtype {depth.dtype}")
    if rgb is not None and tuple(np.shape(rgb)[:2]) != want:
        h, w = np.shape(rgb)[:2]
        raise InvalidInputError(f"rgb image is {w} x {h} but the camera is {want[1]} x {want[0]}")
    depth = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0)
    if depth.size == 0 or not valid.any():
        raise PerceptionError(f"depth image has no valid pixels ({depth.size} pixels, all 0, NaN or inf)")
    clean = np.where(valid, depth, 0.0)
    points, dropped = depth_to_points(clean, camera.intrinsics, camera.T_map_camera)
    return _Frame(camera, clean, points, np.flatnonzero(valid.ravel()), int(depth.size - valid.sum()))


def _candidates(frame: _Frame, plane: SupportPlane, params: DetectionParams) -> tuple[np.ndarray, np.ndarray]:
    """Indices (into the frame's points) of pixels standing on the plane within its footprint,
    and the heights of all points above the plane."""
    h = plane.heights(frame.points)
    clearance = max(params.min_clearance, params.clearance_sigmas * plane.sigma)
    above = (h > clearance) & (h <= params.max_object_height)
    idx = np.flatnonzero(above)
    idx = idx[plane.contains_xy(frame.points[idx, :2], margin=params.footprint_margin)]
    return idx, h


_SHIFTS = ((0, 1), (0, -1), (1, 0), (-1, 0))


def _shifted(image: np.ndarray, dv: int, du: int, fill) -> np.ndarray:
    """``image`` moved so that entry (v, u) holds image[v + dv, u + du] (``fill`` off the edge)."""
    out = np.full_like(image, fill)
    h, w = image.shape
    out[max(0, -dv):h - max(0, dv), max(0, -du):w - max(0, du)] = \
        image[max(0, dv):h - max(0, -dv), max(0, du):w - max(0, -du)]
    return out


def _components(frame: _Frame, idx: np.ndarray, params: DetectionParams) -> tuple[np.ndarray, np.ndarray]:
    """Object label (len(idx),) of the candidate pixels (-1 for none) and whether each is a core
    pixel (see below).

    Two pixels are neighbours (4-connected in the image) when their depths differ by less than
    ``tau = join_abs + join_rel * depth^2`` (a sensor's depth noise grows with the square of the
    range). *Core* pixels are candidates whose every valid neighbour is close in that sense;
    connected components of core pixels are the objects. The remaining candidates (pixels at a
    depth edge: an object's rim, flying pixels mixed from two surfaces, noisy outliers) are then
    grown into the adjacent object of the closest depth, a few pixels at most, which never joins
    two objects: a rim or a curtain of mixed pixels cannot bridge two objects.
    """
    shape = frame.camera.shape
    z = frame.depth
    tau = params.join_abs + params.join_rel * z * z
    cand = np.zeros(shape, dtype=bool)
    cand.flat[frame.pixels[idx]] = True
    core = cand.copy()
    for dv, du in _SHIFTS:
        zn = _shifted(z, dv, du, 0.0)
        core &= (zn <= 0) | (np.abs(z - zn) < tau)
    # split components across depth jumps between core neighbours
    node = np.full(shape, -1, dtype=np.int64)
    node[core] = np.arange(int(core.sum()))
    src, dst = [], []
    for dv, du in ((0, 1), (1, 0)):
        nb = _shifted(node, dv, du, -1)
        zn = _shifted(z, dv, du, 0.0)
        ok = (node >= 0) & (nb >= 0) & (np.abs(z - zn) < tau)
        src.append(node[ok])
        dst.append(nb[ok])
    src, dst = np.concatenate(src), np.concatenate(dst)
    m = int(core.sum())
    graph = coo_matrix((np.ones(len(src), dtype=np.int8), (src, dst)), shape=(m, m))
    comp = connected_components(graph, directed=False)[1]
    label = np.full(shape, -1, dtype=np.int64)
    label[core] = comp
    # grow the other candidates into the adjacent object of the closest depth
    for _ in range(_GROW_STEPS):
        todo = cand & (label < 0)
        if not todo.any():
            break
        best_gap = np.full(shape, np.inf)
        best = np.full(shape, -1, dtype=np.int64)
        for dv, du in _SHIFTS:
            ln = _shifted(label, dv, du, -1)
            gap = np.abs(z - _shifted(z, dv, du, 0.0))
            better = todo & (ln >= 0) & (gap < 2.0 * tau) & (gap < best_gap)
            best_gap[better] = gap[better]
            best[better] = ln[better]
        if not (best >= 0).any():
            break
        label = np.where(best >= 0, best, label)
    flat = frame.pixels[idx]
    return label.flat[flat], core.flat[flat]


def _merge_stacked(labels: np.ndarray, xy: np.ndarray, h: np.ndarray, cell: float = 0.01) -> np.ndarray:
    """Merge components whose height ranges do not overlap and whose footprints share at least
    30 % of the upper one's ``cell``-sized grid cells (one lies on top of the other, as an
    object's top face cut off from its front at a grazing view). Side-by-side objects both reach
    down to the plane and stay apart."""
    n = int(labels.max()) + 1 if len(labels) else 0
    if n < 2:
        return labels
    lo = ndimage.minimum(h, labels, np.arange(n))
    hi = ndimage.maximum(h, labels, np.arange(n))
    key = np.floor(xy / cell).astype(np.int64)
    key = (key[:, 0] << 32) + (key[:, 1] & 0xFFFFFFFF)
    pairs = np.unique(np.stack([key, labels], axis=1), axis=0)
    cells = np.bincount(pairs[:, 1], minlength=n)
    same = pairs[1:, 0] == pairs[:-1, 0]
    a, b = pairs[:-1, 1][same], pairs[1:, 1][same]
    if len(a) == 0:
        return labels
    shared = np.unique(np.stack([a, b], axis=1), axis=0, return_counts=True)
    (a, b), count = shared[0].T, shared[1]
    upper = np.where(lo[a] >= lo[b], a, b)
    stacked = ((np.minimum(hi[a], hi[b]) <= np.maximum(lo[a], lo[b]) + 0.005)
               & (count >= 0.3 * cells[upper]))
    graph = coo_matrix((np.ones(int(stacked.sum())), (a[stacked], b[stacked])), shape=(n, n))
    return connected_components(graph, directed=False)[1][labels]


def _merge_touching(labels: np.ndarray, points: np.ndarray, core: np.ndarray, gap: float) -> np.ndarray:
    """Merge components whose core points come within ``gap`` m of each other in 3D: the pieces
    of one object that a grazing face or a hole split in the image (distinct objects stand
    further apart; grown edge pixels, which may be flying pixels, do not count)."""
    from scipy.spatial import cKDTree

    n = int(labels.max()) + 1 if len(labels) else 0
    if n < 2:
        return labels
    labels_core = labels[core]
    order = np.argsort(labels_core, kind="stable")
    parts = np.split(points[core][order], np.cumsum(np.bincount(labels_core, minlength=n))[:-1])
    empty = np.array([len(p) == 0 for p in parts])
    far = np.full(3, np.inf)
    lo = np.array([p.min(axis=0) if len(p) else far for p in parts])
    hi = np.array([p.max(axis=0) if len(p) else -far for p in parts])
    trees = [cKDTree(p) if len(p) else None for p in parts]
    a_idx, b_idx = [], []
    for a in range(n):  # a loop over components (a few dozen at most), not over points
        for b in range(a + 1, n):
            if empty[a] or empty[b] or np.any(lo[a] - hi[b] > gap) or np.any(lo[b] - hi[a] > gap):
                continue
            small, big = (a, b) if len(parts[a]) <= len(parts[b]) else (b, a)
            d, _ = trees[big].query(parts[small], distance_upper_bound=gap)
            if np.isfinite(d).any():
                a_idx.append(a)
                b_idx.append(b)
    if not a_idx:
        return labels
    graph = coo_matrix((np.ones(len(a_idx)), (a_idx, b_idx)), shape=(n, n))
    return connected_components(graph, directed=False)[1][labels]


def _to_object(oid: int, frame: _Frame, sel: np.ndarray, plane: SupportPlane) -> DetectedObject:
    shape = frame.camera.shape
    flat = frame.pixels[sel]
    rows, cols = np.divmod(flat, shape[1])
    points = frame.points[sel]
    position, width, height = measure_object(points, rows, cols, frame.camera, plane, frame.depth > 0)
    mask = np.zeros(shape, dtype=bool)
    mask.flat[flat] = True
    mask.setflags(write=False)
    points.setflags(write=False)
    position.setflags(write=False)
    bbox = (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max()))
    return DetectedObject(oid, position, width, height, bbox, mask, points)


def _objects(frame: _Frame, idx: np.ndarray, h: np.ndarray, plane: SupportPlane,
             params: DetectionParams) -> list[np.ndarray]:
    """Point-index sets (into the frame's points) of the objects among candidates ``idx``,
    largest first."""
    if len(idx) == 0:
        return []
    labels, core = _components(frame, idx, params)
    keep = labels >= 0
    idx, labels, core = idx[keep], labels[keep], core[keep]
    if len(idx) == 0:
        return []
    labels = _merge_stacked(labels, frame.points[idx, :2], h[idx])
    labels = np.unique(labels, return_inverse=True)[1]
    labels = _merge_touching(labels, frame.points[idx], core, params.merge_gap)
    labels = np.unique(labels, return_inverse=True)[1]
    counts = np.bincount(labels)
    tops = ndimage.maximum(h[idx], labels, np.arange(len(counts)))
    # a part cut off by the height window (a wall, a person) is not an object on the surface
    keep = np.flatnonzero((counts >= params.min_pixels) & (tops >= params.min_object_height)
                          & (tops < params.max_object_height - 0.01))
    order = np.argsort(labels, kind="stable")
    groups = np.split(idx[order], np.cumsum(counts)[:-1])
    return sorted((groups[k] for k in keep), key=len, reverse=True)


def detect_objects(rgb: np.ndarray | None, depth: np.ndarray, camera: PinholeCamera,
                   params: DetectionParams | None = None) -> Detections:
    """The objects standing on the largest horizontal surface in view (see the module docstring).

    Args:
        rgb: (H, W, 3) image, or None; checked for size only (detection uses geometry).
        depth: (H, W) metres along the optical axis; 0, NaN and inf are invalid (dropped, counted).
        camera: the frame's intrinsics and ``T_map_camera``.
        params: detection parameters (defaults suit a 640 x 480 RGB-D head camera at 0.5-4 m).

    Objects are ordered left to right in the image and numbered from 0. Raises
    :class:`InvalidInputError` for images whose size differs from the camera, and
    :class:`PerceptionError` for an empty or all-invalid depth image or a frame with no plane.
    """
    from base_placement.perception.plane import find_support_plane

    params = params or DetectionParams()
    frame = _prepare(rgb, depth, camera)
    plane, _ = find_support_plane(frame.points, frame.pixels, camera.shape, params)
    idx, h = _candidates(frame, plane, params)
    groups = _objects(frame, idx, h, plane, params)
    groups.sort(key=lambda g: float(np.mean(frame.pixels[g] % camera.shape[1])))
    objects = tuple(_to_object(i, frame, g, plane) for i, g in enumerate(groups))
    return Detections(objects, plane, frame.dropped)


def _check_bbox(bbox, shape: tuple[int, int]) -> tuple[int, int, int, int]:
    try:
        u0, v0, u1, v1 = (int(round(float(v))) for v in bbox)
    except (TypeError, ValueError):
        raise InvalidInputError(f"bbox must be (u0, v0, u1, v1) pixels, got {bbox!r}") from None
    h, w = shape
    u0, u1 = max(0, min(u0, u1)), min(w - 1, max(u0, u1))
    v0, v1 = max(0, min(v0, v1)), min(h - 1, max(v0, v1))
    if u0 > u1 or v0 > v1:
        raise InvalidInputError(f"bbox {tuple(bbox)!r} lies outside the {w} x {h} image")
    return u0, v0, u1, v1


def localize_in_bbox(bbox, rgb: np.ndarray | None, depth: np.ndarray, camera: PinholeCamera,
                     params: DetectionParams | None = None) -> DetectedObject:
    """Measure the object inside a 2D box ``bbox`` = (u0, v0, u1, v1) (pixels, inclusive) from
    any detector: the supporting plane and the background are removed, and of the parts standing
    on the plane inside the box, the one with the most pixels in it is the object (``id`` 0; its
    mask and points are limited to the box).

    Raises :class:`PerceptionError` when nothing stands on the plane inside the box.
    """
    from base_placement.perception.plane import find_support_plane

    params = params or DetectionParams()
    frame = _prepare(rgb, depth, camera)
    u0, v0, u1, v1 = _check_bbox(bbox, camera.shape)
    plane, _ = find_support_plane(frame.points, frame.pixels, camera.shape, params)
    idx, h = _candidates(frame, plane, params)
    rows, cols = np.divmod(frame.pixels[idx], camera.shape[1])
    idx = idx[(rows >= v0) & (rows <= v1) & (cols >= u0) & (cols <= u1)]
    relaxed = DetectionParams(**{**params.as_dict(), "min_pixels": min(params.min_pixels, 5)})
    groups = _objects(frame, idx, h, plane, relaxed)
    if not groups:
        raise PerceptionError(f"nothing stands on the supporting plane inside bbox {(u0, v0, u1, v1)}")
    return _to_object(0, frame, groups[0], plane)
