"""Algorithms 1 and 2 on the simulated robot, with the Python API (what `base-placement demo` does).

    .venv/bin/python examples/sim_pick.py [--cell X Y] [--seed S]
"""

import argparse

import numpy as np

from base_placement import PlannerParams, pick_with_fallback, plan_placements
from base_placement.core.ranking import motion_cost
from base_placement.sim.mapping import occupancy_grid
from base_placement.sim.robot import SimRobot
from base_placement.sim.scene import default_scene, start_pose
from base_placement.sim.world import build_world



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", type=int, nargs=2, default=(2, 3), metavar=("X", "Y"),
                        help="the paper's grid cell of the object (default: 2 3, the far row)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the scene and the robot (default: 1)")
    args = parser.parse_args()
    scene = default_scene(cell=tuple(args.cell), clutter=3, seed=args.seed)  # some clutter on the table
    world = build_world(scene, robot_start=start_pose(args.seed, scene), seed=args.seed)
    grid = occupancy_grid(world)                               # laser-height map of the room
    robot = SimRobot(world, grid, seed=args.seed, localization_noise=(0.02, 0.02))
    robot.look_at([0.0, 0.0, scene.table.height])              # head at the table
    cloud, dropped = robot.capture().point_cloud()             # map-frame cloud from RGB-D
    obj = world.object_position("target")                      # (from the simulator, for now)
    w, _, h = scene.target.size
    plan = plan_placements(object_position=obj, object_size=(w, h), cloud=cloud, grid=grid,
                           params=PlannerParams(), start=robot.current_pose())
    outcome = pick_with_fallback(plan.candidates, obj, robot, cost=motion_cost(plan, grid))
    print(f"{len(plan.candidates)} stand points; {len(outcome.attempts)} attempt(s); "
          f"success={outcome.success} reason={outcome.failure_reason}")
    print(f"object now at z = {world.object_position('target')[2]:.3f} m (table top {scene.table.height} m)")
    print("final pose:", np.round(world.base_pose().xy, 3))


if __name__ == "__main__":
    main()
