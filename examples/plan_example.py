"""Plan stand points for the bundled example scene with the Python API and print them ranked.

    .venv/bin/python examples/plan_example.py
"""

from pathlib import Path

import numpy as np
import yaml

from base_placement import PlannerParams, Pose2D, plan_placements, rank_candidates
from base_placement.io.cloudfile import load_cloud
from base_placement.io.mapfile import load_map

HERE = Path(__file__).resolve().parent / "dining_room"

if __name__ == "__main__":
    meta = yaml.safe_load((HERE / "object.yaml").read_text())
    grid = load_map(HERE / "map.yaml")
    cloud = load_cloud(HERE / "cloud.ply")
    obj = np.array(meta["position"])
    plan = plan_placements(object_position=obj, object_size=meta["size"], cloud=cloud, grid=grid,
                           params=PlannerParams())
    robot = Pose2D(*meta["robot_pose"])
    for i, c in enumerate(rank_candidates(plan.candidates, obj, robot), 1):
        print(f"{i}. x={c.x:+.3f} y={c.y:+.3f} yaw={np.degrees(c.yaw):+7.1f} deg")
