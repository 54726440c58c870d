"""Write a run's :class:`~base_placement.record.tape.RunTape` as Foxglove messages: into an MCAP
file, to Foxglove's live WebSocket, or both (``foxglove-sdk``).

Topics (the layout ``docs/foxglove_layout.json`` shows them; the docs page on recording lists
what each holds):

========================  ================  ===================================================
topic                     schema            what
========================  ================  ===================================================
``/tf``                   FrameTransforms   ``map`` -> ``base_link`` (start, every pose while
                                            driving), ``map`` -> the camera's optical frame
``/map``                  Grid              the occupancy grid (``occupancy`` 0..100, 255 unknown)
``/camera/rgb``           RawImage          the head camera's colour image (``rgb8``)
``/camera/depth``         RawImage          its depth (``32FC1``, metres)
``/camera/calibration``   CameraCalibration its pinhole model
``/camera/annotations``   ImageAnnotations  detection boxes and ids, hand landmarks, pointing ray
``/cloud``                PointCloud        the cloud the planner used, coloured by height
``/detections``           SceneUpdate       the detections as 3D boxes with ids (target yellow)
``/plan/tries``           SceneUpdate       every try: accepted green, rejected red with the
                                            checks it failed as text
``/plan/regions``         SceneUpdate       body boxes and arm corridors (``reach``: the arm's
                                            swept volumes) of the accepted tries
``/plan/ranking``         SceneUpdate       the stand points in the order they are tried, costs
``/navigation/route``     SceneUpdate       each navigation's planned route and goal
``/navigation/base_pose`` PoseInFrame       the base's pose while driving
``/grasp``                SceneUpdate       each grasp: where the arm aimed, kind, result
``/outcome``              SceneUpdate       the run's outcome, as text above the object
``/log``                  Log               the plan, each navigation and grasp, the outcome
========================  ================  ===================================================
"""

from __future__ import annotations

import math
from pathlib import Path

import foxglove
import numpy as np
from foxglove import channels as fc
from foxglove import messages as fm

from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.core.footprint import Footprint
from base_placement.core.pose import Pose2D
from base_placement.record import messages as msg
from base_placement.record.tape import RunTape

TOPICS = {
    "tf": "/tf", "map": "/map", "rgb": "/camera/rgb", "depth": "/camera/depth",
    "calibration": "/camera/calibration", "annotations": "/camera/annotations", "cloud": "/cloud",
    "detections": "/detections", "tries": "/plan/tries", "regions": "/plan/regions",
    "ranking": "/plan/ranking", "route": "/navigation/route", "base_pose": "/navigation/base_pose",
    "look": "/look", "grasp": "/grasp", "outcome": "/outcome", "log": "/log",
}
#: The most base poses a second of driving gives (the controller runs faster).
POSE_RATE_HZ = 20.0
#: The cloud is thinned to at most this many points (a uniform stride), to keep files small.
MAX_CLOUD_POINTS = 200_000
_TRY_SIZE = 0.04


