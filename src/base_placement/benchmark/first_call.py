"""The first plan of a fresh process, against the warm ones that follow it (run as a module).

``python -m base_placement.benchmark.first_call SCENE.npz STRATEGY [ROBOT]`` loads a scene
written by :func:`save_scene` (cloud, map, object), imports the planner, loads the robot's
profile and reach model (if a robot is named; else the planner's defaults, whose model the first
plan loads), plans once and then ``WARM_RUNS`` more times, and prints one JSON line: ``import_s``
(the planner's import), ``setup_s`` (the robot's profile and model), ``first_s`` (the first
plan) and ``warm_s`` (the median of the others), seconds. The parent
(:func:`measure`) runs it in a new interpreter, so nothing is cached yet but what the import
itself sets up.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

#: Warm plans after the first one; their median is the warm figure.
WARM_RUNS = 5


def save_scene(path: Path, cloud: np.ndarray, grid, object_position, object_size) -> None:
    """Write what the child needs to plan: the cloud (N, 3), the map and the object (map frame)."""
    np.savez(path, cloud=np.asarray(cloud, float), data=grid.data, resolution=grid.resolution,
             origin=np.asarray(grid.origin, float), origin_yaw=grid.origin_yaw,
             threshold=grid.occupied_threshold, object_position=np.asarray(object_position, float),
             object_size=np.asarray(object_size, float))


def measure(scene: Path, strategy: str, robot: str | None = None, timeout: float = 300.0) -> dict:
    """Run the child on ``scene`` (a :func:`save_scene` file) in a fresh interpreter and return
    its figures (see the module)."""
    argv = [sys.executable, "-m", __name__, str(scene), strategy] + ([robot] if robot else [])
    src = str(Path(__file__).resolve().parents[2])  # the package's own tree first
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"first-call benchmark failed: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _child(scene: str, strategy: str, robot: str | None) -> dict:
    t0 = time.perf_counter()
    from base_placement.core.grid import OccupancyGrid
    from base_placement.core.params import PlannerParams
    from base_placement.core.planner import plan_placements

    if robot:
        import base_placement.robots  # noqa: F401 - imported with the planner, as a process would

    import_s = time.perf_counter() - t0
    with np.load(scene) as z:
        grid = OccupancyGrid(z["data"], float(z["resolution"]), tuple(z["origin"]), int(z["threshold"]),
                             origin_yaw=float(z["origin_yaw"]))
        cloud, pos, size = z["cloud"], z["object_position"], tuple(z["object_size"])
    t0 = time.perf_counter()
    reach_map = None  # the planner's default model (loaded in the first plan), or the robot's:
    if robot:         # its profile and model loaded here, as a node or a command does at start
        from base_placement.robots import load_reach_model, load_robot

        profile = load_robot(robot)
        params = profile.planner_params(strategy=strategy)
        reach_map = load_reach_model(profile) if strategy == "reach" else None
    else:
        params = PlannerParams(strategy=strategy)
    model_s = time.perf_counter() - t0
    kwargs = dict(object_position=pos, object_size=size, cloud=cloud, grid=grid, params=params,
                  reach_map=reach_map)
    times = []
    for _ in range(1 + WARM_RUNS):
        t = time.perf_counter()
        plan_placements(**kwargs)
        times.append(time.perf_counter() - t)
    return {"import_s": import_s, "setup_s": model_s, "first_s": times[0], "warm_s": float(np.median(times[1:]))}


if __name__ == "__main__":
    print(json.dumps(_child(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)))
