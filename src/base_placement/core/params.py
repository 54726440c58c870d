"""Planner parameters (Algorithm 1), validated on construction."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields

import numpy as np

from base_placement.core import validate
from base_placement.core.errors import InvalidParameterError
from base_placement.core.footprint import Footprint

#: The robot whose values the defaults below are: its profile, ``robots/<name>/profile.yaml``, and
#: its reachability model, the ``reach`` strategy's default. The only place the core names it.
DEFAULT_ROBOT = "hsr"
#: The defaults are the default robot's, the HSR-like robot of ``robots/hsr/profile.yaml`` (a
#: test keeps the two equal; any other robot's come from its profile,
#: :meth:`~base_placement.core.robot.RobotProfile.planner_params`). ``d_min``/``d_max`` match the
#: simulated robot's reach for a 5 x 5 x 10 cm box on a 0.74 m table: top grasps work with the
#: base centre 0.49-0.66 m from the object, side grasps 0.46-0.73 m
#: (``tests/sim/measure_reach.py``); the tries are then 0.50 m and 0.72 m.
DEFAULT_ROBOT_RADIUS = 0.22
DEFAULT_ROBOT_HEIGHT = 1.35
DEFAULT_D_MIN = 0.50
DEFAULT_D_MAX = 0.75
#: How far (m) the navigation keeps the base's disc from obstacles beyond ``robot_radius``: the
#: simulated navigation plans for ``robot_radius + footprint_padding`` (0.25 m for the HSR-like
#: base), as Nav2 pads its costmap footprint by its own ``footprint_padding`` (default 0.01 m).
DEFAULT_FOOTPRINT_PADDING = 0.03

#: Bounds on the planner's work, checked when the parameters are made, so that no parameter set
#: can make :func:`~base_placement.core.planner.plan_placements` run for minutes or exhaust memory:
#: at most MAX_DIRECTIONS directions (0.1 degree apart), MAX_TRIES_PER_DIRECTION tries along one
#: direction and MAX_TRIES tries in all (each try is a body box and an arm corridor checked against
#: the cloud, and each is kept in the plan); lengths at most MAX_LENGTH metres (beyond any room, and
#: far enough from overflow that squares of lengths stay finite).
MAX_DIRECTIONS = 3600
MAX_TRIES_PER_DIRECTION = 1000
MAX_TRIES = 50_000
MAX_LENGTH = 1000.0
#: Placement strategies: the paper's Algorithm 1, and the reachability-aware extension.
STRATEGIES = ("paper", "reach")
#: What the grid is: an occupancy map (values 0..100, -1 unknown), or a navigation costmap
#: (Nav2's global costmap as nav_msgs/OccupancyGrid: costs 0..100, 99 inscribed, 100 lethal).
MAP_KINDS = ("occupancy", "costmap")
#: How a base drives: sideways too (``holonomic``) or only along its heading (``differential``).
DRIVES = ("holonomic", "differential")
#: A costmap cell at or above this cost is within the robot's inscribed radius of an obstacle.
COSTMAP_INSCRIBED = 99
#: The finest spacing (rad) of the ``reach`` strategy's refined directions: 1 degree.
MIN_REFINE_STEP = math.radians(1.0)
#: The finest spacing of the ``reach`` strategy's tries (m): finer than a base can be placed.
MIN_REACH_STEP = 0.005


@dataclass(frozen=True)
class PlannerParams:
    """Parameters of the placement planner. Lengths in metres, angles in radians. The defaults
    are the HSR-like robot's; :meth:`~base_placement.core.robot.RobotProfile.planner_params`
    gives another robot's.

    Attributes:
        robot_radius: r_r, radius of the robot's footprint (half the body box; the body disc of
            the ``reach`` strategy).
        footprint_padding: the margin (m) the robot's navigation keeps beyond ``robot_radius``:
            a goal whose disc of :attr:`navigation_radius` (``robot_radius +
            footprint_padding``) is not free in the map is refused, and routes are planned on the
            map inflated by it. The planner's map check and its path-length cost use that same
            disc, so it never offers a stand point the navigation refuses. Set it so that
            ``navigation_radius`` is the navigation's own (for Nav2: the inscribed radius of its
            padded costmap footprint); 0 is the paper's map check, the disc of ``r_r``.
        robot_height: h_r, height of the body box above the floor.
        d_min, d_max: reach range; tries lie at d_min + k * distance_step while below d_max.
        k_obs: a body box or arm corridor holding more than this many points is an obstacle.
        angle_step: spacing of the radial directions; ``None`` means ``2 asin(r_r / (2 d_min))``
            (neighbouring footprints at d_min just touch, as in the paper).
        floor_clearance: cloud points at or below this height (map z) are floor, not obstacles.
        surface_clearance: the arm corridor starts this far above the object's bottom, so the
            supporting surface is not an obstacle.
        unknown_is_free: treat unknown grid cells as free (default: as occupied).
        distance_step: spacing of the tries along a direction; ``None`` means ``r_r`` (the
            paper's Algorithm 1). A finer step finds stand points nearer the object when the
            first try is blocked, at the cost of more tries.
        own_margin: cloud points within this distance (m) beyond the target's own extent are
            its own, not obstacles in the arm corridor: sensor noise smears an object's surface
            by a few millimetres (2-10 mm for a structured-light camera at 1-2.5 m, more for
            flying pixels at its edges), so the bare footprint would count its own points. The
            own extent is the circumcircle ``w / sqrt(2)`` of the footprint, or the farthest
            point perception assigned to the target when those points are given.
        strategy: ``"reach"`` (the default: distances from the robot's reachability model,
            the arm's swept volume instead of the corridor, several candidates per direction
            scored by reach margin; see :mod:`base_placement.core.reach_planner`; it picks at
            least as many objects as the paper's strategy in every scenario of the README) or
            ``"paper"`` (Algorithm 1 as published). ``d_min``/``d_max``/``distance_step`` are
            the paper strategy's; ``reach`` takes its distances from the model.
        reach_step: spacing (m) of the ``reach`` strategy's tries along a direction.
        reach_keep: at most this many candidates per direction (largest margins) for ``reach``.
        reach_refine_step: when the ``reach`` strategy's directions (``angle_step`` apart) give
            no candidate, it plans once more with directions this far apart (radians; 0: never).
            A gap between a table's corner and a chair can be narrower than the paper's
            directions (about 25 degrees apart at ``d_min``), and most plans never pay for it.
        reach_fine_step: when those refined directions too give no candidate, at every distance
            of the model's own axis, it plans a last time with directions this far apart
            (radians; 0: never), between the refined ones: a pocket between two chairs, or the
            window a table's corner leaves the stowed hand, can be narrower than the refined
            directions' spacing (10 degrees: 11 cm across at 0.65 m).
        reach_sure_margin: when every candidate of those directions has a reach margin below
            this (m: about the navigation's final-pose error), the refined directions are
            planned too and the plan whose best candidate has the larger margin is kept (0:
            never). A stand point a few millimetres inside the reach is lost to the first
            centimetre the base parks off.
        stow_margin: how far (m) the base may park off its stand point sideways or along its
            heading (the navigation's final-pose error): the ``reach`` strategy's stowed hand
            keeps this much further than its clearance from the parts of the supporting surface
            the reachability model does not know (a table's corner, an edge askew; the model
            keeps the hand off the edge ahead with its own margin along the approach).
        footprint: the base's outline as a polygon in ``base_link`` (x forward, y left, metres;
            at least three vertices), or ``None`` for the disc of ``robot_radius`` about the base
            origin (the paper's robot). With a polygon, the map check asks the polygon padded by
            ``footprint_padding`` (as Nav2 pads its footprint) turned to each stand point's
            heading to be free, the body check counts the cloud points in the turned polygon,
            and routes are planned for the padded polygon's inscribed radius, as Nav2's planners
            do; ``robot_radius`` is then the polygon's half-size, half the longer side of its
            bounding box (it spaces the paper's directions and tries, as ``r_r`` does for a
            disc). See :class:`~base_placement.core.footprint.Footprint`.
        upper_body: the body above a low polygon base, by height: ``((bottom, polygon), ...)``,
            bottoms (m above the floor) increasing, from above ``floor_clearance`` to below
            ``robot_height``; each polygon (``base_link``, as ``footprint``) holds the body from
            its bottom up to the next tier's bottom (the last's up to ``robot_height``), and the
            ``footprint`` holds it below the first. The body check counts a cloud point in the
            outline at its height, so a table top over the base and clear of the mast blocks
            nothing. ``None`` (or empty): the footprint up to ``robot_height``; a round base
            (``footprint`` None) has no tiers (its body check is the disc up to ``robot_height``).
        map_kind: ``"occupancy"`` (the default: a map, checked with the base's footprint
            and padding) or ``"costmap"`` (a navigation costmap, already inflated by the
            navigation's footprint: a stand point's centre must lie in a known cell of cost below
            :data:`COSTMAP_INSCRIBED`, and routes run over such cells; the body and arm checks
            on the cloud are unchanged).
        arm_direction: the direction the arm reaches in, in ``base_link`` (rad: 0 forward, as
            the HSR's; ``-pi/2`` to the base's right, as Stretch's telescoping arm). Stand points
            are turned so that this direction points at the object; the ``reach`` strategy's
            model must have been computed for the same direction.
        drive: ``"holonomic"`` (the default: the base moves sideways too) or ``"differential"``
            (only along its heading, as Stretch's). A differential base with a polygon
            ``footprint`` parks straight, so the ``reach`` strategy's accepted stand points must
            also have a straight-in approach on an occupancy map: a place on the heading line,
            behind or ahead, where the padded polygon's circumscribed disc is free (to turn), with
            the polygon free all the way from there (:mod:`base_placement.core.approach`);
            without one a try fails ``map``.
    """

    robot_radius: float = DEFAULT_ROBOT_RADIUS
    footprint_padding: float = DEFAULT_FOOTPRINT_PADDING
    robot_height: float = DEFAULT_ROBOT_HEIGHT
    d_min: float = DEFAULT_D_MIN
    d_max: float = DEFAULT_D_MAX
    k_obs: int = 10
    angle_step: float | None = None
    floor_clearance: float = 0.05
    surface_clearance: float = 0.02
    unknown_is_free: bool = False
    distance_step: float | None = None
    own_margin: float = 0.03
    strategy: str = "reach"
    reach_step: float = 0.02
    reach_keep: int = 3
    reach_refine_step: float = math.radians(10.0)
    reach_fine_step: float = math.radians(2.5)
    reach_sure_margin: float = 0.02
    stow_margin: float = 0.02
    footprint: tuple[tuple[float, float], ...] | None = None
    upper_body: tuple[tuple[float, tuple[tuple[float, float], ...]], ...] | None = None
    arm_direction: float = 0.0
    map_kind: str = "occupancy"
    drive: str = "holonomic"

    def __post_init__(self) -> None:
        if self.drive not in DRIVES:
            raise InvalidParameterError(
                f"drive must be one of {', '.join(DRIVES)}, got {validate.describe(self.drive)}")
        if self.map_kind not in MAP_KINDS:
            raise InvalidParameterError(
                f"map_kind must be one of {', '.join(MAP_KINDS)}, got {validate.describe(self.map_kind)}")
        if self.footprint is not None:
            shape = Footprint(polygon=self.footprint)
            object.__setattr__(self, "footprint", shape.polygon)
            object.__setattr__(self, "robot_radius", half_size(shape.polygon))
        object.__setattr__(self, "arm_direction", validate.real(
            self.arm_direction, "arm_direction", minimum=-math.pi, maximum=math.pi))
        for name in _LENGTHS:
            if name in ("angle_step", "distance_step") and getattr(self, name) is None:
                continue
            object.__setattr__(self, name, validate.real(getattr(self, name), name))
        object.__setattr__(self, "k_obs", _k_obs(self.k_obs))
        if self.strategy not in STRATEGIES:
            raise InvalidParameterError(
                f"strategy must be one of {', '.join(STRATEGIES)}, got {validate.describe(self.strategy)}")
        object.__setattr__(self, "reach_step", validate.real(self.reach_step, "reach_step",
                                                             minimum=MIN_REACH_STEP, maximum=1.0))
        object.__setattr__(self, "reach_keep", validate.integer(self.reach_keep, "reach_keep",
                                                                minimum=1, maximum=MAX_TRIES_PER_DIRECTION))
        object.__setattr__(self, "reach_refine_step", validate.real(
            self.reach_refine_step, "reach_refine_step", minimum=0.0, maximum=math.pi))
        object.__setattr__(self, "reach_sure_margin", validate.real(
            self.reach_sure_margin, "reach_sure_margin (m)", minimum=0.0, maximum=1.0))
        object.__setattr__(self, "stow_margin", validate.real(self.stow_margin, "stow_margin (m)",
                                                              minimum=0.0, maximum=0.5))
        object.__setattr__(self, "reach_fine_step", validate.real(
            self.reach_fine_step, "reach_fine_step", minimum=0.0, maximum=math.pi))
        for name in ("reach_refine_step", "reach_fine_step"):
            if 0.0 < getattr(self, name) < MIN_REFINE_STEP:
                raise InvalidParameterError(
                    f"{name} must be 0 (never) or at least {MIN_REFINE_STEP:.4f} rad (1 degree), "
                    f"got {getattr(self, name)!r}")
        object.__setattr__(self, "unknown_is_free",
                           validate.boolean(self.unknown_is_free, "unknown_is_free"))
        for name in ("robot_radius", "robot_height", "d_min", "d_max"):
            validate.positive(getattr(self, name), name, maximum=MAX_LENGTH)
        for name in ("floor_clearance", "surface_clearance", "own_margin", "footprint_padding"):
            if getattr(self, name) < 0:
                raise InvalidParameterError(f"{name} must be >= 0, got {getattr(self, name)}")
            validate.real(getattr(self, name), name, maximum=MAX_LENGTH)
        if self.d_min >= self.d_max:
            raise InvalidParameterError(
                f"d_min ({self.d_min}) must be smaller than d_max ({self.d_max})"
            )
        if self.floor_clearance >= self.robot_height:
            raise InvalidParameterError(
                f"floor_clearance ({self.floor_clearance}) must be below robot_height "
                f"({self.robot_height})"
            )
        object.__setattr__(self, "upper_body", _upper_body(self))
        derived_angle, derived_step = self.angle_step is None, self.distance_step is None
        if self.angle_step is None:
            if self.robot_radius > 2 * self.d_min:
                raise InvalidParameterError(
                    "cannot derive angle_step: robot_radius must be at most 2 * d_min "
                    f"(got r_r={self.robot_radius}, d_min={self.d_min}); give angle_step"
                )
            step = 2.0 * math.asin(self.robot_radius / (2.0 * self.d_min))
            object.__setattr__(self, "angle_step", step)
        elif not 0 < self.angle_step <= 2 * math.pi:
            raise InvalidParameterError(f"angle_step must be in (0, 2*pi], got {self.angle_step}")
        if self.distance_step is None:
            object.__setattr__(self, "distance_step", float(self.robot_radius))
        elif self.distance_step <= 0:
            raise InvalidParameterError(f"distance_step must be positive, got {self.distance_step}")
        self._check_work(derived_angle, derived_step)

    def _check_work(self, derived_angle: bool, derived_step: bool) -> None:
        """Refuse parameter sets whose directions or tries exceed the documented maxima."""
        angle = f"angle_step {self.angle_step:g} rad" + (
            " (derived: 2 asin(robot_radius / 2 d_min))" if derived_angle else "")
        step = f"distance_step {self.distance_step:g} m" + (" (derived: robot_radius)" if derived_step else "")
        ratio = 2.0 * math.pi / self.angle_step
        n_dir = _direction_count(self.angle_step) if ratio <= MAX_DIRECTIONS + 1 else math.inf
        if n_dir > MAX_DIRECTIONS:
            raise InvalidParameterError(
                f"{angle} gives {ratio:,.0f} directions; at most "
                f"{MAX_DIRECTIONS} are planned (0.1 degree apart, finer than a base can be "
                "placed): raise angle_step"
            )
        span = (self.d_max - self.d_min) / self.distance_step
        if not span <= MAX_TRIES_PER_DIRECTION:
            raise InvalidParameterError(
                f"d_min {self.d_min:g} to d_max {self.d_max:g} m every {step} gives "
                f"{span:,.0f} tries per direction; at most "
                f"{MAX_TRIES_PER_DIRECTION} are planned: raise distance_step or narrow d_min..d_max"
            )
        dists = self.try_distances()
        if len(dists) > 1 and not np.all(np.diff(dists) > 0):
            raise InvalidParameterError(
                f"{step} is below the floating-point resolution "
                f"at d_min {self.d_min:g} m (tries would not advance): raise distance_step"
            )
        if n_dir * len(dists) > MAX_TRIES:
            raise InvalidParameterError(
                f"{n_dir} directions ({angle}) x {len(dists)} tries ({step}) = "
                f"{n_dir * len(dists):,} tries; at most "
                f"{MAX_TRIES:,} are planned (each is checked against the whole cloud): raise "
                "angle_step or distance_step"
            )

    @classmethod
    def from_dict(cls, values: dict) -> PlannerParams:
        """Build from a mapping (e.g. a YAML config); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InvalidParameterError(
                f"unknown parameter(s): {', '.join(unknown)} (known: {', '.join(sorted(known))})"
            )
        return cls(**values)

    def as_dict(self) -> dict:
        """All parameters, with the derived ``angle_step``, for JSON/YAML output (the footprint
        polygon as a list of ``[x, y]`` pairs)."""
        values = asdict(self)
        if self.footprint is not None:
            values["footprint"] = [list(p) for p in self.footprint]
        if self.upper_body is not None:
            values["upper_body"] = [[bottom, [list(p) for p in polygon]] for bottom, polygon in self.upper_body]
        return values

    @property
    def navigation_radius(self) -> float:
        """The disc (m) the navigation keeps free around the base centre: ``robot_radius +
        footprint_padding``; the planner's map check and path-length cost use it. For a
        polygon :attr:`footprint`, the padded polygon's inscribed radius (what Nav2's planners
        keep free along a route; the stand point itself is checked with the whole polygon)."""
        if self.footprint is not None:
            return self.base_footprint.inscribed_radius(padded=True)
        return self.robot_radius + self.footprint_padding

    @property
    def base_footprint(self) -> Footprint:
        """The base's outline with the navigation's padding: the :attr:`footprint` polygon, or
        the disc of ``robot_radius``."""
        if self.footprint is not None:
            return Footprint(polygon=self.footprint, padding=self.footprint_padding)
        return Footprint(radius=self.robot_radius, padding=self.footprint_padding)

    def try_distances(self) -> np.ndarray:
        """Distances tried along each direction: ``d_min + k distance_step`` while below ``d_max``.

        Closed form (float64, the same IEEE operations as the loop ``d = d_min + k * step``), so
        the count is bounded by construction and a step too small to advance is caught.
        """
        count = math.floor((self.d_max - self.d_min) / self.distance_step) + 2
        k = np.arange(min(count, MAX_TRIES_PER_DIRECTION + 2), dtype=np.float64)
        d = self.d_min + k * self.distance_step
        return d[d < self.d_max]

    def direction_angles(self, step: float | None = None) -> np.ndarray:
        """Direction angles (radians, map frame): ``i * step`` for ``i < floor(2 pi / step)``
        (``step`` default: ``angle_step``)."""
        step = self.angle_step if step is None else step
        return np.arange(_direction_count(step), dtype=np.float64) * step


def half_size(polygon) -> float:
    """Half the longer side (m) of a polygon's bounding box: the ``r_r`` of a polygon base."""
    vertices = np.asarray(polygon, dtype=float)
    return float((vertices.max(axis=0) - vertices.min(axis=0)).max() / 2.0)


def _upper_body(params: PlannerParams) -> tuple | None:
    """``params.upper_body`` checked (see :class:`PlannerParams`) as tuples, or None."""
    tiers = params.upper_body
    if tiers is None or (isinstance(tiers, Sequence) and not isinstance(tiers, (str, bytes)) and not tiers):
        return None
    if isinstance(tiers, (str, bytes)) or not isinstance(tiers, Sequence):
        raise InvalidParameterError(f"upper_body must be a list of (bottom, polygon), got {validate.describe(tiers)}")
    if params.footprint is None:  # a round base (e.g. Nav2's robot_radius given for it): one disc
        return None
    out, below = [], params.floor_clearance
    for i, tier in enumerate(tiers):
        if isinstance(tier, (str, bytes)) or not isinstance(tier, Sequence) or len(tier) != 2:
            raise InvalidParameterError(f"upper_body tier {i} must be (bottom, polygon), got {validate.describe(tier)}")
        bottom = validate.real(tier[0], f"upper_body tier {i} bottom (m)", maximum=MAX_LENGTH)
        if not bottom > below:
            raise InvalidParameterError(
                f"upper_body tier {i} bottom ({bottom:g} m) must be above {below:g} m (the tier below's "
                f"bottom, or floor_clearance): bottoms must increase")
        try:
            polygon = Footprint(polygon=tier[1]).polygon
        except InvalidParameterError as exc:
            raise InvalidParameterError(f"upper_body tier {i}: {exc}") from None
        out.append((bottom, polygon))
        below = bottom
    if not below < params.robot_height:
        raise InvalidParameterError(
            f"upper_body tier {len(out) - 1} bottom ({below:g} m) must be below robot_height "
            f"({params.robot_height:g} m)")
    return tuple(out)


def _direction_count(angle_step: float) -> int:
    return max(1, int(math.floor(2.0 * math.pi / angle_step + 1e-9)))


def _k_obs(value: object) -> int:
    return validate.integer(value, "k_obs", minimum=0)


_LENGTHS = ("robot_radius", "footprint_padding", "robot_height", "d_min", "d_max", "angle_step",
            "floor_clearance", "surface_clearance", "distance_step", "own_margin")
