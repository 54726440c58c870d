"""Measure how the base distance (and so the grasp's pitch) decides a pick when the robot's
localisation is off (not a test).

Run: ``.venv/bin/python tests/sim/measure_grasp_pitch.py [trials]``. The 5 x 5 x 10 cm box stands
on the 0.74 m bench table 0.1 m in from the short edge, turned 30 degrees about z; the base stands
at distance D from it, arm plane through it, table edge at least 0.4 m ahead. Each trial draws a
localisation error as ``sim experiment`` does (x, y ~ N(0, 2 cm), yaw ~ N(0, 0.02 rad), seeded)
and hands the pickup the box where the robot would believe it is; the same draws are used at
every D. Prints, per D, the grasp and pitch chosen and how many of the trials lifted the box.
"""

from __future__ import annotations

import math
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from base_placement.core.pose import Pose2D
from base_placement.sim import hsr
from base_placement.sim.pickup import pickup

SPEC = hsr.HSRSpec()
OBJECT = (0.0, -0.8)  # 0.1 m in from the short edge: the table edge >= 0.4 m ahead


def _se2(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def _attempt(distance: float, error: np.ndarray):
    xml = hsr.bench_world_xml(object_xy=OBJECT)
    yaw = math.radians(30.0)
    xml = xml.replace('<body name="object_box" pos=',
                      f'<body name="object_box" quat="{math.cos(yaw / 2):.6f} 0 0 {math.sin(yaw / 2):.6f}" pos=', 1)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    along = math.sqrt(distance ** 2 - SPEC.arm_offset_y ** 2)
    believed = Pose2D(OBJECT[0] + SPEC.arm_offset_y, OBJECT[1] - along, math.pi / 2)  # facing +y
    true = Pose2D(believed.x + error[0], believed.y + error[1], believed.yaw + error[2])
    hsr.reset_robot(model, data, true)
    # the box where the robot believes it is, in the true frame (what SimRobot.pickup does)
    T = _se2(true.x, true.y, true.yaw) @ np.linalg.inv(_se2(believed.x, believed.y, believed.yaw))
    p = T @ np.array([OBJECT[0], OBJECT[1], 1.0])

    class W:
        pass

    w = W()
    w.model, w.data = model, data
    return pickup(w, np.array([p[0], p[1], 0.79]))


def main() -> None:
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 12
    errors = np.random.default_rng(0).normal(0.0, 1.0, (trials, 3)) * np.array([0.02, 0.02, 0.02])
    for d in (0.50, 0.54, 0.58, 0.62, 0.66, 0.70):
        results = [_attempt(d, e) for e in errors]
        grasps = sorted({r.detail.split(":")[0] for r in results if "pitch" in r.detail})
        reasons = {}
        for r in results:
            if not r:
                reasons[r.reason] = reasons.get(r.reason, 0) + 1
        print(f"D {d:.2f} m: {sum(map(bool, results))}/{trials} lifted; failures {reasons or 'none'}; "
              f"grasps: {', '.join(g.split(', turned')[0] for g in grasps)}", flush=True)


if __name__ == "__main__":
    main()
