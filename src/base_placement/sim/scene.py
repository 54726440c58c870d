"""The simulated world, described as data: room, dining table, objects, chairs and clutter.

Frames and units: everything is in ``map`` (== the MuJoCo world frame), metres, z up, floor at
z = 0 (REP 103/105). The table is the paper's dining table (74 H x 80 W x 180 L cm) centred at the
origin with its long axis along y; the paper's 3x4 grid of 20 cm cells starts at the short edge
y = -0.9 (see :func:`cell_position`).

The dataclasses here are plain descriptions (no MuJoCo import). :func:`scene_mjcf` turns a
:class:`Scene` into MJCF fragments that :mod:`base_placement.sim.world` composes with the robot.
MJCF names follow the shared contract: ``floor``, ``wall_<side>``, ``table_top``, ``table_leg_<i>``,
``object_<name>`` (body, geom; free joint ``object_<name>_joint``), ``chair_<i>_<part>``,
``clutter_<i>`` (body, geom; free joint ``clutter_<i>_joint``).

Chairs are static (welded to the world) so that a chair the map does not show really blocks the
base; objects and clutter are free bodies that can be picked, pushed or knocked over.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from base_placement.core.errors import InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.sim.limits import CHAIR_SLOTS, MAX_CLUTTER, MAX_JITTER  # noqa: F401 - re-exported

#: The paper's fixed baseline goal: by the short edge y = -0.9 (row cy = 0 side), facing the table
#: (+y), base centre 0.45 m from that edge. The arm's plane sits 0.078 m to the robot's left
#: (-x when facing +y), so x = +0.078 puts the arm's plane through the grid's middle column: the
#: goal an engineer would fix for this table, not one tuned to any result.
BASELINE_GOAL = Pose2D(0.078, -1.35, math.pi / 2.0)
#: The baseline goal's offsets in the table frame: across (x) and beyond the short edge (y).
BASELINE_OFFSET = (0.078, 0.45)

OBJECT_KINDS = ("box", "cylinder", "can")
#: The paper's 3 x 4 grid cells (cx across the table 0..2, cy along it 0..3), row by row.
CELLS = tuple((cx, cy) for cy in range(4) for cx in range(3))
CLUTTER_KINDS = ("box", "cylinder")

#: Default (size (x, y, z) full extents in metres, mass in kg, rgba) per object kind. For round
#: kinds the first two extents are the diameter.
OBJECT_DEFAULTS: dict[str, tuple[tuple[float, float, float], float, tuple[float, ...]]] = {
    "box": ((0.05, 0.05, 0.10), 0.10, (0.85, 0.15, 0.15, 1.0)),
    "cylinder": ((0.06, 0.06, 0.12), 0.12, (0.15, 0.35, 0.85, 1.0)),
    "can": ((0.066, 0.066, 0.122), 0.20, (0.75, 0.75, 0.78, 1.0)),
}

_NAME_RE = re.compile(r"^[A-Za-z0-9_]+$")

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


def _fmt(values: Sequence[float]) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise InvalidParameterError(f"{name} must be a positive number, got {value!r}")
    return value


def _vec(name: str, values: Sequence[float], n: int) -> tuple[float, ...]:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be {n} finite numbers, got {values!r}")
    return tuple(float(v) for v in arr)


# -- geometric parts ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Part:
    """One static primitive of a piece of furniture, in ``map``.

    ``shape`` is ``box`` (``half`` = half extents x, y, z in its own frame) or ``cylinder``
    (``half`` = (radius, radius, half height), axis along z). ``yaw`` rotates about z (radians).
    """

    name: str
    shape: str
    centre: Vec3
    half: Vec3
    yaw: float = 0.0
    rgba: RGBA = (0.5, 0.5, 0.5, 1.0)
    material: str | None = None

    def mjcf_geom(self, extra: str = "") -> str:
        """A ``<geom>`` element at this part's pose (world-frame, for a body at the origin)."""
        size = self.half if self.shape == "box" else self.half[::2]
        quat = (math.cos(self.yaw / 2.0), 0.0, 0.0, math.sin(self.yaw / 2.0))
        look = f'material="{self.material}"' if self.material else f'rgba="{_fmt(self.rgba)}"'
        return (f'<geom name="{self.name}" type="{self.shape}" size="{_fmt(size)}" '
                f'pos="{_fmt(self.centre)}" quat="{_fmt(quat)}" {look} {extra}/>')


# -- furniture ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Room:
    """Floor and four walls; inner wall faces at x = +-half_x, y = +-half_y (metres)."""

    half_x: float = 2.5
    half_y: float = 3.0
    wall_thickness: float = 0.1
    wall_height: float = 1.0

    def __post_init__(self) -> None:
        for name in ("half_x", "half_y", "wall_thickness", "wall_height"):
            _positive(f"Room.{name}", getattr(self, name))

    @property
    def outer_half(self) -> tuple[float, float]:
        """Half extents (x, y) of the room including the walls, metres."""
        return (self.half_x + self.wall_thickness, self.half_y + self.wall_thickness)

    def parts(self) -> tuple[Part, ...]:
        """The four walls as boxes (``wall_east`` at +x, ``wall_west``, ``wall_north`` +y, ``wall_south``)."""
        t, h = self.wall_thickness / 2.0, self.wall_height / 2.0
        ox, oy = self.outer_half
        grey = (0.82, 0.80, 0.76, 1.0)
        return (
            Part("wall_east", "box", (self.half_x + t, 0.0, h), (t, oy, h), rgba=grey),
            Part("wall_west", "box", (-self.half_x - t, 0.0, h), (t, oy, h), rgba=grey),
            Part("wall_north", "box", (0.0, self.half_y + t, h), (ox, t, h), rgba=grey),
            Part("wall_south", "box", (0.0, -self.half_y - t, h), (ox, t, h), rgba=grey),
        )


