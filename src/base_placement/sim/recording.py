"""A simulated run as :class:`~base_placement.record.tape.RunTape` parts, on the simulator's clock.

The demo hands this what its run produced and gets plain data back for the recorder, in the
order it happens, so a live viewer follows the run: :func:`start_tape` (the map and the start
pose, before the pipeline), :func:`planned_tape` (the capture at its simulated time, the cloud,
the detections, the operator's hands, the plan and the ranking, once the plan is made and
before the robot moves), :func:`trace_tape` (each navigation's route and the base's poses while
driving, the physics pose, and each grasp, as the robot's trace grows: after every attempt),
:func:`look_tape` (each look from a stand point, its frame and what it found, as it is made) and
:func:`outcome_tape` (when the run ends). Map frame, metres. :class:`DemoRecording` keeps track
of what was written.
"""

from __future__ import annotations

import numpy as np

from base_placement.core.executor import PickOutcome
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import candidate_costs, motion_cost
from base_placement.record.tape import Box3D, CameraShot, Drive, Grasp, Hand, Look, Ranked, RunTape


class DemoRecording:
    """Feeds one simulated run to ``recorder`` part by part (see the module)."""

    def __init__(self, recorder, grid: OccupancyGrid, start: Pose2D, t0: float) -> None:
        self.recorder, self.grid, self.start = recorder, grid, start
        self._written = 0
        self._target: np.ndarray | None = None  # where the outcome is shown (the target, once known)
        recorder.write(start_tape(grid, start, t0))

    def trace(self, trace) -> None:
        """Write the trace events not yet written (call after each attempt and at the end)."""
        self.recorder.write(trace_tape(trace[self._written:], first_drive=self._drives(trace)))
        self._written = len(trace)

    def _drives(self, trace) -> int:
        return sum(e.kind == "navigate" for e in trace[:self._written])

    def planned(self, planned, gesture=None, robot_pose: Pose2D | None = None) -> None:
        """Write what the pipeline saw and decided (a :class:`~base_placement.pipeline.Planned`),
        ``gesture`` the operator's :class:`~base_placement.sim.operator.SceneGesture` (or None);
        the ranking is from ``robot_pose`` (where the robot stands when the plan is made: a second
        look's viewpoint; default the start)."""
        tape = planned_tape(self.grid, robot_pose or self.start, planned, gesture)
        self._target = None if tape.target is None else tape.target.position
        self.recorder.write(tape)

    def look(self, frame, record, trace=None) -> None:
        """Write one look from a stand point: its frame (the camera channels show the new view)
        and ``record`` (a :class:`~base_placement.reobserve.LookRecord`), after the ``trace``
        events not yet written (the drive to the stand point)."""
        if trace is not None:
            self.trace(trace)
        self.recorder.write(look_tape(frame, record))

    def view(self, frame, trace=None) -> None:
        """Write a second look (:mod:`base_placement.second_look`): the drive to its viewpoint
        (the ``trace`` events not yet written) and the frame captured there (None: no viewpoint
        was reached), on the camera channels."""
        if trace is not None:
            self.trace(trace)
        if frame is not None:
            t = float(getattr(frame, "time", 0.0))
            self.recorder.write(RunTape(camera=CameraShot(t, frame.rgb, frame.depth, frame.intrinsics,
                                                          frame.T_map_camera)))

    def finish(self, outcome: PickOutcome, trace, end_time: float) -> None:
        """Write the trace events not yet written and the outcome at ``end_time`` (s)."""
        self.trace(trace)
        self.recorder.write(outcome_tape(outcome, end_time, self._target))


def start_tape(grid: OccupancyGrid, start: Pose2D, t0: float = 0.0) -> RunTape:
    """The map and the robot's start pose at ``t0``."""
    return RunTape(t0=t0, grid=grid, start_pose=start)


