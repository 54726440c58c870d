"""The robots that ship with the package, one folder per robot.

Each folder holds what is specific to that robot: ``profile.yaml`` (its
:class:`~base_placement.core.robot.RobotProfile`), ``reach.npz`` (its reachability model, made by
``base-placement reach --robot NAME``) and, for a robot computed from its own description, the
code that builds its model (``stretch3/``: Hello Robot's published URDF, compiled by MuJoCo).
Everything else in the package names no robot: it takes a profile.

``load_robot("stretch3")`` reads a shipped profile; ``load_robot("path/to/my_robot.yaml")`` a
user's own (see the documentation's "Your robot" page).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from functools import lru_cache
from importlib import resources
from pathlib import Path

from base_placement.core.errors import InvalidParameterError
from base_placement.core.params import DEFAULT_ROBOT
from base_placement.core.reachability import ReachabilityMap
from base_placement.core.robot import RobotProfile
from base_placement.io.robotfile import load_profile

#: The robots whose profile and reach model ship with the package; the first is the default
#: (the one :class:`~base_placement.core.params.PlannerParams` defaults to).
SHIPPED_ROBOTS = (DEFAULT_ROBOT, "stretch3")


def robot_names() -> tuple[str, ...]:
    """The shipped robots' names."""
    return SHIPPED_ROBOTS


def load_robot(robot: str | Path = DEFAULT_ROBOT, what: str = "robot") -> RobotProfile:
    """The profile of a shipped robot (by name) or of the profile YAML file at ``robot``
    (``what`` names the setting in errors, e.g. ``--robot``)."""
    name = str(robot)
    if name in SHIPPED_ROBOTS:
        with resources.as_file(resources.files(__package__) / name / "profile.yaml") as path:
            return load_profile(path)
    path = Path(name)
    if path.suffix.lower() not in (".yaml", ".yml") and not path.exists():
        raise InvalidParameterError(
            f"{what}: unknown robot {name!r}: give a shipped robot ({', '.join(SHIPPED_ROBOTS)}) or a profile YAML file")
    return load_profile(path)


#: Where each shipped robot's reachability model is computed (``compute_map`` of the module):
#: from the robot's own kinematics and collision model, with its pickup's static check.
REACH_COMPUTERS = {"hsr": "base_placement.robots.hsr.reach_model",
                   "stretch3": "base_placement.robots.stretch3.reach_model"}


def reach_computer(profile: RobotProfile) -> Callable[..., ReachabilityMap]:
    """``compute_map(*, on_cell=None)`` of the robot's model computation (MuJoCo loads here)."""
    module = REACH_COMPUTERS.get(profile.name)
    if module is None:
        raise InvalidParameterError(
            f"no kinematic model of robot {profile.name!r} to compute a reach model from (computable: "
            f"{', '.join(REACH_COMPUTERS)}); compute yours as docs/your-robot.md shows and name it in "
            "the profile's reach_model")
    return importlib.import_module(module).compute_map


def load_reach_model(profile: RobotProfile) -> ReachabilityMap:
    """The profile's reachability model, loaded once per file and checked against the profile
    (a model computed for another robot or arm is an
    :class:`~base_placement.core.errors.InvalidParameterError`)."""
    path = Path(profile.reach_model)
    stat = path.stat() if path.is_file() else None
    model = _load(str(path.resolve()), stat.st_mtime_ns if stat else 0)
    profile.check_reach_model(model)
    return model


@lru_cache(maxsize=8)
def _load(path: str, _mtime_ns: int) -> ReachabilityMap:
    return ReachabilityMap.load(path)
