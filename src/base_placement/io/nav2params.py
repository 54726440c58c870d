"""Nav2 parameter files as the source of the robot's footprint.

A Nav2 bringup states the footprint once, in the global costmap's parameters::

    global_costmap:
      global_costmap:
        ros__parameters:
          footprint: "[[0.048, 0.171], [0.048, -0.170], [-0.276, -0.170], [-0.276, 0.171]]"
          footprint_padding: 0.02        # Nav2's default: 0.01
          # or, for a round base: robot_radius: 0.22

:func:`nav2_footprint` reads it with Nav2's own rules
(:meth:`~base_placement.core.footprint.Footprint.from_nav2`: a footprint other than ``"[]"`` wins
over ``robot_radius``). The node may sit under a namespace (``/robot1/global_costmap/global_costmap``,
or the nested form) or match a ``/**`` wildcard, as ROS 2 parameter files allow.
"""

from __future__ import annotations

from pathlib import Path

from base_placement.core.errors import BasePlacementError, FileFormatError
from base_placement.core.footprint import Footprint
from base_placement.io import validate as files

#: The node whose parameters hold the footprint.
NODE = ("global_costmap", "global_costmap")
#: Nav2's default footprint_padding (m).
NAV2_PADDING = 0.01


def nav2_footprint(path: str | Path) -> Footprint:
    """The global costmap's footprint (with its padding) in the Nav2 parameter file ``path``;
    a file without it, or a footprint Nav2 would reject, is one
    :class:`~base_placement.core.errors.FileFormatError` naming the file."""
    what = "Nav2 params file"
    data = files.load_yaml_mapping(path, what)
    params = _costmap_parameters(data)
    if params is None:
        raise FileFormatError(f"{what} {path}: no global_costmap.global_costmap.ros__parameters "
                              "(Nav2's layout) in it")
    if "footprint" not in params and "robot_radius" not in params:
        raise FileFormatError(f"{what} {path}: its global costmap sets neither footprint nor robot_radius "
                              "(Nav2 would take robot_radius 0.1 m; state the robot's)")
    try:
        return Footprint.from_nav2(robot_radius=params.get("robot_radius"), footprint=params.get("footprint"),
                                   footprint_padding=params.get("footprint_padding", NAV2_PADDING))
    except BasePlacementError as exc:
        raise FileFormatError(f"{what} {path}: global costmap: {exc}") from None


def _costmap_parameters(data: dict, trail: tuple[str, ...] = ()) -> dict | None:
    """The ``ros__parameters`` mapping of the global costmap node, searched through namespaces."""
    for key, value in data.items():
        if not isinstance(value, dict):
            continue
        names = trail + tuple(part for part in str(key).split("/") if part)
        if "ros__parameters" in value and isinstance(value["ros__parameters"], dict) and (
                names[-2:] == NODE or names[-1:] == ("**",)):
            params = value["ros__parameters"]
            if names[-2:] == NODE or "footprint" in params or "robot_radius" in params:
                return params
        found = _costmap_parameters(value, names)
        if found is not None:
            return found
    return None


def planner_values(footprint: Footprint) -> dict:
    """The planner parameters a footprint sets: ``footprint`` (the polygon, or None for a disc),
    ``robot_radius`` (a disc's radius; a polygon derives its own) and ``footprint_padding``."""
    values = {"footprint": footprint.polygon, "footprint_padding": footprint.padding}
    if footprint.is_circle:
        values["robot_radius"] = footprint.radius
    return values

