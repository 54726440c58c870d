"""Measure how fast detection is (not a test): ``detect_objects`` in process, and the whole
``base-placement detect --json`` command, start-up included.

Run: ``.venv/bin/python tests/perception/measure_speed.py [RUNS] [FRAME_DIR]`` from the repository
(default 10 runs; the frame: ``../shared/data/rgbd/uoc-0`` when present, else a 640 x 480 frame
ray-cast here with five objects). Each figure is the median of RUNS runs after one warm-up: wall
seconds and CPU seconds (this process's, or the finished child's user + system), with a reference
measured in the same run, so that the ratio holds on any machine however loaded: one pass over the
frame's pixels (``depth_to_points``) for ``detect_objects``, and ``python -c pass`` for the command.
"""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
SHARED = ROOT.parent / "shared" / "data" / "rgbd" / "uoc-0"
if not SHARED.is_dir():
    SHARED = Path("/work/shared/data/rgbd/uoc-0")
SCRIPT = Path(sys.executable).parent / "base-placement"
CLI = [str(SCRIPT)] if SCRIPT.is_file() else [sys.executable, "-m", "base_placement.cli.main"]
TARGETS_S = {"detect_objects": 0.150, "base-placement detect --json": 0.5}


def _synthetic(folder: Path) -> Path:
    """A 640 x 480 frame ray-cast with the test scenes (five objects on a rotated table)."""
    from base_placement.io.camerafile import save_camera
    from base_placement.io.images import save_depth_mm, save_rgb
    from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

    top = 0.74
    shapes = room(table_yaw=0.3) + [OBox((0.12, -0.15, top + 0.05), (0.05, 0.05, 0.10), 0.6),
                                    Cyl((-0.15, 0.0), 0.033, top, top + 0.122),
                                    OBox((0.15, 0.3, top + 0.04), (0.07, 0.07, 0.08), 0.2),
                                    Cyl((-0.1, 0.3), 0.04, top, top + 0.09),
                                    OBox((-0.25, -0.2, top + 0.1), (0.2, 0.07, 0.2), 0.9)]
    camera = camera_at((0.3, -1.3, 1.35), (0.0, 0.0, top))
    save_depth_mm(sensor(render(shapes, camera), np.random.default_rng(0)), folder / "depth.png")
    save_rgb(np.full((480, 640, 3), 128, np.uint8), folder / "rgb.png")
    save_camera(camera, folder / "camera.json")
    return folder


def _median_runs(fn, runs: int) -> tuple[float, float]:
    """Median wall and CPU seconds of ``runs`` calls of ``fn`` after one warm-up."""
    fn()
    wall, cpu = [], []
    for _ in range(runs):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def _run_child(argv: list[str]) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _median_children(commands: dict[str, list[str]], runs: int) -> dict[str, tuple[float, float]]:
    """Median wall and CPU seconds of each command, started in turn ``runs`` times after a warm-up."""
    for argv in commands.values():
        _run_child(argv)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
    for _ in range(runs):
        for name, argv in commands.items():
            times[name].append(_run_child(argv))
    return {name: (statistics.median(t[0] for t in ts), statistics.median(t[1] for t in ts))
            for name, ts in times.items()}


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(sys.argv[2]) if len(sys.argv) > 2 else (SHARED if SHARED.is_dir() else _synthetic(Path(tmp)))
        from base_placement.core.camera import depth_to_points
        from base_placement.io.camerafile import load_camera, load_depth
        from base_placement.perception import detect_objects

        depth_file = folder / "depth.png" if (folder / "depth.png").is_file() else folder / "depth.npy"
        camera = load_camera(folder / "camera.json")
        depth = load_depth(depth_file)
        clean = np.where(np.isfinite(depth) & (depth > 0), depth, 0.0)
        found = len(detect_objects(None, depth, camera).objects)
        ref = _median_runs(lambda: depth_to_points(clean, camera.intrinsics, camera.T_map_camera), runs)
        det = _median_runs(lambda: detect_objects(None, depth, camera), runs)
        cmd = [*CLI, "detect", "--rgb", str(folder / "rgb.png"), "--depth", str(depth_file),
               "--camera", str(folder / "camera.json"), "--json"]
        children = _median_children({"python -c pass": [sys.executable, "-c", "pass"],
                                     "base-placement detect --json": cmd}, runs)
    print(f"frame {folder} ({depth.shape[1]} x {depth.shape[0]}, {found} objects); medians of {runs} runs")
    print(f"{'what':32s} {'wall':>9s} {'CPU':>9s} {'ratio (wall)':>22s} {'target':>9s}")
    print(f"{'depth_to_points (reference)':32s} {ref[0] * 1e3:7.1f}ms {ref[1] * 1e3:7.1f}ms {'1x':>22s}")
    print(f"{'detect_objects':32s} {det[0] * 1e3:7.1f}ms {det[1] * 1e3:7.1f}ms "
          f"{det[0] / ref[0]:13.1f}x reference {TARGETS_S['detect_objects'] * 1e3:7.0f}ms")
    bare = children["python -c pass"]
    whole = children["base-placement detect --json"]
    print(f"{'python -c pass (reference)':32s} {bare[0]:8.3f}s {bare[1]:8.3f}s {'1x':>22s}")
    print(f"{'base-placement detect --json':32s} {whole[0]:8.3f}s {whole[1]:8.3f}s "
          f"{whole[0] / bare[0]:13.1f}x reference {TARGETS_S['base-placement detect --json']:8.2f}s")


if __name__ == "__main__":
    main()
