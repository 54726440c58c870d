"""Objects standing on the supporting surface in one RGB-D frame.

:func:`detect_objects`: back-project the depth image into ``map`` (invalid pixels dropped and
counted), find the supporting plane (:mod:`.plane`), keep the pixels standing above it inside its
footprint, split them into objects by connectivity in the image (neighbouring pixels whose depths
are close join; a depth jump or a gap where the surface shows through separates), merge parts
that lie on top of one another, touch, or that one holds up (a handle whose foot does not reach
the plane), drop the parts too small to be objects or seen edge-on, and measure each
(:mod:`.measure`). :func:`localize_in_bbox` does the same measurement for one object given only
its 2D box (from any detector). Neither uses colour: ``rgb`` is checked for size only.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from base_placement.core.camera import PinholeCamera, depth_to_points
from base_placement.core.errors import InvalidInputError, PerceptionError
from base_placement.perception import merge, phantoms, split
from base_placement.perception.components import dense_labels, grid_components
from base_placement.perception.measure import edge_holes, measure_object, object_height
from base_placement.perception.params import DetectionParams
from base_placement.perception.robust import median
from base_placement.perception.types import DetectedObject, Detections, SupportPlane

_GROW_STEPS = 3  # pixels a depth-edge pixel may lie from its object's core


_BLAS: list = []  # threadpoolctl's controller, made once: finding the loaded libraries costs ~1 ms


def one_blas_thread():  # noqa: ANN201 - threadpoolctl's context manager
    """A context in which NumPy's BLAS runs on one thread (threadpoolctl), restored after it.

    Detection's matrix products are small (an (N, 3) cloud times a 3 x 3 rotation or a plane's
    normal, a thousand points times 200 plane hypotheses): OpenBLAS's threads, one per core,
    make them no faster but spin between calls, and doubled the CPU time of a detection (278
    against 138 ms on a 640 x 480 frame, on 2 cores, for the same wall time). The controller
    that knows the process's BLAS libraries is made on the first call and kept."""
    if not _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController())
    return _BLAS[0].limit(limits=1, user_api="blas")


@dataclass(frozen=True, eq=False)
class _Frame:
    """A frame's valid pixels: map-frame ``points`` (N, 3), their flat pixel indices, the depth
    image (invalid = 0), the number of invalid pixels dropped and the (H, W) mask of valid ones."""

    camera: PinholeCamera
    depth: np.ndarray
    points: np.ndarray
    pixels: np.ndarray
    dropped: int
    valid: np.ndarray


class FrameInputError(InvalidInputError, PerceptionError):
    """A frame detection cannot read: an image whose size or type does not fit the camera. An
    invalid input (as every other), and a perception failure to whoever handles those (the
    pipeline's ``localise`` reports the frame as one in which nothing was found)."""


#: Depths (m) beyond this are invalid: no depth sensor measures them, and points that far would
#: stretch the plane search's height histogram over kilometres.
MAX_DEPTH_M = 100.0