@dataclass(frozen=True)
class Table:
    """The dining table: top slab plus four square legs, long axis along y.

    ``height`` is the top surface's z, ``width`` the extent across the table (its local x),
    ``length`` along it (local y); legs are ``leg_size`` square and inset ``leg_inset`` from the
    top's edges. ``centre`` (x, y) and ``yaw`` (radians, local x from map x) place it in ``map``;
    the default is the paper's table at the origin with its long axis along map y. Metres.
    """

    height: float = 0.74
    width: float = 0.80
    length: float = 1.80
    top_thickness: float = 0.03
    leg_size: float = 0.05
    leg_inset: float = 0.05
    centre: tuple[float, float] = (0.0, 0.0)
    top_rgba: RGBA = (0.62, 0.45, 0.30, 1.0)
    leg_rgba: RGBA = (0.35, 0.25, 0.17, 1.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("height", "width", "length", "top_thickness", "leg_size"):
            _positive(f"Table.{name}", getattr(self, name))
        if self.leg_inset < 0 or 2 * (self.leg_inset + self.leg_size) > min(self.width, self.length):
            raise InvalidParameterError(f"Table.leg_inset {self.leg_inset!r} does not fit the table")
        if self.top_thickness >= self.height:
            raise InvalidParameterError("Table.top_thickness must be smaller than Table.height")
        object.__setattr__(self, "centre", _vec("Table.centre", self.centre, 2))
        if not math.isfinite(self.yaw):
            raise InvalidParameterError(f"Table.yaw must be finite, got {self.yaw!r}")
        object.__setattr__(self, "yaw", float(self.yaw))

    def to_map(self, local: np.ndarray) -> np.ndarray:
        """Table-frame points (..., 2) (x across, y along, origin at the centre) in ``map``."""
        local = np.asarray(local, dtype=float)
        if self.yaw == 0.0:  # exact for the paper's table
            return local + np.asarray(self.centre)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y = local[..., 0], local[..., 1]
        return np.stack([self.centre[0] + c * x - s * y, self.centre[1] + s * x + c * y], axis=-1)

    def to_local(self, xy: np.ndarray) -> np.ndarray:
        """Map points (..., 2) in the table frame (inverse of :meth:`to_map`)."""
        d = np.asarray(xy, dtype=float) - np.asarray(self.centre)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)

    def corners(self) -> np.ndarray:
        """The top's corners (4, 2) in ``map``: (-x,-y), (+x,-y), (-x,+y), (+x,+y) in the table frame."""
        hw, hl = self.width / 2, self.length / 2
        return self.to_map(np.array([[-hw, -hl], [hw, -hl], [-hw, hl], [hw, hl]]))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the table top in ``map`` (its axis-aligned bounding
        box when the table is rotated), metres."""
        if self.yaw == 0.0:
            cx, cy = self.centre
            return (cx - self.width / 2, cx + self.width / 2, cy - self.length / 2, cy + self.length / 2)
        c = self.corners()
        return (float(c[:, 0].min()), float(c[:, 0].max()), float(c[:, 1].min()), float(c[:, 1].max()))

    def leg_centres(self) -> np.ndarray:
        """Leg axis positions (4, 2) in ``map``, order (-x,-y), (+x,-y), (-x,+y), (+x,+y) (table frame)."""
        dx = self.width / 2 - self.leg_inset - self.leg_size / 2
        dy = self.length / 2 - self.leg_inset - self.leg_size / 2
        signs = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]], dtype=float)
        return self.to_map(signs * [dx, dy])

    def parts(self) -> tuple[Part, ...]:
        """``table_top`` and ``table_leg_0..3`` as boxes."""
        cx, cy = self.centre
        t = self.top_thickness / 2.0
        top = Part("table_top", "box", (cx, cy, self.height - t),
                   (self.width / 2, self.length / 2, t), yaw=self.yaw, material="table_wood")
        leg_h = (self.height - self.top_thickness) / 2.0
        s = self.leg_size / 2.0
        legs = tuple(
            Part(f"table_leg_{i}", "box", (float(x), float(y), leg_h), (s, s, leg_h), yaw=self.yaw,
                 rgba=self.leg_rgba)
            for i, (x, y) in enumerate(self.leg_centres())
        )
        return (top, *legs)


@dataclass(frozen=True)
class Chair:
    """A static dining chair: seat, back and four legs.

    ``position`` is the seat centre (x, y) in ``map``; ``yaw`` is the direction a seated person
    faces (the back is on the opposite side). Seat top at ``seat_height``. Metres, radians.
    """

    position: tuple[float, float]
    yaw: float = 0.0
    seat_size: float = 0.42
    seat_height: float = 0.45
    seat_thickness: float = 0.04
    back_height: float = 0.45
    back_thickness: float = 0.03
    leg_size: float = 0.03
    rgba: RGBA = (0.30, 0.22, 0.16, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec("Chair.position", self.position, 2))
        for name in ("seat_size", "seat_height", "seat_thickness", "back_height", "leg_size"):
            _positive(f"Chair.{name}", getattr(self, name))

    def parts(self, index: int) -> tuple[Part, ...]:
        """``chair_<index>_seat``, ``_back`` and ``_leg_0..3``, rotated by ``yaw`` about the seat centre."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        px, py = self.position

        def at(u: float, v: float) -> tuple[float, float]:  # chair frame (u forward, v left) -> map
            return (px + c * u - s * v, py + s * u + c * v)

        half = self.seat_size / 2.0
        seat_z = self.seat_height - self.seat_thickness / 2.0
        name = f"chair_{index}"
        seat = Part(f"{name}_seat", "box", (*at(0.0, 0.0), seat_z),
                    (half, half, self.seat_thickness / 2.0), self.yaw, self.rgba)
        bt = self.back_thickness / 2.0
        back = Part(f"{name}_back", "box", (*at(-half + bt, 0.0), self.seat_height + self.back_height / 2.0),
                    (bt, half, self.back_height / 2.0), self.yaw, self.rgba)
        leg_h = (self.seat_height - self.seat_thickness) / 2.0
        ls = self.leg_size / 2.0
        off = half - ls
        legs = tuple(
            Part(f"{name}_leg_{i}", "box", (*at(u, v), leg_h), (ls, ls, leg_h), self.yaw, self.rgba)
            for i, (u, v) in enumerate([(-off, -off), (off, -off), (-off, off), (off, off)])
        )
        return (seat, back, *legs)


