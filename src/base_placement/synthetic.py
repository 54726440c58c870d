"""Synthetic scenes made of axis-aligned boxes: a dining room with a table, clutter and a chair.

Used by the benchmark, the bundled example and the tests: it yields a depth-camera point cloud
(every pixel of a 640 x 480 pinhole camera ray-cast against the boxes) and a laser-height
occupancy grid of the same scene, all in ``map`` (metres, z up). Pure NumPy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import (
    CameraIntrinsics,
    depth_to_points,
    look_at,
    pixel_rays,
)
from base_placement.core.grid import OccupancyGrid

TABLE_HEIGHT = 0.74


@dataclass(frozen=True)
class Box:
    """An axis-aligned box from corner ``lo`` to corner ``hi`` (map frame, metres)."""

    name: str
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]


@dataclass(frozen=True)
class SyntheticScene:
    """Boxes of a scene, the target object's centre and (width, height), and the camera."""

    boxes: tuple[Box, ...]
    object_position: tuple[float, float, float]
    object_size: tuple[float, float]
    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray
    room: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max (inner wall faces)


def _box(name: str, centre, size) -> Box:
    c, s = np.asarray(centre, float), np.asarray(size, float) / 2.0
    return Box(name, tuple(c - s), tuple(c + s))


def dining_scene(
    *, seed: int = 0, object_xy: tuple[float, float] = (0.2, -0.2), clutter: int = 6,
    chair: bool = True, width: int = 640, height: int = 480,
) -> SyntheticScene:
    """A 5 x 6 m room with the paper's 0.80 x 1.80 m table at the origin (long side along y),
    a 5 x 5 x 10 cm target box at ``object_xy`` on the table, ``clutter`` seeded boxes on the
    table, a chair by one long side and a head camera 2.2 m away looking at the table."""
    rng = np.random.default_rng(seed)
    top = TABLE_HEIGHT
    boxes = [
        Box("floor", (-2.6, -3.1, -0.05), (2.6, 3.1, 0.0)),
        Box("ceiling", (-2.6, -3.1, 2.5), (2.6, 3.1, 2.55)),
        Box("wall_w", (-2.6, -3.1, 0.0), (-2.5, 3.1, 2.5)),
        Box("wall_e", (2.5, -3.1, 0.0), (2.6, 3.1, 2.5)),
        Box("wall_s", (-2.6, -3.1, 0.0), (2.6, -3.0, 2.5)),
        Box("wall_n", (-2.6, 3.0, 0.0), (2.6, 3.1, 2.5)),
        Box("table_top", (-0.4, -0.9, top - 0.03), (0.4, 0.9, top)),
    ]
    for i, (sx, sy) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
        boxes.append(_box(f"table_leg_{i}", (sx * 0.325, sy * 0.825, (top - 0.03) / 2), (0.05, 0.05, top - 0.03)))
    ox, oy = object_xy
    boxes.append(_box("object", (ox, oy, top + 0.05), (0.05, 0.05, 0.10)))
    placed = 0
    while placed < clutter:
        cx, cy = rng.uniform(-0.33, 0.33), rng.uniform(-0.8, 0.8)
        if np.hypot(cx - ox, cy - oy) < 0.15:
            continue
        w, d, h = rng.uniform(0.04, 0.12), rng.uniform(0.04, 0.12), rng.uniform(0.05, 0.25)
        boxes.append(_box(f"clutter_{placed}", (cx, cy, top + h / 2), (w, d, h)))
        placed += 1
    if chair:
        cx, cy = 0.75, 0.3
        boxes.append(_box("chair_seat", (cx, cy, 0.45), (0.42, 0.42, 0.04)))
        boxes.append(_box("chair_back", (cx + 0.19, cy, 0.7), (0.04, 0.42, 0.5)))
        for i, (sx, sy) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
            boxes.append(_box(f"chair_leg_{i}", (cx + sx * 0.18, cy + sy * 0.18, 0.215), (0.04, 0.04, 0.43)))
    intr = CameraIntrinsics.from_fovy(width, height, np.deg2rad(45.0))
    T = look_at((0.1, -2.2, 1.1), (0.0, -0.3, top))
    return SyntheticScene(tuple(boxes), (ox, oy, top + 0.05), (0.05, 0.10), intr, T,
                          (-2.5, 2.5, -3.0, 3.0))


def raycast_depth(scene: SyntheticScene) -> np.ndarray:
    """Depth image (height, width), metres along the optical axis; 0 where no box is hit."""
    dirs, axis = pixel_rays(scene.intrinsics, scene.T_map_camera)
    eye = scene.T_map_camera[:3, 3]
    t = np.full(len(dirs), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        for box in scene.boxes:  # a loop over boxes (a few dozen), vectorised over rays
            t0 = (np.asarray(box.lo) - eye) * inv
            t1 = (np.asarray(box.hi) - eye) * inv
            t_near = np.nanmax(np.minimum(t0, t1), axis=1)
            t_far = np.nanmin(np.maximum(t0, t1), axis=1)
            hit = (t_far >= t_near) & (t_near > 1e-6) & (t_near < t)
            t[hit] = t_near[hit]
    depth = np.where(np.isfinite(t), t * axis, 0.0)
    return depth.reshape(scene.intrinsics.height, scene.intrinsics.width)


def scene_cloud(scene: SyntheticScene) -> np.ndarray:
    """The camera's point cloud (N, 3) in ``map``, one point per pixel that hits a box."""
    points, _ = depth_to_points(raycast_depth(scene), scene.intrinsics, scene.T_map_camera)
    return points


def scene_grid(scene: SyntheticScene, resolution: float = 0.05, laser_height: float = 0.25,
               margin: float = 0.3) -> OccupancyGrid:
    """A laser-height occupancy grid: a cell is occupied (100) if its centre, at
    ``laser_height``, lies inside a box; cells outside the room's walls are unknown (-1)."""
    x_min, x_max, y_min, y_max = scene.room
    origin = (x_min - margin, y_min - margin)
    w = int(np.ceil((x_max - x_min + 2 * margin) / resolution))
    h = int(np.ceil((y_max - y_min + 2 * margin) / resolution))
    grid = OccupancyGrid(np.zeros((h, w), np.int8), resolution, origin)
    rows, cols = np.indices((h, w))
    c = grid.cell_to_world(np.stack([rows, cols], axis=-1))
    data = np.zeros((h, w), np.int8)
    for b in scene.boxes:
        if b.lo[2] <= laser_height <= b.hi[2]:
            inside = (c[..., 0] >= b.lo[0]) & (c[..., 0] <= b.hi[0]) & (c[..., 1] >= b.lo[1]) & (c[..., 1] <= b.hi[1])
            data[inside] = 100
    outside = (c[..., 0] < x_min - 0.1) | (c[..., 0] > x_max + 0.1) | (c[..., 1] < y_min - 0.1) | (c[..., 1] > y_max + 0.1)
    data[outside] = -1
    return OccupancyGrid(data, resolution, origin)
