"""Calibrating the depth sensor model (:class:`~base_placement.depth_noise.DepthNoise`) against
recorded frames: how far a real sensor's pixels on a plane scatter about it, by range and by
incidence angle.

For each frame, the supporting plane is found as detection finds it
(:func:`~base_placement.perception.plane.find_support_plane`); each of its pixels has a range
``z`` (depth along the optical axis, m), an incidence angle ``theta`` (between its viewing ray and
the plane's normal) and a residual along the normal. A real table is not flat to the millimetre
and a sensor bends its depth over the image, so the residual is taken about the local median of
the plane's pixels in a ``WINDOW`` x ``WINDOW`` neighbourhood (the bend and the warp vary slowly;
the noise does not). The robust spread (1.4826 x MAD) of those residuals, divided by
``cos(theta)`` (the noise is along the ray; the residual its component along the normal), is the
axial noise the frame shows, compared bin by bin (range ``RANGE_BIN_M``, incidence
``ANGLE_BIN_DEG``) with ``DepthNoise.axial_sigma(z, theta)``. Quantisation is part of both (1 mm
steps in a 16-bit millimetre image). Map frame, metres, radians.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

WINDOW = 9
RANGE_BIN_M = 0.25
ANGLE_BIN_DEG = 10.0
MIN_PIXELS = 500


@dataclass(frozen=True)
class NoiseBin:
    """One (sensor, range, incidence) bin: its pixels, the measured axial sigma (m, from the
    local residuals), the model's, and the RMS (m) of the residuals about the plane itself
    (bend and warp included, along the normal)."""

    sensor: str
    range_m: tuple[float, float]
    angle_deg: tuple[float, float]
    pixels: int
    measured: float
    model: float
    plane: float

    def as_dict(self) -> dict:
        return {"sensor": self.sensor, "range_m": list(self.range_m), "angle_deg": list(self.angle_deg),
                "pixels": self.pixels, "measured_m": self.measured, "model_m": self.model,
                "plane_rms_m": self.plane, "ratio": self.measured / self.model if self.model > 0 else None}


def _support_plane(depth: np.ndarray, camera):
    """One frame's supporting plane, as perception finds it: the depth with invalid pixels 0
    (H, W, metres), the valid pixels' map points (N, 3) and flat indices (N,), the plane and
    its inliers (indices into the points)."""
    from base_placement.core.camera import depth_to_points
    from base_placement.perception.params import DetectionParams
    from base_placement.perception.plane import find_support_plane

    depth = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0)
    clean = np.where(valid, depth, 0.0)
    points, _ = depth_to_points(clean, camera.intrinsics, camera.T_map_camera)
    pixels = np.flatnonzero(valid.ravel())
    plane, inlier = find_support_plane(points, pixels, camera.shape, DetectionParams())
    return clean, points, pixels, plane, inlier


def plane_samples(depth: np.ndarray, camera) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Range (N,), incidence (N,), local residual (N,) and residual about the plane (N,) of the
    plane pixels of one frame
    (``depth`` (H, W) metres, invalid 0/NaN/inf; ``camera`` a PinholeCamera)."""
    import cv2

    clean, points, pixels, plane, inlier = _support_plane(depth, camera)
    h = plane.heights(points)
    resid = np.full(camera.shape, np.nan, dtype=np.float32)
    resid.flat[pixels[inlier]] = h[inlier]
    # local median of the plane's pixels (NaN elsewhere): OpenCV's median filter wants no NaN, so
    # fill with the plane (0) and count only windows that are mostly plane
    filled = np.nan_to_num(resid, nan=0.0).astype(np.float32)
    local = cv2.medianBlur(filled, 5) if WINDOW <= 5 else _median(filled, WINDOW)
    share = cv2.blur(np.isfinite(resid).astype(np.float32), (WINDOW, WINDOW))
    ok = np.isfinite(resid) & (share > 0.9)
    flat = np.flatnonzero(ok.ravel())
    z = clean.flat[flat]
    eye = camera.position
    where = np.searchsorted(pixels, flat)
    ray = points[where] - eye
    cos_t = np.abs(ray @ plane.normal) / np.linalg.norm(ray, axis=1)
    raw = resid.flat[flat].astype(np.float64)
    return z, np.arccos(np.clip(cos_t, 0.0, 1.0)), raw - local.flat[flat], raw


