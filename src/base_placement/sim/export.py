"""``base-placement sim export``: what a real robot would hand the planner, written to files.

``map.yaml`` + ``map.pgm`` (map_server), ``rgb.png``, ``depth.png`` (16-bit millimetres),
``camera.json`` (``width``, ``height``, ``fx``, ``fy``, ``cx``, ``cy``, ``T_map_camera`` as a 4x4
row-major list, optical frame), ``cloud.ply`` (map frame) and ``truth.json`` (object pose, size
and cell, the robot's start pose), so that ``base-placement plan`` can run on them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

EXPORT_FILES = ("map.yaml", "map.pgm", "rgb.png", "depth.png", "camera.json", "cloud.ply", "truth.json")


def export_scene(out: str | Path, *, cell: tuple[int, int] = (1, 0), seed: int = 0,
                 depth_noise: str = "structured-light") -> dict:
    """Build the scene, map it, capture from the head camera and write :data:`EXPORT_FILES`.

    The frame goes through the ``depth_noise`` sensor model (seeded as the demo's first capture
    with the same seed), so ``depth.png`` and ``cloud.ply`` are what a real head camera would give.

    Returns the ``truth.json`` document plus ``files`` (paths written) and ``dropped`` (invalid
    depth pixels left out of the cloud).
    """
    from base_placement.io.cloudfile import save_cloud
    from base_placement.io.images import save_depth_mm, save_rgb
    from base_placement.io.mapfile import save_map
    from base_placement.depth_noise import DepthNoise
    from base_placement.sim import camera as sim_camera
    from base_placement.sim.mapping import occupancy_grid
    from base_placement.sim.scene import default_scene, start_pose
    from base_placement.sim.robot import CAPTURE_STREAM
    from base_placement.sim.world import build_world

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scene = default_scene(cell=cell, seed=seed)
    start = start_pose(seed, scene)
    world = build_world(scene, robot_start=start, seed=seed)
    grid = occupancy_grid(world)
    cx, cy = scene.table.centre
    sim_camera.look_at(world, np.array([cx, cy, scene.table.height]))
    frame = sim_camera.capture(world, noise=DepthNoise.profile(depth_noise),
                               rng=np.random.default_rng([seed, CAPTURE_STREAM, 0]))
    cloud, dropped = frame.point_cloud()

    save_map(grid, out / "map.yaml")
    save_rgb(frame.rgb, out / "rgb.png")
    save_depth_mm(frame.depth, out / "depth.png")
    camera = {**frame.intrinsics.as_dict(), "frame": "optical (x right, y down, z forward)",
              "T_map_camera": np.asarray(frame.T_map_camera).tolist()}
    (out / "camera.json").write_text(json.dumps(camera, indent=2))
    save_cloud(cloud, out / "cloud.ply")
    position = world.object_position(scene.target.name)
    size = scene.target.size
    truth = {
        "object": {"name": scene.target.name, "kind": scene.target.kind,
                   "position": [float(v) for v in position],
                   "size": {"width": float(size[0]), "depth": float(size[1]), "height": float(size[2])}},
        "cell": list(cell), "seed": seed, "robot_start": start.as_dict(),
        "depth_noise": depth_noise,
        "frame": "map", "units": "metres",
    }
    (out / "truth.json").write_text(json.dumps(truth, indent=2))
    return {**truth, "files": [str(out / f) for f in EXPORT_FILES], "dropped": int(dropped)}
