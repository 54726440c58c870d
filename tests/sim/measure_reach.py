"""Measure the base-to-object distances over which top and side grasps succeed (not a test).

Run: ``.venv/bin/python tests/sim/measure_reach.py``. For the default 5x5x10 cm box on the 0.74 m
bench table, it places the base facing the table with the arm plane through the box at distance
D (1 cm steps), for boxes 0.1 m and 0.3 m in from the short edge and 0.2 m in from a long edge,
with the base starting 0 or 10 degrees off the grasp heading, and prints the successful D range
per grasp kind plus the wall time per pickup.
"""

from __future__ import annotations

import math
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from base_placement.core.pose import Pose2D
from base_placement.sim import hsr
from base_placement.sim.pickup import pickup

SPEC = hsr.HSRSpec()


class _World:
    def __init__(self, object_xy: tuple[float, float]):
        self.model = mujoco.MjModel.from_xml_string(hsr.bench_world_xml(object_xy=object_xy))
        self.data = mujoco.MjData(self.model)


def _attempt(object_xy: tuple[float, float], approach_yaw: float, distance: float, grasp: str, yaw_offset: float):
    """Base ``distance`` from the box, heading ``approach_yaw`` (the arm plane through the box)."""
    world = _World(object_xy)
    along = math.sqrt(distance**2 - SPEC.arm_offset_y**2)
    c, s = math.cos(approach_yaw), math.sin(approach_yaw)
    # base = object - along * heading - offset * left
    x = object_xy[0] - along * c + SPEC.arm_offset_y * s
    y = object_xy[1] - along * s - SPEC.arm_offset_y * c
    front = np.array([x, y]) + SPEC.base_radius * np.array([c, s])
    if abs(front[0]) < 0.4 and abs(front[1]) < 0.9:
        return None  # the base would stand inside the table
    hsr.reset_robot(world.model, world.data, Pose2D(x, y, approach_yaw + yaw_offset))
    t0 = time.perf_counter()
    result = pickup(world, np.array([object_xy[0], object_xy[1], 0.79]), grasp=grasp)
    return result, time.perf_counter() - t0


def main() -> None:
    cases = {
        "0.1 m from the short edge (cell row 0)": ((0.0, -0.8), math.pi / 2),
        "0.3 m from the short edge (cell row 1)": ((0.0, -0.6), math.pi / 2),
        "0.2 m from a long edge": ((0.2, 0.0), 0.0 + math.pi),
    }
    walls = []
    for label, (xy, heading) in cases.items():
        for yaw_offset in (0.0, math.radians(10)):
            for grasp in ("top", "side"):
                ok = []
                for d in np.round(np.arange(0.40, 0.86, 0.01), 2):
                    out = _attempt(xy, heading, float(d), grasp, yaw_offset)
                    if out is None:
                        continue
                    result, wall = out
                    walls.append(wall)
                    if result:
                        ok.append(float(d))
                span = f"{min(ok):.2f}-{max(ok):.2f} m ({len(ok)} of {round((max(ok) - min(ok)) * 100) + 1} ok)" if ok else "none"
                print(f"{label:40s} start {math.degrees(yaw_offset):4.0f} deg  {grasp:4s}: {span}")
    print(f"wall time per pickup: median {np.median(walls):.3f} s, max {np.max(walls):.3f} s over {len(walls)} runs")


if __name__ == "__main__":
    main()