def trace_tape(events, first_drive: int = 0) -> RunTape:
    """The navigations and pickups among the robot's :class:`~base_placement.sim.robot.TraceEvent`
    ``events``; ``first_drive`` numbers the first drive (earlier ones were written before)."""
    drives, grasps = [], []
    for event in events:
        if event.kind == "navigate":
            r = event.result
            goal = event.request["goal"]
            drives.append(Drive(event.sim_time, Pose2D(goal["x"], goal["y"], goal["yaw"]),
                                None if r.path is None else np.asarray(r.path.waypoints, float),
                                np.empty((0, 4)) if r.track is None else r.track, bool(r.success), r.reason))
        elif event.kind == "pickup":
            r = event.result
            grasps.append(Grasp(event.sim_time, np.asarray(event.request["object_position"], float),
                                getattr(r, "grasp", None), bool(r), getattr(r, "reason", None)))
    return RunTape(drives=tuple(drives), grasps=tuple(grasps), first_drive=first_drive)


def planned_tape(grid: OccupancyGrid, start: Pose2D, planned, gesture=None) -> RunTape:
    """What the pipeline saw and decided before the robot moved: ``planned`` a
    :class:`~base_placement.pipeline.Planned`, ``gesture`` the operator's
    :class:`~base_placement.sim.operator.SceneGesture` (None without one); the ranking is the
    candidates' cost order from ``start``."""
    frame = planned.frame
    t_cap = float(getattr(frame, "time", 0.0))
    camera = CameraShot(t_cap, frame.rgb, frame.depth, frame.intrinsics, frame.T_map_camera)
    detections = () if planned.detections is None else tuple(
        Box3D(o.id, np.asarray(o.position, float), (o.width, o.width, o.height), tuple(int(v) for v in o.bbox))
        for o in planned.detections.objects)
    target = None
    if planned.target is not None:
        det = planned.target.detection
        target = Box3D(-1 if det is None else det.id, np.asarray(planned.target.position, float),
                       tuple(float(v) for v in planned.target.size),
                       None if det is None else tuple(int(v) for v in det.bbox), "target")
    plan, ranking = planned.plan, ()
    if plan is not None and plan.candidates:
        costs = candidate_costs(plan.candidates, np.asarray(plan.object_position), start,
                                *([c] if (c := motion_cost(plan, grid)) else []))
        ranking = tuple(Ranked(p, float(c)) for c, p in sorted(zip(costs, plan.candidates),
                                                                  key=lambda pc: pc[0]))
    return RunTape(camera=camera, cloud=planned.cloud, detections=detections, target=target,
                   hands=_hands(t_cap, gesture), plan=plan, plan_t=t_cap, ranking=ranking)


def look_tape(frame, record) -> RunTape:
    """A look from a stand point: the frame it took last (at its simulated time) and what it found
    (``record`` a :class:`~base_placement.reobserve.LookRecord`)."""
    t = float(getattr(frame, "time", 0.0))
    look = Look(t, np.asarray(record.expected, float),
                None if record.remeasured is None else np.asarray(record.remeasured, float),
                record.size, record.found_by, record.correction_m, record.correction_rad, record.verdict)
    return RunTape(camera=CameraShot(t, frame.rgb, frame.depth, frame.intrinsics, frame.T_map_camera),
                   looks=(look,))


def outcome_tape(outcome: PickOutcome, end_time: float, where: np.ndarray | None = None) -> RunTape:
    """The run's outcome at ``end_time`` (s, the simulator's clock), shown above ``where`` (map,
    m; the target)."""
    return RunTape(success=bool(outcome.success), failure_reason=outcome.failure_reason,
                   outcome_t=float(end_time), outcome_at=where)


def _hands(t: float, gesture) -> tuple[Hand, ...]:
    """The operator's open palm (its last Scan frame) and the pointing hand with its ray."""
    sel = None if gesture is None else gesture.selection
    if sel is None:
        return ()
    hands = []
    scan = [f for f in sel.frames if f.phase == "scan" and f.landmarks is not None]
    if scan:
        hands.append(Hand(t, np.asarray(scan[-1].landmarks, float), "scan"))
    result = sel.result
    if result.landmarks is not None:
        ray = result.ray
        hands.append(Hand(t, np.asarray(result.landmarks, float), "point",
                          None if ray is None else np.asarray(ray.origin, float),
                          None if ray is None else np.asarray(ray.direction, float)))
    return tuple(hands)
