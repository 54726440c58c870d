"""The simulated pick workflow behind ``base-placement demo``: the MuJoCo backend of the one
pipeline (:mod:`base_placement.pipeline`), and its report.

Stages (each timed): build the world with the object in a cell and the robot at a seeded start,
map it (laser-height occupancy grid), point the head at the table; then the pipeline: capture
RGB-D, detect the objects and select the target among them (by default the virtual operator
points at the scene's target, :mod:`base_placement.sim.operator`; ``select="cell"`` takes the
detection nearest the cell's object; ``perception="truth"`` the simulator's position and size), plan stand points around it
(proposed) or take the paper's fixed goal by the short edge (baseline), and execute Algorithm 2
with :class:`~base_placement.sim.robot.SimRobot`. The report says which perception ran.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from base_placement.core import validate
from base_placement.core.errors import InvalidParameterError
from base_placement.core.executor import Attempt, PickOutcome
from base_placement.core.params import PlannerParams
from base_placement.core.planner import REASONS, PlacementPlan
from base_placement.core.pose import Pose2D
from base_placement.depth_noise import DepthNoise
from base_placement.pipeline import PERCEPTION_MODES, Target, nearest_to, run_pipeline
from base_placement.robots import load_reach_model, load_robot
from base_placement.second_look import SecondLookParams
from base_placement.sim.robot_models import sim_robot, sim_robot_names

if TYPE_CHECKING:
    from base_placement.sim.scene import Scene

#: A detection is the requested cell's object when its centre lies within this distance (m) of
#: where the scene put that object (half a grid cell).
SELECT_RADIUS = 0.1
#: How the target is chosen among the detections: ``gesture`` (the virtual operator points at it,
#: :class:`~base_placement.sim.operator.OperatorSelector`) or ``cell`` (the detection nearest the
#: cell's object, :data:`SELECT_RADIUS`).
SELECT_MODES = ("gesture", "cell")
#: Seed stream of the virtual operator (spot, hand, noise), apart from the robot's streams.
GESTURE_STREAM = 7

Approach = Literal["proposed", "baseline"]
APPROACHES = ("proposed", "baseline")
#: The largest localisation-noise standard deviations accepted (1 m, pi rad): beyond, a pose
#: error is not noise but a different place.
MAX_NOISE_M, MAX_NOISE_RAD = 1.0, 3.141592653589793
#: At most this many re-plans around a re-measured target per run.
MAX_REPLANS = 10


@dataclass(frozen=True)
class DemoConfig:
    """What to run: the object's cell, the approach, the seed and where to write figures.

    ``localization_noise`` = (std in m, std in rad) of the seeded error on each navigation's final
    pose; ``object_jitter`` = half-width (m) of a seeded offset of the object within its cell;
    ``retry_unreachable`` lets Algorithm 2 go on to the next stand point when the pickup finds no
    reachable grasp (an extension of the paper; off by default); ``object_kind`` (box, cylinder,
    can), ``chairs`` (seeded chairs around the table, in the map) and ``clutter`` (seeded items on
    the table, seen only by the camera) vary the scene; ``depth_noise`` names the head camera's
    depth model (:data:`~base_placement.depth_noise.DEPTH_NOISE_PROFILES`: ``structured-light``,
    the default, or ``none`` for perfect depth); ``perception`` is ``detect`` (the target is the
    detection nearest the cell's object, its detected position, size and points go to the
    planner and the pickup) or ``truth`` (the simulator's position and size).

    For experiments beyond the paper: ``scene`` replaces the scene the cell fields describe (a
    :class:`~base_placement.sim.scene.Scene`, e.g. :func:`~base_placement.sim.scene.random_scene`;
    ``cell`` is then only a label); ``checks`` restricts Algorithm 1's checks (ablations:
    ``("map",)`` without the RGB-D checks, ``("body", "arm")`` without the map);
    ``fallback=False`` gives up after the first failed navigation; ``nav_failure_rate`` makes
    each navigation goal fail with that probability (seeded); ``base_slack`` (m, default 0) lets
    the pickup move the base that far towards or away from the object when no grasp is clear from
    where it stands (:class:`~base_placement.sim.pickup.PickupParams`), as the real HSR's
    whole-body control does; every approach gets the same pickup. ``robot`` names the simulated
    robot (:mod:`base_placement.sim.robot_models`: ``hsr``, the default, or ``stretch3``); its
    profile gives its footprint, drive and reach model, and ``params`` must be planned for it
    (:meth:`~base_placement.core.robot.RobotProfile.planner_params`). ``open_loop=True`` is the
    paper's pipeline: the pickup gets the object as measured from the start pose; by default
    (closed loop) the robot looks at it again from every stand point
    (:mod:`base_placement.reobserve`), for every approach. ``second_look=False`` gives up
    where the robot would drive to a viewpoint and look again (a target not found from the start,
    one something in front of it hides in part, or no stand point for a target seen from afar:
    :mod:`base_placement.second_look`).
    ``replans``: how many times the closed loop plans again around a re-measured target when
    every stand point was refused for it (:func:`~base_placement.pipeline.run_pipeline`; 0: never).
    ``gesture_model`` is a gesture classifier file (``gesture train`` / ``gesture adapt --out``)
    the virtual operator's hands are classified with, instead of the shipped one.
    """

    cell: tuple[int, int] = (1, 0)
    approach: Approach = "proposed"
    seed: int = 0
    out: Path | None = None
    params: PlannerParams = field(default_factory=PlannerParams)
    localization_noise: tuple[float, float] = (0.0, 0.0)
    object_jitter: float = 0.0
    retry_unreachable: bool = False
    object_kind: str = "box"
    chairs: int = 0
    clutter: int = 0
    depth_noise: str = "structured-light"
    scene: Scene | None = None
    checks: tuple[str, ...] = REASONS
    fallback: bool = True
    nav_failure_rate: float = 0.0
    base_slack: float = 0.0
    perception: str = "detect"
    select: str = "gesture"
    open_loop: bool = False
    robot: str = "hsr"
    second_look: bool = True
    gesture_model: Path | None = None
    replans: int = 1

    def __post_init__(self) -> None:
        if isinstance(self.replans, bool) or not isinstance(self.replans, int) or not 0 <= self.replans <= MAX_REPLANS:
            raise InvalidParameterError(f"replans must be a whole number from 0 to {MAX_REPLANS}, got {self.replans!r}")
        DepthNoise.profile(self.depth_noise)  # raises a named error for an unknown model
        if self.robot not in sim_robot_names():
            raise InvalidParameterError(
                f"--robot must be a simulated robot ({', '.join(sim_robot_names())}), got {self.robot!r}")
        if self.perception not in PERCEPTION_MODES:
            raise InvalidParameterError(
                f"--perception must be one of {', '.join(PERCEPTION_MODES)}, got {self.perception!r}")
        if self.approach not in APPROACHES:
            raise InvalidParameterError(
                f"approach must be one of {', '.join(APPROACHES)}, got {self.approach!r}")
        if self.select not in SELECT_MODES:
            raise InvalidParameterError(
                f"--select must be one of {', '.join(SELECT_MODES)}, got {self.select!r}")
        self.validate_inputs()

    def validate_inputs(self) -> None:
        """Check every input before a run starts (nothing is simulated or written before)."""
        from base_placement.sim.scene import default_scene

        validate.integer(self.seed, "seed", minimum=0, maximum=2**32 - 1)
        noise = tuple(self.localization_noise)
        if len(noise) != 2:
            raise InvalidParameterError(
                f"localization_noise must be (metres, radians), got {self.localization_noise!r}")
        validate.real(noise[0], "localization_noise (m)", minimum=0.0, maximum=MAX_NOISE_M)
        validate.real(noise[1], "localization_noise (rad)", minimum=0.0, maximum=MAX_NOISE_RAD)
        validate.real(self.nav_failure_rate, "nav_failure_rate", minimum=0.0, maximum=1.0)
        validate.real(self.base_slack, "base_slack", minimum=0.0, maximum=0.5)
        unknown = sorted(set(self.checks) - set(REASONS))
        if unknown:
            raise InvalidParameterError(f"unknown planner check(s): {', '.join(unknown)}")
        if self.scene is None:
            # The scene description is pure data: building it checks cell, kind, chairs, clutter, jitter.
            default_scene(cell=self.cell, object_kind=self.object_kind, chairs=self.chairs,
                          clutter=self.clutter, seed=self.seed, jitter=self.object_jitter)

    def build_scene(self):
        """The :class:`~base_placement.sim.scene.Scene` this run uses."""
        from base_placement.sim.scene import default_scene

        if self.scene is not None:
            return self.scene
        return default_scene(cell=self.cell, object_kind=self.object_kind, chairs=self.chairs,
                             clutter=self.clutter, seed=self.seed, jitter=self.object_jitter)


@dataclass(frozen=True)
class DemoReport:
    """Everything the demo found and did (map frame, metres, seconds of wall time)."""

    config: DemoConfig
    start_pose: Pose2D
    object_position: np.ndarray
    object_size: tuple[float, float]
    object_source: str
    cloud_points: int
    dropped_points: int
    plan: PlacementPlan | None
    outcome: PickOutcome
    timings_s: dict[str, float]
    figures: tuple[str, ...]
    raycast: bool
    figure_error: str | None = None
    sparse_removed: int = 0
    true_position: np.ndarray | None = None
    detections: int | None = None
    perception_error: str | None = None
    selection: dict | None = None
    looks: tuple = ()
    views: tuple = ()
    replans: int = 0

    @property
    def reobservation(self) -> dict:
        """Whether the robot looked again before the pickup that ended the run, and what it
        found: the correction (m, rad) and the re-measured position and size (believed map
        frame), from the last look (None fields when it did not look)."""
        last = self.looks[-1].as_dict() if self.looks else None
        return {"closed_loop": not self.config.open_loop, "reobserved": bool(self.looks),
                "looks": len(self.looks),
                "correction_m": None if last is None else last["correction_m"],
                "correction_rad": None if last is None else last["correction_rad"],
                "remeasured": None if last is None else last["remeasured"],
                "size": None if last is None else last["size"],
                "verdict": None if last is None else last["verdict"]}

    @property
    def selected_object(self) -> dict | None:
        """How the target was selected (``by``: gesture | cell | truth, and for gestures the
        selected box, whether it is the intended object and why not)."""
        return self.selection

    @property
    def success(self) -> bool:
        return self.outcome.success

    @property
    def position_error(self) -> float | None:
        """Horizontal distance (m) of the position used from the simulator's, when both are known."""
        if self.object_position is None or self.true_position is None:
            return None
        return float(np.hypot(*(np.asarray(self.object_position)[:2] - self.true_position[:2])))

    def as_dict(self) -> dict:
        """The ``--json`` document of ``base-placement demo``."""
        pickup = self.outcome.pickup_result
        return {
            "success": self.success,
            "robot": self.config.robot,
            "approach": self.config.approach,
            "cell": list(self.config.cell),
            "seed": self.config.seed,
            "attempts": [{"goal": a.goal.as_dict(), "navigated": a.navigated,
                          "start": a.start.as_dict(), "cost": a.cost,
                          "pickup": None if a.pickup_result is None
                          else getattr(a.pickup_result, "reason", None) or "success",
                          "look": None if a.sighting is None or a.sighting.record is None
                          else a.sighting.record.as_dict()}
                         for a in self.outcome.attempts],
            "reobservation": self.reobservation,
            "second_looks": [v.as_dict() for v in self.views],
            "replans": self.replans,
            "failure_reason": self.outcome.failure_reason,
            "pickup": None if pickup is None else {
                "success": bool(pickup), "reason": getattr(pickup, "reason", None),
                "grasp": getattr(pickup, "grasp", None),
                "lift_height_m": getattr(pickup, "lift_height_m", None),
                "detail": getattr(pickup, "detail", None)},
            "object": {"kind": self.config.object_kind,
                       "position": None if self.object_position is None
                       else [float(v) for v in self.object_position],
                       "size": None if self.object_size is None else list(self.object_size),
                       "source": self.object_source,
                       "true_position": None if self.true_position is None
                       else [float(v) for v in self.true_position],
                       "position_error_m": self.position_error},
            "perception": {"mode": self.config.perception, "detected_objects": self.detections,
                           "error": self.perception_error},
            "selection": self.selection,
            "scene": {"chairs": self.config.chairs, "clutter": self.config.clutter},
            "start_pose": self.start_pose.as_dict(),
            "candidates": 0 if self.plan is None else len(self.plan.candidates),
            "cloud": {"points": self.cloud_points, "dropped_invalid": self.dropped_points,
                      "raycast_fallback": self.raycast, "depth_noise": self.config.depth_noise,
                      "sparse_removed": self.sparse_removed},
            "timings_s": self.timings_s,
            "figures": list(self.figures),
            "figure_error": self.figure_error,
        }


