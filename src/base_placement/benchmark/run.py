"""Time the planner against the per-try reference and against one pass over the cloud.

All three run in one process on the same 640 x 480-point synthetic scene (a dining table with
clutter and a chair, HSR-like defaults); each figure is the median of repeated runs, and the
planner's result must equal the reference's. The ``reach`` strategy (beyond the paper) is timed
on the same frame, interleaved with the paper's strategy run for run so that the machine's load
weighs on both alike.

The default (``reach``) strategy's goals are stated per scene size (:class:`SceneTiming`: a
small frame and the full 640 x 480 one), as ratios measured in the same run: warm, at most
:data:`GOAL_MAX_REACH_RATIO` times the paper's strategy and :data:`GOAL_MAX_REACH_VS_ONE_PASS`
times one pass over the cloud (on the full frame); the first plan of a fresh process (measured
in a new interpreter, :mod:`base_placement.benchmark.first_call`) at most
:data:`GOAL_MAX_FIRST_EXTRA_S` slower than the warm plans that follow it.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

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
GOAL_MAX_REACH_RATIO = 1.5
GOAL_MAX_REACH_VS_ONE_PASS = 3.0
GOAL_MAX_FIRST_EXTRA_S = 0.030
#: The scene sizes the default strategy is timed on: name -> camera (width, height).
SCENE_SIZES = {"small": (160, 120), "frame": (640, 480)}


#: One pass over the cloud: a rigid transform (a quarter turn and a shift) of every point.
_ONE_PASS = np.eye(4)
_ONE_PASS[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
_ONE_PASS[:3, 3] = (0.1, -0.2, 0.3)


@dataclass(frozen=True)
class SceneTiming:
    """One scene size's figures (seconds; ratios to one pass over its cloud): warm medians of
    one pass, the paper's strategy and the ``reach`` one (run alternately), and, from a fresh
    process per strategy, the planner's import, its first plan and the warm plans after it; with
    ``--profile``, the reach strategy's profiles (functions by own time) and its warm plan's
    stages (:func:`~base_placement.benchmark.profile.stages`)."""

    name: str
    points: int
    one_pass_s: float
    paper_s: float
    reach_s: float
    paper_first: dict | None = None
    reach_first: dict | None = None
    profile_warm: list | None = None
    profile_first: list | None = None
    stages_warm: list | None = None

    @property
    def reach_vs_paper(self) -> float:
        return self.reach_s / self.paper_s

    @property
    def reach_vs_one_pass(self) -> float:
        return self.reach_s / self.one_pass_s

    @property
    def paper_vs_one_pass(self) -> float:
        return self.paper_s / self.one_pass_s

    @property
    def first_extra_s(self) -> float | None:
        """How much slower (s) the reach strategy's first plan of a process is than its warm ones."""
        return None if self.reach_first is None else self.reach_first["first_s"] - self.reach_first["warm_s"]

    def as_dict(self) -> dict:
        return {**asdict(self), "reach_vs_paper": self.reach_vs_paper,
                "reach_vs_one_pass": self.reach_vs_one_pass, "paper_vs_one_pass": self.paper_vs_one_pass,
                "first_extra_s": self.first_extra_s}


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
    scenes: tuple[SceneTiming, ...] = ()
    reach_checked: int | None = None

    @property
    def reach_goals(self) -> dict[str, bool]:
        """The default strategy's goals (see the module), each met or not; empty if not timed."""
        goals = {}
        frame = next((t for t in self.scenes if t.name == "frame"), None)
        if frame is not None:
            goals["reach_vs_paper"] = frame.reach_vs_paper <= GOAL_MAX_REACH_RATIO
            goals["reach_vs_one_pass"] = frame.reach_vs_one_pass <= GOAL_MAX_REACH_VS_ONE_PASS
        extras = [t.first_extra_s for t in self.scenes if t.first_extra_s is not None]
        if extras:
            goals["first_call"] = max(extras) <= GOAL_MAX_FIRST_EXTRA_S
        return goals

    @property
    def goals_met(self) -> bool:
        return (self.equal is not False
                and (self.speedup_vs_reference is None or self.speedup_vs_reference >= GOAL_SPEEDUP_VS_REFERENCE)
                and self.ratio_vs_one_pass <= GOAL_MAX_RATIO_VS_ONE_PASS
                and (self.reach_ratio is None or self.reach_ratio <= GOAL_MAX_REACH_RATIO)
                and all(self.reach_goals.values()))

    def as_dict(self) -> dict:
        doc = asdict(self)
        doc["scenes"] = [t.as_dict() for t in self.scenes]
        return {**doc, "goals": {"speedup_vs_reference_min": GOAL_SPEEDUP_VS_REFERENCE,
                                 "ratio_vs_one_pass_max": GOAL_MAX_RATIO_VS_ONE_PASS,
                                 "reach_ratio_max": GOAL_MAX_REACH_RATIO,
                                 "reach_vs_one_pass_max": GOAL_MAX_REACH_VS_ONE_PASS,
                                 "first_call_extra_max_s": GOAL_MAX_FIRST_EXTRA_S,
                                 "reach": self.reach_goals,
                                 "met": self.goals_met}}


