"""The simulated world: a :class:`~base_placement.sim.scene.Scene` plus the HSR-like robot in one
MuJoCo model, with name -> id lookups and a few physics-backed queries.

Frames: ``map`` == MuJoCo world frame, metres, radians, z up. The robot's base pose is read from
its planar joints ``base_x``, ``base_y`` (world-axis slides) and ``base_yaw`` (hinge about z).

MuJoCo picks its GL backend when first imported, so this module sets ``MUJOCO_GL=egl`` unless the
user has set it (``MUJOCO_GL=disable`` makes :mod:`base_placement.sim.camera` ray-cast instead).
Same scene + same start pose -> the same model and the same trajectory (MuJoCo is deterministic).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass, field  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from base_placement.core.errors import InvalidParameterError  # noqa: E402
from base_placement.core.pose import Pose2D, wrap_angle  # noqa: E402
from base_placement.sim.scene import Scene, scene_mjcf  # noqa: E402

BASE_JOINTS = ("base_x", "base_y", "base_yaw")
BASE_ACTUATORS = ("base_x_vel", "base_y_vel", "base_yaw_vel")


@dataclass(frozen=True)
class PhysicsOptions:
    """MuJoCo ``<option>`` values (stable grasps: 2 ms implicitfast, elliptic cone, impratio 10)."""

    timestep: float = 0.002
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0

    def mjcf(self) -> str:
        return (f'<option timestep="{self.timestep:.6g}" integrator="{self.integrator}" '
                f'cone="{self.cone}" impratio="{self.impratio:.6g}"/>')


def world_xml(scene: Scene, robot=None, options: PhysicsOptions | None = None) -> str:
    """The complete MJCF document for ``scene`` plus an optional robot fragment.

    ``robot`` is any object with string attributes ``assets``, ``defaults``, ``worldbody``,
    ``actuators``, ``contact`` and ``sensors`` (children of the MJCF sections of those names).
    """
    options = options or PhysicsOptions()
    frag = scene_mjcf(scene)
    part = (lambda name: getattr(robot, name, "") or "") if robot is not None else (lambda name: "")
    return (
        '<mujoco model="base_placement">'
        '<compiler angle="radian" autolimits="true"/>'
        f'{options.mjcf()}'
        f'<visual>{frag.visual}</visual>'
        f'<asset>{frag.assets}{part("assets")}</asset>'
        f'<default>{part("defaults")}</default>'
        f'<worldbody>{frag.worldbody}{part("worldbody")}</worldbody>'
        f'<actuator>{part("actuators")}</actuator>'
        f'<contact>{part("contact")}</contact>'
        f'<sensor>{part("sensors")}</sensor>'
        '</mujoco>'
    )


def compile_scene(scene: Scene) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The scene alone (no robot) as a forwarded MuJoCo model and data."""
    model = mujoco.MjModel.from_xml_string(world_xml(scene))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data
