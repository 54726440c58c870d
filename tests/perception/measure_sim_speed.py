"""Measure how fast ``detect_objects`` is on the simulator's frames (not a test).

Run: ``.venv/bin/python tests/perception/measure_sim_speed.py [RUNS] [DEPTH_MODEL...]`` from the
repository (default 5 runs; models ``structured-light`` and ``active-stereo``). The frames are
those of ``base-placement eval perception`` (12 cells x 3 target kinds x clutter 0 and 4, seeded
as it seeds them). Per frame the figure is the CPU time of the fastest of RUNS calls after a
warm-up (one process: what the detection costs, not the queue for a shared machine's cores);
printed are the median and the maximum over the frames, with one pass over the frame's pixels
(``depth_to_points``) measured the same way as the reference.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np


def _frames(depth_noise: str):
    from base_placement.core.camera import PinholeCamera
    from base_placement.depth_noise import DepthNoise
    from base_placement.sim import camera as sim_camera
    from base_placement.sim.perception_eval import KINDS
    from base_placement.sim.scene import CELLS, default_scene, start_pose
    from base_placement.sim.world import build_world

    combos = [(c, k, n) for c in CELLS for k in KINDS for n in (0, 4)]
    for seed, (cell, kind, clutter) in enumerate(combos):
        scene = default_scene(cell=cell, object_kind=kind, clutter=clutter, seed=seed, jitter=0.03)
        world = build_world(scene, robot_start=start_pose(seed, scene), seed=seed)
        sim_camera.look_at(world, np.array([*scene.table.centre, scene.table.height]))
        frame = sim_camera.capture(world, noise=DepthNoise.profile(depth_noise), rng=np.random.default_rng([seed, 7]))
        yield frame.depth, PinholeCamera(frame.intrinsics, frame.T_map_camera)


def _fastest(fn, runs: int) -> float:
    fn()
    best = np.inf
    for _ in range(runs):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return best


def main() -> None:
    from base_placement.core.camera import depth_to_points
    from base_placement.perception import detect_objects

    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    for model in sys.argv[2:] or ["structured-light", "active-stereo"]:
        det, ref = [], []
        for depth, camera in _frames(model):
            clean = np.where(np.isfinite(depth) & (depth > 0), depth, 0.0)
            ref.append(_fastest(lambda: depth_to_points(clean, camera.intrinsics, camera.T_map_camera), runs))
            det.append(_fastest(lambda: detect_objects(None, depth, camera), runs))
        print(f"{model}: {len(det)} frames; detect_objects CPU median {statistics.median(det) * 1e3:.1f} ms, "
              f"max {max(det) * 1e3:.1f} ms; depth_to_points (reference) median {statistics.median(ref) * 1e3:.1f} ms "
              f"({statistics.median(det) / statistics.median(ref):.1f}x); target 100 ms")


if __name__ == "__main__":
    main()
