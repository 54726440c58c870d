"""Occupancy grids of the simulated world, made the way a 2D laser map would be.

A planar laser at ``laser_height`` (metres above the floor) sees whatever geometry crosses that
horizontal plane: walls, table legs, chair legs, objects standing on the floor; not the table top
or the objects on it. Each grid cell is supersampled (points about 1 cm apart) on the plane and
every point is tested against the real geometry of every world geom (boxes, cylinders, spheres,
capsules, ellipsoids, at their poses in the MuJoCo model): a cell is occupied (100) when any
sample falls inside a geom, free (0) when none does and its centre is inside the room, and
unknown (-1) beyond the walls' outer faces (where a laser inside the room cannot see).

Planes, meshes and height fields are not mapped (the scene has none above the floor); the
robot's own geoms never are. :func:`overhead_grid` maps a height band instead of a
plane (what a 3D obstacle layer would add: the table top, chair seats), which navigation uses as
a cost. Frames: ``map`` (== MuJoCo world), metres.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from base_placement.core.errors import InvalidParameterError
from base_placement.core.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from base_placement.sim.scene import Scene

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


def _cross_section(model: mujoco.MjModel, data: mujoco.MjData, geom_ids: np.ndarray,
                   xs: np.ndarray, ys: np.ndarray, z_range: tuple[float, float]) -> np.ndarray:
    """Boolean (len(ys), len(xs)) mask of sample points (x, y) covered by a geom somewhere in the
    height band ``z_range``.

    Each geom reaching into the band is cut by the horizontal plane at its own centre height
    clamped to the band; for upright boxes and cylinders (all the furniture here) that cut is
    the geom's exact footprint within the band. With ``z_range = (z, z)`` this is the exact
    cross-section at height z.
    """
    z_lo, z_hi = z_range
    hit = np.zeros((len(ys), len(xs)), dtype=bool)
    for g in geom_ids:  # a loop over geoms; each test is vectorised over the sample points
        centre = data.geom_xpos[g]
        rbound = float(model.geom_rbound[g])
        if centre[2] + rbound < z_lo or centre[2] - rbound > z_hi:
            continue
        z = float(np.clip(centre[2], z_lo, z_hi))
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


def room_grid_geometry(room_half: tuple[float, float], resolution: float, margin: float = 0.1
                       ) -> tuple[tuple[float, float], int, int]:
    """``(origin, width, height)`` of a grid centred on the room covering it plus ``margin`` m."""
    nx = int(math.ceil(2.0 * (room_half[0] + margin) / resolution - 1e-9))
    ny = int(math.ceil(2.0 * (room_half[1] + margin) / resolution - 1e-9))
    return (-0.5 * nx * resolution, -0.5 * ny * resolution), nx, ny


def occupancy_from_model(
    model: mujoco.MjModel, data: mujoco.MjData, room_half: tuple[float, float], *,
    exclude_geoms: np.ndarray | None = None, resolution: float = 0.05,
    z_range: tuple[float, float] = (0.25, 0.25), margin: float = 0.1,
    samples_per_metre: float = 100.0, like: OccupancyGrid | None = None,
) -> OccupancyGrid:
    """Occupancy grid of a compiled model at its current state (see the module docstring).

    Cells are occupied where geometry crosses the height band ``z_range`` (a single laser
    height when both ends are equal; see :func:`_cross_section`). ``room_half`` is the room's
    half extent (x, y) including the walls; the grid covers it plus ``margin`` metres on every
    side (or has exactly the geometry of ``like``), cells outside the room are unknown.
    ``data`` must hold current kinematics.
    """
    if like is not None:
        origin, nx, ny, resolution = like.origin, like.width, like.height, like.resolution
    else:
        origin, nx, ny = room_grid_geometry(room_half, resolution, margin)
    k = max(2, int(math.ceil(resolution * samples_per_metre)))
    # Sample points at the centres of a k x k sub-grid of every cell.
    sub = (np.arange(k) + 0.5) / k * resolution
    xs = (origin[0] + np.arange(nx)[:, None] * resolution + sub[None, :]).ravel()
    ys = (origin[1] + np.arange(ny)[:, None] * resolution + sub[None, :]).ravel()
    exclude = np.asarray([] if exclude_geoms is None else exclude_geoms, dtype=int)
    hit = _cross_section(model, data, _geoms_to_map(model, data, exclude), xs, ys, z_range)
    occupied = hit.reshape(ny, k, nx, k).any(axis=(1, 3))
    cx = origin[0] + (np.arange(nx) + 0.5) * resolution
    cy = origin[1] + (np.arange(ny) + 0.5) * resolution
    inside = (np.abs(cy)[:, None] < room_half[1]) & (np.abs(cx)[None, :] < room_half[0])
    grid = np.where(occupied, OCCUPIED, np.where(inside, FREE, UNKNOWN)).astype(np.int8)
    return OccupancyGrid(grid, resolution, origin)


def _model_of(world_or_scene):
    """(model, data, scene, robot geoms to exclude) for a World (current state) or a Scene."""
    from base_placement.sim.world import World, compile_scene

    if isinstance(world_or_scene, World):
        mujoco.mj_kinematics(world_or_scene.model, world_or_scene.data)
        return world_or_scene.model, world_or_scene.data, world_or_scene.scene, world_or_scene.robot_geom_ids
    if isinstance(world_or_scene, Scene):
        model, data = compile_scene(world_or_scene)
        return model, data, world_or_scene, None
    raise InvalidParameterError(f"expected a World or a Scene, got {type(world_or_scene).__name__}")


def _check_resolution(resolution: float) -> None:
    if not (math.isfinite(resolution) and 0.005 <= resolution <= 0.5):
        raise InvalidParameterError(f"resolution must be in 0.005..0.5 m, got {resolution!r}")


def occupancy_grid(world_or_scene, resolution: float = 0.05, laser_height: float = 0.25) -> OccupancyGrid:
    """A 2D laser-style occupancy grid of a :class:`~base_placement.sim.world.World` or a :class:`Scene`.

    Geometry crossing the plane ``laser_height`` metres above the floor is occupied (walls,
    table and chair legs; not the table top or what stands on it). For a World the current
    physics state is mapped (objects where they are now; robot geoms excluded); for a Scene the
    scene alone is compiled (no robot). Occupied 100, free 0, unknown (beyond the walls) -1;
    ``resolution`` metres per cell; the grid is centred on the room, map frame.
    """
    _check_resolution(resolution)
    if not (math.isfinite(laser_height) and laser_height > 0.0):
        raise InvalidParameterError(f"laser_height must be a positive height in metres, got {laser_height!r}")
    model, data, scene, exclude = _model_of(world_or_scene)
    return occupancy_from_model(model, data, scene.room.outer_half, exclude_geoms=exclude,
                                resolution=resolution, z_range=(laser_height, laser_height))


def overhead_grid(world_or_scene, resolution: float = 0.05,
                  z_range: tuple[float, float] = (0.30, 1.50), like: OccupancyGrid | None = None
                  ) -> OccupancyGrid:
    """Obstacles *above* the laser plane, as a robot's 3D (RGB-D) obstacle layer would see them:
    cells covered by geometry anywhere in the height band ``z_range`` (metres), e.g. the table
    top, chair seats and backs. Same grid geometry and values as :func:`occupancy_grid`, or
    exactly the geometry (origin, size, resolution) of ``like``.

    Navigation uses it as a cost (the base, 0.25 m tall, may reach under a table top at the
    goal, but should not drive under it on the way), not as a hard obstacle.
    """
    _check_resolution(resolution)
    lo, hi = float(z_range[0]), float(z_range[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
        raise InvalidParameterError(f"z_range must be (low, high) heights in metres, got {z_range!r}")
    model, data, scene, exclude = _model_of(world_or_scene)
    return occupancy_from_model(model, data, scene.room.outer_half, exclude_geoms=exclude,
                                resolution=resolution, z_range=(lo, hi), like=like)
