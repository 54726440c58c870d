"""Does a robot's reach model agree with what its pickup can do? Measured over the paper's grid.

For every cell of the paper's grid (the object at the cell's centre, the true position and
size; the cloud of one head-camera frame from the start pose, perfect depth, the head aimed at
the object), the ``reach`` strategy plans with the robot's profile and shipped model; the robot is
then put at each accepted stand point in turn (at most ``per_cell``, best margin first: the
base teleported there, the arm stowed, the physics settled) and runs its own pickup in physics.
A stand point the model calls reachable where the pickup fails is a defect of the model (or of
the pickup); the agreement is the share of stand points where the pickup succeeds.

Run it: ``python -m base_placement.sim.reach_agreement --robot stretch3`` (``--json`` for one
JSON object); it prints per cell the stand points tried, the picks and the failures by reason.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass

from base_placement.core.planner import plan_placements
from base_placement.robots import load_reach_model, load_robot
from base_placement.sim.camera import capture, look_at
from base_placement.sim.robot_models import sim_robot
from base_placement.sim.scene import CELLS, default_scene
from base_placement.sim.world import build_world


@dataclass(frozen=True)
class CellAgreement:
    """One cell: the stand points tried (the model's reachable ones), the picks, the failures."""

    cell: tuple[int, int]
    tried: int
    picked: int
    failures: dict[str, int]


def cell_agreement(robot: str, cell: tuple[int, int], per_cell: int = 6) -> CellAgreement:
    """Plan for ``cell``'s object with ``robot``'s profile and model, then pick from each of the
    best ``per_cell`` stand points (see the module)."""
    profile = load_robot(robot)
    model_of = sim_robot(robot)
    scene = default_scene(cell=cell, seed=0)
    world = build_world(scene, seed=0, robot=robot)
    size = tuple(float(v) for v in scene.target.size)
    obj = world.object_position(scene.target.name)
    look_at(world, obj)  # the head aimed at the object from where the robot starts, as the demo looks
    frame = capture(world)
    cloud, _ = frame.point_cloud()
    from base_placement.sim.mapping import occupancy_grid

    plan = plan_placements(object_position=obj, object_size=(max(size[:2]), size[2]), cloud=cloud,
                           grid=occupancy_grid(world), params=profile.planner_params(),
                           reach_map=load_reach_model(profile))
    pairs = sorted(zip(plan.candidates, plan.candidate_directions), key=lambda p: -p[1][1].margin)[:per_cell]
    picked, failures = 0, {}
    saved = world.data.qpos.copy(), world.data.qvel.copy(), world.data.ctrl.copy()
    for cand, _ in pairs:
        world.data.qpos[:], world.data.qvel[:], world.data.ctrl[:] = saved
        model_of.reset_robot(world.model, world.data, cand)
        world.settle(0.3)
        result = model_of.pickup(world, world.object_position(scene.target.name), object_size=size)
        if result.success:
            picked += 1
        else:
            failures[result.reason] = failures.get(result.reason, 0) + 1
    return CellAgreement(tuple(cell), len(pairs), picked, failures)


def measure(robot: str, per_cell: int = 6) -> dict:
    """Every cell of the paper's grid (:func:`cell_agreement`), and the totals."""
    t0 = time.perf_counter()
    cells = [cell_agreement(robot, c, per_cell) for c in CELLS]
    tried = sum(c.tried for c in cells)
    picked = sum(c.picked for c in cells)
    failures: dict[str, int] = {}
    for c in cells:
        for k, v in c.failures.items():
            failures[k] = failures.get(k, 0) + v
    return {"robot": robot, "per_cell": per_cell, "tried": tried, "picked": picked,
            "agreement": picked / tried if tried else None, "failures": failures,
            "cells": [asdict(c) for c in cells], "wall_s": round(time.perf_counter() - t0, 1)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="stretch3")
    parser.add_argument("--per-cell", type=int, default=6)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    doc = measure(args.robot, args.per_cell)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    for c in doc["cells"]:
        print(f"cell {c['cell']}: {c['picked']}/{c['tried']} picked" +
              (f"; failures {c['failures']}" if c["failures"] else ""))
    print(f"{doc['robot']}: the pickup succeeded from {doc['picked']} of {doc['tried']} stand points the "
          f"reach model calls reachable ({100 * (doc['agreement'] or 0):.1f} %); failures {doc['failures']}; "
          f"{doc['wall_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
