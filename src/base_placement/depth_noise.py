"""A structured-light depth sensor model: what a real RGB-D head camera does to a perfect depth image.

The simulated head camera renders exact depth; an Xtion or Kinect-class sensor (the HSR's head
camera is an Xtion) does not deliver that. :class:`DepthNoise` turns an exact depth image
(float metres along the optical axis, 0 = no return) into a plausible sensor frame, seeded:

* **Axial noise** growing with range and incidence angle (Nguyen, Izadi, Lovell 2012, "Modeling
  Kinect sensor noise for improved 3D reconstruction and tracking"):
  ``sigma_z = 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2 + 0.1 mm m^0.5 / sqrt(z) * theta^2 / (pi/2 - theta)^2``.
* **Lateral jitter**: each pixel takes the depth of a neighbour displaced by a rounded
  ``N(0, 0.8 px)`` offset in u and v (the paper's ``sigma_L`` ~ 0.8 px), which ragged-edges
  object boundaries as real frames show.
* **Projector shadows**: a pixel whose projector ray is blocked by a nearer surface gets no
  return. The projector sits ``baseline_m`` to the camera's right (+x of the optical frame), so
  shadows fall on the left of foreground objects, ``f b (1/z_near - 1/z_far)`` pixels wide.
* **Holes at depth discontinuities**: most pixels next to a jump in depth are lost; the rest
  become *flying pixels*, a depth somewhere between the two surfaces.
* **Grazing and dark surfaces**: returns thin out as the incidence angle approaches 90 degrees
  and on very dark surfaces (when an RGB image is given; a proxy for low IR reflectivity).
* **Random dropouts** of a few per cent, the **working range** and the **16-bit millimetre
  quantisation** of the published image (16UC1).
* The active-stereo sensor (RealSense D435, Stretch's head camera) is modelled beside this one,
  in :mod:`base_placement.depth_noise_stereo` (profile ``active-stereo``).
* Optionally (``bend_ratio`` > 0; the ``structured-light-measured`` profile) a **slow, correlated
  error**: a smooth random field (white noise on a grid ``bend_px`` pixels apart, interpolated
  bicubically, unit variance) times ``bend_ratio`` x the axial sigma, as a real sensor's depth
  bends over the image and steps with its disparity.

Everything is vectorised over pixels. Angles in radians, lengths in metres, pixels as (u, v) =
(column, row) of a row-major (H, W) image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core import validate
from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidParameterError
from base_placement.depth_fields import (  # noqa: F401 - incidence_angles, projector_shadow: public here too
    _neighbour_range,
    discontinuities,
    incidence_angles,
    projector_shadow,
    smooth_field,
)
from base_placement.depth_noise_stereo import ActiveStereoNoise


#: Names accepted by ``--depth-noise``.
DEPTH_NOISE_PROFILES = ("none", "structured-light", "structured-light-measured", "active-stereo")
#: What ``eval depth-noise`` measured on a Kinect v1's frames at 1-2 m (README): pixel-to-pixel
#: noise 0.65-0.75 of the default sigma, the whole residual about a plane 1.7-2.4 times it, most
#: of it a slow error correlated over tens of pixels.
#: Matched by ``tests/test_depth_calibration.py`` (the same measurement on a table rendered
#: through the profile): the axial sigma scaled by 0.6 and the lateral jitter lowered to 0.3 px
#: (independent jitter on a sloping table is pixel noise too), plus a slow error of 1.9 times the
#: default sigma on an 80 px grid.
MEASURED_PIXEL_SCALE = 0.6
MEASURED_LATERAL_PX = 0.3
MEASURED_BEND_RATIO = 1.9 / MEASURED_PIXEL_SCALE
MEASURED_BEND_PX = 80.0


@dataclass(frozen=True)
class DepthNoise:
    """Parameters of the structured-light sensor model (defaults: an Xtion / Kinect v1 class sensor).

    Attributes:
        sigma_base_m, sigma_quad_m, sigma_z0_m: axial noise ``base + quad (z - z0)^2`` (metres).
        sigma_angle_m: coefficient of Nguyen et al.'s incidence-angle term (metres * sqrt(m)).
        lateral_px: std of the lateral jitter, pixels.
        baseline_m: projector-camera baseline for the shadows (0 turns shadows off).
        edge_jump_m, edge_jump_rel: a 4-neighbour depth difference above
            ``max(edge_jump_m, edge_jump_rel * z)`` marks a discontinuity.
        edge_drop: fraction of discontinuity pixels lost; the others become flying pixels.
        grazing_start, grazing_end: incidence angles (radians) between which the return
            probability falls linearly from 1 to 0.
        dark_threshold, dark_drop: pixels whose RGB luminance (0..1) is below the threshold are
            lost with this probability.
        dropout: probability that any pixel is lost at random.
        min_range_m, max_range_m: working range; depth outside it reads 0.
        quantization_m: output resolution (1 mm: a 16UC1 image in millimetres).
        bend_ratio: sigma of the slow correlated error as a multiple of the axial sigma (0: none).
        bend_px: the correlated error's grid spacing (pixels).
    """

    sigma_base_m: float = 0.0012
    sigma_quad_m: float = 0.0019
    sigma_z0_m: float = 0.4
    sigma_angle_m: float = 0.0001
    lateral_px: float = 0.8
    baseline_m: float = 0.075
    edge_jump_m: float = 0.03
    edge_jump_rel: float = 0.03
    edge_drop: float = 0.7
    grazing_start: float = math.radians(78.0)
    grazing_end: float = math.radians(89.0)
    dark_threshold: float = 0.06
    dark_drop: float = 0.5
    dropout: float = 0.02
    min_range_m: float = 0.4
    max_range_m: float = 4.5
    quantization_m: float = 0.001
    bend_ratio: float = 0.0
    bend_px: float = 40.0

    def __post_init__(self) -> None:
        for name in ("sigma_base_m", "sigma_quad_m", "sigma_z0_m", "sigma_angle_m", "lateral_px",
                     "baseline_m", "edge_jump_m", "edge_jump_rel", "quantization_m", "min_range_m",
                     "bend_ratio"):
            validate.real(getattr(self, name), f"DepthNoise.{name}", minimum=0.0)
        for name in ("edge_drop", "dark_drop", "dropout", "dark_threshold"):
            validate.real(getattr(self, name), f"DepthNoise.{name}", minimum=0.0, maximum=1.0)
        validate.real(self.bend_px, "DepthNoise.bend_px", minimum=1.0)
        validate.real(self.grazing_start, "DepthNoise.grazing_start")
        validate.real(self.grazing_end, "DepthNoise.grazing_end")
        if not 0.0 < self.grazing_start < self.grazing_end <= math.pi / 2:
            raise InvalidParameterError(
                "DepthNoise needs 0 < grazing_start < grazing_end <= pi/2, got "
                f"{self.grazing_start!r}, {self.grazing_end!r}")
        if not validate.real(self.max_range_m, "DepthNoise.max_range_m") > self.min_range_m:
            raise InvalidParameterError(
                f"DepthNoise.max_range_m must exceed min_range_m, got {self.max_range_m!r}")

    @classmethod
    def profile(cls, name: str) -> DepthNoise | ActiveStereoNoise | None:
        """The model named by ``--depth-noise``: ``none`` (perfect depth), ``structured-light``
        (the defaults), ``structured-light-measured`` (the level and structure measured on a
        Kinect v1's frames: less pixel noise, a slow correlated error) or ``active-stereo`` (a
        RealSense D435 class sensor calibrated on real frames:
        :class:`~base_placement.depth_noise_stereo.ActiveStereoNoise`, same ``apply``)."""
        if name == "none":
            return None
        if name == "active-stereo":
            return ActiveStereoNoise()
        if name == "structured-light":
            return cls()
        if name == "structured-light-measured":
            base = cls()
            return cls(sigma_base_m=MEASURED_PIXEL_SCALE * base.sigma_base_m,
                       sigma_quad_m=MEASURED_PIXEL_SCALE * base.sigma_quad_m,
                       sigma_angle_m=MEASURED_PIXEL_SCALE * base.sigma_angle_m,
                       lateral_px=MEASURED_LATERAL_PX, bend_ratio=MEASURED_BEND_RATIO,
                       bend_px=MEASURED_BEND_PX)
        raise InvalidParameterError(
            f"--depth-noise must be one of {', '.join(DEPTH_NOISE_PROFILES)}, got {name!r}")

    def axial_sigma(self, z: np.ndarray, theta: np.ndarray | float = 0.0) -> np.ndarray:
        """Axial noise std (metres) at depth ``z`` (metres) and incidence angle ``theta`` (radians)."""
        z = np.asarray(z, dtype=np.float64)
        theta = np.minimum(np.asarray(theta, dtype=np.float64), self.grazing_end)
        angle = self.sigma_angle_m / np.sqrt(np.maximum(z, 1e-3)) * theta**2 / (math.pi / 2 - theta + 1e-3) ** 2
        return self.sigma_base_m + self.sigma_quad_m * (z - self.sigma_z0_m) ** 2 + angle

    def apply(self, depth: np.ndarray, intrinsics: CameraIntrinsics, rng: np.random.Generator,
              rgb: np.ndarray | None = None) -> np.ndarray:
        """A noisy copy (float32 metres, 0 = no return) of the exact ``depth`` (H, W).

        ``rgb`` (H, W, 3) uint8, if given, lets very dark surfaces lose returns.
        """
        z = np.asarray(depth, dtype=np.float64)
        if z.shape != (intrinsics.height, intrinsics.width):
            raise InvalidParameterError(
                f"depth is {z.shape[1]} x {z.shape[0]} but the camera is "
                f"{intrinsics.width} x {intrinsics.height}")
        valid = np.isfinite(z) & (z > 0)
        z = np.where(valid, z, 0.0)
        edge = discontinuities(z, valid, self.edge_jump_m, self.edge_jump_rel)
        # normals across a depth jump are meaningless: edges are handled as edges, not as grazing
        theta = np.where(edge, 0.0, incidence_angles(z, valid, intrinsics))
        shadow = projector_shadow(z, valid, intrinsics.fx * self.baseline_m)

        # lateral jitter: sample a rounded-Gaussian neighbour (clipped to the image)
        h, w = z.shape
        vv, uu = np.indices((h, w))
        if self.lateral_px > 0:
            du = np.rint(rng.normal(0.0, self.lateral_px, (h, w))).astype(np.intp)
            dv = np.rint(rng.normal(0.0, self.lateral_px, (h, w))).astype(np.intp)
            src_v, src_u = np.clip(vv + dv, 0, h - 1), np.clip(uu + du, 0, w - 1)
        else:
            src_v, src_u = vv, uu
        zj, vj, tj = z[src_v, src_u], valid[src_v, src_u], theta[src_v, src_u]
        ej, sj = edge[src_v, src_u], shadow[src_v, src_u]

        out = zj + rng.standard_normal((h, w)) * self.axial_sigma(zj, tj)
        if self.bend_ratio > 0:
            out = out + self.bend_ratio * self.axial_sigma(zj) * smooth_field((h, w), self.bend_px, rng)
        # flying pixels: discontinuity pixels that survive get a depth between the two surfaces
        lo, hi = _neighbour_range(z, valid)
        flying = ej & (rng.random((h, w)) >= self.edge_drop)
        mix = rng.random((h, w))
        out = np.where(flying, lo[src_v, src_u] + mix * (hi - lo)[src_v, src_u], out)

        keep = vj & ~sj & (~ej | flying)
        span = self.grazing_end - self.grazing_start
        p_return = np.clip((self.grazing_end - tj) / span, 0.0, 1.0)
        keep &= rng.random((h, w)) < p_return
        if rgb is not None:
            lum = np.asarray(rgb, dtype=np.float64)[..., :3] @ np.array([0.299, 0.587, 0.114]) / 255.0
            dark = lum[src_v, src_u] < self.dark_threshold
            keep &= ~(dark & (rng.random((h, w)) < self.dark_drop))
        keep &= rng.random((h, w)) >= self.dropout
        keep &= (out >= self.min_range_m) & (out <= self.max_range_m)
        if self.quantization_m > 0:
            out = np.rint(out / self.quantization_m) * self.quantization_m
        return np.where(keep, out, 0.0).astype(np.float32)