# -- movable things -----------------------------------------------------------------------------
def _validate_movable(owner: str, kind: str, kinds: Sequence[str], size: tuple, mass: float) -> tuple:
    if kind not in kinds:
        raise InvalidParameterError(f"{owner}.kind must be one of {', '.join(kinds)}, got {kind!r}")
    size = _vec(f"{owner}.size", size, 3)
    for v in size:
        _positive(f"{owner}.size", v)
    if kind != "box" and not math.isclose(size[0], size[1]):
        raise InvalidParameterError(
            f"{owner}.size of a {kind} needs equal x and y extents (the diameter), got {size!r}")
    _positive(f"{owner}.mass", mass)
    return size


def _free_body(name: str, kind: str, size: Vec3, mass: float, rgba: RGBA, position: Vec3,
               yaw: float, friction: Vec3) -> str:
    """MJCF for a free rigid body with one geom, ``condim=4`` (torsional friction) for grasping."""
    quat = (math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))
    if kind == "box":
        gsize = _fmt([v / 2.0 for v in size])
        shape = "box"
    else:
        gsize = _fmt([size[0] / 2.0, size[2] / 2.0])
        shape = "cylinder"
    return (f'<body name="{name}" pos="{_fmt(position)}" quat="{_fmt(quat)}">'
            f'<freejoint name="{name}_joint"/>'
            f'<geom name="{name}" type="{shape}" size="{gsize}" mass="{mass:.6g}" rgba="{_fmt(rgba)}" '
            f'condim="4" friction="{_fmt(friction)}" solref="0.01 1" solimp="0.95 0.99 0.001"/>'
            f'</body>')


@dataclass(frozen=True)
class GraspObject:
    """An object that can be picked: a box, cylinder or can (a cylinder with can dimensions).

    ``size`` is the full extent (x, y, z) in metres (for round kinds x = y = the diameter);
    ``position`` the centre of the object in ``map``; ``yaw`` about z (radians); ``mass`` in kg.
    """

    name: str = "target"
    kind: str = "box"
    size: Vec3 = OBJECT_DEFAULTS["box"][0]
    mass: float = OBJECT_DEFAULTS["box"][1]
    rgba: RGBA = OBJECT_DEFAULTS["box"][2]
    position: Vec3 = (0.0, -0.8, 0.79)
    yaw: float = 0.0
    friction: Vec3 = (1.0, 0.005, 0.0001)

    def __post_init__(self) -> None:
        if not _NAME_RE.match(self.name):
            raise InvalidParameterError(f"GraspObject.name must be letters, digits or _, got {self.name!r}")
        size = _validate_movable("GraspObject", self.kind, OBJECT_KINDS, self.size, self.mass)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "position", _vec("GraspObject.position", self.position, 3))
        object.__setattr__(self, "rgba", _vec("GraspObject.rgba", self.rgba, 4))

    @classmethod
    def of_kind(cls, kind: str, position: Sequence[float], name: str = "target",
                yaw: float = 0.0) -> GraspObject:
        """An object with the default size/mass/colour of ``kind``, its *bottom* centre at ``position``."""
        if kind not in OBJECT_DEFAULTS:
            raise InvalidParameterError(f"object kind must be one of {', '.join(OBJECT_KINDS)}, got {kind!r}")
        size, mass, rgba = OBJECT_DEFAULTS[kind]
        x, y, z = _vec("position", position, 3)
        return cls(name, kind, size, mass, rgba, (x, y, z + size[2] / 2.0), yaw)

    @property
    def body_name(self) -> str:
        """MJCF body (and geom) name, ``object_<name>``."""
        return f"object_{self.name}"

    def mjcf(self) -> str:
        """The object's free body."""
        return _free_body(self.body_name, self.kind, self.size, self.mass, self.rgba,
                          self.position, self.yaw, self.friction)