class Recorder:
    """A recording sink: an MCAP file at ``path``, a live Foxglove WebSocket server on
    ``live_port`` (``host``, default localhost), or both (the server starts first: a port that
    cannot be served leaves no file behind). Use as a context manager, or
    :meth:`close` it; :meth:`write` adds one run (several runs may share a recording)."""

    def __init__(self, path: str | Path | None = None, *, live_port: int | None = None,
                 host: str = "127.0.0.1") -> None:
        self.path = None if path is None else Path(path)
        self._context = foxglove.Context()
        self._channels: dict[str, object] = {}
        self._writer = self._server = None
        self._grasps = 0
        self._looks = 0
        if live_port is not None:
            try:
                self._server = foxglove.start_server(name="base-placement", host=host, port=live_port,
                                                     context=self._context)
            except RuntimeError as exc:  # foxglove's error: the port is taken or not allowed
                self.close()
                reason = str(exc).split(": ", 1)[-1]
                raise InvalidParameterError(f"live recording: port {live_port} cannot be served ({reason})") from None
        if self.path is not None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._writer = foxglove.open_mcap(str(self.path), allow_overwrite=True, context=self._context)
            except OSError as exc:
                self.close()
                raise FileFormatError(f"recording {self.path} cannot be written: "
                                      f"{exc.strerror or exc}") from None

    @property
    def url(self) -> str | None:
        """The live server's WebSocket address (None without one)."""
        if self._server is None:
            return None
        return f"ws://127.0.0.1:{self._server.port}"

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Finish the MCAP file and stop the live server."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._server is not None:
            self._server.stop()
            self._server = None

    # -- plumbing ----------------------------------------------------------------------------
    def _log(self, key: str, message, t: float) -> None:
        channel = self._channels.get(key)
        if channel is None:
            kind = getattr(fc, type(message).__name__ + "Channel")
            channel = self._channels[key] = kind(TOPICS[key], context=self._context)
        channel.log(message, log_time=max(0, int(round(t * 1e9))))

    def _scene(self, key: str, t: float, *entities: fm.SceneEntity) -> None:
        self._log(key, fm.SceneUpdate(entities=list(entities)), t)

    # -- a run ---------------------------------------------------------------------------------
    def write(self, tape: RunTape) -> None:
        """Add every part of ``tape`` that is present, each at its own time (a live viewer sees
        it now; a run may be written in several parts, as it happens)."""
        if tape.grid is not None:
            self._log("map", msg.grid(tape.t0, tape.grid), tape.t0)
        if tape.start_pose is not None:
            self._log("tf", fm.FrameTransforms(transforms=[msg.base_transform(tape.t0, tape.start_pose)]), tape.t0)
        if tape.camera is not None:
            self._write_camera(tape)
        if tape.cloud is not None:
            t = tape.camera.t if tape.camera is not None else tape.plan_t
            pts = np.asarray(tape.cloud, dtype=float).reshape(-1, 3)
            if len(pts) > MAX_CLOUD_POINTS:
                pts = pts[:: math.ceil(len(pts) / MAX_CLOUD_POINTS)]
            self._log("cloud", msg.cloud(t, pts), t)
        if tape.detections or tape.target is not None:
            self._write_detections(tape)
        if tape.plan is not None:
            self._write_plan(tape)
        for i, drive in enumerate(tape.drives, tape.first_drive):
            self._write_drive(i, drive)
        for look in tape.looks:
            self._write_look(self._looks, look)
            self._looks += 1
        for grasp in tape.grasps:
            self._write_grasp(self._grasps, grasp)
            self._grasps += 1
        for t, note in tape.notes:
            self._log("log", msg.log(t, note), t)
        if tape.success is not None:
            self._write_outcome(tape)

    def _write_camera(self, tape: RunTape) -> None:
        cam = tape.camera
        t = cam.t
        self._log("tf", fm.FrameTransforms(transforms=[msg.camera_transform(t, cam.T_map_camera)]), t)
        self._log("rgb", msg.rgb_image(t, cam.rgb), t)
        self._log("depth", msg.depth_image(t, cam.depth), t)
        self._log("calibration", msg.calibration(t, cam.intrinsics), t)
        points, texts = [], []
        for box in tape.detections:
            if box.bbox is None:
                continue
            u0, v0, u1, v1 = box.bbox
            is_target = tape.target is not None and box.id == tape.target.id
            rgba = (1.0, 0.85, 0.1, 1.0) if is_target else msg.BLUE
            points.append(msg.image_points(t, [(u0, v0), (u1, v0), (u1, v1), (u0, v1)], rgba, kind="loop"))
            texts.append(msg.image_text(t, u0, max(0, v0 - 16), f"#{box.id}" + (" target" if is_target else ""), rgba))
        for hand in tape.hands:
            ht = hand.t
            points.append(msg.image_points(ht, hand.landmarks, msg.GREEN if hand.label == "scan" else msg.ORANGE,
                                           thickness=4.0))
            texts.append(msg.image_text(ht, *np.asarray(hand.landmarks)[0], hand.label))
            if hand.ray_origin is not None and hand.ray_direction is not None:
                o, d = np.asarray(hand.ray_origin, float), np.asarray(hand.ray_direction, float)
                length = float(max(cam.intrinsics.width, cam.intrinsics.height))
                points.append(msg.image_points(ht, [o, o + d * length], msg.ORANGE, kind="strip", thickness=2.0))
        if points or texts:
            self._log("annotations", fm.ImageAnnotations(timestamp=msg.stamp(t), points=points, texts=texts), t)

    def _write_detections(self, tape: RunTape) -> None:
        t = tape.camera.t if tape.camera is not None else tape.plan_t
        entities = []
        boxes = list(tape.detections) or [tape.target]
        for box in boxes:
            is_target = tape.target is not None and box.id == tape.target.id
            rgba = (1.0, 0.85, 0.1, 0.5) if is_target else (*msg.BLUE[:3], 0.4)
            x, y, z = np.asarray(box.position, float)
            entities.append(msg.entity(t, f"object-{box.id}", cubes=[msg.cube(x, y, z, box.size, rgba)],
                                       texts=[msg.text(x, y, z + box.size[2] / 2 + 0.05,
                                                       f"#{box.id}" + (" target" if is_target else ""))]))
        self._scene("detections", t, *entities)

    def _write_plan(self, tape: RunTape) -> None:
        from base_placement.core.regions import arm_z_band, body_rectangle

        plan, t = tape.plan, tape.plan_t
        p = plan.params
        o = np.asarray(plan.object_position, float)
        ok, bad, labels, regions = [], [], [], []
        kept = {id(tr) for _, tr in plan.candidate_directions}  # the reach strategy keeps the best few
        for direction in plan.directions:
            for tr in direction.tries:
                if id(tr) in kept:
                    ok.append(msg.cube(tr.x, tr.y, _TRY_SIZE / 2, (_TRY_SIZE,) * 3, msg.GREEN))
                elif not tr.accepted:
                    bad.append(msg.cube(tr.x, tr.y, _TRY_SIZE / 2, (_TRY_SIZE,) * 3, msg.RED))
                    labels.append(msg.text(tr.x, tr.y, 0.12, ", ".join(tr.reasons), msg.RED, size=10.0))
        self._scene("tries", t, msg.entity(t, "accepted", cubes=ok),
                    msg.entity(t, "rejected", cubes=bad, texts=labels))
        z_lo, z_hi = arm_z_band(o[2], plan.object_size[1], p)
        body_z = (p.floor_clearance, p.robot_height)
        for direction in plan.directions:
            for tr in direction.kept_tries:
                if p.footprint is not None and tr.yaw is not None:  # the polygon base, turned
                    outline = Footprint(polygon=p.footprint).turned(np.array([[tr.x, tr.y]]), np.array([tr.yaw]))[0]
                    for z in body_z:
                        ring = np.column_stack([outline, np.full(len(outline), z)])
                        regions.append(("line", msg.polyline(ring, (*msg.GREEN[:3], 0.8), 0.01, closed=True)))
                else:
                    body = body_rectangle(o[:2], direction.angle, tr.distance, p)
                    centre = body.mean(axis=0)
                    regions.append(msg.cube(centre[0], centre[1], sum(body_z) / 2,
                                            (2 * p.robot_radius, 2 * p.robot_radius, body_z[1] - body_z[0]),
                                            (*msg.GREEN[:3], 0.12), yaw=direction.angle))
                arm = self._arm_footprints(plan, tr, direction.angle)
                for quad in arm:
                    ring = np.column_stack([quad, np.full(len(quad), z_lo)])
                    regions.append(("line", msg.polyline(ring, (*msg.GREEN[:3], 0.8), 0.01, closed=True)))
                if not arm:
                    mid = o[:2] + 0.5 * tr.distance * np.array([math.cos(direction.angle), math.sin(direction.angle)])
                    regions.append(msg.cube(mid[0], mid[1], (z_lo + z_hi) / 2,
                                            (tr.distance, plan.object_size[0], z_hi - z_lo),
                                            (*msg.ORANGE[:3], 0.2), yaw=direction.angle))
        cubes = [r for r in regions if not isinstance(r, tuple)]
        lines = [r[1] for r in regions if isinstance(r, tuple)]
        self._scene("regions", t, msg.entity(t, "regions", cubes=cubes, lines=lines))
        texts, arrows = [], []
        for rank, r in enumerate(tape.ranking, 1):
            label = f"#{rank}" + ("" if r.cost is None else f" {r.cost:.2f} m")
            texts.append(msg.text(r.pose.x, r.pose.y, 0.3, label, msg.GREEN, size=12.0))
            arrows.append(fm.ArrowPrimitive(pose=msg.pose(r.pose.x, r.pose.y, 0.05, r.pose.yaw), shaft_length=0.2,
                                            shaft_diameter=0.02, head_length=0.06, head_diameter=0.05,
                                            color=msg.color(msg.GREEN)))
        self._scene("ranking", t, msg.entity(t, "ranking", texts=texts, arrows=arrows))
        n_tries = sum(len(d.tries) for d in plan.directions)
        self._log("log", msg.log(t, f"plan ({p.strategy}): {len(plan.directions)} directions, {n_tries} tries, "
                                    f"{len(plan.candidates)} accepted"), t)

    @staticmethod
    def _arm_footprints(plan, tr, angle: float) -> list[np.ndarray]:
        """The footprints (4, 2) of the arm's swept volume of a ``reach`` try (none otherwise)."""
        if getattr(plan, "arm", None) is None or tr.pitch is None:
            return []
        from base_placement.core.arms import arm_boxes

        boxes = arm_boxes(plan.arm).approach(plan.arm, np.array([[tr.x, tr.y]]), np.array(plan.object_position),
                               plan.object_size[1], np.array([tr.pitch]), np.array([tr.branch]),
                               np.array([tr.grasp == "top"]))
        return list(boxes.corners_xy()[0])

    def _write_drive(self, i: int, drive) -> None:
        t = drive.t
        lines = []
        if drive.route is not None and len(drive.route) >= 2:
            route = np.column_stack([np.asarray(drive.route, float), np.full(len(drive.route), 0.02)])
            lines.append(msg.polyline(route, msg.ORANGE if drive.arrived else msg.RED, 0.03))
        g = drive.goal
        self._scene("route", t, msg.entity(
            t, f"route-{i}", lines=lines,
            arrows=[fm.ArrowPrimitive(pose=msg.pose(g.x, g.y, 0.05, g.yaw), shaft_length=0.25, shaft_diameter=0.03,
                                      head_length=0.08, head_diameter=0.07, color=msg.color(msg.ORANGE))],
            texts=[msg.text(g.x, g.y, 0.45, f"goal {i + 1}" + ("" if drive.arrived else f": {drive.reason}"),
                            msg.ORANGE if drive.arrived else msg.RED, size=12.0)]))
        verdict = "arrived" if drive.arrived else f"failed ({drive.reason})"
        self._log("log", msg.log(t, f"navigation {i + 1} to ({g.x:.2f}, {g.y:.2f}, {g.yaw:.2f}): {verdict}"), t)
        poses = np.asarray(drive.poses, float).reshape(-1, 4)
        last = -math.inf
        for k, (pt, x, y, yaw) in enumerate(poses):
            if pt - last < 1.0 / POSE_RATE_HZ and k != len(poses) - 1:
                continue
            last = pt
            p2 = Pose2D(float(x), float(y), float(yaw))
            self._log("tf", fm.FrameTransforms(transforms=[msg.base_transform(pt, p2)]), pt)
            self._log("base_pose", fm.PoseInFrame(timestamp=msg.stamp(pt), frame_id=msg.MAP,
                                                  pose=msg.pose(p2.x, p2.y, 0.0, p2.yaw)), pt)

    def _write_look(self, i: int, look) -> None:
        """The expected box (grey) and the re-found one (yellow), the correction in words."""
        t = look.t
        ex, ey, ez = np.asarray(look.expected, float)
        size = look.size or (0.05, 0.05, 0.05)
        cubes = [msg.cube(ex, ey, ez, size, (0.6, 0.6, 0.6, 0.35))]
        if look.remeasured is None:
            words = f"look {i + 1}: {look.verdict}"
        else:
            cubes.append(msg.cube(*np.asarray(look.remeasured, float), size, (1.0, 0.85, 0.1, 0.6)))
            words = (f"look {i + 1}: {look.verdict}, by {look.found_by}, corrected {look.correction_m * 100:.1f} cm "
                     f"{math.degrees(look.correction_rad):+.1f} deg")
        ok = look.verdict == "ok"
        self._scene("look", t, msg.entity(t, f"look-{i}", cubes=cubes, texts=[
            msg.text(ex, ey, ez + size[2] / 2 + 0.15, words, msg.GREEN if ok else msg.RED)]))
        self._log("log", msg.log(t, words, level="info" if ok else "warning"), t)

    def _write_grasp(self, i: int, g) -> None:
        x, y, z = np.asarray(g.position, float)
        top = g.kind != "side"
        arrow = fm.ArrowPrimitive(
            pose=fm.Pose(position=msg.vec(x, y, z + 0.25 if top else z),
                         orientation=fm.Quaternion(x=0.0, y=math.sin(math.pi / 4), z=0.0, w=math.cos(math.pi / 4))
                         if top else msg.yaw_quaternion(0.0)),
            shaft_length=0.17, shaft_diameter=0.015, head_length=0.06, head_diameter=0.04,
            color=msg.color(msg.GREEN if g.success else msg.RED))
        words = f"{g.kind or 'no'} grasp: " + ("held" if g.success else (g.reason or "failed"))
        self._scene("grasp", g.t, msg.entity(g.t, f"grasp-{i}", arrows=[arrow],
                                             texts=[msg.text(x, y, z + 0.35, words, msg.GREEN if g.success else msg.RED)]))
        self._log("log", msg.log(g.t, f"grasp {i + 1} at ({x:.3f}, {y:.3f}, {z:.3f}): {words}",
                                 level="info" if g.success else "warning"), g.t)

    def _write_outcome(self, tape: RunTape) -> None:
        t = tape.outcome_t
        words = "picked" if tape.success else f"failed: {tape.failure_reason}"
        where = None
        if tape.target is not None:
            where = np.asarray(tape.target.position, float)
        elif tape.plan is not None:
            where = np.asarray(tape.plan.object_position, float)
        elif tape.outcome_at is not None:
            where = np.asarray(tape.outcome_at, float)
        if where is not None:
            self._scene("outcome", t, msg.entity(t, "outcome", texts=[
                msg.text(where[0], where[1], where[2] + 0.5, words, msg.GREEN if tape.success else msg.RED, 18.0)]))
        self._log("log", msg.log(t, f"outcome: {words}", level="info" if tape.success else "error"), t)
