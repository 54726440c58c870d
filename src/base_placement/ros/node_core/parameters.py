"""The node's parameter table, for both ROS nodes: every planner parameter and node setting with
its type, default, description and range, and one check of a whole set of values.

Planner parameters are the :class:`~base_placement.core.params.PlannerParams` fields (their
descriptions and ranges are in :data:`PLANNER_DOCS`); node settings are the fields of
:class:`NodeSettings`, each described by its ``metadata`` (:func:`setting`). To add a setting,
add one field to :class:`NodeSettings` (or to an adapter's subclass of it): it becomes a parameter
of the node (a private ``~name`` in ROS 1, a declared parameter with a descriptor in ROS 2) and is
checked by :func:`configure`. Values are SI: lengths in metres, angles in radians, times in seconds.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field, fields
from typing import Any

from base_placement.core import validate
from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.core.footprint import Footprint
from base_placement.core.params import (
    DRIVES,
    MAP_KINDS,
    MAX_LENGTH,
    MAX_TRIES_PER_DIRECTION,
    MIN_REACH_STEP,
    STRATEGIES,
    PlannerParams,
)
from base_placement.core.reachability import ReachabilityMap
from base_placement.core.robot import RobotProfile
from base_placement.core.viewpoints import ViewpointParams
from base_placement.io.nav2params import nav2_footprint, planner_values
from base_placement.robots import DEFAULT_ROBOT, SHIPPED_ROBOTS, load_reach_model, load_robot
from base_placement.second_look import SecondLookParams

#: The longest time (s) a timeout may be: a day.
MAX_SECONDS = 86_400.0
INT32_MAX = 2**31 - 1


@dataclass(frozen=True)
class ParamSpec:
    """One node parameter: name, type, default, what it means, its allowed range.

    ``kind`` is ``bool``, ``int``, ``float``, ``str`` or ``list`` (a list of strings). A ``float``
    with ``optional`` set is ``None`` (derived by the planner) when absent, or 0 where the
    middleware has no "unset" value (ROS 2 parameters). ``minimum``/``maximum`` are inclusive.
    """

    name: str
    kind: type
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    optional: bool = False
    planner: bool = False

    @property
    def constraints(self) -> str:
        """The range or choices in words ("" when none)."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.minimum is None and self.maximum is None:
            return ""
        text = f"{self.minimum:.12g} to {self.maximum:.12g}"
        return text + ("; 0: derived by the planner" if self.optional else "")


def setting(description: str, default: Any, *, minimum: float | None = None,
            maximum: float | None = None, choices: tuple[str, ...] = ()) -> Any:
    """A :class:`NodeSettings` field with its parameter description and range."""
    meta = {"description": description, "minimum": minimum, "maximum": maximum, "choices": choices}
    if isinstance(default, (list, tuple)):
        return field(default_factory=lambda: tuple(default), metadata=meta)
    return field(default=default, metadata=meta)


