"""RViz markers of a plan (``visualization_msgs/MarkerArray``), as in the paper's Fig. 3.

Namespaces: ``object`` (the target's box, blue), ``stand_points`` (the plan's candidates: green
arrows facing the object), ``body`` (their 2 r_r x 2 r_r x h_r body boxes, translucent green),
``arm`` (their arm corridors, from the object to the stand point, w_o wide, over the arm's height
band) and ``rejected`` (rejected tries: red spheres). The first marker deletes the previous plan's.

Each marker is a shallow copy of the first (a message built once through the factory) with its
own id, namespace, type, action, pose, scale and colour set: the markers share their header,
lifetime and empty lists, and every equal scale and colour is one message object. A plan's array
is built to be published, not changed.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from base_placement.core.planner import PlacementPlan
from base_placement.core.pose import Pose2D
from base_placement.core.regions import arm_z_band
from base_placement.ros.convert import pose2d_to_pose

ARROW, CUBE, SPHERE = 0, 1, 2
ADD, DELETEALL = 0, 3
GREEN, RED, BLUE = (0.1, 0.8, 0.2), (0.9, 0.1, 0.1), (0.2, 0.4, 1.0)


def plan_markers(plan: PlacementPlan, factory, *, frame: str, stamp_ns: int):
    """A ``MarkerArray`` drawing ``plan`` in ``frame`` (the map frame)."""
    header, lifetime = factory.header(frame, stamp_ns), factory.duration(0)
    shared: dict[tuple, object] = {}

    def once(key: tuple, make):
        if key not in shared:
            shared[key] = make()
        return shared[key]

    first = factory.new("visualization_msgs/Marker", header=header, ns="", id=0, lifetime=lifetime,
                        frame_locked=False, points=[], colors=[], text="", mesh_resource="",
                        mesh_use_embedded_materials=False, type=ARROW, action=DELETEALL,
                        pose=pose2d_to_pose(Pose2D(0, 0, 0), factory), scale=_vec(factory, 1, 1, 1),
                        color=_rgba(factory, GREEN, 0.0))
    markers = [first]
    p = plan.params
    ox, oy, oz = plan.object_position
    width, height = plan.object_size

    def add(ns, kind, pose, z, scale, color, alpha):
        msg_pose = pose2d_to_pose(pose, factory, z=z)
        scale = tuple(float(v) for v in scale)
        m = copy.copy(first)
        m.ns, m.id, m.type, m.action, m.pose = ns, len(markers), kind, ADD, msg_pose
        m.scale = once(("scale", scale), lambda: _vec(factory, *scale))
        m.color = once(("color", color, alpha), lambda: _rgba(factory, color, alpha))
        markers.append(m)

    add("object", CUBE, Pose2D(ox, oy, 0.0), oz, (width, width, height), BLUE, 0.9)
    z_low, z_high = arm_z_band(oz, height, p)
    kept = {id(t) for _, t in plan.candidate_directions}
    for direction in plan.directions:
        for t in direction.tries:
            if not t.accepted:
                add("rejected", SPHERE, Pose2D(t.x, t.y, 0.0), 0.05, (0.08, 0.08, 0.08), RED, 0.9)
                continue
            if id(t) not in kept:  # accepted, but the reach strategy kept tries with more margin
                continue
            phi = direction.angle
            facing = math.atan2(oy - t.y, ox - t.x) - p.arm_direction  # the base's heading
            add("stand_points", ARROW, Pose2D(t.x, t.y, facing), 0.05, (0.3, 0.04, 0.04), GREEN, 1.0)
            if p.footprint is not None and t.yaw is not None:  # the polygon's box, turned
                lo, hi = np.min(p.footprint, axis=0), np.max(p.footprint, axis=0)
                c, sn = math.cos(t.yaw), math.sin(t.yaw)
                mx, my = (lo + hi) / 2.0
                add("body", CUBE, Pose2D(t.x + c * mx - sn * my, t.y + sn * mx + c * my, t.yaw),
                    p.robot_height / 2.0, (hi[0] - lo[0], hi[1] - lo[1], p.robot_height), GREEN, 0.2)
            else:
                add("body", CUBE, Pose2D(t.x, t.y, phi), p.robot_height / 2.0,
                    (2 * p.robot_radius, 2 * p.robot_radius, p.robot_height), GREEN, 0.2)
            mid = t.distance / 2.0
            add("arm", CUBE, Pose2D(ox + mid * math.cos(phi), oy + mid * math.sin(phi), phi),
                (z_low + z_high) / 2.0, (t.distance, width, max(z_high - z_low, 1e-3)), GREEN, 0.4)
    return factory.new("visualization_msgs/MarkerArray", markers=markers)


def _vec(factory, x: float, y: float, z: float):
    return factory.new("geometry_msgs/Vector3", x=float(x), y=float(y), z=float(z))


def _rgba(factory, rgb: tuple[float, float, float], alpha: float):
    return factory.new("std_msgs/ColorRGBA", r=rgb[0], g=rgb[1], b=rgb[2], a=float(alpha))
