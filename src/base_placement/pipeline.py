"""One pipeline for every backend: capture -> localise (perception) -> select -> plan (Algorithm 1)
-> execute (Algorithm 2).

The sequence is written once, here, over small protocols: a camera that captures an RGB-D frame
with its pose (:class:`RGBDCamera`) and a robot that reports its pose, navigates and picks up
(:class:`PickRobot`). The simulated demo, the experiment and a ROS node supply those; they do
not re-implement the sequence. Which detected object is the target is a pluggable step
(:data:`Selector`): :func:`nearest_to` picks the detection nearest a point (the simulated
experiment's "the object in cell (x, y)"); a gesture front end plugs in its own selector.

``perception="truth"`` skips detection and takes a :class:`Target` the caller knows (the
simulator's ground truth), for comparison. A frame in which perception finds no target is a
failed pick with reason ``object_not_detected``, not an exception.

The loop is closed at the stand point (``closed_loop=True``, the default): after every arrival
the robot looks at the target again and the pickup gets the re-measured position and size
(:mod:`base_placement.reobserve`; a target not found again fails the attempt as
``object_lost``, a stand point no longer good for it as ``unreachable``, and Algorithm 2 moves
on to the next stand point after either). ``closed_loop=False`` is the paper's pipeline: the pickup gets what was measured before
the drive. Map frame, metres.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, replace
from typing import Any, Literal, Protocol

import numpy as np

from base_placement.core.camera import PinholeCamera, depth_to_points
from base_placement.core.errors import InvalidParameterError, PerceptionError
from base_placement.core.executor import Attempt, PickOutcome, pick_with_fallback
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.planner import REASONS, PlacementPlan, plan_placements
from base_placement.core.pose import Pose2D
from base_placement.core.reachability import ReachabilityMap
from base_placement.core.ranking import motion_cost
from base_placement.core.regions import influence_radius
from base_placement.perception import DetectedObject, DetectionParams, Detections, detect_objects
from base_placement.perception.phantoms import flying_pixels
from base_placement.core.cloud import remove_sparse_points
from base_placement.observation import Frame, Target
from base_placement.core.carving import CARVE_MARGIN, DepthView, fuse_looks
from base_placement.registration import register_look, registered_frame
from base_placement.reobserve import MOVE_ON, LookParams, LookRecord, StandPointLook, find_again
from base_placement.second_look import (CLOSER, HIDDEN, PARTLY, SEARCHING, SecondLookParams, View, ViewRecord,
                                        camera_range, go_and_look, hidden_share, record)

PERCEPTION_MODES = ("detect", "truth")
Perception = Literal["detect", "truth"]
#: Failure reason of a pick whose target perception did not find.
NOT_DETECTED = "object_not_detected"
#: Neighbourhood (m) of the sparse-point filter applied to the capture before planning.
SPARSE_RADIUS = 0.03


class RGBDCamera(Protocol):
    def capture(self) -> Frame:
        """One frame from the camera as it points now."""


class PickRobot(Protocol):
    """The executor's robot, whose pickup is told the target's size (w, d, h) in metres.

    For the look from the stand point it may also offer ``look_at(point)`` (aim the head at a
    map point) and ``grasp_check(position, size)`` (why no grasp is clear from where it
    stands, None if one is); without them the look captures as the head points and leaves the
    verdict to the pickup (:mod:`base_placement.reobserve`).
    """

    def current_pose(self) -> Pose2D: ...

    def navigate(self, goal: Pose2D) -> bool: ...

    def pickup(self, object_position: np.ndarray, object_size: Sequence[float] | None = None,
               object_yaw: float | None = None) -> Any: ...


Selector = Callable[[Detections, Frame], DetectedObject | None]


class nearest_to:  # noqa: N801 - a selector, used like the function it replaced
    """A selector taking the detection horizontally nearest ``point`` (map frame), if it lies
    within ``max_distance`` metres. Its :attr:`expected` place (``point``, with its height if
    given) is where the second look searches when no detection is near it."""

    def __init__(self, point: Sequence[float], max_distance: float = 0.1) -> None:
        p = np.asarray(point, dtype=float).reshape(-1)
        self._xy, self.max_distance = p[:2], float(max_distance)
        self.expected = p[:3] if len(p) >= 3 else None

    def __call__(self, detections: Detections, frame: Frame) -> DetectedObject | None:
        best = detections.nearest(self._xy)
        if best is None or np.hypot(*(best.position[:2] - self._xy)) > self.max_distance:
            return None
        return best


@dataclass(frozen=True, eq=False)
class PipelineResult:
    """What one run of the pipeline saw and did. ``plan`` is None when no target was found
    (then ``outcome.failure_reason`` is :data:`NOT_DETECTED` and ``perception_error`` says why).
    ``looks`` are the looks from the stand points, in order (empty with ``closed_loop=False``);
    ``views`` the second looks before the plan (:mod:`base_placement.second_look`); ``frame``
    is the last frame the target was localised in before the robot moved; ``replans`` how many
    times the stand points were planned again around a re-measured target (``plan`` is the
    latest plan, ``target`` and ``cloud`` what it was made from)."""

    perception: str
    frame: Frame
    detections: Detections | None
    target: Target | None
    cloud: np.ndarray
    dropped_pixels: int
    sparse_removed: int
    plan: PlacementPlan | None
    outcome: PickOutcome
    perception_error: str | None = None
    closed_loop: bool = False
    looks: tuple[LookRecord, ...] = ()
    views: tuple[ViewRecord, ...] = ()
    replans: int = 0


@dataclass(frozen=True)
class Planned:
    """What the pipeline knows before the robot moves, handed to ``on_planned`` (a live recording
    shows it then): the frame, the detections (None with ``perception="truth"``), the target and
    the plan (both None when no target was found) and the cloud the planner used (map frame, m)."""

    frame: Frame
    detections: Detections | None
    target: Target | None
    cloud: np.ndarray
    plan: PlacementPlan | None


class _SizedPickup:
    """The robot as the executor sees it, its pickup told the latest target's size."""

    def __init__(self, robot: PickRobot, target: Callable[[], Target]) -> None:
        self._robot, self._target = robot, target

    def current_pose(self) -> Pose2D:
        return self._robot.current_pose()

    def navigate(self, goal: Pose2D) -> bool:
        return self._robot.navigate(goal)

    def pickup(self, object_position: np.ndarray) -> Any:
        return self._robot.pickup(object_position, **self._target().pickup_options())