def run_benchmark(*, repeats: int = 21, reference_repeats: int = 5, seed: int = 0,
                  progress: Callable[[str], None] | None = None, reach: bool = True,
                  robot: RobotProfile | None = None, reach_map: ReachabilityMap | None = None,
                  first_call: bool = True, robot_source: str | None = None,
                  profile: bool = False) -> BenchResult:
    """Build the scene, check the planner against the reference, then time all three (and the
    ``reach`` strategy against the paper's, if ``reach``), for ``robot`` (default: the planner's
    HSR-like defaults) and its ``reach_map``. The reference is the paper's Algorithm 1 for a
    round base: for a polygon footprint it is neither compared nor timed (``equal``,
    ``reference_s`` and ``speedup_vs_reference`` are None).

    With ``reach``, every size of :data:`SCENE_SIZES` is timed too (:class:`SceneTiming`), and
    with ``first_call`` each strategy's first plan in a fresh process (``robot_source``: the
    robot's name or profile file for that process; None: the planner's defaults); with
    ``profile``, where the reach strategy's time goes (:mod:`base_placement.benchmark.profile`)."""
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
    say("timing one pass over the cloud")
    one_pass = median_time(lambda: transform_points(cloud, _ONE_PASS), repeats)
    reach_s = reach_tries = reach_checked = None
    if reach:
        say("timing the planner, paper and reach strategies alternately")
        reach_kwargs = {**kwargs, "params": replace(params, strategy="reach"), "reach_map": reach_map}
        reach_plan = plan_placements(**reach_kwargs)
        reach_tries = sum(len(d.tries) for d in reach_plan.directions)
        # the tries that got the reach and arm checks (those whose map and body checks passed)
        reach_checked = sum(t.margin is not None for d in reach_plan.directions for t in d.tries)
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
    scenes = ()
    if reach:
        fresh = first_call and (robot is None or robot_source is not None)
        scenes = tuple(_time_scene(name, size, seed, params, reach_map, repeats, say, fresh, robot_source,
                                   profile)
                       for name, size in SCENE_SIZES.items())
    return BenchResult(
        points=len(cloud), directions=len(plan.directions),
        tries=sum(len(d.tries) for d in plan.directions), planner_s=planner,
        reference_s=reference, one_pass_s=one_pass,
        speedup_vs_reference=None if reference is None else reference / planner,
        ratio_vs_one_pass=planner / one_pass, equal=equal, reach_s=reach_s, reach_tries=reach_tries,
        reach_checked=reach_checked,
        reach_ratio=None if reach_s is None else reach_s / planner, scenes=scenes,
    )


def _time_scene(name: str, size: tuple[int, int], seed: int, params: PlannerParams,
                reach_map: ReachabilityMap | None, repeats: int, say: Callable[[str], None],
                first_call: bool, robot_source: str | None, profile: bool = False) -> SceneTiming:
    """Time one pass, the paper's and the reach strategy on the dining scene seen by a camera of
    ``size`` (width, height) pixels; with ``first_call``, each strategy in a fresh process too."""
    say(f"timing the {name} scene ({size[0]} x {size[1]})")
    scene = dining_scene(seed=seed, width=size[0], height=size[1])
    cloud, grid = scene_cloud(scene), scene_grid(scene)
    kwargs = dict(object_position=scene.object_position, object_size=scene.object_size,
                  cloud=cloud, grid=grid, params=params)
    reach_kwargs = {**kwargs, "params": replace(params, strategy="reach"), "reach_map": reach_map}
    plan_placements(**reach_kwargs)  # warm
    one_pass = median_time(lambda: transform_points(cloud, _ONE_PASS), repeats)
    paper_s, reach_s = paired_medians(lambda: plan_placements(**kwargs),
                                      lambda: plan_placements(**reach_kwargs), repeats)
    firsts = {}
    if first_call:
        from base_placement.benchmark.first_call import measure, save_scene

        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "scene.npz"
            save_scene(path, cloud, grid, scene.object_position, scene.object_size)
            for strategy in ("paper", "reach"):
                say(f"the first {strategy} plan of a fresh process, {name} scene")
                firsts[strategy] = measure(path, strategy, robot_source)
    warm_rows = first_rows = warm_stages = None
    if profile:
        from base_placement.benchmark.profile import WARM_PLANS, profile_plans, rows, stages

        say(f"profiling the reach strategy, {name} scene")
        warm = profile_plans(reach_kwargs)
        warm_rows, warm_stages = rows(warm, WARM_PLANS), stages(warm, WARM_PLANS)
        if first_call:
            from base_placement.benchmark.profile import first_profile

            first_rows = first_profile(cloud, grid, scene.object_position, scene.object_size, robot_source)
    return SceneTiming(name, len(cloud), one_pass, paper_s, reach_s, firsts.get("paper"), firsts.get("reach"),
                       warm_rows, first_rows, warm_stages)
