"""How much of a box a depth image sees (:func:`box_occlusion`): which of the pixels whose rays
meet the box show something nearer (the box hidden behind it), which show the box or what lies
beyond, and which measured nothing.

A target that something in front of it hides in part is measured from its visible part alone:
its centre, height and footprint are off by as much as is hidden. The pipeline's second look
(:mod:`base_placement.second_look`) goes to see such a target better when more than a share of
it is hidden. The box is upright (axes along ``map``'s z and turned ``yaw`` about it), given by
its centre and size; the rays are the depth image's pixels' (pinhole, the optical frame x
right, y down, z forward, depth along z). Pure NumPy; map frame, metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidInputError

#: A pixel is hidden when its depth is nearer than where its ray meets the box by more than this
#: (m): the sensor's noise at a metre or two and the box's own slack.
HIDDEN_MARGIN = 0.03


@dataclass(frozen=True)
class BoxOcclusion:
    """The pixels whose rays meet the box (``silhouette``), and of those how many showed
    something nearer than the box by more than the margin (``hidden``) and how many measured
    nothing (``unknown``: 0 or NaN depth)."""

    silhouette: int
    hidden: int
    unknown: int

    @property
    def hidden_share(self) -> float:
        """The share of the silhouette's measured pixels that show something in front of the
        box (0 when the box is out of view or nothing was measured over it)."""
        measured = self.silhouette - self.unknown
        return self.hidden / measured if measured > 0 else 0.0


def box_occlusion(depth: np.ndarray, intrinsics: CameraIntrinsics, T_map_camera: np.ndarray,
                  centre: np.ndarray, size: tuple[float, float, float], yaw: float = 0.0,
                  margin: float = HIDDEN_MARGIN) -> BoxOcclusion:
    """:class:`BoxOcclusion` of the upright box at ``centre`` (3,, map) of ``size`` (its
    extents along its own x, y and z, m) turned ``yaw`` (rad) about ``map``'s z, in the
    ``depth`` image (H, W, m along the optical axis) of the camera at ``T_map_camera`` (4x4,
    optical frame -> map). Only the pixels within the box's projected corners are cast."""
    depth = np.asarray(depth, dtype=float)
    k = intrinsics
    if depth.shape != (k.height, k.width):
        raise InvalidInputError(f"depth image is {depth.shape}, the intrinsics say {(k.height, k.width)}")
    half = np.asarray(size, dtype=float).reshape(3) / 2.0
    centre = np.asarray(centre, dtype=float).reshape(3)
    if not (np.all(np.isfinite(half)) and np.all(half > 0) and np.all(np.isfinite(centre))):
        raise InvalidInputError(f"the box needs a finite centre and positive size, got {centre}, {size}")
    c, s = np.cos(yaw), np.sin(yaw)
    R_map_box = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.asarray(T_map_camera, dtype=float)
    R_box_cam = R_map_box.T @ T[:3, :3]                 # optical-frame directions into the box frame
    origin = R_map_box.T @ (T[:3, 3] - centre)          # the camera in the box frame
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    corners = (signs * half) @ R_map_box.T + centre      # (8, 3) map
    inv = np.linalg.inv(T)
    cam = corners @ inv[:3, :3].T + inv[:3, 3]
    if np.all(np.abs(origin) <= half):                   # the camera inside the box: all of it
        return BoxOcclusion(0, 0, 0)
    front = cam[:, 2] > 1e-6
    if not front.any():
        return BoxOcclusion(0, 0, 0)
    # a corner behind the camera: the box may fill any part of the view
    if front.all():
        u = k.fx * cam[:, 0] / cam[:, 2] + k.cx
        v = k.fy * cam[:, 1] / cam[:, 2] + k.cy
        u0, u1 = int(max(np.floor(u.min()), 0)), int(min(np.ceil(u.max()), k.width - 1))
        v0, v1 = int(max(np.floor(v.min()), 0)), int(min(np.ceil(v.max()), k.height - 1))
    else:
        u0, u1, v0, v1 = 0, k.width - 1, 0, k.height - 1
    if u0 > u1 or v0 > v1:
        return BoxOcclusion(0, 0, 0)
    uu, vv = np.meshgrid(np.arange(u0, u1 + 1), np.arange(v0, v1 + 1))
    rays = np.stack([(uu - k.cx) / k.fx, (vv - k.cy) / k.fy, np.ones(uu.shape)], axis=-1).reshape(-1, 3)
    d = rays @ R_box_cam.T                               # per unit of optical depth, in the box frame
    with np.errstate(divide="ignore", invalid="ignore"):  # a ray along a face: +-inf, or 0/0 on it
        t0 = (-half - origin) / d
        t1 = (half - origin) / d
    near = np.fmin(t0, t1).max(axis=1)                   # the slabs' entries and exits (slab test)
    far = np.fmax(t0, t1).min(axis=1)
    hit = (near <= far) & (far > 0.0)
    if not hit.any():
        return BoxOcclusion(0, 0, 0)
    measured = depth[vv.reshape(-1)[hit], uu.reshape(-1)[hit]]
    known = np.isfinite(measured) & (measured > 0.0)
    entry = np.maximum(near[hit], 0.0)                   # optical depth where the ray enters the box
    hidden = known & (measured < entry - margin)
    return BoxOcclusion(int(hit.sum()), int(hidden.sum()), int((~known).sum()))