@contextmanager
def _no_stage(name: str) -> Iterator[None]:
    yield


def localise(frame: Frame, select: Selector, params: DetectionParams | None = None
             ) -> tuple[Detections | None, Target | None, str | None]:
    """Detect the objects in ``frame`` and select the target: ``(detections, target, why not)``;
    a frame with no plane or no selectable object gives ``target=None`` and the reason."""
    camera = PinholeCamera(frame.intrinsics, frame.T_map_camera)
    try:
        detections = detect_objects(frame.rgb, frame.depth, camera, params)
    except PerceptionError as exc:
        return None, None, str(exc)
    chosen = select(detections, frame)
    if chosen is None:
        why = (f"none of the {len(detections.objects)} detected object(s) was selected"
               if detections.objects else "no object stands on the supporting plane")
        return detections, None, why
    return detections, Target.from_detection(chosen), None


#: Mixed pixels this far (m) or more below the target's supporting surface are its curtain.
CURTAIN_BELOW = 0.02


def without_curtain(frame: Frame, cloud: np.ndarray, target: Target) -> tuple[np.ndarray, int]:
    """``cloud`` (the frame's points, map) without the curtain of mixed pixels below the target's
    supporting surface: depth-edge pixels (perception's
    :func:`~base_placement.perception.phantoms.flying_pixels`) more than :data:`CURTAIN_BELOW`
    below the surface, between its edge and the floor behind it. They are not dense enough to
    be a surface, too dense along an edge for the sparse-point filter, and they stand where a
    robot's arm rises beside the table. Mixed pixels at the surface's height or above (the rims
    of things on it) stay. Returns the cloud and how many points went."""
    v, u = np.nonzero(flying_pixels(frame.depth))
    if len(v) == 0:
        return cloud, 0
    k, T, d = frame.intrinsics, frame.T_map_camera, frame.depth[v, u]
    z_map = T[2, 0] * (u - k.cx) / k.fx * d + T[2, 1] * (v - k.cy) / k.fy * d + T[2, 2] * d + T[2, 3]
    support = float(target.position[2]) - float(target.planner_size[1]) / 2.0
    low = z_map < support - CURTAIN_BELOW
    if not low.any():
        return cloud, 0
    depth = frame.depth.copy()
    depth[v[low], u[low]] = 0.0
    kept, _ = depth_to_points(depth, frame.intrinsics, T)
    return kept, int(low.sum())


