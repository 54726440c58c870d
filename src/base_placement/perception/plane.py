"""The supporting plane: the largest horizontal surface above the floor in a camera's view.

Candidate surfaces are the peaks of the histogram of point heights in ``map`` (a horizontal
surface piles its points up at one height; the floor is below ``min_plane_height``, walls spread
over all heights); RANSAC fits a plane in the slab around each peak, then removes its inliers
and searches the slab again, so neither the floor, the walls nor a far, noisy background hides a
table. The RANSAC is NumPy's, seeded and vectorised over hypotheses: Open3D's ``segment_plane``
(which this replaced) is multi-threaded and gives slightly different planes run to run, and the
simulated experiment must replay every trial exactly. Each horizontal plane above the floor is
then re-fitted on the full-resolution pixels (least squares on its inlier band), its inlier pixels are split into
connected regions of the image, and the plane whose largest region has the most pixels wins: the
largest surface in view, not merely the largest set of coplanar points. Its footprint is the
convex hull of that region's inliers, so a table at any yaw is handled. Map frame, metres.
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.core.errors import PerceptionError
from base_placement.perception.columns import col_mean
from base_placement.perception.params import DetectionParams
from base_placement.perception.robust import mad_sigma
from base_placement.perception.types import SupportPlane

_MAX_RANSAC_POINTS = 8000
_RANSAC_CHUNK = 1024  # points scored at once against all hypotheses: 1.6 MB of distances stay in cache
_MAX_HULL_POINTS = 40000
_HULL_TOLERANCE_M = 0.005
_MAX_REFIT_POINTS = 40000
_MAX_CANDIDATES = 3  # planes re-fitted on all pixels
_BIN = 0.01  # height histogram bin (m)
_SLAB = 0.08  # half-height of the slab searched around a histogram peak (m)


def _ransac_planes(points: np.ndarray, params: DetectionParams) -> list[np.ndarray]:
    """Plane models (a, b, c, d), unit upward normal, of the horizontal surfaces above
    ``min_plane_height``: every peak of the histogram of point heights (a horizontal surface is
    a peak; walls and the floor's far, noisy range are not) seeds a RANSAC search
    (:func:`_ransac`) in the slab of points around it; after each plane its inliers are removed
    and the slab searched again, so a surface at the height of another is not hidden by it.
    Works on a subsample of the pixels (every k-th, at most ``_MAX_RANSAC_POINTS``: a plane's
    share of the sample is its share of the view)."""
    rng = np.random.default_rng(params.seed)
    step = max(1, int(np.ceil(len(points) / _MAX_RANSAC_POINTS)))
    sample = points[::step]
    min_points = max(3, len(sample) // 200)
    cos_tilt = math.cos(math.radians(params.max_tilt_deg))
    z = sample[:, 2]
    keep = z >= params.min_plane_height - _SLAB
    if keep.sum() < min_points:
        return []
    bins = np.arange(params.min_plane_height - _SLAB, z[keep].max() + 2 * _BIN, _BIN)
    counts, edges = np.histogram(z[keep], bins=bins)
    smooth = np.convolve(counts, np.ones(3), mode="same")
    peaks = np.flatnonzero((smooth >= np.roll(smooth, 1)) & (smooth > np.roll(smooth, -1))
                           & (smooth >= min_points))
    peaks = peaks[np.argsort(smooth[peaks])[::-1]][:params.max_planes]
    found = []
    for peak in peaks:
        centre = 0.5 * (edges[peak] + edges[peak + 1])
        slab = sample[np.abs(z - centre) <= _SLAB]
        for _ in range(2):  # the surface at this height, then one more at the same height
            if len(slab) < min_points:
                break
            model, inliers = _ransac(slab, params.plane_distance, rng)
            if len(inliers) < min_points:
                break
            pts = slab[inliers]
            height = -(model[3] + col_mean(pts[:, :2]) @ model[:2]) / max(model[2], 1e-9)
            if model[2] >= cos_tilt and height >= params.min_plane_height:
                found.append(model)
            slab = np.delete(slab, inliers, axis=0)
    return _distinct(found, sample, params)


def _distinct(models: list[np.ndarray], sample: np.ndarray, params: DetectionParams) -> list[np.ndarray]:
    """The models with the most inliers in ``sample`` first, without near-duplicates (the same
    surface found from two histogram peaks), at most ``_MAX_CANDIDATES``."""
    if not models:
        return []
    counts = [int(np.count_nonzero(np.abs(sample @ m[:3] + m[3]) < params.plane_distance)) for m in models]
    kept: list[np.ndarray] = []
    for i in np.argsort(counts)[::-1]:
        m = models[int(i)]
        if all(abs(m[3] - k[3]) > params.plane_distance or m[:3] @ k[:3] < math.cos(math.radians(3.0))
               for k in kept):
            kept.append(m)
    return kept[:_MAX_CANDIDATES]


def _refit(points: np.ndarray, model: np.ndarray, band: float, rounds: int = 3, mask: bool = True
           ) -> tuple[np.ndarray, np.ndarray | None]:
    """Least-squares re-fit of ``model`` on the points within ``band`` of it (a few rounds, on
    every k-th point, at most ``_MAX_REFIT_POINTS``); returns the model and the mask of all the
    points within ``band`` of it (None unless ``mask``)."""
    sample = np.ascontiguousarray(points[:: max(1, int(np.ceil(len(points) / _MAX_REFIT_POINTS)))])
    inlier = np.abs(sample @ model[:3] + model[3]) < band
    for _ in range(rounds):
        if inlier.sum() < 3:
            break
        sel = sample[inlier]
        centre = col_mean(sel)
        d = sel - centre
        _, vecs = np.linalg.eigh(d.T @ d)  # the normal: the scatter's least eigenvector
        n = vecs[:, 0] if vecs[2, 0] >= 0 else -vecs[:, 0]
        model = np.array([*n, -n @ centre])
        new = np.abs(sample @ model[:3] + model[3]) < band
        if np.array_equal(new, inlier):
            break
        inlier = new
    return model, (np.abs(points @ model[:3] + model[3]) < band) if mask else None


def _ransac(points: np.ndarray, band: float, rng: np.random.Generator, iterations: int = 200
            ) -> tuple[np.ndarray, np.ndarray]:
    """RANSAC plane (a, b, c, d), unit upward normal, and its inlier indices: ``iterations``
    random triples, all scored at once (vectorised), the one with most points within ``band``."""
    n = len(points)
    triples = points[rng.integers(0, n, size=(iterations, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-12
    normals, triples = normals[ok] / norm[ok, None], triples[ok]
    if len(normals) == 0:
        return np.array([0.0, 0.0, 1.0, 0.0]), np.zeros(0, dtype=np.int64)
    offsets = -np.einsum("kj,kj->k", normals, triples[:, 0])
    counts = np.zeros(len(normals), dtype=np.int64)
    for start in range(0, n, _RANSAC_CHUNK):  # chunks of points, all hypotheses at once
        dist = points[start:start + _RANSAC_CHUNK] @ normals.T
        dist += offsets
        np.abs(dist, out=dist)
        counts += np.count_nonzero(dist < band, axis=0)
    best = int(np.argmax(counts))
    model = np.array([*normals[best], offsets[best]])
    if model[2] < 0:
        model = -model
    return model, np.flatnonzero(np.abs(points @ model[:3] + model[3]) < band)


def _largest_region(inlier: np.ndarray, pixels: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Mask over ``inlier`` points of the largest 8-connected image region of inlier pixels
    (small gaps from missing depth closed first)."""
    import cv2

    on = pixels[inlier]
    image = np.zeros(shape, dtype=np.uint8)
    image.flat[on] = 1
    closed = cv2.morphologyEx(image, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)) | image
    n, labels = cv2.connectedComponents(closed, connectivity=8)
    n -= 1  # label 0 is the background, which no inlier pixel is
    if n == 0:
        return np.zeros_like(inlier)
    on_labels = labels.ravel()[on]  # the inliers' regions only
    region = np.zeros_like(inlier)
    region[inlier] = on_labels == int(np.argmax(np.bincount(on_labels, minlength=n + 1)))
    return region


