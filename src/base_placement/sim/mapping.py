"""Occupancy grids of the simulated world, made the way a 2D laser map would be.

A planar laser at ``laser_height`` (metres above the floor) sees whatever geometry crosses that
horizontal plane: walls, table legs, chair legs, objects standing on the floor; not the table top
or the objects on it. Each grid cell is supersampled (points about 1 cm apart) on the plane and
every point is tested against the real geometry of every world geom (boxes, cylinders, spheres,
capsules, ellipsoids, at their poses in the MuJoCo model): a cell is occupied (100) when any
sample falls inside a geom, free (0) when none does and its centre is inside the room, and
unknown (-1) beyond the walls' outer faces (where a laser inside the room cannot see).

The robot's own geoms are never mapped. Frames: ``map`` (== MuJoCo world), metres.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from base_placement.core.errors import InvalidParameterError  # noqa: E402
from base_placement.core.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid  # noqa: E402
from base_placement.sim.scene import Scene  # noqa: E402

_SOLID = {
    int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_CYLINDER),
    int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CAPSULE),
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID),
}


def _inside(geom_type: int, size: np.ndarray, local: np.ndarray) -> np.ndarray:
    """True for points (N, 3) in a geom's own frame that lie inside (or on) the primitive."""
    x, y, z = local[:, 0], local[:, 1], local[:, 2]
    if geom_type == mujoco.mjtGeom.mjGEOM_BOX:
        return (np.abs(x) <= size[0]) & (np.abs(y) <= size[1]) & (np.abs(z) <= size[2])
    if geom_type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return (x * x + y * y <= size[0] ** 2) & (np.abs(z) <= size[1])
    if geom_type == mujoco.mjtGeom.mjGEOM_SPHERE:
        return x * x + y * y + z * z <= size[0] ** 2
    if geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE:
        zc = np.clip(z, -size[1], size[1])
        return x * x + y * y + (z - zc) ** 2 <= size[0] ** 2
    return (x / size[0]) ** 2 + (y / size[1]) ** 2 + (z / size[2]) ** 2 <= 1.0  # ellipsoid


def _geoms_to_map(model: mujoco.MjModel, data: mujoco.MjData, exclude: np.ndarray) -> np.ndarray:
    """Ids of solid geoms to map: visible-or-colliding primitives, minus ``exclude`` (robot)."""
    ids = np.arange(model.ngeom)
    solid = np.isin(model.geom_type, list(_SOLID))
    collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    keep = solid & collides & ~np.isin(ids, exclude)
    return ids[keep]


def _cut_at_height(model: mujoco.MjModel, data: mujoco.MjData, geom_ids: np.ndarray,
                   xs: np.ndarray, ys: np.ndarray, z: float) -> np.ndarray:
    """Boolean (len(ys), len(xs)) mask of sample points on the plane z that lie inside any geom."""
    hit = np.zeros((len(ys), len(xs)), dtype=bool)
    for g in geom_ids:  # a loop over geoms; each test is vectorised over the sample points
        centre = data.geom_xpos[g]
        rbound = float(model.geom_rbound[g])
        if abs(centre[2] - z) > rbound:
            continue
        ix = np.nonzero(np.abs(xs - centre[0]) <= rbound)[0]
        iy = np.nonzero(np.abs(ys - centre[1]) <= rbound)[0]
        if len(ix) == 0 or len(iy) == 0:
            continue
        gx, gy = np.meshgrid(xs[ix], ys[iy])
        pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)], axis=1)
        R = data.geom_xmat[g].reshape(3, 3)
        local = (pts - centre) @ R  # R^T (p - c), row-vector form
        inside = _inside(int(model.geom_type[g]), model.geom_size[g], local).reshape(gx.shape)
        hit[np.ix_(iy, ix)] |= inside
    return hit


def occupancy_from_model(
    model: mujoco.MjModel, data: mujoco.MjData, room_half: tuple[float, float], *,
    exclude_geoms: np.ndarray | None = None, resolution: float = 0.05,
    laser_height: float = 0.25, margin: float = 0.1, samples_per_metre: float = 100.0,
) -> OccupancyGrid:
    """Occupancy grid of a compiled model at its current state (see the module docstring).

    ``room_half`` is the room's half extent (x, y) including the walls; the grid covers it plus
    ``margin`` metres on every side, cells outside it are unknown. ``data`` must be forwarded.
    """
    nx = int(math.ceil(2.0 * (room_half[0] + margin) / resolution - 1e-9))
    ny = int(math.ceil(2.0 * (room_half[1] + margin) / resolution - 1e-9))
    origin = (-0.5 * nx * resolution, -0.5 * ny * resolution)
    k = max(2, int(math.ceil(resolution * samples_per_metre)))
    # Sample points at the centres of a k x k sub-grid of every cell.
    sub = (np.arange(k) + 0.5) / k * resolution
    xs = (origin[0] + np.arange(nx)[:, None] * resolution + sub[None, :]).ravel()
    ys = (origin[1] + np.arange(ny)[:, None] * resolution + sub[None, :]).ravel()
    exclude = np.asarray([] if exclude_geoms is None else exclude_geoms, dtype=int)
    hit = _cut_at_height(model, data, _geoms_to_map(model, data, exclude), xs, ys, laser_height)
    occupied = hit.reshape(ny, k, nx, k).any(axis=(1, 3))
    cx = origin[0] + (np.arange(nx) + 0.5) * resolution
    cy = origin[1] + (np.arange(ny) + 0.5) * resolution
    inside = (np.abs(cy)[:, None] < room_half[1]) & (np.abs(cx)[None, :] < room_half[0])
    grid = np.where(occupied, OCCUPIED, np.where(inside, FREE, UNKNOWN)).astype(np.int8)
    return OccupancyGrid(grid, resolution, origin)


def occupancy_grid(world_or_scene, resolution: float = 0.05, laser_height: float = 0.25) -> OccupancyGrid:
    """A 2D laser-style occupancy grid of a :class:`~base_placement.sim.world.World` or a :class:`Scene`.

    For a World the current physics state is mapped (objects where they are now; robot geoms
    excluded). For a Scene the scene alone is compiled (no robot) and mapped as described.
    Occupied 100, free 0, unknown (outside the room) -1; ``resolution`` metres per cell; the grid
    is centred on the room (origin = its lower-left corner, map frame).
    """
    if not (math.isfinite(resolution) and 0.005 <= resolution <= 0.5):
        raise InvalidParameterError(f"resolution must be in 0.005..0.5 m, got {resolution!r}")
    if not (math.isfinite(laser_height) and laser_height > 0.0):
        raise InvalidParameterError(f"laser_height must be a positive height in metres, got {laser_height!r}")
    from base_placement.sim.world import World, compile_scene

    if isinstance(world_or_scene, World):
        model, data, scene = world_or_scene.model, world_or_scene.data, world_or_scene.scene
        mujoco.mj_kinematics(model, data)
        exclude = world_or_scene.robot_geom_ids
    elif isinstance(world_or_scene, Scene):
        scene = world_or_scene
        model, data = compile_scene(scene)
        exclude = None
    else:
        raise InvalidParameterError(
            f"occupancy_grid needs a World or a Scene, got {type(world_or_scene).__name__}")
    return occupancy_from_model(model, data, scene.room.outer_half, exclude_geoms=exclude,
                                resolution=resolution, laser_height=laser_height)