def _prepare(rgb: np.ndarray | None, depth: np.ndarray, camera: PinholeCamera) -> _Frame:
    if not isinstance(camera, PinholeCamera):
        raise FrameInputError(f"camera must be a PinholeCamera, got {type(camera).__name__}")
    depth = np.asarray(depth)
    want = camera.shape
    if depth.ndim != 2 or depth.shape != want:
        raise FrameInputError(f"depth image is {depth.shape[::-1]} (w x h) but the camera is "
                              f"{want[1]} x {want[0]}")
    if not np.issubdtype(depth.dtype, np.number) or np.iscomplexobj(depth):
        raise FrameInputError(f"depth image must be real numeric metres, got dtype {depth.dtype}")
    if rgb is not None and (np.ndim(rgb) < 2 or tuple(np.shape(rgb)[:2]) != want):
        h, w = (tuple(np.shape(rgb)) + (0, 0))[:2]
        raise FrameInputError(f"rgb image is {w} x {h} but the camera is {want[1]} x {want[0]}")
    depth = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0) & (depth <= MAX_DEPTH_M)
    if depth.size == 0 or not valid.any():
        raise PerceptionError(f"depth image has no valid pixels ({depth.size} pixels, all 0, NaN, inf "
                              f"or beyond {MAX_DEPTH_M:g} m)")
    clean = np.where(valid, depth, 0.0)
    points, dropped = depth_to_points(clean, camera.intrinsics, camera.T_map_camera)
    return _Frame(camera, clean, points, np.flatnonzero(valid.ravel()), int(depth.size - valid.sum()), valid)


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
    rows, cols = np.divmod(frame.pixels[idx], frame.camera.shape[1])
    h, w = frame.camera.shape
    v0, v1 = max(0, int(rows.min()) - 1), min(h, int(rows.max()) + 2)
    u0, u1 = max(0, int(cols.min()) - 1), min(w, int(cols.max()) + 2)
    z = frame.depth[v0:v1, u0:u1]  # the candidates' box and its one-pixel rim
    shape = z.shape
    tau = params.join_abs + params.join_rel * z * z
    cand = np.zeros(shape, dtype=bool)
    cand[rows - v0, cols - u0] = True
    # the depth steps to the right and downward neighbours (each also the step back from them)
    step_u, step_v = np.abs(z[:, 1:] - z[:, :-1]), np.abs(z[1:] - z[:-1])
    right, down = np.zeros(shape, dtype=bool), np.zeros(shape, dtype=bool)
    right[:, :-1] = step_u < tau[:, :-1]
    down[:-1] = step_v < tau[:-1]
    invalid = z <= 0
    core = cand.copy()  # every neighbour in the image either without depth or close
    core[:, :-1] &= invalid[:, 1:] | right[:, :-1]
    core[:, 1:] &= invalid[:, :-1] | (step_u < tau[:, 1:])
    core[:-1] &= invalid[1:] | down[:-1]
    core[1:] &= invalid[:-1] | (step_v < tau[1:])
    # split components across depth jumps between core neighbours
    label = grid_components(core, right, down).astype(np.int64) - 1
    # grow the other candidates into the adjacent object of the closest depth (a few pixels each)
    hh, ww = shape
    tv, tu = np.nonzero(cand & (label < 0))
    for _ in range(_GROW_STEPS):
        if len(tv) == 0:
            break
        zt, taut = z[tv, tu], tau[tv, tu]
        best_gap = np.full(len(tv), np.inf)
        best = np.full(len(tv), -1, dtype=np.int64)
        for dv, du in _SHIFTS:  # the four neighbours of the pixels still to place
            nv, nu = tv + dv, tu + du
            inside = (nv >= 0) & (nv < hh) & (nu >= 0) & (nu < ww)
            nv, nu = np.clip(nv, 0, hh - 1), np.clip(nu, 0, ww - 1)
            ln = np.where(inside, label[nv, nu], -1)
            gap = np.abs(zt - z[nv, nu])
            better = (ln >= 0) & (z[nv, nu] > 0) & (gap < 2.0 * taut) & (gap < best_gap)
            best_gap[better] = gap[better]
            best[better] = ln[better]
        placed = best >= 0
        if not placed.any():
            break
        label[tv[placed], tu[placed]] = best[placed]
        tv, tu = tv[~placed], tu[~placed]  # the candidates still to place, in the same order
    return label[rows - v0, cols - u0], core[rows - v0, cols - u0]


@dataclass(frozen=True, eq=False)
class _Surface:
    """The frame's surface pixels (standing less than the clearance above the plane, more than
    ``plane_distance`` below it): a (H, W) mask, every pixel's height (NaN where invalid), and
    the flying pixels (:func:`.phantoms.flying_pixels`, found around the candidates only), and
    the index (H * W,) into the frame's points of every valid pixel (flat index)."""

    mask: np.ndarray
    height: np.ndarray
    flying: np.ndarray
    point_of: np.ndarray


def _surface(frame: _Frame, h: np.ndarray, plane: SupportPlane, params: DetectionParams,
             idx: np.ndarray) -> _Surface:
    shape = frame.camera.shape
    flying = np.zeros(shape, dtype=bool)
    if len(idx):
        rows, cols = np.divmod(frame.pixels[idx], shape[1])
        m = phantoms.FLY_WINDOW // 2 + 2  # the window and the extrapolation's two pixels
        v0, v1 = max(0, int(rows.min()) - m), min(shape[0], int(rows.max()) + m + 1)
        u0, u1 = max(0, int(cols.min()) - m), min(shape[1], int(cols.max()) + m + 1)
        flying[v0:v1, u0:u1] = phantoms.flying_pixels(frame.depth[v0:v1, u0:u1])
    clearance = max(params.min_clearance, params.clearance_sigmas * plane.sigma)
    height = np.full(shape, np.nan)
    height.flat[frame.pixels] = h
    with np.errstate(invalid="ignore"):
        mask = (height > -params.plane_distance) & (height <= clearance)
    point_of = np.zeros(height.size, dtype=np.int64)
    point_of[frame.pixels] = np.arange(len(frame.pixels))
    return _Surface(mask, height, flying, point_of)


