"""Algorithms 1 and 2 on the simulated robot, with the Python API (what `base-placement demo` does).

    .venv/bin/python examples/sim_pick.py
"""

import numpy as np

from base_placement import PlannerParams, pick_with_fallback, plan_placements
from base_placement.sim.mapping import occupancy_grid
from base_placement.sim.robot import SimRobot
from base_placement.sim.scene import default_scene, start_pose
from base_placement.sim.world import build_world

if __name__ == "__main__":
    scene = default_scene(cell=(2, 3), clutter=3, seed=1)     # far row, some clutter on the table
    world = build_world(scene, robot_start=start_pose(1, scene), seed=1)
    grid = occupancy_grid(world)                               # laser-height map of the room
    robot = SimRobot(world, grid, seed=1, localization_noise=(0.02, 0.02))
    robot.look_at([0.0, 0.0, scene.table.height])              # head at the table
    cloud, dropped = robot.capture().point_cloud()             # map-frame cloud from RGB-D
    obj = world.object_position("target")                      # (from the simulator, for now)
    w, _, h = scene.target.size
    plan = plan_placements(object_position=obj, object_size=(w, h), cloud=cloud, grid=grid,
                           params=PlannerParams())
    outcome = pick_with_fallback(plan.candidates, obj, robot)
    print(f"{len(plan.candidates)} stand points; {len(outcome.attempts)} attempt(s); "
          f"success={outcome.success} reason={outcome.failure_reason}")
    print(f"object now at z = {world.object_position('target')[2]:.3f} m (table top {scene.table.height} m)")
    print("final pose:", np.round(world.base_pose().xy, 3))