def _hull(xy: np.ndarray, mid: np.ndarray) -> tuple[np.ndarray, float]:
    """Corners (K, 2), counter-clockwise, and area (m^2) of the convex hull of map xy (N, 2)
    (OpenCV's, of every k-th point, at most ``_MAX_HULL_POINTS``, on coordinates taken about
    their mean ``mid`` (2,) for float32 precision, its corners thinned
    to within ``_HULL_TOLERANCE_M`` of it by Douglas-Peucker). Raises
    :class:`PerceptionError` for fewer than 3 points or a degenerate (collinear) set."""
    import cv2

    if len(xy) < 3:
        raise PerceptionError("no supporting plane: the horizontal surface found has fewer than 3 pixels")
    xy = xy[:: max(1, int(np.ceil(len(xy) / _MAX_HULL_POINTS)))]
    hull = cv2.convexHull((xy - mid).astype(np.float32))
    # a hull of many pixels has hundreds of corners a few mm apart: keep those that matter
    hull = cv2.approxPolyDP(hull, _HULL_TOLERANCE_M, closed=True).reshape(-1, 2).astype(np.float64)
    x, y = hull[:, 0], hull[:, 1]
    signed = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if len(hull) < 3 or abs(signed) < 1e-12:
        raise PerceptionError("no supporting plane: the horizontal surface found is degenerate")
    if signed < 0:
        hull = hull[::-1]
    return hull + mid, abs(signed)


