"""Compute a :class:`~base_placement.core.reachability.ReachabilityMap` from the simulated robot.

For every grid cell (surface height, object height, gap to the surface edge, base distance) the
robot of :mod:`.hsr` stands on a bare floor at the origin, facing +x so that its arm plane
(``y = arm_offset``) passes through the object at ``(sqrt(D^2 - off^2), off)``; the supporting
surface is a 3 cm slab whose top is at the surface height and whose near edge lies ``gap`` ahead
of the base centre, square to the approach. The pickup's own static check
(:func:`~base_placement.sim.pickup.static_grasp`: closed-form IK, every pose and interpolated
step of reach, approach, lift and retract checked with ``mj_kinematics`` + ``mj_collision``,
5 mm clearance) then says whether a top and a side grasp are feasible, and with which pitch and
arm branch. One MuJoCo model per (surface height, gap); the object is not a geom (the check
ignores objects and keeps the arm off the object's box).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from base_placement.core.pose import Pose2D
from base_placement.core.planar_arm import ArmGeometry
from base_placement.core.reachability import AXES, KINDS, ReachabilityMap, signed_margin
from base_placement.sim import hsr
from base_placement.sim.pickup import PickupParams, static_grasp

#: The default grid: surface heights 0.44-1.04 m (a coffee table to a counter, the 0.74 m
#: dining table on the grid), the scene's object heights, gaps from the body's radius (the
#: closest the body check lets a surface come) to beyond the arm's reach, distances every 1 cm.
DEFAULT_AXES = (
    np.round(np.arange(0.44, 1.041, 0.10), 3),
    np.array([0.05, 0.10, 0.15, 0.25]),
    np.array([0.22, 0.24, 0.26, 0.28, 0.30, 0.40, 0.60]),
    np.round(np.arange(0.38, 0.781, 0.01), 3),
)
#: The widest object of the scene's kinds (the 6.6 cm can): the gripper's keep-out box.
DEFAULT_OBJECT_WIDTH = 0.066
SLAB_THICKNESS = 0.03


@dataclass
class _SurfaceWorld:
    model: mujoco.MjModel
    data: mujoco.MjData
    spec: hsr.HSRSpec


def surface_world(surface_height: float, gap: float, spec: hsr.HSRSpec | None = None) -> _SurfaceWorld:
    """The robot at the origin facing +x and a slab (top at ``surface_height``, near edge at
    ``x = gap``, 2 m deep and wide), arm stowed."""
    spec = spec or hsr.HSRSpec()
    depth = 2.0
    slab = (f'<geom name="surface" type="box" size="{depth / 2:.6g} 1.0 {SLAB_THICKNESS / 2:.6g}" '
            f'pos="{gap + depth / 2:.6g} 0 {surface_height - SLAB_THICKNESS / 2:.6g}"/>')
    model = mujoco.MjModel.from_xml_string(hsr.standalone_robot_xml(spec, worldbody=slab))
    data = mujoco.MjData(model)
    hsr.reset_robot(model, data, Pose2D(0.0, 0.0, 0.0))
    return _SurfaceWorld(model, data, spec)


def arm_geometry(spec: hsr.HSRSpec, params: PickupParams) -> ArmGeometry:
    """The planar chain and grasp rules of ``spec`` and the pickup ``params``, as model data."""
    open_half = spec.pad_gap_closed + spec.finger_stroke + spec.pad_thickness + spec.finger_thickness
    closed_half = spec.pad_gap_closed + spec.pad_thickness + spec.finger_thickness
    return ArmGeometry(
        flex_x=spec.arm_flex_x, offset_y=spec.arm_offset_y, lift_base_height=spec.arm_lift_base_height,
        lift_range=tuple(spec.arm_lift_range), arm_length=spec.arm_length, hand_length=spec.hand_length,
        tip_beyond_site=spec.pad_half_length, hand_half_width=max(spec.palm_half_size[1], open_half),
        hand_half_thickness=max(spec.palm_half_size[0], spec.arm_radius), arm_radius=spec.arm_radius,
        pregrasp_distance=params.pregrasp_distance, top_grasp_depth=params.top_grasp_depth,
        top_min_height=spec.pad_half_length + 0.01, side_grasp_height=params.side_grasp_height,
        max_turn=params.max_turn_rad, lift_distance=params.lift_distance,
        wrist_flex_min=spec.wrist_flex_range[0], closed_half_width=max(spec.palm_half_size[1], closed_half),
        finger_length=spec.finger_length, closed_finger_half_width=closed_half,
        finger_half_thickness=spec.finger_half_width)


def cell_grasp(world, surface_height: float, object_height: float, distance: float, kind: str,
               object_width: float = DEFAULT_OBJECT_WIDTH, params: PickupParams | None = None):
    """The pickup's static check for one cell in a :func:`surface_world`: ``(plan or None, why)``."""
    off = world.spec.arm_offset_y
    if distance <= off:
        return None, "inside the arm offset"
    s = math.sqrt(distance * distance - off * off)
    target = np.array([s, off, surface_height + object_height / 2.0])
    return static_grasp(world, target, object_size=(object_width, object_width, object_height),
                        params=params, grasp=kind, spec=world.spec)


def compute_map(
    *, robot: str = "hsr", axes: Sequence[np.ndarray] = DEFAULT_AXES,
    object_width: float = DEFAULT_OBJECT_WIDTH, spec: hsr.HSRSpec | None = None,
    params: PickupParams | None = None, on_cell: Callable[[int, int], None] | None = None,
) -> ReachabilityMap:
    """Run the static check on every cell and kind; ``on_cell(done, total)`` reports progress."""
    if robot != "hsr":
        from base_placement.core.errors import InvalidParameterError

        raise InvalidParameterError(f"no simulated robot {robot!r} (known: hsr)")
    spec = spec or hsr.HSRSpec()
    params = params or PickupParams()
    axes = tuple(np.asarray(a, np.float64) for a in axes)
    shape = tuple(len(a) for a in axes)
    feasible = {k: np.zeros(shape, bool) for k in KINDS}
    pitch = {k: np.full(shape, np.nan, np.float32) for k in KINDS}
    branch = {k: np.full(shape, -1, np.int8) for k in KINDS}
    total, done = int(np.prod(shape)), 0
    for i, hs in enumerate(axes[0]):
        for k, gap in enumerate(axes[2]):
            world = surface_world(float(hs), float(gap), spec)
            for j, ho in enumerate(axes[1]):
                for n, d in enumerate(axes[3]):
                    for kind in KINDS:
                        plan, _ = cell_grasp(world, float(hs), float(ho), float(d), kind, object_width, params)
                        if plan is not None:
                            feasible[kind][i, j, k, n] = True
                            pitch[kind][i, j, k, n] = plan.pitch
                            branch[kind][i, j, k, n] = int(-plan.approach[-1][1] > math.pi / 2)
                    done += 1
                    if on_cell is not None:
                        on_cell(done, total)
    step = float(np.min(np.diff(axes[3])))
    margin = {k: signed_margin(feasible[k], step).astype(np.float32) for k in KINDS}
    source = (f"base-placement reach --robot {robot}: pickup static check on the simulated {robot}, "
              f"object width {object_width:g} m, axes {', '.join(AXES)}")
    return ReachabilityMap(robot, axes, margin, pitch, branch, arm_geometry(spec, params),
                           float(object_width), source)
