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


def plane_samples(depth: np.ndarray, camera) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Range (N,), incidence (N,), local residual (N,) and residual about the plane (N,) of the
    plane pixels of one frame
    (``depth`` (H, W) metres, invalid 0/NaN/inf; ``camera`` a PinholeCamera)."""
    import cv2

    from base_placement.core.camera import depth_to_points
    from base_placement.perception.params import DetectionParams
    from base_placement.perception.plane import find_support_plane

    depth = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0)
    clean = np.where(valid, depth, 0.0)
    points, _ = depth_to_points(clean, camera.intrinsics, camera.T_map_camera)
    pixels = np.flatnonzero(valid.ravel())
    plane, inlier = find_support_plane(points, pixels, camera.shape, DetectionParams())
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
