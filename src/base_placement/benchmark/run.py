"""Time the planner against the per-try reference and against one pass over the cloud.

All three run in one process on the same 640 x 480-point synthetic scene (a dining table with
clutter and a chair, HSR-like defaults); each figure is the median of repeated runs, and the
planner's result must equal the reference's.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from base_placement.benchmark.reference import plan_as_records, reference_plan
from base_placement.core.cloud import transform_points
from base_placement.core.params import PlannerParams
from base_placement.core.planner import plan_placements
from base_placement.synthetic import dining_scene, scene_cloud, scene_grid

GOAL_SPEEDUP_VS_REFERENCE = 20.0
GOAL_MAX_RATIO_VS_ONE_PASS = 10.0


@dataclass(frozen=True)
class BenchResult:
    """Medians in seconds and the ratios the goals are stated in."""

    points: int
    directions: int
    tries: int
    planner_s: float
    reference_s: float
    one_pass_s: float
    speedup_vs_reference: float
    ratio_vs_one_pass: float
    equal: bool

    @property
    def goals_met(self) -> bool:
        return (self.equal and self.speedup_vs_reference >= GOAL_SPEEDUP_VS_REFERENCE
                and self.ratio_vs_one_pass <= GOAL_MAX_RATIO_VS_ONE_PASS)

    def as_dict(self) -> dict:
        return {**asdict(self), "goals": {"speedup_vs_reference_min": GOAL_SPEEDUP_VS_REFERENCE,
                                          "ratio_vs_one_pass_max": GOAL_MAX_RATIO_VS_ONE_PASS,
                                          "met": self.goals_met}}


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def run_benchmark(*, repeats: int = 21, reference_repeats: int = 5, seed: int = 0,
                  progress: Callable[[str], None] | None = None) -> BenchResult:
    """Build the scene, check the planner against the reference, then time all three."""
    say = progress or (lambda _msg: None)
    say("building the 640 x 480 scene")
    scene = dining_scene(seed=seed)
    cloud = scene_cloud(scene)
    grid = scene_grid(scene)
    params = PlannerParams()
    kwargs = dict(object_position=scene.object_position, object_size=scene.object_size,
                  cloud=cloud, grid=grid, params=params)
    plan = plan_placements(**kwargs)
    say("checking against the reference")
    ref = reference_plan(scene.object_position, scene.object_size, cloud, grid, params)
    equal = plan_as_records(plan) == ref
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    T[:3, 3] = (0.1, -0.2, 0.3)
    say("timing one pass over the cloud")
    one_pass = _median_time(lambda: transform_points(cloud, T), repeats)
    say("timing the planner")
    planner = _median_time(lambda: plan_placements(**kwargs), repeats)
    say("timing the reference")
    reference = _median_time(
        lambda: reference_plan(scene.object_position, scene.object_size, cloud, grid, params),
        reference_repeats)
    return BenchResult(
        points=len(cloud), directions=len(plan.directions),
        tries=sum(len(d.tries) for d in plan.directions), planner_s=planner,
        reference_s=reference, one_pass_s=one_pass, speedup_vs_reference=reference / planner,
        ratio_vs_one_pass=planner / one_pass, equal=equal,
    )