@dataclass(frozen=True)
class Clutter:
    """A small free box or cylinder standing on the table (``position`` = its centre in ``map``)."""

    kind: str = "box"
    size: Vec3 = (0.06, 0.06, 0.08)
    position: Vec3 = (0.0, 0.0, 0.78)
    mass: float = 0.15
    rgba: RGBA = (0.25, 0.65, 0.30, 1.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        size = _validate_movable("Clutter", self.kind, CLUTTER_KINDS, self.size, self.mass)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "position", _vec("Clutter.position", self.position, 3))

    def mjcf(self, index: int) -> str:
        """The clutter item's free body ``clutter_<index>``."""
        return _free_body(f"clutter_{index}", self.kind, self.size, self.mass, self.rgba,
                          self.position, self.yaw, (1.0, 0.005, 0.0001))


#: Handled vessels (opt-in: no default scenario has them): body diameter and height, the
#: handle's reach beyond the body's wall, its span (bottom, top) above the table, its bar's
#: thickness (radial and vertical) and width (tangential), metres; mass in kg, rgba.
VESSEL_KINDS = ("mug", "jug")
VESSEL_DEFAULTS: dict[str, dict] = {
    "mug": {"diameter": 0.082, "height": 0.095, "reach": 0.032, "span": (0.015, 0.08), "bar": 0.012,
            "bar_width": 0.014, "mass": 0.3, "rgba": (0.92, 0.92, 0.88, 1.0)},
    "jug": {"diameter": 0.116, "height": 0.258, "reach": 0.045, "span": (0.05, 0.23), "bar": 0.016,
            "bar_width": 0.022, "mass": 0.4, "rgba": (0.85, 0.85, 0.95, 1.0)},
}


@dataclass(frozen=True)
class Vessel:
    """A mug or a jug: a cylinder body standing on the table with a D-shaped handle on its side
    (three bars: one out from the wall at the top and one at the bottom of the handle's span, and
    the grip joining their ends). ``position`` is the body's bottom centre in ``map``; ``yaw``
    the direction the handle points (radians about z). The body's geom is ``vessel_<i>``, the
    handle's ``vessel_<i>_handle_top``, ``_bottom`` and ``_grip``."""

    kind: str = "mug"
    position: Vec3 = (0.0, 0.0, 0.74)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in VESSEL_KINDS:
            raise InvalidParameterError(f"Vessel.kind must be one of {', '.join(VESSEL_KINDS)}, got {self.kind!r}")
        object.__setattr__(self, "position", _vec("Vessel.position", self.position, 3))

    @property
    def spec(self) -> dict:
        """The kind's dimensions (:data:`VESSEL_DEFAULTS`)."""
        return VESSEL_DEFAULTS[self.kind]

    def handle_boxes(self) -> tuple[tuple[str, Vec3, Vec3], ...]:
        """The handle's bars as (suffix, centre in the body frame (m; z from the body's bottom),
        half sizes (radial, tangential, vertical)); the bars reach 3 mm into the body's wall."""
        g = self.spec
        r, reach, bar, half_w = g["diameter"] / 2, g["reach"], g["bar"], g["bar_width"] / 2
        lo, hi = g["span"]
        inner, outer = r - 0.003, r + reach
        bar_x = 0.5 * (inner + outer - bar)
        bar_half = 0.5 * (outer - bar - inner)
        return (("top", (bar_x, 0.0, hi - bar / 2), (bar_half, half_w, bar / 2)),
                ("bottom", (bar_x, 0.0, lo + bar / 2), (bar_half, half_w, bar / 2)),
                ("grip", (outer - bar / 2, 0.0, 0.5 * (lo + hi)), (bar / 2, half_w, 0.5 * (hi - lo))))

    def mjcf(self, index: int) -> str:
        """The vessel's free body ``vessel_<index>``: the body's cylinder and the handle's boxes."""
        g = self.spec
        name = f"vessel_{index}"
        x, y, z = self.position
        quat = (math.cos(self.yaw / 2.0), 0.0, 0.0, math.sin(self.yaw / 2.0))
        contact = 'condim="4" friction="1 0.005 0.0001" solref="0.01 1" solimp="0.95 0.99 0.001"'
        geoms = (f'<geom name="{name}" type="cylinder" pos="0 0 {g["height"] / 2:.6g}" '
                 f'size="{_fmt((g["diameter"] / 2, g["height"] / 2))}" mass="{g["mass"]:.6g}" '
                 f'rgba="{_fmt(g["rgba"])}" {contact}/>')
        for suffix, centre, half in self.handle_boxes():
            geoms += (f'<geom name="{name}_handle_{suffix}" type="box" pos="{_fmt(centre)}" size="{_fmt(half)}" '
                      f'mass="0.01" rgba="{_fmt(g["rgba"])}" {contact}/>')
        return (f'<body name="{name}" pos="{_fmt((x, y, z))}" quat="{_fmt(quat)}">'
                f'<freejoint name="{name}_joint"/>{geoms}</body>')


