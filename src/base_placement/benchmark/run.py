"""Time the planner against the per-try reference and against one pass over the cloud.

All three run in one process on the same 640 x 480-point synthetic scene (a dining table with
clutter and a chair, HSR-like defaults); each figure is the median of repeated runs, and the
planner's result must equal the reference's. The ``reach`` strategy (beyond the paper) is timed
on the same frame, interleaved with the paper's strategy run for run so that the machine's load
weighs on both alike; its goal is at most :data:`GOAL_MAX_REACH_RATIO` times the paper's time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, replace

import numpy as np

from base_placement.benchmark.reference import plan_as_records, reference_plan
from base_placement.benchmark.timing import median_time, paired_medians
from base_placement.core.cloud import transform_points
from base_placement.core.params import PlannerParams
from base_placement.core.planner import plan_placements
from base_placement.core.reachability import ReachabilityMap
from base_placement.core.robot import RobotProfile
from base_placement.synthetic import dining_scene, scene_cloud, scene_grid

GOAL_SPEEDUP_VS_REFERENCE = 20.0
GOAL_MAX_RATIO_VS_ONE_PASS = 10.0
GOAL_MAX_REACH_RATIO = 3.0


@dataclass(frozen=True)
class BenchResult:
    """Medians in seconds and the ratios the goals are stated in."""

    points: int
    directions: int
    tries: int
    planner_s: float
    reference_s: float | None
    one_pass_s: float
    speedup_vs_reference: float | None
    ratio_vs_one_pass: float
    equal: bool | None
    reach_s: float | None = None
    reach_tries: int | None = None
    reach_ratio: float | None = None

    @property
    def goals_met(self) -> bool:
        return (self.equal is not False
                and (self.speedup_vs_reference is None or self.speedup_vs_reference >= GOAL_SPEEDUP_VS_REFERENCE)
                and self.ratio_vs_one_pass <= GOAL_MAX_RATIO_VS_ONE_PASS
                and (self.reach_ratio is None or self.reach_ratio <= GOAL_MAX_REACH_RATIO))

    def as_dict(self) -> dict:
        return {**asdict(self), "goals": {"speedup_vs_reference_min": GOAL_SPEEDUP_VS_REFERENCE,
                                          "ratio_vs_one_pass_max": GOAL_MAX_RATIO_VS_ONE_PASS,
                                          "reach_ratio_max": GOAL_MAX_REACH_RATIO,
                                          "met": self.goals_met}}


def run_benchmark(*, repeats: int = 21, reference_repeats: int = 5, seed: int = 0,
                  progress: Callable[[str], None] | None = None, reach: bool = True,
                  robot: RobotProfile | None = None, reach_map: ReachabilityMap | None = None) -> BenchResult:
    """Build the scene, check the planner against the reference, then time all three (and the
    ``reach`` strategy against the paper's, if ``reach``), for ``robot`` (default: the planner's
    HSR-like defaults) and its ``reach_map``. The reference is the paper's Algorithm 1 for a
    round base: for a polygon footprint it is neither compared nor timed (``equal``,
    ``reference_s`` and ``speedup_vs_reference`` are None)."""
    say = progress or (lambda _msg: None)
    say("building the 640 x 480 scene")
    scene = dining_scene(seed=seed)
    cloud = scene_cloud(scene)
    grid = scene_grid(scene)
    params = (robot.planner_params(strategy="paper") if robot is not None
              else PlannerParams(strategy="paper"))  # Algorithm 1, which the reference implements
    kwargs = dict(object_position=scene.object_position, object_size=scene.object_size,
                  cloud=cloud, grid=grid, params=params)
    plan = plan_placements(**kwargs)
    round_base = params.footprint is None
    equal = None
    if round_base:
        say("checking against the reference")
        ref = reference_plan(scene.object_position, scene.object_size, cloud, grid, params)
        equal = plan_as_records(plan) == ref
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    T[:3, 3] = (0.1, -0.2, 0.3)
    say("timing one pass over the cloud")
    one_pass = median_time(lambda: transform_points(cloud, T), repeats)
    reach_s = reach_tries = None
    if reach:
        say("timing the planner, paper and reach strategies alternately")
        reach_kwargs = {**kwargs, "params": replace(params, strategy="reach"), "reach_map": reach_map}
        reach_plan = plan_placements(**reach_kwargs)
        reach_tries = sum(len(d.tries) for d in reach_plan.directions)
        planner, reach_s = paired_medians(lambda: plan_placements(**kwargs),
                                           lambda: plan_placements(**reach_kwargs), repeats)
    else:
        say("timing the planner")
        planner = median_time(lambda: plan_placements(**kwargs), repeats)
    reference = None
    if round_base:
        say("timing the reference")
        reference = median_time(
            lambda: reference_plan(scene.object_position, scene.object_size, cloud, grid, params),
            reference_repeats)
    return BenchResult(
        points=len(cloud), directions=len(plan.directions),
        tries=sum(len(d.tries) for d in plan.directions), planner_s=planner,
        reference_s=reference, one_pass_s=one_pass,
        speedup_vs_reference=None if reference is None else reference / planner,
        ratio_vs_one_pass=planner / one_pass, equal=equal, reach_s=reach_s, reach_tries=reach_tries,
        reach_ratio=None if reach_s is None else reach_s / planner,
    )