def run_pipeline(
    camera: RGBDCamera, robot: PickRobot, grid: OccupancyGrid, *,
    perception: Perception = "detect", select: Selector | None = None, truth: Target | None = None,
    params: PlannerParams | None = None, detection: DetectionParams | None = None,
    goals: Callable[[PlacementPlan], Sequence[Pose2D]] | None = None,
    checks: Sequence[str] = REASONS, fallback: bool = True,
    retry_pickup_reasons: frozenset[str] = frozenset(),
    stage: Callable[[str], AbstractContextManager] = _no_stage,
    on_attempt: Callable[[Attempt], None] | None = None,
    closed_loop: bool = True,
    on_planned: Callable[[Planned], None] | None = None,
    on_look: Callable[[Frame, LookRecord], None] | None = None,
    reach_map: ReachabilityMap | None = None,
    second_look: SecondLookParams | None = SecondLookParams(),
    on_view: Callable[[Frame | None, ViewRecord], None] | None = None,
    replans: int = 1,
) -> PipelineResult:
    """Capture, localise the target, plan stand points around it and pick it up.

    ``perception="detect"`` finds the objects in the frame and lets ``select`` choose the target;
    ``"truth"`` uses ``truth``. ``goals`` turns the plan into the goals to try (default: its
    candidates; the paper's baseline passes its fixed goal). ``checks`` restricts Algorithm 1's
    checks and ``fallback=False`` stops after the first failed navigation (ablations).
    ``closed_loop`` looks at the target again from every stand point before the pickup (see the
    module; False: the paper's open loop). ``second_look`` (None: never) drives to a viewpoint
    and looks again when the target is not found (and ``select`` knows its ``expected`` place),
    when something in front of it hides more than ``second_look.partly`` of it, or when no stand
    point is found for a target seen from afar (:mod:`base_placement.second_look`; that last only
    when the goals are the plan's candidates). Each step runs inside ``stage(name)`` (``capture``,
    ``perception``, ``searching`` for a second look, ``plan``, ``execute``, and ``reobserve`` for
    each look, within ``execute``) for timing. ``reach_map`` is the robot's reachability model for
    the ``reach`` strategy (default: the HSR-like robot's). ``on_planned`` gets a :class:`Planned`
    once the plan is made (or perception found no target), before the robot moves; ``on_view``
    each second look's frame (None if no viewpoint was reached) and record; ``on_look`` each
    look's last frame and record; ``on_attempt`` each attempt as it ends.

    ``replans`` (closed loop, the plan's candidates as goals): when every stand point has been
    tried and the last was refused for the re-measured target (:data:`~base_placement.reobserve.MOVE_ON`:
    the estimate from afar was off by more than the stand points' margin), plan again up to this
    many times around the re-measured target, on the cloud with the look that re-measured it
    fused in (registered into the map first, and the target found again there: :func:`_in_the_map`),
    from where the robot stands, and go on with those stand points (0: give up then).
    """
    if isinstance(replans, bool) or not isinstance(replans, int) or replans < 0:
        raise InvalidParameterError(f"replans must be a whole number >= 0, got {replans!r}")
    if perception not in PERCEPTION_MODES:
        raise InvalidParameterError(
            f"perception must be one of {', '.join(PERCEPTION_MODES)}, got {perception!r}")
    if perception == "detect" and select is None:
        raise InvalidParameterError("perception='detect' needs a target selector")
    if perception == "truth" and truth is None:
        raise InvalidParameterError("perception='truth' needs the true target")
    params = params or PlannerParams()
    with stage("capture"):
        frame = camera.capture()
        raw_cloud, dropped = depth_to_points(frame.depth, frame.intrinsics, frame.T_map_camera)
    frames, raws, views = [frame], [raw_cloud], []
    detections, error = None, None
    with stage("perception"):
        if perception == "detect":
            detections, target, error = localise(frame, select, detection)
        else:
            target = truth
    place = getattr(select, "expected", None)
    if target is None and second_look is not None and second_look.hidden and place is not None:
        with stage(SEARCHING):
            seen, found, view = _look_for_hidden(camera, robot, grid, params, np.asarray(place, float).reshape(3),
                                                 raw_cloud, frame, second_look, lambda f: localise(f, select, detection))
        views.append(view)
        if on_view is not None:
            on_view(seen.frame, view)
        if found is not None:
            frame, (detections, target, error) = seen.frame, found
            frames.append(frame)
            raws.append(depth_to_points(frame.depth, frame.intrinsics, frame.T_map_camera)[0])
    if target is None:
        if on_planned is not None:
            on_planned(Planned(frame, detections, None, raw_cloud, None))
        return PipelineResult(perception, frame, detections, None, raw_cloud, int(dropped), 0, None,
                              PickOutcome(False, (), NOT_DETECTED), error, views=tuple(views))
    partly = second_look is not None and perception == "detect" and second_look.partly > 0
    share = hidden_share(frame, target, second_look.partly_grow) if partly else 0.0
    if partly and share > second_look.partly:
        with stage(SEARCHING):
            seen, better, view = _look_past(camera, robot, grid, params, target, np.vstack(raws), frame, second_look,
                                            detection, share)
        views.append(view)
        if on_view is not None:
            on_view(seen.frame, view)
        if better is not None:
            frame, target = seen.frame, better
            frames.append(frame)
            raws.append(depth_to_points(frame.depth, frame.intrinsics, frame.T_map_camera)[0])

    def plan_on(frames: list[Frame], target: Target) -> tuple[np.ndarray, int, PlacementPlan]:
        margin = second_look.carve_margin if second_look is not None else CARVE_MARGIN
        cloud, sparse = _planning_cloud(frames, raws, target, params, margin)
        plan = plan_placements(object_position=target.position, object_size=target.planner_size,
                               cloud=cloud, grid=grid, params=params, object_points=target.points,
                               start=robot.current_pose(), reach_map=reach_map, views=_views(frames),
                               checks=tuple(checks))
        return cloud, sparse, plan

    with stage("plan"):
        cloud, sparse, plan = plan_on(frames, target)
    if (not plan.candidates and goals is None and second_look is not None and second_look.closer
            and camera_range(frame, target.position) > second_look.closer_than):
        with stage(SEARCHING):
            seen, again, view = _look_closer(camera, robot, grid, params, target, cloud, frame, second_look,
                                             perception, detection)
        if again is not None:
            frame, target = seen.frame, again
            frames.append(frame)
            raws.append(depth_to_points(frame.depth, frame.intrinsics, frame.T_map_camera)[0])
            with stage("plan"):
                cloud, sparse, plan = plan_on(frames, target)
            view = view.with_candidates(len(plan.candidates))
        views.append(view)
        if on_view is not None:
            on_view(seen.frame, view)
    if on_planned is not None:
        on_planned(Planned(frame, detections, target, cloud, plan))
    chosen = list(goals(plan)) if goals is not None else plan.candidates
    look = (StandPointLook(camera, robot, target, Target.from_detection, detection=detection,
                           stage=stage, on_look=on_look) if closed_loop else None)
    if closed_loop:
        retry_pickup_reasons = frozenset(retry_pickup_reasons) | MOVE_ON
    latest = (lambda: look.target) if look is not None else (lambda: target)
    def execute(goals: Sequence[Pose2D], target: Target, plan: PlacementPlan) -> PickOutcome:
        with stage("execute"):
            return pick_with_fallback(goals, target.position, _SizedPickup(robot, latest),
                                      retry_pickup_reasons=retry_pickup_reasons, fallback=fallback,
                                      on_attempt=on_attempt, cost=motion_cost(plan, grid), look=look)

    outcome = execute(chosen, target, plan)
    done = 0
    while (look is not None and goals is None and done < replans and not outcome.success
           and outcome.failure_reason in MOVE_ON and look.seen is not None):
        done += 1
        seen_there, target = _in_the_map(look.seen, look.target, cloud, detection)
        frames.append(seen_there)
        raws.append(depth_to_points(seen_there.depth, seen_there.intrinsics, seen_there.T_map_camera)[0])
        with stage("plan"):
            cloud, sparse, plan = plan_on(frames, target)
        if not plan.candidates:
            break
        again = execute(plan.candidates, target, plan)
        outcome = PickOutcome(again.success, outcome.attempts + again.attempts, again.failure_reason,
                              again.pickup_result)
    return PipelineResult(perception, frame, detections, target, cloud, int(dropped), int(sparse),
                          plan, outcome, closed_loop=closed_loop,
                          looks=tuple(look.records) if look is not None else (), views=tuple(views),
                          replans=done)


