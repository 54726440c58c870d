"""One trial of a campaign: a scene, an approach, a seed, through the one simulated pipeline."""

from __future__ import annotations

import contextlib
import time

from base_placement.campaign.scenarios import build_scene, unit_cell
from base_placement.campaign.recording import TrialRecording
from base_placement.campaign.spec import CampaignSpec, TrialKey

#: Fields of a record that measure time; everything else is a function of the spec and the key.
TIMING_FIELDS = ("timings_s", "wall_s")


def ask_oracle(scene, seed: int, navigation_radius: float | None = None, robot: str = "hsr",
               noise: tuple[float, float] = (0.0, 0.0)):
    """Whether a feasible stand point existed for the scene's target: the oracle's dense search
    in a fresh copy of the trial's world (the true scene, the robot's own map and goal checks,
    with the navigation's radius ``navigation_radius``, m: the trial's, default the robot's), and
    whether one survives the trial's localisation error ``noise`` (std, m and rad).
    None for a robot without an oracle (:attr:`~base_placement.sim.robot_models.SimRobotModel.oracle`)."""
    from base_placement.sim.robot import SimRobot
    from base_placement.sim.robot_models import sim_robot
    from base_placement.sim.world import build_world

    find_stand_point = sim_robot(robot).oracle
    if find_stand_point is None:
        return None
    world = build_world(scene, seed=seed, robot=robot)
    robot = SimRobot(world, seed=seed, robot_radius=navigation_radius)
    return find_stand_point(robot, world.object_position(scene.target.name),
                            tuple(float(v) for v in scene.target.size), noise=tuple(noise))


def run_trial(spec: CampaignSpec, key: TrialKey, recording: TrialRecording | None = None) -> dict:
    """Run one trial and return its record (plain JSON data; see :data:`TIMING_FIELDS`).

    ``recording`` (``--record-failures``/``--record-trials``) keeps a Foxglove recording of the
    trial when it asks for one (:mod:`base_placement.campaign.recording`); the record is the same."""
    from base_placement.core.params import PlannerParams
    from base_placement.robots import load_robot
    from base_placement.sim.oracle import ASKED_AFTER
    from base_placement.sim.workflow import DemoConfig, run_demo

    t0 = time.perf_counter()
    approach = spec.approach(key.approach)
    scene = build_scene(spec.scenario, key.unit, key.seed, object_kind=spec.object_kind,
                        jitter=spec.object_jitter,
                        scene_seed=spec.scene_seed(key.unit) if spec.scenario == "random" else None)
    params = {**load_robot(spec.robot).planner_values(), **spec.params}
    if approach.distance_step is not None:
        params["distance_step"] = approach.distance_step
    if approach.strategy is not None:
        params["strategy"] = approach.strategy
    cell = unit_cell(key.unit) or (1, 0)
    config = DemoConfig(cell=cell, seed=key.seed, params=PlannerParams.from_dict(params),
                        localization_noise=tuple(spec.localization_noise), object_jitter=spec.object_jitter,
                        object_kind=scene.target.kind, depth_noise=spec.depth_noise,
                        nav_failure_rate=spec.nav_failure_rate, base_slack=spec.base_slack, scene=scene,
                        robot=spec.robot, **approach.demo_options(), **dict(spec.demo))
    with (recording.session(key) if recording is not None else contextlib.nullcontext()) as session:
        report = run_demo(config, recorder=None if session is None else session.recorder)
        if session is not None:
            session.finish(bool(report.outcome.success))
    outcome = report.outcome
    oracle, oracle_s = None, None
    if outcome.failure_reason in ASKED_AFTER:  # could the planner have found a stand point?
        t_oracle = time.perf_counter()
        found = ask_oracle(scene, key.seed, config.params.navigation_radius, spec.robot,
                           tuple(spec.localization_noise))
        oracle = None if found is None else found.as_dict()
        oracle_s = time.perf_counter() - t_oracle
    used = next((a for a in reversed(outcome.attempts) if a.navigated), None)
    pickup = outcome.pickup_result
    return {
        **key.as_dict(),
        "scenario": spec.scenario,
        "success": bool(outcome.success),
        "failure_reason": outcome.failure_reason,
        "attempts": len(outcome.attempts),
        "navigation_failures": sum(not a.navigated for a in outcome.attempts),
        "candidates": 0 if report.plan is None else len(report.plan.candidates),
        "stand_point": used.goal.as_dict() if used is not None else None,
        "grasp": getattr(pickup, "grasp", None),
        "base_shift_m": round(float(getattr(pickup, "base_shift_m", 0.0) or 0.0), 4),
        "object": {"kind": scene.target.kind,
                   "position": None if report.object_position is None
                   else [round(float(v), 6) for v in report.object_position],
                   "source": report.object_source, "position_error_m": report.position_error},
        "selected": getattr(report, "selected_object", None),
        "scene": {"table": {"width": scene.table.width, "length": scene.table.length,
                            "height": scene.table.height, "yaw": scene.table.yaw,
                            "centre": list(scene.table.centre)},
                  "clutter": len(scene.clutter), "chairs": len(scene.chairs)},
        "reobservation": report.reobservation,
        "second_looks": [v.as_dict() for v in report.views],
        "replans": report.replans,
        "oracle": oracle,
        "oracle_feasible": None if oracle is None else bool(oracle["feasible"]),
        "timings_s": {k: round(v, 4) for k, v in
                      {**report.timings_s, **({"oracle": oracle_s} if oracle_s is not None else {})}.items()},
        "wall_s": round(time.perf_counter() - t0, 4),
    }