def find_support_plane(points: np.ndarray, pixels: np.ndarray, shape: tuple[int, int],
                       params: DetectionParams | None = None) -> tuple[SupportPlane, np.ndarray]:
    """The supporting plane of a frame's map-frame ``points`` (N, 3) seen at flat pixel indices
    ``pixels`` (N,) of an image of ``shape``; returns the plane and the mask (N,) of its inliers.

    Raises :class:`PerceptionError` when no horizontal plane above the floor covers
    ``min_plane_area``.
    """
    params = params or DetectionParams()
    best = None
    for model in _ransac_planes(points, params):
        model, inlier = _refit(points, model, params.plane_distance)
        if model[2] < math.cos(math.radians(params.max_tilt_deg)):
            continue
        if best is not None and np.count_nonzero(inlier) <= best[2]:
            continue  # its largest region, a part of its inliers, cannot be larger than the best
        region = _largest_region(inlier, pixels, shape)
        size = int(np.count_nonzero(region))
        if best is None or size > best[2]:
            best = (model, region, size)
    if best is None:
        raise PerceptionError(
            "no supporting plane: no horizontal surface at least "
            f"{params.min_plane_height:g} m above the floor and {params.min_plane_area:g} m^2 in view")
    model, region, size = best
    on = points[region]
    model, _ = _refit(on, model, params.plane_distance, mask=False)
    residual = on @ model[:3] + model[3]
    sigma = mad_sigma(residual)
    xy = on[:, :2]
    centre = col_mean(xy)
    corners, area = _hull(xy, centre)
    if area < params.min_plane_area:
        raise PerceptionError(
            f"no supporting plane: the largest horizontal surface in view covers {area:.3f} m^2 "
            f"(< min_plane_area {params.min_plane_area:g} m^2)")
    height = float(-(model[3] + centre @ model[:2]) / model[2])
    plane = SupportPlane(model[:3].copy(), float(model[3]), height, size, sigma, corners)
    return plane, region