def _look_for_hidden(camera: RGBDCamera, robot: PickRobot, grid: OccupancyGrid, params: PlannerParams,
                     place: np.ndarray, cloud: np.ndarray, first: Frame, look: SecondLookParams,
                     find: Callable[[Frame], tuple[Detections | None, Target | None, str | None]]):
    """The ``hidden`` second look: drive to a viewpoint of ``place`` (3,) past ``cloud`` (what
    ``first``, the frame without the target, saw; map frame) and localise there with ``find``.
    Returns the view, what ``find`` gave (None unless the target was found) and the record."""
    seen = go_and_look(camera, robot, grid, params, place, cloud, float(np.asarray(first.T_map_camera)[2, 3]),
                       look.viewpoints)
    seen, registration = _registered(seen, cloud, place)
    found = find(seen.frame) if seen.frame is not None else None
    found = found if found is not None and found[1] is not None else None
    return seen, found, replace(record(HIDDEN, place, seen, camera_range(first, place), found is not None),
                                registration=registration)


def _look_past(camera: RGBDCamera, robot: PickRobot, grid: OccupancyGrid, params: PlannerParams, target: Target,
               cloud: np.ndarray, first: Frame, look: SecondLookParams, detection: DetectionParams | None,
               share: float):
    """The ``partly_seen`` second look: ``share`` of ``target`` was hidden in ``first``; drive
    to a viewpoint with a line of sight to its centre past ``cloud`` (what the looks so far saw,
    map frame), find it again there and measure how much of it that look hides. Returns the view,
    the target found there if that look hides less of it (None otherwise) and the record."""
    seen = go_and_look(camera, robot, grid, params, target.position, cloud, float(np.asarray(first.T_map_camera)[2, 3]),
                       look.viewpoints, sight=target.position)
    seen, registration = _registered(seen, cloud, target.position)
    again, after = None, None
    if seen.frame is not None:
        found, _ = find_again(seen.frame, target.position, target.size, _CLOSER_RADIUS, detection)
        if found is not None:
            again = Target.from_detection(found)
            after = hidden_share(seen.frame, again, look.partly_grow)
    better = again if again is not None and after < share else None
    return seen, better, replace(record(PARTLY, target.position, seen, camera_range(first, target.position),
                                        again is not None), registration=registration, hidden_share=(share, after))