def _surface_near(frame: _Frame, surface: _Surface, rows: np.ndarray, cols: np.ndarray,
                  pixel: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat pixel indices (M,) and heights (M,) of the surface pixels in the part's image box
    grown by ``phantoms.RING_M`` (at the part's range, ``pixel`` m per pixel); their map xy is
    ``frame.points[surface.point_of[flat], :2]``, gathered only where the flat test needs it."""
    grow = int(np.ceil(phantoms.RING_M / max(pixel, 1e-4)))
    h, w = frame.camera.shape
    v0, v1 = max(0, rows.min() - grow), min(h, rows.max() + grow + 1)
    u0, u1 = max(0, cols.min() - grow), min(w, cols.max() + grow + 1)
    sub = surface.mask[v0:v1, u0:u1]
    vv, uu = np.nonzero(sub)
    flat = (vv + v0) * w + (uu + u0)
    return flat, surface.height.flat[flat]


def _judge(frame: _Frame, sel: np.ndarray, plane: SupportPlane, params: DetectionParams,
           surface: _Surface) -> tuple[np.ndarray | None, float, float, str]:
    """The part's points that make an object (its flying pixels dropped), or None, the local
    noise of the surface around it (m, :func:`.phantoms.local_sigma`), its height (m, as
    :func:`.measure.object_height` measures it) and the rule (see
    :mod:`.phantoms`) that it failed: ``flying``, ``sliver``, ``edgeon``, ``low``, ``noise``, ``smear``, ``flat``
    or ``cut`` (it reaches the top of the height window: a wall, a person)."""
    solid = sel[~surface.flying.flat[frame.pixels[sel]]]
    if len(solid) < max(10, phantoms.SOLID_SHARE * len(sel)):
        return None, 0.0, 0.0, "flying"
    sel = solid
    rows, cols = np.divmod(frame.pixels[sel], frame.camera.shape[1])
    if phantoms.is_sliver(rows, cols):
        return None, 0.0, 0.0, "sliver"
    if phantoms.edge_on_share(frame.depth, rows, cols, frame.camera.intrinsics) >= phantoms.EDGE_ON_SHARE:
        return None, 0.0, 0.0, "edgeon"
    points = frame.points[sel]
    h = plane.heights(points)
    if h.max() >= params.max_object_height - 0.01:
        return None, 0.0, 0.0, "cut"
    pixel = median(frame.depth.flat[frame.pixels[sel]]) / frame.camera.intrinsics.fx
    ring, ring_h = _surface_near(frame, surface, rows, cols, pixel)
    sigma = phantoms.local_sigma(ring_h)
    height = object_height(h, sigma)
    if height < params.min_object_height:
        return None, sigma, height, "low"
    if height < params.clearance_sigmas * sigma:
        return None, sigma, height, "noise"
    if median(h) < 0.5 * params.min_object_height:
        return None, sigma, height, "smear"
    if (height < phantoms.FLAT_MAX_M and phantoms.bordered_by(rows, cols, surface.mask) >= phantoms.OPEN_SHARE
            and phantoms.vertical_extent(points[:, :2], h, frame.points[surface.point_of[ring], :2], ring_h)
            < 0.5 * params.min_object_height):
        return None, sigma, height, "flat"
    return sel, sigma, height, ""


def _to_object(oid: int, frame: _Frame, sel: np.ndarray, plane: SupportPlane, noise: float,
               height: float | None = None) -> DetectedObject:
    shape = frame.camera.shape
    flat = frame.pixels[sel]
    rows, cols = np.divmod(flat, shape[1])
    points = frame.points[sel]
    m = measure_object(points, frame.camera, plane, noise, edge_holes(frame.valid, rows, cols), height)
    mask = np.zeros(shape, dtype=bool)
    mask.flat[flat] = True
    mask.setflags(write=False)
    points.setflags(write=False)
    m.position.setflags(write=False)
    bbox = (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max()))
    return DetectedObject(oid, m.position, m.width, m.height, bbox, mask, points, m.depth, m.footprint)


def _parts(frame: _Frame, idx: np.ndarray, h: np.ndarray, params: DetectionParams,
           flying: np.ndarray | None = None) -> list[np.ndarray]:
    """Point-index sets (into the frame's points) of the parts among candidates ``idx``: image
    components (:func:`_components`) with the pieces of one object merged (:mod:`.merge`);
    ``flying`` (H, W) marks the flying pixels (:func:`.phantoms.flying_pixels`), which no held
    part may be made of."""
    if len(idx) == 0:
        return []
    labels, core = _components(frame, idx, params)
    keep = labels >= 0
    idx, labels, core = idx[keep], labels[keep], core[keep]
    if len(idx) == 0:
        return []
    labels = dense_labels(merge.merge_overlapping(labels, frame.points[idx, :2], h[idx]))
    labels = merge.merge_touching(labels, frame.points[idx], core, params.merge_gap,
                                  frame.camera.position, frame.camera.intrinsics.fx)
    labels = dense_labels(labels)
    foot = _feet(frame, idx, labels, core, h, params, flying)
    labels = dense_labels(merge.merge_held(labels, frame.points[idx], core, foot, params.min_object_height,
                                           frame.camera.position, frame.camera.intrinsics.fx))
    solid = core if flying is None else core & ~flying.flat[frame.pixels[idx]]
    labels = dense_labels(split.split_touching(labels, frame.points[idx], h[idx], solid, params.min_object_height,
                                               params.min_pixels, frame.camera.position, frame.camera.intrinsics.fx,
                                               (params.join_abs, params.join_rel)))
    counts = np.bincount(labels)
    order = np.argsort(labels, kind="stable")
    return np.split(idx[order], np.cumsum(counts)[:-1])


#: A part's foot is the ``FOOT_QUANTILE`` height of its core points (at least ``FOOT_MIN_CORE``
#: of them); it is unknown (may be hidden) when nearer surfaces lie in the ``HIDDEN_PX`` pixels
#: below the lowest pixel of ``HIDDEN_SHARE`` or more of its image columns, or when it is made
#: mostly of flying pixels.
FOOT_QUANTILE = 0.01
FOOT_MIN_CORE = 10
HIDDEN_SHARE = 1.0 / 3.0
HIDDEN_PX = 3


def _feet(frame: _Frame, idx: np.ndarray, labels: np.ndarray, core: np.ndarray, h: np.ndarray,
          params: DetectionParams, flying: np.ndarray | None) -> np.ndarray:
    """Per part (label), the height (m) above the plane of its lowest points (its core points'
    ``FOOT_QUANTILE`` height), or NaN where that may not be its foot: a nearer surface hides
    it (an object behind another shows only its top and stands all the same), or it is made
    of flying pixels (less than ``phantoms.SOLID_SHARE`` of it solid: a curtain of mixed pixels
    behind an edge floats too, and is no part of what is in front), or too few core points."""
    from base_placement.perception.robust import quantile

    n = int(labels.max()) + 1 if len(labels) else 0
    foot = np.full(n, np.nan)
    shape = frame.camera.shape
    flat = frame.pixels[idx]
    rows, cols = np.divmod(flat, shape[1])
    order = np.argsort(labels, kind="stable")
    bounds = np.r_[0, np.cumsum(np.bincount(labels, minlength=n))]
    for part in range(n):  # a loop over parts (tens), vectorised over their pixels
        sel = order[bounds[part]:bounds[part + 1]]
        cs = sel[core[sel]]
        if len(cs) < FOOT_MIN_CORE:
            continue
        low = quantile(h[idx[cs]], FOOT_QUANTILE)
        if low < params.min_object_height:  # it stands on the plane: no need to see more
            foot[part] = low
            continue
        if flying is not None and np.count_nonzero(~flying.flat[flat[sel]]) < phantoms.SOLID_SHARE * len(sel):
            continue
        if _foot_seen(frame, rows[sel], cols[sel], params):
            foot[part] = low
    return foot


def _foot_seen(frame: _Frame, rows: np.ndarray, cols: np.ndarray, params: DetectionParams) -> bool:
    """Whether, below the part's lowest pixel in each of its image columns, the ``HIDDEN_PX``
    pixels hold nothing nearer (by the join tolerance) in at least ``1 - HIDDEN_SHARE`` of them."""
    h, w = frame.camera.shape
    key = cols.astype(np.int64) * h + rows  # per column, the lowest pixel has the largest key
    order = np.argsort(key)
    k = key[order]
    last = np.r_[k[1:] // h != k[:-1] // h, True]
    col, low = np.divmod(k[last], h)
    z = frame.depth[low, col]
    tau = params.join_abs + params.join_rel * z * z
    hidden = np.zeros(len(col), dtype=bool)
    for step in range(1, HIDDEN_PX + 1):  # a few pixels, vectorised over columns
        v = low + step
        ok = v < h
        below = np.where(ok, frame.depth[np.minimum(v, h - 1), col], 0.0)
        hidden |= ok & (below > 0) & (below < z - tau)
    return bool(np.count_nonzero(hidden) < HIDDEN_SHARE * len(col))


def _objects(frame: _Frame, idx: np.ndarray, h: np.ndarray, plane: SupportPlane,
             params: DetectionParams) -> tuple[list[tuple[np.ndarray, float, float]], dict[str, int]]:
    """Point-index sets of the objects among candidates ``idx``, largest first, each with the
    local noise of the surface around it (m) and its height (m), and how many parts each phantom
    rule rejected."""
    surface = _surface(frame, h, plane, params, idx)
    kept, rejected = [], {}
    for part in _parts(frame, idx, h, params, surface.flying):  # a loop over parts (tens), not over points
        if len(part) < params.min_pixels:
            rejected["small"] = rejected.get("small", 0) + 1
            continue
        sel, sigma, height, why = _judge(frame, part, plane, params, surface)
        if sel is None:
            rejected[why] = rejected.get(why, 0) + 1
        else:
            kept.append((sel, sigma, height))
    return sorted(kept, key=lambda k: len(k[0]), reverse=True), rejected


def detect_objects(rgb: np.ndarray | None, depth: np.ndarray, camera: PinholeCamera,
                   params: DetectionParams | None = None) -> Detections:
    """The objects standing on the largest horizontal surface in view (see the module docstring).

    Args:
        rgb: (H, W, 3) image, or None; checked for size only (detection uses geometry).
        depth: (H, W) metres along the optical axis; 0, NaN, inf and depths beyond
            ``MAX_DEPTH_M`` are invalid (dropped, counted).
        camera: the frame's intrinsics and ``T_map_camera``.
        params: detection parameters (defaults suit a 640 x 480 RGB-D head camera at 0.5-4 m).

    Objects are ordered left to right in the image and numbered from 0. Raises
    :class:`FrameInputError` (an :class:`InvalidInputError` and a :class:`PerceptionError`) for
    images whose size or type does not fit the camera, and :class:`PerceptionError` for an empty
    or all-invalid depth image or a frame with no plane.
    """
    from base_placement.perception.plane import find_support_plane

    params = params or DetectionParams()
    with one_blas_thread():
        frame = _prepare(rgb, depth, camera)
        plane, _ = find_support_plane(frame.points, frame.pixels, camera.shape, params)
        idx, h = _candidates(frame, plane, params)
        groups, rejected = _objects(frame, idx, h, plane, params)
        return _detections(frame, groups, plane, rejected)


def _detections(frame: _Frame, groups: list[tuple[np.ndarray, float, float]], plane: SupportPlane,
                rejected: dict[str, int]) -> Detections:
    """The objects measured from the point-index sets ``groups`` (each with its local noise and
    height), numbered left to right, those not standing on the plane dropped (``off``)."""
    camera = frame.camera
    groups.sort(key=lambda g: float(np.mean(frame.pixels[g[0]] % camera.shape[1])))
    measured = [_to_object(0, frame, g, plane, sigma, height) for g, sigma, height in groups]
    on = [o for o in measured if phantoms.on_surface(o.footprint, plane)]
    if len(on) < len(measured):
        rejected["off"] = len(measured) - len(on)
    objects = tuple(replace(o, id=i) for i, o in enumerate(on))
    return Detections(objects, plane, frame.dropped, rejected)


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
    with one_blas_thread():
        frame = _prepare(rgb, depth, camera)
        u0, v0, u1, v1 = _check_bbox(bbox, camera.shape)
        plane, _ = find_support_plane(frame.points, frame.pixels, camera.shape, params)
        idx, h = _candidates(frame, plane, params)
        rows, cols = np.divmod(frame.pixels[idx], camera.shape[1])
        idx = idx[(rows >= v0) & (rows <= v1) & (cols >= u0) & (cols <= u1)]
        relaxed = DetectionParams(**{**params.as_dict(), "min_pixels": min(params.min_pixels, 5)})
        groups, _ = _objects(frame, idx, h, plane, relaxed)
        if not groups:
            raise PerceptionError(f"nothing stands on the supporting plane inside bbox {(u0, v0, u1, v1)}")
        sel, sigma, height = groups[0]
        return _to_object(0, frame, sel, plane, sigma, height)