#: Description and (minimum, maximum) or choices of every planner parameter.
PLANNER_DOCS: dict[str, tuple[str, tuple]] = {
    "robot_radius": ("r_r: radius of the robot's footprint (m), half the body box",
                     (0.0, MAX_LENGTH)),
    "footprint_padding": ("margin (m) the navigation keeps beyond robot_radius: the map check and "
                          "path costs use the disc robot_radius + footprint_padding (match the "
                          "navigation's inscribed radius)", (0.0, MAX_LENGTH)),
    "robot_height": ("h_r: height of the body box above the floor (m)", (0.0, MAX_LENGTH)),
    "d_min": ("nearest stand-point distance from the object (m); below d_max", (0.0, MAX_LENGTH)),
    "d_max": ("farthest stand-point distance from the object (m), exclusive", (0.0, MAX_LENGTH)),
    "k_obs": ("a body box or arm corridor holding more than this many cloud points is blocked",
              (0, INT32_MAX)),
    "angle_step": ("spacing of the radial directions (rad); 0: 2 asin(r_r / (2 d_min))",
                   (0.0, 2 * math.pi)),
    "floor_clearance": ("cloud points at or below this height (m) are floor", (0.0, MAX_LENGTH)),
    "surface_clearance": ("the arm corridor starts this far (m) above the object's bottom",
                          (0.0, MAX_LENGTH)),
    "unknown_is_free": ("treat unknown map cells as free (default: occupied)", ()),
    "distance_step": ("spacing of the tries along a direction (m); 0: robot_radius",
                      (0.0, MAX_LENGTH)),
    "own_margin": ("cloud points this close (m) beyond the object's extent are its own",
                   (0.0, MAX_LENGTH)),
    "strategy": ("placement strategy: paper (Algorithm 1) or reach (reachability model)", STRATEGIES),
    "reach_step": ("spacing (m) of the reach strategy's tries", (MIN_REACH_STEP, 1.0)),
    "reach_keep": ("at most this many reach candidates per direction", (1, MAX_TRIES_PER_DIRECTION)),
    "reach_refine_step": ("with no reach candidate, plan again with directions this far apart "
                          "(rad); 0: never", (0.0, math.pi)),
    "reach_fine_step": ("with no reach candidate still, plan once more with directions this far apart "
                        "(rad) between the refined ones; 0: never", (0.0, math.pi)),
    "reach_sure_margin": ("when every reach candidate's margin is below this (m), plan the refined "
                          "directions too and keep the plan with the larger best margin; 0: never", (0.0, 1.0)),
    "stow_margin": ("how far (m) the base may park off its stand point: the reach strategy's stowed "
                    "hand keeps this much further from the supporting surface the model does not know", (0.0, 0.5)),
    "footprint": ("the base's outline as a polygon in the base frame, in Nav2's form "
                  "\"[[x, y], ...]\" (m); \"[]\": the disc of robot_radius; empty: the robot profile's", ()),
    "arm_direction": ("the direction the arm reaches in, in the base frame (rad): 0 forward, "
                      "-pi/2 to the right", (-math.pi, math.pi)),
    "map_kind": ("what map_topic carries: occupancy (a map) or costmap (Nav2's global costmap: a "
                 "stand point's centre must have a known cost below inscribed, 99)", MAP_KINDS),
    "drive": ("how the base drives: holonomic, or differential (a polygon base then parks straight: "
              "stand points need a straight-in approach from a place to turn)", DRIVES),
}
#: The planner parameter given as text (Nav2's footprint string), parsed by :func:`configure`.
TEXT_PLANNER_PARAMS = ("footprint",)
#: Planner parameters that only the robot profile sets (no node parameter): the body's tiers.
PROFILE_PLANNER_PARAMS = ("upper_body",)


@dataclass(frozen=True)
class NodeSettings:
    """The node's own parameters: topics, frames, action names, timeouts (s)."""

    robot: str = setting(f"robot profile: a shipped robot ({', '.join(SHIPPED_ROBOTS)}) or a profile YAML file; "
                         "it gives the planner parameters' defaults and the reach model", DEFAULT_ROBOT)
    map_topic: str = setting("nav_msgs/OccupancyGrid topic (latched, as map_server publishes it)", "/map")
    cloud_topic: str = setting("sensor_msgs/PointCloud2 topic (any frame with a transform to the map)",
                               "/points")
    base_frame: str = setting("the robot's base frame (tf map -> base_frame ranks the stand points)",
                              "base_link")
    navigation_action: str = setting("navigation action server (Nav2 NavigateToPose)", "navigate_to_pose")
    pickup_action: str = setting("pickup action server (base_placement_msgs/Pickup)", "pickup")
    tf_timeout: float = setting("how long (s) a request waits for a transform", 0.5,
                                minimum=0.0, maximum=MAX_SECONDS)
    input_timeout: float = setting("how long (s) a request waits for the first map and cloud", 2.0,
                                   minimum=0.0, maximum=MAX_SECONDS)
    navigation_timeout: float = setting("how long (s) one navigation goal may run", 120.0,
                                        minimum=0.0, maximum=MAX_SECONDS)
    pickup_timeout: float = setting("how long (s) the pickup may run", 120.0, minimum=0.0, maximum=MAX_SECONDS)
    server_timeout: float = setting("how long (s) to wait for the action servers", 5.0,
                                    minimum=0.0, maximum=MAX_SECONDS)
    retry_pickup_reasons: tuple[str, ...] = setting(
        "pickup failure reasons that move on to the next stand point (default none: the paper)", ())
    record: str = setting("directory for a Foxglove recording (.mcap) of every plan (map, tries, "
                          "ranking, robot pose), one file per request; empty: none", "")
    open_loop: bool = setting("grasp the object where the request put it, without looking again from "
                              "the stand point (the paper's pipeline; default: look again)", False)
    look_timeout: float = setting("how long (s) the look from the stand point waits for a cloud taken "
                                  "after the arrival (none: the pickup gets the requested position)", 1.0,
                                  minimum=0.0, maximum=MAX_SECONDS)
    second_look: bool = setting("when the plan finds no stand point for an object the camera saw from farther "
                                "than second_look_closer_than, drive to a viewpoint nearer it (feedback "
                                "searching), look again and plan again before giving up (no_candidates); "
                                "false: never", True)
    second_look_closer_than: float = setting(
        "the second look is made for an object seen from farther than this (m, horizontally from the "
        "camera)", SecondLookParams().closer_than, minimum=0.0, maximum=MAX_LENGTH)
    second_look_max_views: int = setting("at most this many viewpoints are driven to for a second look "
                                         "(the first one reached is looked from)",
                                         ViewpointParams().max_views, minimum=1, maximum=100)
    camera_frame: str = setting("the camera's frame: tf map -> camera_frame at a cloud's stamp is where it was "
                                "seen from (the second look's range); empty: the cloud's own frame", "")
    nav2_params_file: str = setting(
        "a Nav2 parameters YAML: its global costmap's footprint (or robot_radius) and "
        "footprint_padding replace the robot profile's and the footprint, robot_radius and "
        "footprint_padding parameters (nav2_planner_values); empty: none", "")

    def __post_init__(self) -> None:
        for spec in settings_specs(type(self)):
            object.__setattr__(self, spec.name, check_value(spec, getattr(self, spec.name)))


