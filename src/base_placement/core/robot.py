"""A robot as data: its base, its arm's place on the base, its reach model and its camera.

A :class:`RobotProfile` is everything the planner needs to know about one robot; the planner,
the pipeline and the nodes name no robot. Profiles are YAML files
(:func:`base_placement.io.robotfile.load_profile`); the ones that ship with the package are in
``base_placement/robots/<name>/profile.yaml`` (:func:`base_placement.robots.load_robot`).

Frames and units: ``base_link`` (REP 105: x forward, y left, z up), metres and radians. The
arm's *reach direction* is the horizontal direction in which its gripper moves out from the base
to an object (0 for an arm that reaches forward, as the HSR's; ``-pi/2`` for one that reaches to
the base's right, as Stretch's telescoping arm); its *mount* is a point of the vertical plane the
gripper works in, so that the plane's lateral offset (to the left of the reach direction) is
``-mount_x sin(direction) + mount_y cos(direction)``. A stand point is turned so that this plane
passes through the object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from base_placement.core import validate
from base_placement.core.errors import InvalidParameterError
from base_placement.core.footprint import Footprint
from base_placement.core.params import DRIVES, PlannerParams, half_size

#: How far (m) a reach model's arm plane may lie from the profile's before they disagree.
OFFSET_TOLERANCE = 0.01


@dataclass(frozen=True)
class ArmMount:
    """Where the arm works, in ``base_link``: ``direction`` (rad) it reaches in and ``mount``
    (x, y) (m), a point of its gripper's vertical plane."""

    direction: float
    mount: tuple[float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", validate.real(
            self.direction, "arm direction (rad)", minimum=-math.pi, maximum=math.pi))
        mount = tuple(self.mount) if isinstance(self.mount, (list, tuple)) else ()
        if len(mount) != 2:
            raise InvalidParameterError(f"arm mount must be [x, y] in metres, got {validate.describe(self.mount)}")
        object.__setattr__(self, "mount", tuple(validate.real(v, f"arm mount {n} (m)", minimum=-10.0, maximum=10.0)
                                                for v, n in zip(mount, "xy")))

    @property
    def offset(self) -> float:
        """The gripper plane's lateral offset (m) to the left of the reach direction."""
        x, y = self.mount
        return -x * math.sin(self.direction) + y * math.cos(self.direction)


@dataclass(frozen=True)
class RobotProfile:
    """One robot (see the module docstring).

    Attributes:
        name: the robot's name (a reach model must have been computed for it).
        footprint: the base's outline and its navigation padding (Nav2's ``footprint`` or
            ``robot_radius``, and ``footprint_padding``).
        drive: ``holonomic`` or ``differential``.
        body_height: height (m) of the body above the floor: cloud points up to it inside the
            body (the footprint, or the tier at their height) block a stand point.
        upper_body: the body above a low base, ``((bottom, polygon), ...)`` in ``base_link``
            with bottoms increasing below ``body_height`` (see
            :attr:`~base_placement.core.params.PlannerParams.upper_body`; e.g. the mast and the
            lift's column over a base that fits under a table top), or ``None``: the footprint
            up to ``body_height``.
        arm: the arm's reach direction and mount.
        reach_model: path of the robot's reachability model (``.npz``).
        head_camera_frame: the head camera's optical frame (the name in its URDF / tf tree).
        d_min, d_max: the paper strategy's reach band (m, base origin to object).
        description: one line for people; source: where the profile was read from.
    """

    name: str
    footprint: Footprint
    drive: str
    body_height: float
    arm: ArmMount
    reach_model: str
    head_camera_frame: str
    d_min: float
    d_max: float
    description: str = ""
    source: str = ""
    upper_body: tuple[tuple[float, tuple[tuple[float, float], ...]], ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidParameterError(f"robot name must be a non-empty string, got {validate.describe(self.name)}")
        if self.drive not in DRIVES:
            raise InvalidParameterError(f"drive must be one of {', '.join(DRIVES)}, got {validate.describe(self.drive)}")
        validate.positive(self.body_height, "body_height (m)", maximum=10.0)
        if not isinstance(self.head_camera_frame, str) or not self.head_camera_frame:
            raise InvalidParameterError("head_camera_frame must be a frame name")
        # d_min, d_max, the footprint and the upper body must make a valid planner
        object.__setattr__(self, "upper_body", self.planner_params().upper_body)

    def planner_values(self) -> dict:
        """The :class:`~base_placement.core.params.PlannerParams` fields this robot sets."""
        fp = self.footprint
        return {"robot_radius": fp.radius if fp.is_circle else half_size(fp.polygon),
                "footprint_padding": fp.padding, "robot_height": self.body_height,
                "d_min": self.d_min, "d_max": self.d_max,
                "footprint": None if fp.is_circle else fp.polygon, "arm_direction": self.arm.direction,
                "drive": self.drive, "upper_body": self.upper_body}

    def planner_params(self, **overrides) -> PlannerParams:
        """Planner parameters for this robot; ``overrides`` (other fields, or these) win."""
        return PlannerParams.from_dict({**self.planner_values(), **overrides})

    def check_reach_model(self, model) -> None:
        """Refuse a reachability model computed for another robot or another arm."""
        arm = model.arm
        where = f"reach model {self.reach_model}"
        if model.robot != self.name:
            raise InvalidParameterError(f"{where} was computed for robot {model.robot!r}, not {self.name!r}")
        direction = float(getattr(arm, "direction", 0.0))
        if abs(math.remainder(direction - self.arm.direction, 2 * math.pi)) > 1e-6:
            raise InvalidParameterError(
                f"{where} is for an arm reaching at {math.degrees(direction):.1f} deg, the profile's "
                f"arm reaches at {math.degrees(self.arm.direction):.1f} deg")
        if abs(arm.offset_y - self.arm.offset) > OFFSET_TOLERANCE:
            raise InvalidParameterError(
                f"{where} has its arm plane {arm.offset_y:+.3f} m to the side, the profile's arm mount "
                f"puts it at {self.arm.offset:+.3f} m")

    def as_dict(self) -> dict:
        """The profile as JSON-ready data (what ``--json`` reports as the robot used)."""
        return {"name": self.name, "source": self.source, "drive": self.drive,
                "footprint": self.footprint.as_dict(), "body_height": self.body_height,
                "upper_body": None if self.upper_body is None else
                [{"above": bottom, "footprint": [list(p) for p in polygon]} for bottom, polygon in self.upper_body],
                "arm": {"direction": self.arm.direction, "mount": list(self.arm.mount),
                        "offset": self.arm.offset},
                "reach_model": self.reach_model, "head_camera_frame": self.head_camera_frame,
                "d_min": self.d_min, "d_max": self.d_max}
