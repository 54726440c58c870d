"""A planning request, whichever ROS serves it: the latest map and cloud, tf, Algorithm 1, the reply.

:class:`Planner` keeps the latest ``nav_msgs/OccupancyGrid`` and ``sensor_msgs/PointCloud2``
(messages of either ROS, read through :mod:`base_placement.ros.convert`), brings the cloud and
the requested object into the map frame through a ``lookup`` the adapter supplies (tf2 in ROS 1,
the NumPy tf buffer in ROS 2), plans, and returns a :class:`PlanReply` of plain data that the
adapter copies into its ``PlanStandPoints`` response. Frames: the map's ``header.frame_id``
(default ``map``); lengths in metres, angles in radians.

What a request needs from its inputs is kept between requests: the map is converted once per
message, and a map message whose content equals the kept map's (a map or costmap republished
with a new stamp) keeps the kept grid object, so the rasters and distance fields the planner
caches on it stay (:class:`~base_placement.core.grid.OccupancyGrid`); the cloud is converted
and brought into the map frame once per cloud message and transform (:class:`KeptCloud`: the
message object, its stamp and frame, the map frame and the 4 x 4 transform tf gave). An
organised cloud (a depth camera driver's, ``height`` > 1 rows) whose pixels are a pinhole
camera's also gives the look it was taken in (:func:`~base_placement.ros.node_core.organised.cloud_view`:
its depth image, the intrinsics fitted to it, and the transform), kept with it: the planner then
knows where the camera saw past the points (``plan_placements(views=...)``: a piece of the table
top hidden behind clutter is not free space). The fit is made once per cloud message, with its
conversion (a look at another transform reuses it); a cloud that is not organised, or not a
pinhole camera's, is planned on without a look, as the points alone.

With a ``lookup_now`` (a lookup that neither waits nor extrapolates), a new cloud is brought into
the map frame on arrival, off the request path: a thread of its own (the newest cloud only, when
several came meanwhile) asks tf for the transform at the cloud's stamp until tf can give it (up
to ``arrival_timeout`` s, while no newer cloud came) and converts it. A request still looks the
transform up itself and plans on the converted points only if its transform is the same, bit for
bit; if the conversion of its cloud at that transform is running, it waits for it, and otherwise
(tf could not give the transform on arrival, or gives another one now) it converts the cloud
itself, as without ``lookup_now``.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from base_placement.core.carving import DepthView
from base_placement.core.cloud import transform_points
from base_placement.core.errors import BasePlacementError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.reachability import ReachabilityMap
from base_placement.core.planner import PlacementPlan, plan_placements
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import candidate_costs
from base_placement.ros.node_core.after_reply import AfterReply
from base_placement.ros.node_core.organised import cloud_view
from base_placement.ros.convert import (cloud_from_msg, cloud_in_frame, frame_id, grid_from_msg, header_stamp_ns,
                                        matrix_to_pose2d)

#: ``lookup(target, source, stamp_ns)`` -> ``T_target_source`` (4x4); ``stamp_ns`` None: the latest.
Lookup = Callable[[str, str, "int | None"], np.ndarray]
#: How often (s) the arrival thread asks tf again for a new cloud's transform.
ARRIVAL_POLL_S = 0.01
#: The longest (s) a request waits for the arrival thread's conversion of its cloud (a safeguard:
#: the conversion itself takes milliseconds).
ARRIVAL_WAIT_S = 5.0


class RequestFailed(BasePlacementError):
    """A planning request cannot be served (no map or cloud yet, no transform, ...)."""


@dataclass(frozen=True)
class RejectedTry:
    """A try Algorithm 1 rejected (map frame): where, along which direction, and why."""

    x: float
    y: float
    direction: float
    distance: float
    reasons: tuple[str, ...]
    body_points: int
    arm_points: int


@dataclass(frozen=True)
class PlanReply:
    """A ``PlanStandPoints`` response as plain data: stand points cheapest first when the robot's
    pose is known (``costs`` then holds their costs in m, else it is empty and they keep the
    planner's order), each one's distance from the object, and every rejected try."""

    success: bool
    message: str
    frame: str = "map"
    candidates: tuple[Pose2D, ...] = ()
    costs: tuple[float, ...] = ()
    distances: tuple[float, ...] = ()
    rejected: tuple[RejectedTry, ...] = ()


@dataclass(frozen=True)
class KeptCloud:
    """A cloud message brought into the map frame, and what it was computed from: the message
    object (held, so its identity stays its own), its ``header.stamp`` (ns) and frame, the map
    frame and the transform ``T_map_cloud`` (4 x 4) tf gave at that stamp. Points (N, 3), m.
    ``view``: the look the cloud was taken in, with ``T`` as its camera's pose, when the cloud is
    organised and a pinhole camera's (:func:`~base_placement.ros.node_core.organised.cloud_view`),
    else None."""

    msg: Any
    stamp_ns: int
    frame: str
    map_frame: str
    T: np.ndarray
    points: np.ndarray
    view: DepthView | None = None

    @property
    def views(self) -> tuple[DepthView, ...]:
        """The looks these points came from, for ``plan_placements(views=...)``: the cloud's own
        (one), or none when it is not an organised pinhole camera's."""
        return () if self.view is None else (self.view,)

    def matches(self, msg: Any, stamp_ns: int, frame: str, map_frame: str, T: np.ndarray) -> bool:
        """Whether these points are ``msg``'s (the same object, stamp and frame) in ``map_frame``
        under the same transform (bit for bit)."""
        return (msg is self.msg and stamp_ns == self.stamp_ns and frame == self.frame
                and map_frame == self.map_frame and np.array_equal(T, self.T))


def view_at(msg: Any, stamp_ns: int, frame: str, T: np.ndarray,
            known: tuple[KeptCloud | None, ...] = ()) -> DepthView | None:
    """The look of cloud ``msg`` (its stamp and frame) at ``T`` (4 x 4, map <- cloud frame): the
    depth image and intrinsics of a kept conversion of the same message, stamp and frame
    (``known``) at the new pose, or fitted now (:func:`~base_placement.ros.node_core.organised.cloud_view`;
    None when the cloud is not an organised pinhole camera's)."""
    for kept in known:
        if kept is not None and kept.msg is msg and kept.stamp_ns == stamp_ns and kept.frame == frame:
            view = kept.view
            return None if view is None else dataclasses.replace(view, T_map_camera=np.array(T, dtype=np.float64))
    return cloud_view(msg, T)


def same_grid(a: OccupancyGrid | None, b: OccupancyGrid) -> bool:
    """Whether grid ``b`` has ``a``'s cells, resolution and placement (origin, its yaw)."""
    return (a is not None and a.data.shape == b.data.shape and a.resolution == b.resolution
            and tuple(a.origin) == tuple(b.origin) and a.origin_yaw == b.origin_yaw
            and a.occupied_threshold == b.occupied_threshold and np.array_equal(a.data, b.data))


def plan_reply(plan: PlacementPlan, frame: str, robot_pose: Pose2D | None) -> PlanReply:
    """The reply for ``plan``, ranked from ``robot_pose`` (map frame) when it is known."""
    candidates = plan.candidates
    distances = [t.distance for _, t in plan.candidate_directions]
    order = list(range(len(candidates)))
    costs: tuple[float, ...] = ()
    if robot_pose is not None:
        all_costs = candidate_costs(candidates, np.array(plan.object_position), robot_pose)
        order.sort(key=all_costs.__getitem__)
        costs = tuple(float(all_costs[i]) for i in order)
    rejected = tuple(RejectedTry(t.x, t.y, d.angle, t.distance, tuple(t.reasons), t.body_points, t.arm_points)
                     for d in plan.directions for t in d.tries if not t.accepted)
    message = (f"{len(candidates)} stand point(s), {len(rejected)} rejected tries"
               + ("" if robot_pose is not None else "; robot pose unknown, not ranked"))
    return PlanReply(True, message, frame, tuple(candidates[i] for i in order), costs,
                     tuple(float(distances[i]) for i in order), rejected)


class Planner:
    """The latest map and cloud, and Algorithm 1 on them for one object at a time.

    ``on_plan(plan, frame)`` is called after every successful plan (the adapters publish the
    markers there). A request before the first map or cloud waits up to ``input_timeout`` s for
    them (a node asked right after it started). ``params`` may be replaced while the node runs
    (ROS 2 parameter sets). ``lookup_now`` (raises at once when tf cannot give the transform, and
    gives only transforms tf knows on both sides of the stamp): each new cloud is converted on
    arrival in a thread of its own, which tries for up to ``arrival_timeout`` s (see the module);
    :meth:`close` stops that thread.
    """

    def __init__(self, params: PlannerParams, lookup: Lookup, *, base_frame: str = "base_link",
                 map_topic: str = "/map", cloud_topic: str = "/points", input_timeout: float = 0.0,
                 on_plan: Callable[[PlacementPlan, str], None] | None = None,
                 reach_map: ReachabilityMap | None = None, lookup_now: Lookup | None = None,
                 arrival_timeout: float = 0.0) -> None:
        self.params, self.lookup, self.base_frame = params, lookup, base_frame
        self.reach_map = reach_map  # the robot's, for the reach strategy (None: the HSR's)
        self.map_topic, self.cloud_topic, self.on_plan = map_topic, cloud_topic, on_plan
        self.input_timeout = input_timeout
        self.lookup_now, self.arrival_timeout = lookup_now, arrival_timeout
        self._lock = threading.Condition()
        self._grid = None
        self._map_frame = "map"
        self._cloud_msg: Any = None
        self._clouds = 0  # clouds received so far
        self._kept: KeptCloud | None = None  # the cloud the latest plan was made on, in the map frame
        self._arrived: KeptCloud | None = None  # the newest cloud, converted on arrival
        self._converting: tuple[Any, str, np.ndarray] | None = None  # (msg, map frame, T) being converted
        self._arrivals = (AfterReply(self._on_arrival, name="base_placement-cloud")
                          if lookup_now is not None else None)

    def close(self) -> None:
        """Stop converting clouds on arrival (the thread ends; requests convert as they need)."""
        arrivals, self._arrivals = self._arrivals, None
        if arrivals is not None:
            arrivals.close(timeout=1.0)

    @property
    def map_frame(self) -> str:
        return self._map_frame

    @property
    def grid(self):  # noqa: ANN201 - the OccupancyGrid, or None before a map came
        """The map the next request plans on (None until one is received)."""
        return self._grid

    def set_map(self, msg: Any) -> None:
        """Keep ``msg`` (an OccupancyGrid) as the map; a bad one raises and the old one stays. A
        map equal to the kept one (cells, resolution, placement) keeps the kept grid object, and
        with it what the planner has cached on it."""
        grid = grid_from_msg(msg)
        frame = frame_id(msg, "OccupancyGrid") or "map"
        with self._lock:
            if not same_grid(self._grid, grid):
                self._grid = grid
            self._map_frame = frame
            self._lock.notify_all()

    def set_cloud(self, msg: Any) -> None:
        """Keep ``msg`` (a PointCloud2); it is brought into the map frame at its stamp's tf on
        arrival (with ``lookup_now``), or by the first request that needs it."""
        with self._lock:
            self._cloud_msg = msg
            self._clouds += 1
            self._lock.notify_all()
        arrivals = self._arrivals
        if arrivals is not None:
            arrivals.submit(msg)

    def _latest(self, msg: Any) -> bool:
        return msg is self._cloud_msg and self._arrivals is not None

    def _on_arrival(self, msgs: list) -> None:
        """(Arrival thread) bring the newest of ``msgs`` into the map frame once tf can give its
        transform, unless a newer cloud comes first or a request already did."""
        msg = msgs[-1]
        with self._lock:
            if not self._latest(msg):
                return
            map_frame = self._map_frame
        try:
            frame = frame_id(msg, "PointCloud2") or map_frame
            stamp = header_stamp_ns(msg, "PointCloud2")
        except BasePlacementError:
            return  # a request reports it
        deadline = time.monotonic() + self.arrival_timeout
        while True:
            try:
                T = np.asarray(self.lookup_now(map_frame, frame, stamp), dtype=np.float64).copy()
                break
            except BasePlacementError:
                if time.monotonic() >= deadline or not self._latest(msg):
                    return
            time.sleep(ARRIVAL_POLL_S)
        with self._lock:
            if not self._latest(msg) or any(k is not None and k.matches(msg, stamp, frame, map_frame, T)
                                            for k in (self._arrived, self._kept)):
                return
            self._converting = (msg, map_frame, T)
        arrived = None
        try:
            points = cloud_in_frame(msg, T)
            points.setflags(write=False)
            arrived = KeptCloud(msg, stamp, frame, map_frame, T, points, cloud_view(msg, T))
        except BasePlacementError:
            pass  # a request reports it
        finally:
            with self._lock:
                if arrived is not None and msg is self._cloud_msg:
                    self._arrived = arrived
                self._converting = None
                self._lock.notify_all()

    @property
    def clouds_received(self) -> int:
        """How many clouds have come so far (to wait for one taken after some moment)."""
        with self._lock:
            return self._clouds

    def cloud_after(self, count: int, timeout: float) -> np.ndarray | None:
        """The first cloud received after the ``count``-th, in the map frame (its stamp's tf),
        waiting up to ``timeout`` s for it; None if none came (or it cannot be transformed)."""
        with self._lock:
            if not self._lock.wait_for(lambda: self._clouds > count, timeout):
                return None
            msg, map_frame = self._cloud_msg, self._map_frame
        try:
            frame = frame_id(msg, "PointCloud2") or map_frame
            T = self.lookup(map_frame, frame, header_stamp_ns(msg, "PointCloud2"))
            return transform_points(cloud_from_msg(msg), T)
        except BasePlacementError:
            return None

    def robot_pose(self) -> Pose2D | None:
        """The base's pose in the map frame (tf, latest), or None when tf does not know it."""
        try:
            return matrix_to_pose2d(self.lookup(self._map_frame, self.base_frame, None))
        except BasePlacementError:
            return None

    def plan(self, obj: Any, width: float, height: float, start: Pose2D | None = None
             ) -> tuple[PlacementPlan, str]:
        """Algorithm 1 for a ``geometry_msgs/PointStamped`` ``obj`` (any frame tf knows) of
        ``width`` x ``height`` (m); returns the plan and the map frame it is in. ``start``: the
        robot's pose in the map (None: looked up in tf now)."""
        with self._lock:
            self._lock.wait_for(lambda: self._grid is not None and self._cloud_msg is not None,
                                timeout=self.input_timeout)
            grid, map_frame, cloud_msg, params = self._grid, self._map_frame, self._cloud_msg, self.params
            reach_map = self.reach_map
        if grid is None:
            raise RequestFailed(f"no map received on {self.map_topic} yet")
        if cloud_msg is None:
            raise RequestFailed(f"no point cloud received on {self.cloud_topic} yet")
        kept = self.kept_in_map(cloud_msg, map_frame)
        obj_frame = frame_id(obj, "object") or map_frame
        T_obj = self.lookup(map_frame, obj_frame, header_stamp_ns(obj, "object"))
        p = obj.point
        position = T_obj @ np.array([p.x, p.y, p.z, 1.0])
        plan = plan_placements(object_position=position[:3], object_size=(width, height),
                               cloud=kept.points, grid=grid, params=params,
                               start=start if start is not None else self.robot_pose(), reach_map=reach_map,
                               views=kept.views)
        if self.on_plan is not None:
            self.on_plan(plan, map_frame)
        return plan, map_frame

    def cloud_in_map(self, msg: Any, map_frame: str) -> np.ndarray:
        """``msg``'s points (N, 3) in ``map_frame`` at the cloud's stamp (tf looked up each time);
        converted and transformed only when the message or the transform differs from the last
        request's and from the conversion on arrival (:class:`KeptCloud`); while the arrival
        thread converts this message at this transform, waits for it."""
        return self.kept_in_map(msg, map_frame).points

    def kept_in_map(self, msg: Any, map_frame: str) -> KeptCloud:
        """``msg`` in ``map_frame`` at the cloud's stamp as a :class:`KeptCloud` (its points and
        its look), found or made as :meth:`cloud_in_map` says; it becomes the kept cloud."""
        frame = frame_id(msg, "PointCloud2") or map_frame
        stamp = header_stamp_ns(msg, "PointCloud2")
        T = np.asarray(self.lookup(map_frame, frame, stamp), dtype=np.float64)

        def converting() -> bool:
            c = self._converting
            return c is not None and c[0] is msg and c[1] == map_frame and np.array_equal(c[2], T)

        with self._lock:
            if converting():
                self._lock.wait_for(lambda: not converting(), timeout=ARRIVAL_WAIT_S)
            candidates = (self._kept, self._arrived)
        for kept in candidates:
            if kept is not None and kept.matches(msg, stamp, frame, map_frame, T):
                self._kept = kept
                return kept
        points = cloud_in_frame(msg, T)
        points.setflags(write=False)  # shared by the requests that plan on it
        kept = KeptCloud(msg, stamp, frame, map_frame, T.copy(), points, view_at(msg, stamp, frame, T, candidates))
        self._kept = kept
        return kept

    def request(self, obj: Any, width: float, height: float) -> PlanReply:
        """A whole ``plan_stand_points`` request: a failure is a reply naming the reason."""
        start = self.robot_pose()  # one tf lookup: the plan's route checks and the ranking
        try:
            plan, frame = self.plan(obj, width, height, start=start)
        except BasePlacementError as exc:
            return PlanReply(False, str(exc), self._map_frame)
        return plan_reply(plan, frame, start)

    def kept_cloud(self) -> KeptCloud | None:
        """The cloud the latest plan was made on, in the map frame (None before the first)."""
        return self._kept

    def kept_after(self, count: int, timeout: float) -> KeptCloud | None:
        """The first cloud received after the ``count``-th as a :class:`KeptCloud` (its message,
        frame and transform to the map at its stamp, and its points in the map), waiting up to
        ``timeout`` s for it; None if none came (or it cannot be transformed)."""
        with self._lock:
            if not self._lock.wait_for(lambda: self._clouds > count, timeout):
                return None
            msg, map_frame = self._cloud_msg, self._map_frame
        try:
            return self.kept_in_map(msg, map_frame)
        except BasePlacementError:
            return None
