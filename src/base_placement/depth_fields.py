"""Image-space pieces the depth sensor models share (pure NumPy/OpenCV): incidence angles,
depth discontinuities, a projector's (or stereo pair's) shadow, smooth random fields.

Depth images are (H, W) metres with a validity mask; pixels follow OpenCV's (u right, v down).
:mod:`base_placement.depth_noise` (structured light) and :mod:`base_placement.depth_noise_stereo`
(active stereo) build their models from these.
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.core.camera import CameraIntrinsics


def incidence_angles(z: np.ndarray, valid: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Angle (radians, 0..pi/2) between each pixel's viewing ray and its surface normal.

    Normals come from central differences of the back-projected points; pixels without valid
    neighbours on both sides get 0 (facing the camera).
    """
    h, w = z.shape
    v, u = np.indices((h, w), dtype=np.float64)
    p = np.stack([(u - intrinsics.cx) / intrinsics.fx * z, (v - intrinsics.cy) / intrinsics.fy * z, z], axis=-1)
    du = np.zeros_like(p)
    dv = np.zeros_like(p)
    du[:, 1:-1] = p[:, 2:] - p[:, :-2]
    dv[1:-1, :] = p[2:, :] - p[:-2, :]
    ok = np.zeros_like(valid)
    ok[1:-1, 1:-1] = (valid[1:-1, 2:] & valid[1:-1, :-2] & valid[2:, 1:-1] & valid[:-2, 1:-1]
                      & valid[1:-1, 1:-1])
    n = np.cross(du, dv)
    norm = np.linalg.norm(n, axis=-1)
    ray = np.linalg.norm(p, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.abs(np.sum(n * p, axis=-1)) / (norm * ray)
    cos = np.where(ok & (norm > 0) & (ray > 0), cos, 1.0)
    return np.arccos(np.clip(cos, 0.0, 1.0))


def discontinuities(z: np.ndarray, valid: np.ndarray, jump_m: float, jump_rel: float) -> np.ndarray:
    """Pixels (H, W) bool beside a depth jump: along u or v, the difference to one neighbour is
    above ``max(jump_m, jump_rel * z)`` and more than 3 times the difference to the opposite
    neighbour (a smooth slope, such as a floor at a grazing angle, changes evenly on both sides;
    an edge jumps on one side only). Neighbours with no return are ignored."""
    threshold = np.maximum(jump_m, jump_rel * z)
    out = np.zeros(z.shape, dtype=bool)
    for axis in (0, 1):
        diffs = []
        for shift in (1, -1):
            nb = _shifted(np.where(valid, z, np.nan), shift, axis, np.nan)
            diffs.append(np.abs(nb - z))
        a, b = diffs
        big = np.fmax(a, b)
        small = np.where(np.isnan(a) | np.isnan(b), 0.0, np.fmin(a, b))
        with np.errstate(invalid="ignore"):
            out |= (big > threshold) & (big > 3.0 * small)
    return valid & out


def _neighbour_range(z: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest valid depth among each pixel and its 4 neighbours."""
    big = np.where(valid, z, np.inf)
    small = np.where(valid, z, -np.inf)
    lo, hi = big.copy(), small.copy()
    for axis, shift in ((0, 1), (0, -1), (1, 1), (1, -1)):
        lo = np.minimum(lo, _shifted(big, shift, axis, np.inf))
        hi = np.maximum(hi, _shifted(small, shift, axis, -np.inf))
    lo = np.where(np.isfinite(lo), lo, z)
    hi = np.where(np.isfinite(hi), hi, z)
    return lo, hi


def _shifted(a: np.ndarray, shift: int, axis: int, fill: float) -> np.ndarray:
    out = np.full_like(a, fill)
    src = [slice(None)] * 2
    dst = [slice(None)] * 2
    if shift > 0:
        dst[axis], src[axis] = slice(shift, None), slice(None, -shift)
    else:
        dst[axis], src[axis] = slice(None, shift), slice(-shift, None)
    out[tuple(dst)] = a[tuple(src)]
    return out


def projector_shadow(z: np.ndarray, valid: np.ndarray, f_times_baseline: float) -> np.ndarray:
    """Pixels (H, W) bool that the projector cannot light, for a projector at ``+x`` of the camera.

    With disparity ``d = f b / z`` (pixels), pixel ``u`` is occluded when a pixel ``u + k`` to its
    right satisfies ``d(u + k) - k >= d(u)``, i.e. ``max_{j > u} (d(j) - j) >= d(u) - u``: one
    reversed cumulative maximum per row, no loop over shifts.
    """
    if f_times_baseline <= 0:
        return np.zeros(z.shape, dtype=bool)
    with np.errstate(divide="ignore"):
        d = np.where(valid, f_times_baseline / np.where(valid, z, 1.0), 0.0)
    u = np.arange(z.shape[1], dtype=np.float64)
    key = d - u
    # best[:, j] = max over columns > j of key; the last column has nothing to its right
    rev = np.maximum.accumulate(key[:, ::-1], axis=1)[:, ::-1]
    best = np.full_like(key, -np.inf)
    best[:, :-1] = rev[:, 1:]
    return valid & (best >= key + 0.5)  # half a pixel: flat or gently slanted surfaces stay lit


def smooth_field(shape: tuple[int, int], spacing_px: float, rng: np.random.Generator) -> np.ndarray:
    """A smooth random field (H, W) of zero mean and unit variance: white noise on a grid
    ``spacing_px`` pixels apart, interpolated bicubically (OpenCV) and normalised."""
    import cv2

    h, w = shape
    coarse = rng.standard_normal((int(math.ceil(h / spacing_px)) + 2, int(math.ceil(w / spacing_px)) + 2))
    field = cv2.resize(coarse.astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC).astype(np.float64)
    field -= field.mean()
    return field / max(float(field.std()), 1e-12)