class _Stages:
    """Times named stages and reports them to an optional callback."""

    def __init__(self, on_stage: Callable[[str], None] | None) -> None:
        self.timings: dict[str, float] = {}
        self.on_stage = on_stage

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        if self.on_stage:
            self.on_stage(name)
        t0 = time.perf_counter()
        try:
            yield
        finally:  # a stage that runs more than once (a look per stand point) adds up
            self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - t0


def run_demo(config: DemoConfig, *, on_stage: Callable[[str], None] | None = None,
             on_attempt: Callable[[Attempt], None] | None = None, recorder=None) -> DemoReport:
    """Run the whole simulated workflow once and return its report (figures in ``config.out``).

    ``recorder`` (a :class:`~base_placement.record.recorder.Recorder`, optional) gets the run on
    the simulator's clock as it happens (:class:`~base_placement.sim.recording.DemoRecording`)."""
    from base_placement.sim import camera as sim_camera
    from base_placement.sim.mapping import occupancy_grid
    from base_placement.sim.pickup import PickupParams
    from base_placement.sim.robot import SimRobot
    from base_placement.sim.scene import baseline_goal, start_pose
    from base_placement.sim.world import build_world

    stage = _Stages(on_stage)
    profile = load_robot(config.robot)
    with stage("scene"):
        scene = config.build_scene()
        start = start_pose(config.seed, scene)
        world = build_world(scene, robot_start=start, seed=config.seed, robot=config.robot)
    truth = Target(world.object_position(scene.target.name),
                   tuple(float(v) for v in scene.target.size), source="truth")
    with stage("map"):
        grid = occupancy_grid(world)
        robot = SimRobot(world, grid, seed=config.seed, localization_noise=config.localization_noise,
                         robot_radius=config.params.navigation_radius,
                         pickup_kwargs={"object_size": truth.size,
                                        "params": PickupParams(base_slack_m=config.base_slack)},
                         depth_noise=DepthNoise.profile(config.depth_noise),
                         nav_failure_rate=config.nav_failure_rate,
                         footprint=driven_footprint(profile, config.params))
    tape = None
    if recorder is not None:  # the map and the start now, the plan when made, each drive after its attempt
        from base_placement.sim.recording import DemoRecording

        tape = DemoRecording(recorder, grid, start, world.time)
        on_attempt = _also(on_attempt, lambda attempt: tape.trace(robot.trace))
    with stage("look"):
        robot.look_at(_table_centre(scene))
    goal = baseline_goal(scene.table, **baseline_arm(profile))
    gesture = None
    if config.select == "gesture" and config.perception == "detect":
        from base_placement.sim.operator import OperatorSelector

        from base_placement.gesture.mlp import GestureClassifier

        classifier = None if config.gesture_model is None else GestureClassifier.load(config.gesture_model)
        gesture = OperatorSelector(world, scene, np.random.default_rng([config.seed, GESTURE_STREAM]),
                                   classifier=classifier)
    on_planned = on_look = on_view = None
    if tape is not None:  # the capture, the detections and the plan before the robot moves
        def on_planned(planned):
            tape.planned(planned, None if gesture is None else gesture.last, robot.current_pose())
        def on_look(frame, record):
            tape.look(frame, record, robot.trace)
        def on_view(frame, record):
            tape.view(frame, robot.trace)
    run = run_pipeline(
        robot, robot, grid, perception=config.perception, truth=truth,
        select=gesture or nearest_to(truth.position, SELECT_RADIUS), params=config.params,
        goals=None if config.approach == "proposed" else (lambda plan: [goal]),
        checks=config.checks, fallback=config.fallback,
        retry_pickup_reasons=frozenset({"unreachable"}) if config.retry_unreachable else frozenset(),
        stage=stage, on_attempt=on_attempt, closed_loop=not config.open_loop, on_planned=on_planned,
        on_look=on_look, reach_map=load_reach_model(profile) if config.params.strategy == "reach" else None,
        second_look=SecondLookParams() if config.second_look else None, on_view=on_view, replans=config.replans)
    frame, plan, outcome, cloud = run.frame, run.plan, run.outcome, run.cloud
    selection, perception_error = _selection_doc(config, gesture, run), run.perception_error
    if gesture is not None and gesture.last is not None and gesture.last.failure is not None:
        # the operator's gesture did not give the intended object: the robot never moves
        outcome = replace(outcome, failure_reason=gesture.last.failure)
        perception_error = f"gesture selection: {gesture.last.failure}"
    if tape is not None:
        with stage("record"):
            tape.finish(outcome, robot.trace, world.time)
    figures: list[str] = []
    figure_error = None
    if config.out is not None:
        with stage("figures"):
            try:
                figures = _write_figures(config.out, plan, grid, cloud, frame, start, outcome,
                                         robot, sim_camera.render_overview(world), config,
                                         run.detections, None if gesture is None else gesture.last)
            except OSError as exc:  # keep the run's results; the caller reports the error
                figure_error = f"could not write figures to {config.out}: {exc}"
    target = run.target
    return DemoReport(config, start, None if target is None else target.position,
                      None if target is None else target.planner_size,
                      "perception" if config.perception == "detect" else "simulator",
                      len(cloud), run.dropped_pixels, plan, outcome, stage.timings, tuple(figures),
                      bool(frame.raycast), figure_error, run.sparse_removed, truth.position,
                      None if run.detections is None else len(run.detections.objects),
                      perception_error, selection, run.looks, run.views, run.replans)