def _median(image: np.ndarray, window: int) -> np.ndarray:
    """Median filter of a float32 image with an odd ``window`` (OpenCV's for float needs <= 5:
    the median of the medians of 5 x 5 blocks, close enough for a noise estimate)."""
    import cv2

    out = cv2.medianBlur(image, 5)
    for _ in range((window - 5) // 4):
        out = cv2.medianBlur(out, 5)
    return out


def measure_frames(folders: Iterable[str | Path]) -> list[NoiseBin]:
    """The noise bins of the frame folders (each with ``camera.json``, ``depth.png`` or
    ``depth.npy`` and optionally ``truth.json`` naming its ``sensor``), pooled per sensor."""
    import json

    from base_placement.depth_noise import DepthNoise
    from base_placement.io.camerafile import load_camera, load_depth

    pooled: dict[str, list[np.ndarray]] = {}
    for folder in folders:
        folder = Path(folder)
        depth_path = folder / "depth.png" if (folder / "depth.png").is_file() else folder / "depth.npy"
        camera = load_camera(folder / "camera.json")
        z, theta, r, raw = plane_samples(load_depth(depth_path), camera)
        sensor = folder.name
        truth = folder / "truth.json"
        if truth.is_file():
            try:
                sensor = str(json.loads(truth.read_text()).get("sensor", sensor)).split(",")[0].split("(")[0].strip()
            except (ValueError, AttributeError):
                pass
        pooled.setdefault(sensor, []).append(np.column_stack([z, theta, r, raw]))
    model = DepthNoise()
    bins = []
    for sensor, parts in pooled.items():
        data = np.vstack(parts)
        z, theta, r, raw = data.T
        zk = np.floor(z / RANGE_BIN_M).astype(int)
        ak = np.floor(np.degrees(theta) / ANGLE_BIN_DEG).astype(int)
        for zb, ab in sorted(set(zip(zk.tolist(), ak.tolist()))):
            sel = (zk == zb) & (ak == ab)
            if sel.sum() < MIN_PIXELS:
                continue
            rs = r[sel]
            sigma_n = 1.4826 * float(np.median(np.abs(rs - np.median(rs))))
            measured = sigma_n / max(math.cos(float(np.median(theta[sel]))), 0.05)
            predicted = float(np.median(model.axial_sigma(z[sel], theta[sel])))
            bins.append(NoiseBin(sensor, (zb * RANGE_BIN_M, (zb + 1) * RANGE_BIN_M),
                                 (ab * ANGLE_BIN_DEG, (ab + 1) * ANGLE_BIN_DEG), int(sel.sum()),
                                 measured, predicted, float(np.sqrt(np.mean(raw[sel] ** 2)))))
    return bins


# -- the active-stereo model (RealSense D400 class): correlated error and occlusion holes -------
#: Horizontal pixel lags of the plane-residual variogram (:func:`stereo_plane_variogram`).
LAGS_PX = (1, 2, 4, 8, 16, 32)
#: Range bins (m) of the variogram; a bin needs ``MIN_VARIOGRAM_PIXELS`` plane pixels.
VARIOGRAM_BIN_M = 0.2
MIN_VARIOGRAM_PIXELS = 3000
#: A depth step between two valid pixels of a row (at most ``MAX_GAP_PX`` apart) above
#: ``max(EDGE_JUMP_M, EDGE_JUMP_REL * z)`` is an edge (:func:`edge_hole_samples`).
EDGE_JUMP_M = 0.03
EDGE_JUMP_REL = 0.03
MAX_GAP_PX = 40
MAX_EDGE_STEP_M = 1.5


@dataclass(frozen=True)
class VariogramBin:
    """One frame's plane pixels in one range bin: their median range (m), count, and
    ``sqrt(gamma(lag))`` (m) of the axial residual about the plane for each of ``LAGS_PX``
    (``gamma(l) = E[(r(u + l) - r(u))^2] / 2`` along rows: its square root tends to the
    residual's std when ``l`` exceeds the error's correlation length)."""

    frame: str
    range_m: float
    pixels: int
    root_gamma: tuple[float, ...]

    def scaled(self) -> np.ndarray:
        """``sqrt(gamma) / z^2`` (m per m^2): constant over range for a stereo error."""
        return np.asarray(self.root_gamma) / self.range_m**2


def stereo_plane_variogram(depth: np.ndarray, camera, frame: str = "") -> list[VariogramBin]:
    """Variogram bins (:class:`VariogramBin`) of one frame's supporting plane: the residual of
    each plane inlier about the plane, along the normal, divided by ``cos(incidence)`` (axial),
    paired with the pixel ``lag`` columns to its right in the same range bin."""
    clean, points, pixels, plane, inlier = _support_plane(depth, camera)
    ray = points[inlier] - camera.position
    cos_t = np.abs(ray @ plane.normal) / np.linalg.norm(ray, axis=1)
    axial = np.full(camera.shape, np.nan)
    axial.flat[pixels[inlier]] = plane.heights(points[inlier]) / np.maximum(cos_t, 0.2)
    out = []
    ok = np.isfinite(axial)
    for lo in np.arange(0.0, 10.0, VARIOGRAM_BIN_M):
        sel = ok & (clean >= lo) & (clean < lo + VARIOGRAM_BIN_M)
        if sel.sum() < MIN_VARIOGRAM_PIXELS:
            continue
        roots = []
        for lag in LAGS_PX:
            pair = sel[:, :-lag] & sel[:, lag:]
            d = (axial[:, :-lag] - axial[:, lag:])[pair]
            roots.append(float(np.sqrt(0.5 * np.mean(d**2))) if d.size > 500 else float("nan"))
        out.append(VariogramBin(frame, float(np.median(clean[sel])), int(sel.sum()), tuple(roots)))
    return out


@dataclass(frozen=True)
class EdgeSamples:
    """The depth edges of one frame along its rows, split by side. ``left``: the nearer surface
    is on the right of the step (where a right-hand stereo imager's occlusion shadow falls);
    ``right``: the nearer surface is on the left. For each edge: the number of invalid pixels
    between the two surfaces (``gap``) and the shadow width ``f b (1/z_near - 1/z_far)`` pixels
    expected for ``baseline_m`` (``expected``)."""

    left_gap: np.ndarray
    left_expected: np.ndarray
    right_gap: np.ndarray
    right_expected: np.ndarray

    def summary(self, min_expected_px: float = 2.0) -> dict:
        """``left_ratio``: median gap / expected width at left edges (whose expected width is at
        least ``min_expected_px``); ``left_holed`` / ``right_holed``: share of those edges with
        at least one invalid pixel; ``right_gap``: the mean gap at right edges (pixels)."""
        le = self.left_expected >= min_expected_px
        re = self.right_expected >= min_expected_px
        return {"left_edges": int(le.sum()), "right_edges": int(re.sum()),
                "left_ratio": float(np.median(self.left_gap[le] / self.left_expected[le])) if le.any() else float("nan"),
                "left_holed": float((self.left_gap[le] > 0).mean()) if le.any() else float("nan"),
                "right_holed": float((self.right_gap[re] > 0).mean()) if re.any() else float("nan"),
                "right_gap": float(self.right_gap[re].mean()) if re.any() else float("nan")}


def edge_hole_samples(depth: np.ndarray, fx: float, baseline_m: float = 0.05) -> EdgeSamples:
    """The row-wise depth edges of ``depth`` (H, W metres, invalid 0/NaN): consecutive valid
    pixels of a row at most ``MAX_GAP_PX`` apart whose depths differ by more than
    ``max(EDGE_JUMP_M, EDGE_JUMP_REL * z)`` (and less than ``MAX_EDGE_STEP_M``)."""
    depth = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0)
    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {"left": [], "right": []}
    for v in range(depth.shape[0]):
        u = np.flatnonzero(valid[v])
        if u.size < 2:
            continue
        z = depth[v, u]
        za, zb, gap = z[:-1], z[1:], np.diff(u) - 1
        step = za - zb
        near = np.minimum(za, zb)
        edge = ((np.abs(step) > np.maximum(EDGE_JUMP_M, EDGE_JUMP_REL * near)) & (gap <= MAX_GAP_PX)
                & (np.abs(step) < MAX_EDGE_STEP_M))
        expected = fx * baseline_m * np.abs(1.0 / za - 1.0 / zb)
        for side, sel in (("left", edge & (step > 0)), ("right", edge & (step < 0))):
            parts[side].append((gap[sel].astype(np.float64), expected[sel]))

    def cat(side, i):
        return np.concatenate([p[i] for p in parts[side]]) if parts[side] else np.zeros(0)

    return EdgeSamples(cat("left", 0), cat("left", 1), cat("right", 0), cat("right", 1))