# -- the scene ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scene:
    """Room, table, the target object, extra objects, chairs and clutter (all in ``map``)."""

    room: Room = field(default_factory=Room)
    table: Table = field(default_factory=Table)
    target: GraspObject = field(default_factory=GraspObject)
    objects: tuple[GraspObject, ...] = ()
    chairs: tuple[Chair, ...] = ()
    clutter: tuple[Clutter, ...] = ()
    vessels: tuple[Vessel, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "vessels", tuple(self.vessels))
        object.__setattr__(self, "chairs", tuple(self.chairs))
        object.__setattr__(self, "clutter", tuple(self.clutter))
        names = [o.name for o in self.all_objects]
        if len(set(names)) != len(names):
            raise InvalidParameterError(f"object names must be unique, got {names}")

    @property
    def all_objects(self) -> tuple[GraspObject, ...]:
        """The target followed by the extra objects."""
        return (self.target, *self.objects)

    def static_parts(self) -> tuple[Part, ...]:
        """Every static primitive (walls, table, chairs), map frame."""
        parts = [*self.room.parts(), *self.table.parts()]
        for i, chair in enumerate(self.chairs):
            parts.extend(chair.parts(i))
        return tuple(parts)

    def without_chairs(self) -> Scene:
        """The same scene with no chairs (e.g. the map a robot was given before chairs moved in)."""
        return replace(self, chairs=())


