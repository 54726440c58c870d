"""Plan stand points for the bundled example scene with the Python API and print them ranked.

    .venv/bin/python examples/plan_example.py [--scene DIR]

The ranking is the one `base-placement plan --robot-pose` prints for the same scene: the plan's
own motion cost (for the default reach strategy, the navigation's path length plus the turn at
the goal and the reach-margin shortfall; for the paper's, the straight-line travel plus reach).
"""

import argparse
from pathlib import Path

import numpy as np
import yaml

from base_placement import PlannerParams, Pose2D, plan_placements, rank_candidates
from base_placement.core.ranking import motion_cost
from base_placement.io.cloudfile import load_cloud
from base_placement.io.mapfile import load_map

HERE = Path(__file__).resolve().parent / "dining_room"



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", type=Path, default=HERE,
                        help="folder with map.yaml, cloud.ply and object.yaml (default: %(default)s)")
    scene = parser.parse_args().scene
    meta = yaml.safe_load((scene / "object.yaml").read_text())
    grid = load_map(scene / "map.yaml")
    cloud = load_cloud(scene / "cloud.ply")
    obj = np.array(meta["position"])
    robot = Pose2D(*meta["robot_pose"])
    plan = plan_placements(object_position=obj, object_size=meta["size"], cloud=cloud, grid=grid,
                           params=PlannerParams(), start=robot)
    for i, c in enumerate(rank_candidates(plan.candidates, obj, robot, motion_cost(plan, grid)), 1):
        print(f"{i}. x={c.x:+.3f} y={c.y:+.3f} yaw={np.degrees(c.yaw):+7.1f} deg")


if __name__ == "__main__":
    main()