def _kind(hint: Any) -> type:
    if typing.get_origin(hint) in (tuple, list):
        return list
    return hint if hint in (bool, int, float, str) else str


def settings_specs(cls: type[NodeSettings] = NodeSettings) -> tuple[ParamSpec, ...]:
    """One :class:`ParamSpec` per field of ``cls`` (a :class:`NodeSettings` or a subclass)."""
    hints = typing.get_type_hints(cls)
    specs = []
    for f in fields(cls):
        meta = f.metadata
        default = f.default if f.default is not MISSING else f.default_factory()
        specs.append(ParamSpec(f.name, _kind(hints[f.name]), default, meta.get("description", ""),
                               meta.get("minimum"), meta.get("maximum"), tuple(meta.get("choices", ()))))
    return tuple(specs)


def planner_specs(profile: RobotProfile | None = None) -> tuple[ParamSpec, ...]:
    """One :class:`ParamSpec` per :class:`PlannerParams` field, with its default (the
    ``profile``'s planner parameters; without one, the planner's defaults)."""
    defaults = profile.planner_params() if profile is not None else PlannerParams()
    hints = typing.get_type_hints(PlannerParams)
    specs = []
    for f in fields(PlannerParams):
        if f.name in PROFILE_PLANNER_PARAMS:
            continue
        description, bounds = PLANNER_DOCS[f.name]
        if f.name in TEXT_PLANNER_PARAMS:
            specs.append(ParamSpec(f.name, str, footprint_text(defaults.footprint), description, planner=True))
            continue
        hint = hints[f.name]
        optional = type(None) in typing.get_args(hint)
        kind = next((a for a in typing.get_args(hint) if a is not type(None)), hint) if optional else hint
        default = None if optional else getattr(defaults, f.name)
        choices = bounds if bounds and isinstance(bounds[0], str) else ()
        low, high = (bounds if bounds and not choices else (None, None))
        specs.append(ParamSpec(f.name, kind, default, description, low, high, choices, optional, True))
    return tuple(specs)


def all_specs(cls: type[NodeSettings] = NodeSettings, profile: RobotProfile | None = None) -> tuple[ParamSpec, ...]:
    """The whole table: planner parameters (defaults from ``profile``), then node settings."""
    return planner_specs(profile) + settings_specs(cls)


def footprint_text(polygon: tuple[tuple[float, float], ...] | None) -> str:
    """A footprint polygon in Nav2's string form (``""`` for none)."""
    return "" if polygon is None else "[" + ", ".join(f"[{x:.12g}, {y:.12g}]" for x, y in polygon) + "]"


def footprint_value(text: str, profile: RobotProfile) -> tuple[tuple[float, float], ...] | None:
    """The ``footprint`` parameter (Nav2's string form) as a polygon: ``"[]"`` is Nav2's "no
    polygon" (the disc of ``robot_radius``), an empty string the ``profile``'s footprint."""
    if not isinstance(text, str):
        raise InvalidInputError(f"footprint must be a string such as \"[[x, y], ...]\", got {validate.describe(text)}")
    text = text.strip()
    if text == "[]":
        return None
    if not text:
        return profile.planner_values()["footprint"]
    return Footprint.from_nav2(footprint=text, footprint_padding=0.0).polygon