def cell_position(cx: int, cy: int, table: Table | None = None) -> np.ndarray:
    """Map-frame point (3,) at the centre of the paper's grid cell (cx, cy) on the table top.

    ``cx`` in 0..2 runs across the table (x), from the long edge x = x_min; ``cy`` in 0..3 runs
    along it (y), row 0 at the short edge y = y_min (-0.9 m for the default table). z is the table
    top surface (an object's centre is at z + h/2).
    """
    table = table or Table()
    for name, value, hi in (("cx", cx, 2), ("cy", cy, 3)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value <= hi:
            raise InvalidParameterError(f"cell {name} must be an integer in 0..{hi}, got {value!r}")
    if table.yaw == 0.0:
        x_min, _, y_min, _ = table.bounds
        return np.array([x_min + 0.2 + 0.2 * int(cx), y_min + 0.1 + 0.2 * int(cy), table.height])
    local = np.array([-table.width / 2 + 0.2 + 0.2 * int(cx), -table.length / 2 + 0.1 + 0.2 * int(cy)])
    return np.array([*table.to_map(local), table.height])


def baseline_goal(table: Table | None = None, *, arm_direction: float = 0.0,
                  arm_offset: float = BASELINE_OFFSET[0], standoff: float = BASELINE_OFFSET[1]) -> Pose2D:
    """The paper's baseline goal for ``table``: beyond its short edge at local y = -length/2,
    ``standoff`` away, the arm reaching along the table with its plane through the grid's middle
    column (for the HSR-like robot on the paper's table: :data:`BASELINE_GOAL`). For another
    robot, ``arm_direction`` (rad, base frame) and ``arm_offset`` (m, the plane left of it) are
    its arm's (Stretch: the arm to the right, so the base stands side-on)."""
    table = table or Table()
    default = (arm_direction, arm_offset, standoff) == (0.0, BASELINE_OFFSET[0], BASELINE_OFFSET[1])
    if default and table.yaw == 0.0 and table.length == Table().length and table.centre == (0.0, 0.0):
        return BASELINE_GOAL
    if default:
        x, y = table.to_map(np.array([BASELINE_OFFSET[0], -table.length / 2 - BASELINE_OFFSET[1]]))
        yaw = table.yaw + math.pi / 2.0
        return Pose2D(float(x), float(y), math.atan2(math.sin(yaw), math.cos(yaw)))
    # the arm reaches along local +y; its plane, arm_offset to the left (local -x), on local x = 0
    x, y = table.to_map(np.array([arm_offset, -table.length / 2 - standoff]))
    yaw = table.yaw + math.pi / 2.0 - arm_direction
    return Pose2D(float(x), float(y), math.atan2(math.sin(yaw), math.cos(yaw)))


def chair_slots(table: Table) -> dict[str, tuple[float, float, float]]:
    """:data:`CHAIR_SLOTS` for any table: the same places relative to its sides, in ``map``
    (x, y, yaw the seated person faces)."""
    if table == Table():
        return dict(CHAIR_SLOTS)
    hw, hl = table.width / 2 + 0.22, table.length / 2
    local = {"west_south": (-hw, -hl / 2, 0.0), "west_north": (-hw, hl / 2, 0.0),
             "east_south": (hw, -hl / 2, math.pi), "east_north": (hw, hl / 2, math.pi),
             "north": (0.0, hl + 0.22, -math.pi / 2.0)}
    out = {}
    for name, (x, y, yaw) in local.items():
        mx, my = table.to_map(np.array([x, y]))
        out[name] = (float(mx), float(my), yaw + table.yaw)
    return out


def _chairs_from(spec: int | Sequence[Chair | str], rng: np.random.Generator,
                 table: Table | None = None) -> tuple[Chair, ...]:
    slots = chair_slots(table or Table())
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        if not 0 <= spec <= len(slots):
            raise InvalidParameterError(f"chairs must be 0..{len(slots)}, got {spec}")
        names = sorted(slots)
        spec = [names[i] for i in sorted(rng.choice(len(names), size=int(spec), replace=False))]
    chairs = []
    for item in spec:
        if isinstance(item, Chair):
            chairs.append(item)
        elif item in slots:
            x, y, yaw = slots[item]
            chairs.append(Chair((x, y), yaw))
        else:
            raise InvalidParameterError(
                f"chair {item!r} is neither a Chair nor a slot ({', '.join(CHAIR_SLOTS)})")
    return tuple(chairs)


def _clutter_from(spec: int | Sequence[Clutter], table: Table, keep_away: np.ndarray,
                  rng: np.random.Generator) -> tuple[Clutter, ...]:
    """Seeded clutter: ``spec`` items at least 0.15 m from ``keep_away`` (2,) and from each other."""
    if not (isinstance(spec, (int, np.integer)) and not isinstance(spec, bool)):
        items = tuple(spec)
        if not all(isinstance(c, Clutter) for c in items):
            raise InvalidParameterError("clutter must be a count or a sequence of Clutter")
        return items
    if not 0 <= spec <= MAX_CLUTTER:
        raise InvalidParameterError(f"clutter count must be 0..{MAX_CLUTTER}, got {spec}")
    margin = 0.08
    if table.yaw == 0.0:
        x_min, x_max, y_min, y_max = table.bounds
        candidates = rng.uniform([x_min + margin, y_min + margin], [x_max - margin, y_max - margin],
                                 size=(400, 2))
    else:
        hw, hl = table.width / 2 - margin, table.length / 2 - margin
        candidates = table.to_map(rng.uniform([-hw, -hl], [hw, hl], size=(400, 2)))
    chosen: list[np.ndarray] = [np.asarray(keep_away, dtype=float)]
    for xy in candidates:  # a loop over <= 400 candidate placements, not over points
        if len(chosen) > spec:
            break
        if np.min(np.linalg.norm(np.asarray(chosen) - xy, axis=1)) >= 0.15:
            chosen.append(xy)
    if len(chosen) <= spec:
        raise InvalidParameterError(f"could not place {spec} clutter items on the table")
    items = []
    palette = [(0.25, 0.65, 0.30, 1.0), (0.90, 0.75, 0.20, 1.0), (0.55, 0.30, 0.70, 1.0)]
    for i, xy in enumerate(chosen[1:]):
        kind = CLUTTER_KINDS[int(rng.integers(2))]
        w = float(rng.uniform(0.05, 0.08))
        h = float(rng.uniform(0.06, 0.14))
        size = (w, w if kind == "cylinder" else float(rng.uniform(0.05, 0.08)), h)
        items.append(Clutter(kind, size, (float(xy[0]), float(xy[1]), table.height + h / 2.0),
                             rgba=palette[i % len(palette)], yaw=float(rng.uniform(-math.pi, math.pi))))
    return tuple(items)


def with_vessels(scene: Scene, count: int, seed: int) -> Scene:
    """``scene`` with ``count`` handled vessels added (mugs and jugs in turn, from a generator of
    their own seeded by ``seed``, so the scene's other things are those of the same seed without
    them): each body's axis at least its radius and its handle's reach plus 0.1 m from every
    other movable thing's centre and 0.1 m inside the table's edges, its handle pointing anywhere."""
    if not (isinstance(count, (int, np.integer)) and not isinstance(count, bool)) or not 0 <= count <= 4:
        raise InvalidParameterError(f"vessel count must be 0..4, got {count!r}")
    if count == 0:
        return scene
    rng = np.random.default_rng([seed, 27])
    table = scene.table
    taken = [np.asarray(o.position[:2], dtype=float) for o in scene.all_objects]
    taken += [np.asarray(c.position[:2], dtype=float) for c in scene.clutter]
    hw, hl = table.width / 2 - 0.1, table.length / 2 - 0.1
    vessels: list[Vessel] = []
    for local in rng.uniform([-hw, -hl], [hw, hl], size=(400, 2)):  # <= 400 candidate places
        if len(vessels) == count:
            break
        xy = table.to_map(local[None, :])[0]
        kind = VESSEL_KINDS[len(vessels) % len(VESSEL_KINDS)]
        clear = VESSEL_DEFAULTS[kind]["diameter"] / 2 + VESSEL_DEFAULTS[kind]["reach"] + 0.1
        if taken and np.min(np.linalg.norm(np.asarray(taken) - xy, axis=1)) < clear:
            continue
        vessels.append(Vessel(kind, (float(xy[0]), float(xy[1]), table.height),
                              float(rng.uniform(-math.pi, math.pi))))
        taken.append(xy)
    if len(vessels) < count:
        raise InvalidParameterError(f"could not place {count} vessels on the table")
    return replace(scene, vessels=tuple(vessels))


def default_scene(
    cell: tuple[int, int] = (1, 0),
    object_kind: str = "box",
    chairs: int | Sequence[Chair | str] = (),
    clutter: int | Sequence[Clutter] = (),
    seed: int = 0,
    jitter: float = 0.0,
) -> Scene:
    """The paper's setup: the target of ``object_kind`` standing on ``cell`` of the default table.

    ``chairs``: a count (seeded choice of :data:`CHAIR_SLOTS`), slot names, or :class:`Chair`s.
    ``clutter``: a count (seeded items on the table, >= 0.15 m from the target) or :class:`Clutter`s.
    ``jitter``: half-width (m) of a seeded uniform offset of the target within its cell.
    Same arguments -> same scene.
    """
    if len(cell) != 2:
        raise InvalidParameterError(f"cell must be (cx, cy), got {cell!r}")
    if not (math.isfinite(jitter) and 0.0 <= jitter <= MAX_JITTER):
        raise InvalidParameterError(f"jitter must be in 0..{MAX_JITTER} m, got {jitter!r}")
    table = Table()
    rng = np.random.default_rng(seed)
    centre = cell_position(cell[0], cell[1], table)
    centre[:2] += rng.uniform(-jitter, jitter, size=2) if jitter > 0 else 0.0
    target = GraspObject.of_kind(object_kind, centre)
    return Scene(
        table=table,
        target=target,
        chairs=_chairs_from(chairs, rng, table),
        clutter=_clutter_from(clutter, table, centre[:2], rng),
    )


def random_scene(seed: int, *, max_clutter: int = 4, max_chairs: int = 3) -> Scene:
    """A seeded scene beyond the paper's one table, for testing generality: the room's size, the
    table's size, height, yaw and place in the room, the target's kind and place anywhere on the
    top (6 cm from its edges), 0..``max_clutter`` clutter items and 0..``max_chairs`` chairs are
    all drawn from ``seed``. The table keeps at least 1.2 m of floor on every side, so a robot
    can get round it. Same seed -> same scene.
    """
    rng = np.random.default_rng([int(seed), 0x5CE7E])
    room = Room(half_x=float(rng.uniform(2.5, 3.5)), half_y=float(rng.uniform(3.0, 4.0)))
    width, length = float(rng.uniform(0.6, 1.0)), float(rng.uniform(1.0, 2.0))
    height = float(rng.uniform(0.70, 0.78))
    yaw = float(rng.uniform(-math.pi, math.pi))
    for _ in range(200):  # rejection sampling of the table's place: a loop over tries, not points
        centre = rng.uniform([-room.half_x, -room.half_y], [room.half_x, room.half_y])
        table = Table(height=height, width=width, length=length, centre=tuple(centre), yaw=yaw)
        c = table.corners()
        if np.all(np.abs(c[:, 0]) <= room.half_x - 1.2) and np.all(np.abs(c[:, 1]) <= room.half_y - 1.2):
            break
    else:  # pragma: no cover - the room is always large enough for some place
        raise InvalidParameterError(f"random_scene({seed}): no place for the table")
    kind = OBJECT_KINDS[int(rng.integers(len(OBJECT_KINDS)))]
    local = rng.uniform([-width / 2 + 0.06, -length / 2 + 0.06], [width / 2 - 0.06, length / 2 - 0.06])
    position = np.array([*table.to_map(local), height])
    target = GraspObject.of_kind(kind, position)
    return Scene(room=room, table=table, target=target,
                 chairs=_chairs_from(int(rng.integers(0, max_chairs + 1)), rng, table),
                 clutter=_clutter_from(int(rng.integers(0, max_clutter + 1)), table, position[:2], rng))


# -- MJCF ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SceneMJCF:
    """MJCF fragments (strings) of a scene: children of ``<asset>``, ``<visual>``, ``<worldbody>``."""

    assets: str
    visual: str
    worldbody: str


def look_at_xyaxes(eye: Sequence[float], target: Sequence[float]) -> np.ndarray:
    """MuJoCo camera ``xyaxes`` (6,) for a camera at ``eye`` looking at ``target`` (map frame, z up)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    forward = target - eye
    forward /= np.linalg.norm(forward)
    x = np.cross(forward, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, forward)
    return np.concatenate([x, y])


OVERVIEW_EYE = (2.3, -2.8, 2.4)
OVERVIEW_TARGET = (0.0, -0.2, 0.4)


def scene_mjcf(scene: Scene) -> SceneMJCF:
    """MJCF fragments for the world: checker floor, walls, table, chairs, objects, clutter,
    shadowless lights, a fixed ``overview`` camera (for rendering the end state) and the virtual
    operator's body, parked out of sight (:mod:`base_placement.sim.operator_body`)."""
    from base_placement.sim.operator_body import body_mjcf

    ox, oy = scene.room.outer_half
    assets = (
        '<texture name="sky" type="skybox" builtin="gradient" rgb1="0.92 0.93 0.96" '
        'rgb2="0.70 0.72 0.78" width="64" height="64"/>'
        '<texture name="floor_tex" type="2d" builtin="checker" rgb1="0.78 0.78 0.74" '
        'rgb2="0.60 0.60 0.57" width="512" height="512"/>'
        '<material name="floor_mat" texture="floor_tex" texrepeat="10 12" texuniform="false" '
        'reflectance="0"/>'
        f'<material name="table_wood" rgba="{_fmt(scene.table.top_rgba)}" specular="0.2" shininess="0.2"/>'
    )
    visual = ('<headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.1 0.1 0.1"/>'
              '<global offwidth="1280" offheight="960"/><quality shadowsize="0"/>')
    lights = ('<light name="ceiling" pos="0 0 3.0" dir="0 0 -1" directional="true" castshadow="false" '
              'diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>'
              '<light name="fill" pos="1.5 -2 2.5" dir="-0.4 0.6 -0.7" castshadow="false" '
              'diffuse="0.25 0.25 0.25" specular="0 0 0"/>')
    floor = f'<geom name="floor" type="plane" size="{_fmt((ox, oy, 0.05))}" material="floor_mat"/>'
    shift = np.array([*scene.table.centre, 0.0])
    eye, target = np.asarray(OVERVIEW_EYE) + shift, np.asarray(OVERVIEW_TARGET) + shift
    camera = (f'<camera name="overview" pos="{_fmt(eye)}" '
              f'xyaxes="{_fmt(look_at_xyaxes(eye, target))}" fovy="55"/>')
    walls = "".join(p.mjcf_geom() for p in scene.room.parts())
    table = '<body name="table">' + "".join(p.mjcf_geom() for p in scene.table.parts()) + "</body>"
    chairs = "".join(
        f'<body name="chair_{i}">' + "".join(p.mjcf_geom() for p in c.parts(i)) + "</body>"
        for i, c in enumerate(scene.chairs)
    )
    objects = "".join(o.mjcf() for o in scene.all_objects)
    clutter = "".join(c.mjcf(i) for i, c in enumerate(scene.clutter))
    vessels = "".join(v.mjcf(i) for i, v in enumerate(scene.vessels))
    return SceneMJCF(assets, visual, lights + floor + camera + walls + table + chairs + objects + clutter
                     + vessels + body_mjcf())


# -- start pose ---------------------------------------------------------------------------------
def _table_in_view(eye: np.ndarray, table: Table, fovy_deg: float, width: int, height: int,
                   margin: float) -> np.ndarray:
    """For cameras at ``eye`` (N, 3) aimed at the table-top centre: do the four top corners and
    points 0.15 m above them project inside the image, ``margin`` (fraction) from its border?"""
    z = table.height
    pts = np.array([[x, y, zz] for x, y in table.corners() for zz in (z, z + 0.15)])
    centre = np.array([*table.centre, z])
    fwd = centre - eye
    fwd /= np.linalg.norm(fwd, axis=1, keepdims=True)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    down = np.cross(fwd, right)
    rel = pts[None, :, :] - eye[:, None, :]  # (N, 8, 3)
    depth = np.einsum("nkj,nj->nk", rel, fwd)
    f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
    u = np.einsum("nkj,nj->nk", rel, right) / depth * f
    v = np.einsum("nkj,nj->nk", rel, down) / depth * f
    ok = (depth > 0.3) & (np.abs(u) <= (0.5 - margin) * width) & (np.abs(v) <= (0.5 - margin) * height)
    return ok.all(axis=1)


def start_pose(seed: int = 0, scene: Scene | None = None, *, distance: tuple[float, float] = (1.8, 2.4),
               camera_height: float = 1.05, fovy_deg: float = 45.0, width: int = 640,
               height: int = 480, clearance: float = 0.4) -> Pose2D:
    """A seeded start pose ``distance`` metres from the table centre, off the short edge y = y_min
    (bearing -90 deg +- 30 deg in the table's frame) or a long side (0 or 180 deg +- 30 deg), facing the table centre
    (+- 0.1 rad seeded), at least ``clearance`` m from walls and chairs, with no chair back below a line
    of sight to the table's corners, and chosen so that a head
    camera at ``camera_height`` aimed at the table-top centre sees the whole table top (all
    corners, and 0.15 m above them, at least 4 % inside the image). Same seed -> same pose.
    """
    scene = scene or Scene()
    rng = np.random.default_rng(seed)
    n = 512
    side = scene.table.yaw + rng.choice(np.array([-math.pi / 2, 0.0, math.pi]), size=n, p=[0.5, 0.25, 0.25])
    theta = side + rng.uniform(-math.pi / 6, math.pi / 6, size=n)
    r = rng.uniform(distance[0], distance[1], size=n)
    noise = rng.uniform(-0.1, 0.1, size=n)
    cx, cy = scene.table.centre
    xy = np.stack([cx + r * np.cos(theta), cy + r * np.sin(theta)], axis=1)
    room = scene.room
    ok = (np.abs(xy[:, 0]) <= room.half_x - clearance) & (np.abs(xy[:, 1]) <= room.half_y - clearance)
    sight = np.vstack([scene.table.corners(), [[cx, cy]]])  # (5, 2) lines of sight
    for chair in scene.chairs:
        ok &= np.linalg.norm(xy - np.asarray(chair.position), axis=1) >= clearance + 0.3
        # Only a chair's back rises into the view; it occludes when a line of sight (from the
        # camera down to the table top) passes over it lower than its top edge.
        back = np.asarray(chair.parts(0)[1].centre[:2])
        back_top = chair.seat_height + chair.back_height
        seg = sight[None, :, :] - xy[:, None, :]  # (n, 5, 2)
        t = np.clip(np.einsum("nkj,nkj->nk", back - xy[:, None, :], seg) / np.einsum("nkj,nkj->nk", seg, seg), 0, 1)
        closest = xy[:, None, :] + t[..., None] * seg
        ray_z = camera_height + t * (scene.table.height - camera_height)
        hidden = (np.linalg.norm(closest - back, axis=2) < chair.seat_size / 2 + 0.05) & (ray_z < back_top + 0.02)
        ok &= ~hidden.any(axis=1)
    eye = np.column_stack([xy, np.full(n, camera_height)])
    ok &= _table_in_view(eye, scene.table, fovy_deg, width, height, margin=0.04)
    idx = np.nonzero(ok)[0]
    if len(idx) == 0:
        raise InvalidParameterError("no start pose sees the whole table from the given distance range")
    i = int(idx[0])
    yaw = math.atan2(cy - xy[i, 1], cx - xy[i, 0]) + noise[i]
    return Pose2D(float(xy[i, 0]), float(xy[i, 1]), math.atan2(math.sin(yaw), math.cos(yaw)))