def _look_closer(camera: RGBDCamera, robot: PickRobot, grid: OccupancyGrid, params: PlannerParams,
                 target: Target, cloud: np.ndarray, first: Frame, look: SecondLookParams, perception: str,
                 detection: DetectionParams | None):
    """The ``closer`` second look: drive to a viewpoint nearer ``target`` (seen in ``first``;
    its line of sight to the target's top), find it again there (the true target is kept with
    ``perception="truth"``: only the cloud gets better). Returns the view, the target found
    again (None if not) and the record."""
    top = target.position + np.array([0.0, 0.0, float(target.planner_size[1]) / 2.0])
    seen = go_and_look(camera, robot, grid, params, target.position, cloud, float(np.asarray(first.T_map_camera)[2, 3]),
                       look.viewpoints, sight=top)
    seen, registration = _registered(seen, cloud, target.position)
    again = None
    if seen.frame is not None and perception == "truth":
        again = target
    elif seen.frame is not None:
        found, _ = find_again(seen.frame, target.position, target.size, _CLOSER_RADIUS, detection)
        again = None if found is None else Target.from_detection(found)
    return seen, again, replace(record(CLOSER, target.position, seen, camera_range(first, target.position),
                                       again is not None), registration=registration)


def _in_the_map(frame: Frame, target: Target, cloud: np.ndarray, detection: DetectionParams | None
                ) -> tuple[Frame, Target]:
    """The stand point's look ``frame`` and the ``target`` it re-measured, for planning again: the
    look measured the target in the robot's own pose estimate there (where the arm reaches), the
    plan is made in the map, so the look is registered onto ``cloud`` (what the earlier looks saw)
    and the target found again in the registered frame; both unchanged when the registration is
    not accepted or the target is not found again there."""
    registration = register_look(cloud, depth_to_points(frame.depth, frame.intrinsics, frame.T_map_camera)[0],
                                 target.position)
    if not registration.accepted:
        return frame, target
    moved = registered_frame(frame, registration)
    expected = (registration.T @ np.append(target.position, 1.0))[:3]
    found, _ = find_again(moved, expected, target.size, _CLOSER_RADIUS, detection)
    return (moved, Target.from_detection(found)) if found is not None else (frame, target)


