"""The simulated robots, by name: what the simulator needs of one robot's own model.

The world, the scene, the sensors and the navigation are shared; each robot brings its MuJoCo
model (MJCF fragments and its reset), its physics options and its pickup
(:class:`SimRobotModel`), named in ``robots/<name>/simulated.py``. The HSR-like robot's are
:mod:`base_placement.sim.hsr` and :mod:`base_placement.sim.pickup`; Stretch 3's live with its
profile in :mod:`base_placement.robots.stretch3` (built from Hello Robot's published URDF). A robot module
is imported when the robot is first asked for (Stretch's loads its URDF package).

Conventions every robot model keeps, so the shared parts need no robot's name: its bodies are
named ``<body_prefix>*`` (or descend from such a body); its base has world-axis slide joints
``base_x``, ``base_y`` and a hinge ``base_yaw`` with velocity actuators ``base_x_vel``,
``base_y_vel``, ``base_yaw_vel`` (world frame); its head camera is ``head_rgbd`` on joints
``head_pan_joint`` and ``head_tilt_joint`` (position actuators); its geoms have ``contype=2
conaffinity=1``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache

from base_placement.core.errors import InvalidParameterError

#: Robot name -> the module that provides its simulated model (see :func:`sim_robot`).
MODULES = {"hsr": "base_placement.robots.hsr.simulated", "stretch3": "base_placement.robots.stretch3.simulated"}


@dataclass(frozen=True)
class SimRobotModel:
    """One simulated robot.

    Attributes:
        name: the robot's name (its profile's).
        body_prefix: every robot body is named with it or descends from such a body.
        physics: MuJoCo ``<option>`` values (timestep, integrator, cone, impratio).
        default_spec: makes the robot's default spec (its dimensions and tunables).
        robot_mjcf: ``spec -> fragments`` with string attributes ``assets``, ``defaults``,
            ``worldbody``, ``actuators``, ``equality``, ``contact``, ``sensors``.
        reset_robot: ``(model, data, pose)``: base at the pose, arm stowed, ctrl on the joints.
        pickup: ``(world, object_position, **options) -> PickupResult``: the robot's pickup from
            where its base stands (:class:`~base_placement.sim.pickup.PickupResult`).
        baseline_standoff: how far (m) beyond the table's short edge the paper's fixed-goal
            baseline puts the base origin (the goal an engineer would fix for this robot).
        overhead_footprint: ``(x, y, r)`` disc in the base frame (m) that must stay clear of
            overhead obstacles (a table top) at a goal: the HSR's torso, Stretch's mast; None:
            the spec's torso.
        depth_noise: the head camera's depth model
            (:data:`~base_placement.depth_noise.DEPTH_NOISE_PROFILES`): the HSR's Xtion is
            structured light, Stretch's D435i active stereo.
        oracle: ``(robot, object_position, object_size, noise=(m, rad)) -> result`` with
            ``as_dict()``: the dense search for a feasible stand point, robust against the
            localisation error ``noise`` (:func:`base_placement.sim.oracle.find_stand_point` for
            the HSR-like robot); None where the robot has none.
    """

    name: str
    body_prefix: str
    physics: Mapping[str, object]
    default_spec: Callable[[], object]
    robot_mjcf: Callable[[object], object]
    reset_robot: Callable
    pickup: Callable
    baseline_standoff: float = 0.45
    overhead_footprint: tuple[float, float, float] | None = None
    depth_noise: str = "structured-light"
    oracle: Callable | None = None


@dataclass(frozen=True)
class RobotMJCF:
    """A robot as MJCF fragments: each string goes inside the world's top-level element of its
    name (:func:`base_placement.sim.world.world_xml`)."""

    assets: str
    defaults: str
    worldbody: str
    actuators: str
    equality: str
    contact: str
    sensors: str


def sim_robot_names() -> tuple[str, ...]:
    """The robots the simulator can build."""
    return tuple(MODULES)


@lru_cache(maxsize=None)
def sim_robot(name: str = "hsr") -> SimRobotModel:
    """The simulated model of robot ``name`` (its ``simulated`` module's ``sim_robot_model()``)."""
    if name not in MODULES:
        raise InvalidParameterError(f"no simulated robot {name!r} (simulated: {', '.join(MODULES)})")
    return importlib.import_module(MODULES[name]).sim_robot_model()