def robot_profile(values: Mapping[str, Any]) -> RobotProfile:
    """The robot profile the parameter ``robot`` names (default: the HSR-like robot's)."""
    spec = next(s for s in settings_specs() if s.name == "robot")
    return load_robot(check_value(spec, values.get("robot", DEFAULT_ROBOT)))


def nav2_planner_values(path: str) -> dict[str, Any]:
    """The planner values the ``nav2_params_file`` at ``path`` gives ({} for ``""``): ``footprint``
    (the global costmap's polygon, or None for its ``robot_radius`` disc), ``robot_radius`` (for
    a disc; a polygon derives its own) and ``footprint_padding``. A bad file is one
    :class:`~base_placement.core.errors.FileFormatError` naming it."""
    if not path:
        return {}
    return planner_values(nav2_footprint(path))


def reach_model(settings: NodeSettings, params: PlannerParams) -> ReachabilityMap | None:
    """The reach model the ``reach`` strategy plans with: the ``robot`` profile's (checked
    against it); None for the paper's strategy."""
    if params.strategy != "reach":
        return None
    return load_reach_model(load_robot(settings.robot))


def check_value(spec: ParamSpec, value: Any) -> Any:
    """``value`` as ``spec``'s type, or :class:`InvalidInputError` naming the parameter."""
    name = spec.name
    if spec.kind is list:
        if isinstance(value, str) or not isinstance(value, (list, tuple)):
            raise InvalidInputError(f"{name} must be a list of strings, got {validate.describe(value)}")
        return tuple(str(v) for v in value)
    if spec.kind is str:
        if not isinstance(value, str):
            raise InvalidInputError(f"{name} must be a string, got {validate.describe(value)}")
        if spec.choices and value not in spec.choices:
            raise InvalidInputError(f"{name} must be one of {', '.join(spec.choices)}, got {value!r}")
        return value
    if spec.kind is bool:
        return validate.boolean(value, name)
    if spec.kind is int:
        return validate.integer(value, name, minimum=spec.minimum, maximum=spec.maximum)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or not (
            (spec.minimum is None or value >= spec.minimum) and (spec.maximum is None or value <= spec.maximum)):
        raise InvalidInputError(f"{name} must be a number from {spec.minimum:g} to {spec.maximum:g}"
                                f"{' (s)' if name.startswith('tf_') or name.endswith('_timeout') else ''}, "
                                f"got {validate.describe(value)}")
    return float(value)


def configure(values: Mapping[str, Any], settings_cls: type[NodeSettings] = NodeSettings
              ) -> tuple[PlannerParams, NodeSettings]:
    """Planner parameters and node settings from ``values`` (name -> value; absent names take
    their default). An optional planner float given as 0 or None is derived by the planner.
    Unknown names, wrong types and impossible combinations raise
    :class:`~base_placement.core.errors.InvalidParameterError` / ``InvalidInputError``."""
    planner = {s.name: s for s in planner_specs()}
    settings = {s.name: s for s in settings_specs(settings_cls)}
    unknown = sorted(set(values) - set(planner) - set(settings))
    if unknown:
        raise InvalidParameterError(f"unknown parameter(s) {', '.join(unknown)} "
                                    f"(known: {', '.join(sorted({**planner, **settings}))})")
    profile = robot_profile(values)
    given = {}
    for name, value in values.items():
        spec = planner.get(name)
        if spec is None:
            continue
        if name in TEXT_PLANNER_PARAMS:
            given[name] = footprint_value(check_value(spec, value), profile)
            continue
        if spec.optional and (value is None or (not isinstance(value, bool) and value == 0)):
            continue
        given[name] = check_value(spec, value) if spec.kind in (bool, str) else value
    nav2 = nav2_planner_values(  # the Nav2 file's footprint wins
        check_value(settings["nav2_params_file"], values.get("nav2_params_file", "")))
    params = PlannerParams.from_dict({**profile.planner_values(), **given, **nav2})
    return params, settings_cls(**{n: v for n, v in values.items() if n in settings})


def replace_settings(current: NodeSettings, changes: Mapping[str, Any]) -> NodeSettings:
    """``current`` with ``changes`` applied (checked as at start-up)."""
    values = {f.name: getattr(current, f.name) for f in fields(current)}
    values.update(changes)
    return type(current)(**values)


def as_values(params: PlannerParams, settings: NodeSettings) -> dict[str, Any]:
    """The whole table's current values (derived planner values included)."""
    values = {k: v for k, v in params.as_dict().items() if k not in PROFILE_PLANNER_PARAMS}
    return {**values, "footprint": footprint_text(params.footprint),
            **{f.name: getattr(settings, f.name) for f in fields(settings)}}
