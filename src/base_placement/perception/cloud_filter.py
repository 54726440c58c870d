"""Cleaning a sensor cloud before planning: flying pixels and isolated returns out.

Depth sensors put *flying pixels* at depth discontinuities: depths between the foreground and the
background, scattered along the viewing rays, which land exactly where a robot would stand beside a
table. They are sparse in 3D, while real surfaces, however noisy, are dense; Open3D's radius
outlier removal separates the two. Points are (N, 3) float arrays in ``map`` (metres).
"""

from __future__ import annotations

import numpy as np

from base_placement.core.cloud import as_cloud
from base_placement.core.errors import InvalidParameterError


def remove_sparse_points(points: np.ndarray, *, radius: float = 0.03, min_neighbours: int = 6,
                         centre: np.ndarray | None = None, keep_within: float | None = None
                         ) -> tuple[np.ndarray, int]:
    """Drop points with fewer than ``min_neighbours`` others within ``radius`` metres.

    With ``centre`` (x, y[, z]) and ``keep_within`` (metres), only points within that horizontal
    distance of the centre are kept and filtered (the rest cannot matter to the caller, e.g. the
    planner's regions around an object): the filter then costs what that neighbourhood costs.
    Returns ``(kept points, number removed by the density test)``; non-finite rows are dropped
    and not counted as removed.
    """
    import open3d as o3d

    if not (np.isfinite(radius) and radius > 0):
        raise InvalidParameterError(f"radius must be a positive distance in metres, got {radius!r}")
    if int(min_neighbours) != min_neighbours or min_neighbours < 0:
        raise InvalidParameterError(f"min_neighbours must be a non-negative integer, got {min_neighbours!r}")
    pts = as_cloud(points)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if centre is not None and keep_within is not None:
        c = np.asarray(centre, dtype=np.float64).reshape(-1)[:2]
        d = pts[:, :2] - c
        pts = pts[d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= keep_within * keep_within]
    if len(pts) == 0 or min_neighbours == 0:
        return pts, 0
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    # Open3D counts the point itself among its neighbours
    _, kept = cloud.remove_radius_outlier(nb_points=int(min_neighbours) + 1, radius=float(radius))
    kept = np.asarray(kept, dtype=np.int64)
    return pts[kept], int(len(pts) - len(kept))