def driven_footprint(profile, params: PlannerParams):
    """The padded polygon a differential-drive robot navigates with (None: a round base's disc)."""
    if profile.drive != "differential" or params.footprint is None:
        return None
    return params.base_footprint


def baseline_arm(profile) -> dict:
    """:func:`~base_placement.sim.scene.baseline_goal`'s arguments for ``profile``'s robot: its
    arm's direction and plane, its simulated model's standoff."""
    return {"arm_direction": profile.arm.direction, "arm_offset": profile.arm.offset,
            "standoff": sim_robot(profile.name).baseline_standoff}


def _also(first: Callable[[Attempt], None] | None, then: Callable[[Attempt], None]) -> Callable[[Attempt], None]:
    """A callback calling ``first`` (if any), then ``then``."""
    def both(attempt: Attempt) -> None:
        if first is not None:
            first(attempt)
        then(attempt)

    return both


def _selection_doc(config: DemoConfig, gesture, run) -> dict:
    """The report's ``selection`` entry."""
    if config.perception != "detect":
        return {"by": "truth"}
    if gesture is None:
        det = None if run.target is None else run.target.detection
        return {"by": "cell", "bbox": None if det is None else [int(v) for v in det.bbox]}
    g = gesture.last
    if g is None:  # perception failed before the selection step ran
        return {"by": "gesture", "status": None, "intended": False, "failure": None}
    result = None if g.selection is None else g.selection.result
    op = None if g.selection is None else g.selection.operator
    det = None if result is None else result.detection
    return {"by": "gesture", "status": None if result is None else result.status,
            "reason": None if result is None else result.reason,
            "pointing": None if result is None else result.pointing,
            "bbox": None if det is None else [int(v) for v in det.bbox],
            "intended": g.intended, "failure": g.failure,
            "operator": None if op is None else {"stand": [round(float(v), 3) for v in op.stand],
                                                 "margin_deg": op.margin_deg},
            "events": [] if result is None else [
                {"time_s": round(e.time_s, 2), "state": e.state, "message": e.message}
                for e in result.events]}