def _registered(seen: View, cloud: np.ndarray, place: np.ndarray) -> tuple[View, dict | None]:
    """``seen`` with its frame registered onto ``cloud`` (map frame: what the earlier looks saw)
    around ``place`` (:func:`~base_placement.registration.register_look`: the drive's localisation
    error between the looks), and the registration's record (None when nothing was seen)."""
    if seen.frame is None:
        return seen, None
    points, _ = depth_to_points(seen.frame.depth, seen.frame.intrinsics, seen.frame.T_map_camera)
    registration = register_look(cloud, points, np.asarray(place, dtype=float))
    return replace(seen, frame=registered_frame(seen.frame, registration)), registration.as_dict()


#: How far (m, horizontally) from the far look's estimate the closer look accepts the target:
#: the stand-point look's widened bound.
_CLOSER_RADIUS = LookParams().match_radius * LookParams().reaim_factor


def _views(frames: list[Frame]) -> tuple[DepthView, ...]:
    """The looks behind the planning cloud, for the planner's free-space evidence."""
    return tuple(DepthView(f.depth, f.intrinsics, f.T_map_camera) for f in frames)


def _planning_cloud(frames: list[Frame], raws: list[np.ndarray], target: Target, params: PlannerParams,
                    margin: float) -> tuple[np.ndarray, int]:
    """The cloud the planner gets from ``frames`` (in the order taken) and their points ``raws``
    (map frame): each frame's points without the curtain below the target's support (:func:`without_curtain`), later
    looks fused over earlier ones (:func:`~base_placement.core.carving.fuse_looks`), then the
    sparse points out, within the planner's neighbourhood of the target. Returns the cloud and
    how many points went (curtain and sparse)."""
    cloud, removed = None, 0
    for frame, points in zip(frames, raws):
        points, curtain = without_curtain(frame, points, target)
        removed += curtain
        if cloud is None:
            cloud = points
        else:
            cloud, _ = fuse_looks(cloud, points, frame.depth, frame.intrinsics, frame.T_map_camera, margin)
    cloud, sparse = remove_sparse_points(cloud, centre=target.position,
                                         keep_within=influence_radius(params) + SPARSE_RADIUS)
    return cloud, sparse + removed