def frame_source(folder: str | Path) -> str:
    """The recording a frame folder comes from: its ``truth.json``'s ``source.repo`` (the
    shared frames), else the folder name up to its last ``-`` (``uoc-7`` -> ``uoc``)."""
    import json

    folder = Path(folder)
    try:
        src = json.loads((folder / "truth.json").read_text()).get("source", {})
        if isinstance(src, dict) and src.get("repo"):
            return str(src["repo"])
    except (OSError, ValueError, AttributeError):
        pass
    return folder.name.rsplit("-", 1)[0]


def measure_stereo_frames(folders: Iterable[str | Path], baseline_m: float = 0.05) -> dict[str, dict]:
    """Per source (:func:`frame_source`): the plane variogram bins of every frame, their
    ``sqrt(gamma) / z^2`` per lag (median over bins, m per m^2; ``scaled``, and per frame
    ``per_frame``), the edge-hole summary (:meth:`EdgeSamples.summary`, all frames pooled;
    ``fx`` the frame's) and the share of the image without a return (``invalid``)."""
    from base_placement.io.camerafile import load_camera, load_depth

    out: dict[str, dict] = {}
    for folder in folders:
        folder = Path(folder)
        depth_path = folder / "depth.png" if (folder / "depth.png").is_file() else folder / "depth.npy"
        camera = load_camera(folder / "camera.json")
        depth = np.asarray(load_depth(depth_path), dtype=np.float64)
        entry = out.setdefault(frame_source(folder), {"bins": [], "edges": [], "invalid": [], "frames": []})
        entry["frames"].append(folder.name)
        entry["bins"].extend(stereo_plane_variogram(depth, camera, folder.name))
        entry["edges"].append(edge_hole_samples(depth, camera.intrinsics.fx, baseline_m))
        entry["invalid"].append(float(1.0 - (np.isfinite(depth) & (depth > 0)).mean()))
    for entry in out.values():
        bins = entry["bins"]
        entry["scaled"] = (np.nanmedian(np.stack([b.scaled() for b in bins]), axis=0) if bins
                           else np.full(len(LAGS_PX), np.nan))
        entry["per_frame"] = {f: np.nanmedian(np.stack([b.scaled() for b in bins if b.frame == f]), axis=0)
                              for f in entry["frames"] if any(b.frame == f for b in bins)}
        e = entry["edges"]
        entry["edge"] = EdgeSamples(*(np.concatenate([getattr(s, k) for s in e]) for k in
                                      ("left_gap", "left_expected", "right_gap", "right_expected"))).summary()
    return out