def _table_centre(scene) -> np.ndarray:
    cx, cy = scene.table.centre
    return np.array([cx, cy, scene.table.height])


def _write_figures(out: Path, plan, grid, cloud, frame, start, outcome, robot, overview,
                   config, detections=None, gesture=None) -> list[str]:
    from base_placement.io.images import save_depth_preview, save_rgb
    from base_placement.viz.planning_figure import plot_plan

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    best = outcome.attempts[0].goal if outcome.attempts else None
    verdict = "picked" if outcome.success else f"failed: {outcome.failure_reason}"
    title = f"cell {tuple(config.cell)}, {config.approach}, seed {config.seed}: {verdict}"
    routes = [e.result.path.waypoints for e in robot.trace
              if e.kind == "navigate" and getattr(e.result, "path", None) is not None]
    paths = [] if plan is None else [
        plot_plan(plan, grid, cloud, out / "plan.png", robot_pose=start, best=best, title=title,
                  attempts=outcome.attempts, routes=routes,
                  best_label="best stand point" if config.approach == "proposed"
                  else "fixed goal (baseline)")]
    if detections is not None:
        from base_placement.core.camera import PinholeCamera
        from base_placement.viz.detection_figure import plot_detections

        paths.append(plot_detections(frame.rgb, detections,
                                     PinholeCamera(frame.intrinsics, frame.T_map_camera),
                                     out / "detections.png", title=f"head camera, cell {tuple(config.cell)}"))
    if gesture is not None and gesture.selection is not None:
        paths.append(_gesture_figure(out / "gesture.png", frame, detections, gesture, config))
    paths += [
        save_rgb(frame.rgb, out / "head_rgb.png"),
        save_depth_preview(frame.depth, out / "head_depth.png"),
        save_rgb(overview, out / "end_state.png"),
    ]
    if frame.depth_clean is not None and plan is not None:
        from base_placement.viz.depth_row import plot_depth_row

        q = np.linalg.inv(frame.T_map_camera) @ np.append(plan.object_position, 1.0)
        row = int(np.clip(round(frame.intrinsics.fy * q[1] / q[2] + frame.intrinsics.cy), 0,
                          frame.intrinsics.height - 1)) if q[2] > 0 else None
        paths.append(plot_depth_row(frame.depth_clean, frame.depth, out / "depth_row.png", row=row,
                                    title=f"head camera, {config.depth_noise} sensor model; "
                                          "the row through the target"))
    return [str(p) for p in paths]


