"""An active-stereo depth sensor model: what an Intel RealSense D435 / D435i (Hello Robot Stretch's
head camera) does to a perfect depth image. The structured-light model is
:class:`~base_placement.depth_noise.DepthNoise`; this one has the same API (``apply(depth,
intrinsics, rng, rgb=None)``) and is selected by the ``depth_noise`` name ``"active-stereo"``
(``DepthNoise.profile("active-stereo")``).

Physics (Intel's depth-quality white papers; Halmetschlager-Funek et al. 2019, "An empirical
evaluation of ten depth cameras"):

* **Axial error growing with the square of the range**: ``sigma_z = z^2 subpixel / (f b)``, with
  the baseline ``b`` = 50 mm, the depth imager's focal length ``f = 0.5 W / tan(HFOV / 2)`` pixels
  for an image ``W`` pixels wide (HFOV 87 degrees: 446.9 px at 848, 337.2 px at 640) and the
  stereo matcher's subpixel accuracy. ``sigma_z`` is the *total* std of a pixel's error.
* **Spatially correlated**: stereo matching over a window gives neighbouring pixels nearly the
  same error. The error is ``sigma_z`` times a unit-variance mix of white noise (``white_share``
  of the variance) and two smooth random fields (:func:`~base_placement.depth_fields.smooth_field`)
  on grids ``fine_px`` and ``coarse_px`` apart (``fine_share`` and the rest).
* **Occlusion shadows**: the left imager is the reference and the right imager sits ``b`` to its
  right (+x of the optical frame), so background just left of a nearer surface, seen by one
  imager only, has no depth: ``shadow_scale f_image b (1/z_near - 1/z_far)`` pixels wide
  (``f_image`` the image's own focal length: the shadow is a place in the scene).
* **Holes at depth discontinuities** (``edge_drop`` of the pixels beside a jump; survivors are
  flying pixels between the surfaces), on **dark** (low IR return) and **shiny** (saturated)
  surfaces when an RGB image is given, a few random **dropouts**, the **working range** (Min-Z
  scales with the focal length: ``min_range_m`` at ``reference_width`` px; ``max_range_m``) and
  **1 mm quantisation** (z16, depth units 1 mm).

Calibration against the shared real RealSense frames (``/work/shared/data/rgbd``, read with
:func:`~base_placement.depth_calibration.measure_stereo_frames`; measured with::

    MUJOCO_GL=egl .venv/bin/python -c "import glob; from base_placement.depth_calibration import \\
        measure_stereo_frames as m; r = m(sorted(p[:-12] for p in \\
        glob.glob('/work/shared/data/rgbd/*/camera.json'))); \\
        [print(s, e['scaled'] * 1e3, e['edge']) for s, e in r.items()]"

and, for the noise mix, :func:`~base_placement.depth_calibration.fit_stereo_variogram` on the
``uoc`` bins). The statistic of the noise is the variogram of the axial residual about the
supporting plane along image rows, ``sqrt(gamma(lag)) / z^2`` (mm per m^2), at lags 1, 2, 4, 8,
16, 32 px:

* NVlabs/UnseenObjectClustering (``uoc-0,4,6,7,8``; RealSense D400, colour-aligned 640 x 480,
  1 mm steps; 0.4-1.6 m): pooled 1.18, 1.81, 2.71, 4.34, 6.02, 7.38; per frame the lag-32 value
  is 4.3 (uoc-0), 12.5 (uoc-4), 7.3, 9.0, 6.9 (a factor ~1.7 either way). The ``/ z^2``
  normalisation holds within a frame (uoc-7, 0.48 -> 1.28 m: lag 1 1.50 -> 1.17). A weighted
  non-negative fit of ``quantisation + z^4 k^2 (white + fine (1 - rho_8) + coarse (1 - rho_24))``
  gives ``k`` = 4.72 mm/m^2 with variance shares 0.7 % / 34 % / 65 %, i.e. subpixel 0.080 px
  at 640 px (other grid pairs fit as well and give ``k`` 4.2-6.7 mm/m^2, subpixel 0.07-0.11: the
  long-range part is not pinned down by 640-px frames with a warped table). Rendered through
  the model (a table seen from 0.45-0.6 m above, 0.5-1.3 m away) and measured the same way, that
  level comes out 1.33 x below the real frames at every lag (median of the matched range bins:
  the per-frame plane fit absorbs part of the coarse field), so **subpixel = 0.080 x 1.33 =
  0.106 px** (``tests/test_depth_noise_active_stereo.py`` checks the match, bin by bin).
  Occlusion holes: 99.1 % of 2116 left edges (nearer surface on the right) have a hole, of median
  width **1.30** x ``f b (1/z_near - 1/z_far)`` with ``b`` = 50 mm (the colour camera, 15 mm further
  left, adds its own shadow to colour-aligned depth: 65/50 = 1.3); 23.8 % of 2408 right edges
  have one, mean 1.2 px (``edge_drop`` 0.2 gives 13-20 % on a box before a wall, measured the
  same way; the test accepts 10-45 %). 2-8 % of each image has no depth.
* NVlabs/6dof-graspnet (``6dof-*``; RealSense-class, float metres, 0.36-0.9 m): a *filtered*
  depth (0.1 mm steps, lag-1 residual 0.2 mm at every range: not ``/ z^2``), pooled 0.39, 0.65,
  1.06, 1.69, 2.50, 3.05 mm/m^2: not used for the noise level. Its holes are used as a check:
  99.8 % of 617 left edges holed, median width 1.56 x (short shadows at 0.4 m, where a pixel
  of edge hole counts more); 60 % of right edges, mean 1.0 px.
* Kinect v1 (``tum-*``, a control): left-edge width ratio 0.0 (its shadows are elsewhere), 45 %
  / 65 % of left / right edges holed: the side statistic tells the sensors apart.

Not calibrated (published or guessed values): the dark / shiny thresholds and drop rates, the
random dropout, Min-Z (Intel's 0.28 m, here taken at 848 px as the brief gives it; Intel's data
sheet quotes it at 1280 x 720) and the maximum range.

Angles in radians, lengths in metres, pixels as (u, v) = (column, row) of a row-major (H, W) image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core import validate
from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidParameterError
from base_placement.depth_fields import _neighbour_range, discontinuities, projector_shadow, smooth_field

#: Calibrated on the UnseenObjectClustering RealSense frames (module docstring).
STEREO_SUBPIXEL_PX = 0.106
STEREO_WHITE_SHARE = 0.007
STEREO_FINE_SHARE = 0.338
STEREO_FINE_PX = 8.0
STEREO_COARSE_PX = 24.0
STEREO_SHADOW_SCALE = 1.30
STEREO_EDGE_DROP = 0.2


@dataclass(frozen=True)
class ActiveStereoNoise:
    """Parameters of the active-stereo sensor model (defaults: a RealSense D435 calibrated on real
    frames; see the module docstring).

    Attributes:
        baseline_m: distance of the right imager from the left (reference) one.
        hfov_deg: the depth imager's horizontal field of view; with the image width it gives the
            focal length the matching works at (:meth:`focal_px`).
        subpixel_px: RMS disparity error of the matcher (pixels).
        white_share, fine_share: shares of the error's variance that are white per pixel and on
            the ``fine_px`` grid; the rest is on the ``coarse_px`` grid.
        shadow_scale: occlusion shadow width as a multiple of ``f b (1/z_near - 1/z_far)``
            (0 turns shadows off).
        edge_jump_m, edge_jump_rel, edge_drop: as :class:`~base_placement.depth_noise.DepthNoise`.
        dark_threshold, dark_drop: pixels darker (RGB luminance 0..1) than the threshold are lost
            with this probability; bright_threshold, bright_drop: likewise brighter (specular).
        dropout: probability that any pixel is lost at random.
        min_range_m: Min-Z at an image ``reference_width`` pixels wide (it scales with the focal
            length: the disparity search range is fixed); max_range_m: the far limit.
        quantization_m: output resolution (1 mm: z16 with depth units of 1 mm).
    """

    baseline_m: float = 0.050
    hfov_deg: float = 87.0
    subpixel_px: float = STEREO_SUBPIXEL_PX
    white_share: float = STEREO_WHITE_SHARE
    fine_share: float = STEREO_FINE_SHARE
    fine_px: float = STEREO_FINE_PX
    coarse_px: float = STEREO_COARSE_PX
    shadow_scale: float = STEREO_SHADOW_SCALE
    edge_jump_m: float = 0.03
    edge_jump_rel: float = 0.03
    edge_drop: float = STEREO_EDGE_DROP
    dark_threshold: float = 0.06
    dark_drop: float = 0.5
    bright_threshold: float = 0.98
    bright_drop: float = 0.3
    dropout: float = 0.005
    min_range_m: float = 0.28
    reference_width: int = 848
    max_range_m: float = 10.0
    quantization_m: float = 0.001

    def __post_init__(self) -> None:
        for name in ("baseline_m", "subpixel_px", "shadow_scale", "edge_jump_m", "edge_jump_rel",
                     "quantization_m", "min_range_m"):
            validate.real(getattr(self, name), f"ActiveStereoNoise.{name}", minimum=0.0)
        for name in ("white_share", "fine_share", "edge_drop", "dark_threshold", "dark_drop",
                     "bright_threshold", "bright_drop", "dropout"):
            validate.real(getattr(self, name), f"ActiveStereoNoise.{name}", minimum=0.0, maximum=1.0)
        if self.white_share + self.fine_share > 1.0 + 1e-9:
            raise InvalidParameterError(
                f"ActiveStereoNoise: white_share + fine_share must be <= 1, got "
                f"{self.white_share!r} + {self.fine_share!r}")
        for name in ("fine_px", "coarse_px", "reference_width"):
            validate.real(getattr(self, name), f"ActiveStereoNoise.{name}", minimum=1.0)
        validate.real(self.hfov_deg, "ActiveStereoNoise.hfov_deg", minimum=1.0, maximum=179.0)
        if self.baseline_m <= 0:
            raise InvalidParameterError("ActiveStereoNoise.baseline_m must be positive")
        if not validate.real(self.max_range_m, "ActiveStereoNoise.max_range_m") > self.min_range_m:
            raise InvalidParameterError(
                f"ActiveStereoNoise.max_range_m must exceed min_range_m, got {self.max_range_m!r}")

    def focal_px(self, width: int) -> float:
        """The depth imager's focal length (pixels) for an image ``width`` pixels wide."""
        return 0.5 * float(width) / math.tan(math.radians(self.hfov_deg) / 2.0)

    def axial_sigma(self, z: np.ndarray | float, width: int = 848) -> np.ndarray:
        """Total axial error std (metres) at depth ``z`` for an image ``width`` pixels wide:
        ``z^2 subpixel / (f b)``."""
        z = np.asarray(z, dtype=np.float64)
        return z**2 * self.subpixel_px / (self.focal_px(width) * self.baseline_m)

    def min_range(self, width: int) -> float:
        """Min-Z (metres) for an image ``width`` pixels wide."""
        return self.min_range_m * self.focal_px(width) / self.focal_px(self.reference_width)

    def apply(self, depth: np.ndarray, intrinsics: CameraIntrinsics, rng: np.random.Generator,
              rgb: np.ndarray | None = None) -> np.ndarray:
        """A noisy copy (float32 metres, 0 = no return) of the exact ``depth`` (H, W).

        ``rgb`` (H, W, 3) uint8, if given, lets very dark and saturated surfaces lose returns.
        """
        z = np.asarray(depth, dtype=np.float64)
        if z.shape != (intrinsics.height, intrinsics.width):
            raise InvalidParameterError(
                f"depth is {z.shape[1]} x {z.shape[0]} but the camera is "
                f"{intrinsics.width} x {intrinsics.height}")
        h, w = z.shape
        valid = np.isfinite(z) & (z > 0)
        z = np.where(valid, z, 0.0)
        edge = discontinuities(z, valid, self.edge_jump_m, self.edge_jump_rel)
        shadow = projector_shadow(z, valid, intrinsics.fx * self.baseline_m * self.shadow_scale)

        coarse_share = max(0.0, 1.0 - self.white_share - self.fine_share)
        unit = math.sqrt(self.white_share) * rng.standard_normal((h, w))
        if self.fine_share > 0:
            unit = unit + math.sqrt(self.fine_share) * smooth_field((h, w), self.fine_px, rng)
        if coarse_share > 0:
            unit = unit + math.sqrt(coarse_share) * smooth_field((h, w), self.coarse_px, rng)
        out = z + self.axial_sigma(z, w) * unit

        # a flying pixel mixes the surfaces both imagers see: not the shadowed one beside it
        lo, hi = _neighbour_range(z, valid & ~shadow)
        flying = edge & (rng.random((h, w)) >= self.edge_drop)
        # on the nearer surface's side of the jump the mix is nearer, on the farther side farther:
        # a row across an edge stays monotonic, as real frames show
        mix = 0.5 * rng.random((h, w)) + np.where(z - lo < hi - z, 0.0, 0.5)
        out = np.where(flying, lo + mix * (hi - lo), out)

        keep = valid & ~shadow & (~edge | flying)
        if rgb is not None:
            lum = np.asarray(rgb, dtype=np.float64)[..., :3] @ np.array([0.299, 0.587, 0.114]) / 255.0
            keep &= ~((lum < self.dark_threshold) & (rng.random((h, w)) < self.dark_drop))
            keep &= ~((lum > self.bright_threshold) & (rng.random((h, w)) < self.bright_drop))
        keep &= rng.random((h, w)) >= self.dropout
        keep &= (z >= self.min_range(w)) & (z <= self.max_range_m) & (out > 0)
        if self.quantization_m > 0:
            out = np.rint(out / self.quantization_m) * self.quantization_m
        return np.where(keep, out, 0.0).astype(np.float32)