def fit_stereo_variogram(bins: Iterable[VariogramBin], fine_px: float, coarse_px: float,
                         quantization_m: float = 0.001, seed: int = 0) -> tuple[float, float, float]:
    """``(k, white_share, fine_share)`` of the active-stereo error that best explains the bins:
    a weighted (1 / gamma) non-negative least-squares fit of
    ``gamma(lag) = q^2 / 12 + z^4 k^2 (white + fine (1 - rho_fine(lag)) + coarse (1 - rho_coarse(lag)))``,
    with ``rho`` the correlation of :func:`~base_placement.depth_fields.smooth_field` on the given
    grids (estimated on seeded 640 x 480 fields) and ``k`` in metres per m^2."""
    from scipy.optimize import nnls

    from base_placement.depth_fields import smooth_field

    rng = np.random.default_rng(seed)

    def one_minus_rho(spacing: float) -> np.ndarray:
        g = np.zeros(len(LAGS_PX))
        for _ in range(6):
            f = smooth_field((480, 640), spacing, rng)
            g += [0.5 * np.mean((f[:, :-lag] - f[:, lag:]) ** 2) for lag in LAGS_PX]
        return g / 6

    gf, gc = one_minus_rho(fine_px), one_minus_rho(coarse_px)
    rows, rhs = [], []
    for b in bins:
        for i in range(len(LAGS_PX)):
            gamma = b.root_gamma[i] ** 2
            if not np.isfinite(gamma) or gamma <= 0:
                continue
            rows.append(np.array([1.0, gf[i], gc[i]]) * b.range_m**4 / gamma)
            rhs.append((gamma - quantization_m**2 / 12.0) / gamma)
    x, _ = nnls(np.array(rows), np.array(rhs))
    total = float(x.sum())
    return math.sqrt(total), float(x[0] / total), float(x[1] / total)