def _gesture_figure(path: Path, frame, detections, gesture, config) -> Path:
    """The head camera with the detections, the operator's open palm, the (window-averaged)
    pointing hand, its ray and the selected box."""
    from base_placement.gesture.pointing import pointing_ray
    from base_placement.viz.gesture_figure import plot_gesture_figure

    sel = gesture.selection
    boxes = [] if detections is None else [o.bbox for o in detections.objects]
    scan = [f for f in sel.frames if f.phase == "scan" and f.landmarks is not None]
    hands = [{"landmarks": scan[-1].landmarks, "label": "scan"}] if scan else []
    result = sel.result
    if result.landmarks is not None:
        hands.append({"landmarks": result.landmarks, "label": "point", "ray": result.ray})
    else:
        point = [f for f in sel.frames if f.phase == "point" and f.landmarks is not None]
        if point:
            hands.append({"landmarks": point[-1].landmarks, "label": "point",
                          "ray": pointing_ray(point[-1].landmarks)})
    verdict = ("selected the intended object" if gesture.intended
               else f"{gesture.failure}: {result.reason}")
    shot = sel.pointing_frame  # the head camera with the pointing operator's body, when rendered
    return plot_gesture_figure(path, frame.rgb if shot is None else shot.rgb, hands, boxes, result.index,
                               title=f"gesture selection, cell {tuple(config.cell)}, seed {config.seed}: {verdict}",
                               zoom=True)
