"""Robot footprints in Nav2's conventions: a circle or a polygon in ``base_link``, with padding.

A :class:`Footprint` is the base's outline in ``base_link`` (x forward, y left, metres): either a
``radius`` (a circle about the origin) or a ``polygon`` (vertices in the order given, >= 3, simple,
non-zero area), and a ``padding`` (Nav2's ``footprint_padding``, metres). Nav2's rules, followed
here (``nav2_costmap_2d``, ``footprint.cpp`` and ``costmap_2d_ros.cpp``):

* padding moves each vertex away from the axes: ``x += sign0(x) * padding``, likewise y
  (``padFootprint``; ``sign0(0) = 0``, so a vertex on an axis moves along the other axis only);
  a circle's padded radius is ``radius + padding``;
* the inscribed radius is the least distance from the origin to the polygon's edges (as segments),
  the circumscribed radius the greatest distance to its vertices (``calculateMinAndMaxDistances``),
  both of the padded polygon unless asked otherwise;
* a ``footprint`` parameter other than ``""`` or ``"[]"`` wins over ``robot_radius``, and its
  string form is an array of ``[x, y]`` arrays (``makeFootprintFromString``).

The footprint at a pose ``(x, y, yaw)`` in the ``map`` frame is *free* (:func:`polygons_free`) when
it lies wholly inside the map and no blocked cell's centre lies inside it or on its boundary (within
:data:`ON_EDGE` metres): the disc rule of :meth:`OccupancyGrid.discs_free
<base_placement.core.grid.OccupancyGrid.discs_free>`, which a circle footprint uses unchanged.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import yaml

from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.core.validate import describe, positive, real

if TYPE_CHECKING:
    from base_placement.core.grid import OccupancyGrid

#: A point this close (metres) to a polygon's edge counts as on it, hence inside.
ON_EDGE = 1e-9

#: Polygons with less area than this (square metres) are degenerate.
_MIN_AREA = 1e-12

#: Pose-cell (or pose-point) pairs looked up at once (bounds memory, as the grid's ``_CHUNK``).
_CHUNK = 1 << 18

#: Poses whose point pairs :func:`points_in_footprints` gathers at once (bounds its memory).
_POSE_CHUNK = 1 << 12

#: Side (m) of the cells :func:`points_in_footprints` bins a cloud into for a polygon.
COUNT_CELL = 0.02

#: A number as C++'s ``operator>>`` for float reads it (what Nav2's parser accepts), e.g. ``1e3``,
#: which YAML 1.1 reads as text.
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


class FootprintError(InvalidParameterError):
    """A robot footprint (radius, polygon, padding or Nav2 parameter) is malformed."""


@dataclass(frozen=True)
class Footprint:
    """A robot base outline in ``base_link`` (x forward, y left, metres).

    Attributes:
        radius: radius of a circle about the origin, metres (``None`` for a polygon).
        polygon: vertices ``((x, y), ...)`` in the order given, metres (``None`` for a circle).
        padding: Nav2's ``footprint_padding``, metres, >= 0 (see :meth:`padded_polygon`).
    """

    radius: float | None = None
    polygon: tuple[tuple[float, float], ...] | None = None
    padding: float = 0.0

    def __post_init__(self) -> None:
        padding = _checked(real, self.padding, "footprint padding", minimum=0.0)
        object.__setattr__(self, "padding", padding)
        if (self.radius is None) == (self.polygon is None):
            raise FootprintError("a footprint needs exactly one of radius or polygon")
        if self.radius is not None:
            object.__setattr__(self, "radius", _checked(positive, self.radius, "footprint radius"))
            return
        vertices = _vertices(self.polygon)
        _check_simple(np.asarray(vertices), "footprint polygon")
        object.__setattr__(self, "polygon", vertices)
        if padding > 0:
            _check_simple(self.padded_polygon(), f"footprint polygon padded by {padding:g} m")

    # -- construction -----------------------------------------------------------------------
    @classmethod
    def from_nav2(cls, robot_radius: float | None = None,
                  footprint: str | Sequence | np.ndarray | None = None,
                  footprint_padding: float = 0.01) -> Footprint:
        """The footprint Nav2's costmap would use for these parameters.

        ``footprint`` (Nav2's string ``"[[x, y], [x, y], ...]"`` or a sequence of ``(x, y)``
        pairs) wins over ``robot_radius`` unless it is empty, ``""`` or ``"[]"``. Where Nav2 logs
        an invalid footprint and falls back to the radius, this raises :class:`FootprintError`.
        """
        points = _nav2_points(footprint)
        if points is None:
            if robot_radius is None:
                raise FootprintError("footprint is empty: give robot_radius or a polygon")
            return cls(radius=robot_radius, padding=footprint_padding)
        return cls(polygon=points, padding=footprint_padding)

    def unpadded(self) -> Footprint:
        """The same outline with no padding."""
        return dataclasses.replace(self, padding=0.0)

    # -- geometry ---------------------------------------------------------------------------
    @property
    def is_circle(self) -> bool:
        """True for a circle footprint (``radius``), False for a polygon."""
        return self.radius is not None

    @property
    def padded_radius(self) -> float:
        """A circle footprint's radius plus its padding, metres."""
        if not self.is_circle:
            raise FootprintError("a polygon footprint has no radius (use circumscribed_radius)")
        return self.radius + self.padding

    def padded_polygon(self) -> np.ndarray:
        """Vertices (K, 2) in ``base_link`` padded as Nav2's ``padFootprint`` does, metres."""
        if self.is_circle:
            raise FootprintError("a circle footprint has no polygon (use padded_radius)")
        vertices = np.array(self.polygon, dtype=float)
        return vertices + np.sign(vertices) * self.padding

    def _outline(self, padded: bool) -> np.ndarray:
        return self.padded_polygon() if padded else np.array(self.polygon, dtype=float)

    def inscribed_radius(self, padded: bool = True) -> float:
        """Least distance (metres) from the origin to the polygon's edges; a circle's radius."""
        if self.is_circle:
            return self.padded_radius if padded else self.radius
        a = self._outline(padded)
        return float(_segment_distance(np.zeros(2), a, np.roll(a, -1, axis=0)).min())

    def circumscribed_radius(self, padded: bool = True) -> float:
        """Greatest distance (metres) from the origin to the polygon's vertices; a circle's radius.
        """
        if self.is_circle:
            return self.padded_radius if padded else self.radius
        return float(np.hypot(*self._outline(padded).T).max())

    def turned(self, xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Map-frame vertices (N, K, 2) of the padded polygon at ``xy`` (N, 2) m, ``yaw`` (N,)."""
        xy, yaw = _poses(xy, yaw)
        return _turn(self.padded_polygon(), xy, yaw)

    def as_dict(self) -> dict:
        """JSON-ready description; the radii are those of the padded outline."""
        shape = ({"radius": self.radius} if self.is_circle
                 else {"polygon": [[x, y] for x, y in self.polygon]})
        return {**shape, "padding": self.padding, "inscribed_radius": self.inscribed_radius(),
                "circumscribed_radius": self.circumscribed_radius()}


# -- queries ---------------------------------------------------------------------------------
def polygons_free(grid: OccupancyGrid, xy: np.ndarray, yaw: np.ndarray, footprint: Footprint,
                  unknown_is_free: bool = False) -> np.ndarray:
    """For each pose (``xy`` (N, 2) metres in ``map``, ``yaw`` (N,) radians), is the padded
    footprint there free? Shape (N,), bool.

    Free means wholly inside the mapped area and no blocked cell's centre inside the polygon or
    on its boundary. A circle is exactly :meth:`OccupancyGrid.discs_free` of the padded radius. For
    a polygon, as Nav2 does, poses whose circumscribed disc is free are free; poses whose inscribed
    disc (inside the polygon when the origin is) is not free are not; only the rest are tested
    cell by cell over the polygon's bounding box.
    """
    xy, yaw = _poses(xy, yaw)
    if footprint.is_circle:
        return grid.discs_free(xy, footprint.padded_radius, unknown_is_free)
    polygon = footprint.padded_polygon()
    vertices = _turn(polygon, xy, yaw)
    uv = grid.to_grid_frame(vertices)  # the map's own frame (a turned map's too)
    inside = ((uv[..., 0] >= 0.0) & (uv[..., 0] <= grid.width * grid.resolution)
              & (uv[..., 1] >= 0.0) & (uv[..., 1] <= grid.height * grid.resolution)).all(axis=1)
    free = np.zeros(len(xy), dtype=bool)
    todo = np.flatnonzero(inside)
    if len(todo) == 0:
        return free
    sure = grid.discs_free(xy[todo], footprint.circumscribed_radius() + ON_EDGE, unknown_is_free)
    free[todo[sure]] = True
    todo = todo[~sure]
    if len(todo) and _in_polygon(np.zeros(1), np.zeros(1), polygon)[0]:
        todo = todo[grid.discs_free(xy[todo], footprint.inscribed_radius(), unknown_is_free)]
    if len(todo):
        free[todo] = ~_polygon_hits(grid, xy[todo], yaw[todo], polygon, vertices[todo],
                                    unknown_is_free)
    return free


def points_in_footprints(points_xy: np.ndarray, xy: np.ndarray, yaw: np.ndarray,
                         footprint: Footprint, padded: bool = False) -> np.ndarray:
    """How many points (M, 2) lie inside (or on) the footprint at each pose? Shape (N,), int64.

    ``points_xy`` and the poses (``xy`` (N, 2), ``yaw`` (N,)) are in one frame (``map``), metres
    and radians; the outline is unpadded unless ``padded``. For a polygon the points are binned
    into :data:`COUNT_CELL` cells and only those of the cells across the turned outline are
    tested one by one (:func:`~base_placement.core.polygon_counts.polygon_counts`); for a circle
    only the pairs within it (a KD-tree query) are.
    """
    from scipy.spatial import cKDTree  # imported on first use, as the grid does

    xy, yaw = _poses(xy, yaw)
    points = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    points = points[np.isfinite(points).all(axis=1)]  # a NaN point lies in no footprint
    counts = np.zeros(len(xy), dtype=np.int64)
    valid = np.flatnonzero(np.isfinite(xy).all(axis=1) & np.isfinite(yaw))
    if len(points) == 0 or len(valid) == 0:
        return counts
    reach = footprint.circumscribed_radius(padded)
    outline = None if footprint.is_circle else footprint._outline(padded)
    if outline is not None:
        from base_placement.core.polygon_counts import polygon_counts

        counts[valid] = polygon_counts(points, xy[valid], yaw[valid], outline, COUNT_CELL, _in_polygon)
        return counts
    # neighbours are searched about the outline's bounding-box centre (for a base whose origin
    # is off its middle, as Stretch's is, a disc half the area of the one about the origin)
    centre = np.zeros(2) if outline is None else (outline.min(axis=0) + outline.max(axis=0)) / 2.0
    search = reach if outline is None else float(np.hypot(*(outline - centre).T).max())
    tree = cKDTree(points)
    px, py = points[:, 0].copy(), points[:, 1].copy()
    c, s = np.cos(yaw), np.sin(yaw)
    middle = xy + np.column_stack([c * centre[0] - s * centre[1], s * centre[0] + c * centre[1]])
    for start in range(0, len(valid), _POSE_CHUNK):
        chunk = valid[start:start + _POSE_CHUNK]
        pairs = cKDTree(middle[chunk]).sparse_distance_matrix(tree, search + ON_EDGE,
                                                              output_type="ndarray")
        pose, point = chunk[pairs["i"].astype(np.int64)], pairs["j"].astype(np.int64)
        dx, dy = px[point] - xy[pose, 0], py[point] - xy[pose, 1]
        if outline is None:
            hit = np.sqrt(dx * dx + dy * dy) <= reach
        else:
            cp, sp = c[pose], s[pose]
            hit = _in_polygon(cp * dx + sp * dy, cp * dy - sp * dx, outline)
        counts += np.bincount(pose[hit], minlength=len(xy))
    return counts


# -- helpers ---------------------------------------------------------------------------------
def _polygon_hits(grid: OccupancyGrid, xy: np.ndarray, yaw: np.ndarray, polygon: np.ndarray,
                  vertices: np.ndarray, unknown_is_free: bool) -> np.ndarray:
    """For each pose inside the map, does a blocked cell centre lie in (or on) the polygon?"""
    blocked = grid.blocked(unknown_is_free)
    cells = grid.world_to_cell(vertices)  # (N, K, 2): the polygon's cells span their box
    low = cells.min(axis=1)
    size = (cells.max(axis=1) - low).max(axis=0) + 1
    d_row, d_col = (a.ravel() for a in np.meshgrid(np.arange(size[0]), np.arange(size[1]),
                                                   indexing="ij"))
    hit = np.zeros(len(xy), dtype=bool)
    step = max(1, _CHUNK // len(d_row))
    for s in range(0, len(xy), step):
        rows = low[s:s + step, 0:1] + d_row
        cols = low[s:s + step, 1:2] + d_col
        ok = (rows >= 0) & (rows < grid.height) & (cols >= 0) & (cols < grid.width)
        rows, cols = np.where(ok, rows, 0), np.where(ok, cols, 0)
        pose, cell = np.nonzero(ok & blocked[rows, cols])
        centres = grid.cell_to_world(np.stack([rows[pose, cell], cols[pose, cell]], axis=-1))
        pose = pose + s
        lx, ly = _to_base(centres, xy[pose], yaw[pose])
        hit[pose[_in_polygon(lx, ly, polygon)]] = True
    return hit


def _in_polygon(px: np.ndarray, py: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd test: is each point (px, py) inside the polygon (K, 2) or within ON_EDGE of it?

    Only the points in the polygon's bounding box (grown by ON_EDGE) can be either, so only they
    are tested, and the distance to the edges only of those the even-odd rule leaves outside."""
    px, py = np.asarray(px, dtype=float), np.asarray(py, dtype=float)
    lo, hi = polygon.min(axis=0) - ON_EDGE, polygon.max(axis=0) + ON_EDGE
    idx = np.flatnonzero((px >= lo[0]) & (px <= hi[0]) & (py >= lo[1]) & (py <= hi[1]))
    x, y = px.ravel()[idx], py.ravel()[idx]
    edges = list(zip(polygon, np.roll(polygon, -1, axis=0)))
    inside = np.zeros(len(idx), dtype=bool)
    for (ax, ay), (bx, by) in edges:
        straddles = (ay > y) != (by > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = ax + (y - ay) * (bx - ax) / (by - ay)
        inside ^= straddles & (x < x_cross)
    rest = np.flatnonzero(~inside)
    x, y = x[rest], y[rest]
    on_edge = np.zeros(len(rest), dtype=bool)
    for (ax, ay), (bx, by) in edges:
        ex, ey = bx - ax, by - ay
        t = np.clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        dx, dy = x - (ax + t * ex), y - (ay + t * ey)
        on_edge |= dx * dx + dy * dy <= ON_EDGE * ON_EDGE
    out = np.zeros(px.size, dtype=bool)
    out[idx[inside]] = True
    out[idx[rest[on_edge]]] = True
    return out.reshape(px.shape)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from point ``p`` (2,) to each segment ``a[i]``-``b[i]`` ((K, 2) each)."""
    e = b - a
    t = np.clip(((p - a) * e).sum(axis=1) / (e * e).sum(axis=1), 0.0, 1.0)
    return np.hypot(*(a + t[:, None] * e - p).T)


def _turn(polygon: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """``base_link`` vertices (K, 2) at poses (N, 2), (N,) -> map-frame vertices (N, K, 2)."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    x = xy[:, 0:1] + c * polygon[:, 0] - s * polygon[:, 1]
    y = xy[:, 1:2] + s * polygon[:, 0] + c * polygon[:, 1]
    return np.stack([x, y], axis=-1)


def _to_base(points: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Map-frame points (P, 2) into the ``base_link`` of their poses (P, 2), (P,): (x, y) arrays."""
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = points[:, 0] - xy[:, 0], points[:, 1] - xy[:, 1]
    return c * dx + s * dy, c * dy - s * dx


def _poses(xy: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses as float arrays (N, 2) and (N,); a scalar yaw applies to every pose."""
    xy = np.asarray(xy, dtype=float)
    if xy.ndim == 1 and xy.shape == (2,):
        xy = xy[None, :]
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise InvalidInputError(f"pose positions must have shape (N, 2), got {xy.shape}")
    yaw = np.asarray(yaw, dtype=float)
    if yaw.ndim == 0:
        yaw = np.full(len(xy), float(yaw))
    if yaw.shape != (len(xy),):
        raise InvalidInputError(f"pose yaws must have shape ({len(xy)},), got {yaw.shape}")
    return xy, yaw


def _checked(check, value, name: str, **bounds) -> float:
    """``check(value, name, **bounds)`` with its error raised as a :class:`FootprintError`."""
    try:
        return check(value, name, **bounds)
    except InvalidParameterError as error:
        raise FootprintError(str(error)) from None


def _vertices(polygon: object) -> tuple[tuple[float, float], ...]:
    """The polygon as a tuple of (x, y) float pairs; finite numbers, at least three vertices."""
    if isinstance(polygon, np.ndarray):
        polygon = polygon.tolist()
    if isinstance(polygon, (str, bytes)) or not isinstance(polygon, Sequence):
        raise FootprintError(f"footprint polygon must be a sequence of (x, y) pairs, "
                             f"got {describe(polygon)}")
    if len(polygon) < 3:
        raise FootprintError(f"footprint polygon needs at least three vertices, got {len(polygon)}")
    vertices = []
    for i, vertex in enumerate(polygon):
        if isinstance(vertex, (str, bytes)) or not isinstance(vertex, Sequence) or len(vertex) != 2:
            raise FootprintError(f"footprint vertex {i} must be an (x, y) pair, "
                                 f"got {describe(vertex)}")
        vertices.append(tuple(_checked(real, v, f"footprint vertex {i} {axis}")
                              for v, axis in zip(vertex, "xy")))
    return tuple(vertices)


def _check_simple(a: np.ndarray, name: str) -> None:
    """Raise unless the closed polygon (K, 2) is simple (no repeated vertex, no two edges that are
    not neighbours meeting, which also catches an edge doubling back) and has area."""
    b = np.roll(a, -1, axis=0)
    if (a == b).all(axis=1).any():
        i = int(np.flatnonzero((a == b).all(axis=1))[0])
        if i == len(a) - 1:
            raise FootprintError(f"{name} ends with its first vertex (do not close the ring)")
        raise FootprintError(f"{name} repeats vertex {i} as vertex {i + 1}")
    i, j = np.triu_indices(len(a), 2)
    keep = (j - i) != len(a) - 1  # edges 0 and K-1 share vertex 0
    i, j = i[keep], j[keep]
    if _segments_meet(a[i], b[i], a[j], b[j]).any():
        raise FootprintError(f"{name} intersects itself (vertices must trace its outline in order)")
    area = 0.5 * abs(float(_cross(a, b).sum()))
    if area < _MIN_AREA:
        raise FootprintError(f"{name} has zero area")


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _segments_meet(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Do segments p1-p2 and q1-q2 (each (M, 2)) share a point (touching counts)?"""
    d1, d2 = np.sign(_cross(p2 - p1, q1 - p1)), np.sign(_cross(p2 - p1, q2 - p1))
    d3, d4 = np.sign(_cross(q2 - q1, p1 - q1)), np.sign(_cross(q2 - q1, p2 - q1))
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)

    def on(a, b, c):  # c on segment a-b, given collinear
        return ((np.minimum(a, b) <= c) & (c <= np.maximum(a, b))).all(axis=-1)

    touch = (((d1 == 0) & on(p1, p2, q1)) | ((d2 == 0) & on(p1, p2, q2))
             | ((d3 == 0) & on(q1, q2, p1)) | ((d4 == 0) & on(q1, q2, p2)))
    return proper | touch


def _nav2_points(footprint: object) -> list | None:
    """Nav2's ``footprint`` parameter as a list of [x, y] lists, or None when it is empty."""
    if footprint is None:
        return None
    if isinstance(footprint, str):
        text = footprint.strip()
        if text in ("", "[]"):
            return None
        footprint = _parse(text)
    elif isinstance(footprint, np.ndarray):
        footprint = footprint.tolist()
    if isinstance(footprint, (str, bytes)) or not isinstance(footprint, Sequence):
        raise FootprintError(f"footprint must be an array of [x, y] points, "
                             f"got {describe(footprint)}")
    if len(footprint) == 0:
        return None
    for i, point in enumerate(footprint):
        if isinstance(point, (str, bytes)) or not isinstance(point, Sequence):
            raise FootprintError(f"footprint point {i} must be an array of two numbers [x, y], "
                                 f"got {describe(point)}")
    if len(footprint) < 3:
        raise FootprintError("You must specify at least three points for the robot footprint, "
                             f"got {len(footprint)}")
    for point in footprint:
        if len(point) != 2:
            raise FootprintError("Points in the footprint specification must be pairs of numbers. "
                                 f"Found a point with {len(point)} numbers.")
    return [[_number(v, f"footprint point {i}") for v in point]
            for i, point in enumerate(footprint)]


def _parse(text: str) -> object:
    """Nav2's footprint string read as JSON, or failing that as YAML (flow sequences)."""
    try:
        return json.loads(text)
    except ValueError:
        pass
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        raise FootprintError(f"footprint must be an array of [x, y] points such as "
                             f"[[0.5, 0.3], [0.5, -0.3], [-0.5, 0.0]], "
                             f"got {describe(text)}") from None


def _number(value: object, name: str) -> float:
    """A coordinate: a real number, or text C++ reads as a float (YAML leaves ``1e3`` as text)."""
    if isinstance(value, str) and _NUMBER.fullmatch(value.strip()):
        value = float(value)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise FootprintError(f"{name} must be two numbers [x, y], got {describe(value)}")
    if not math.isfinite(float(value)):
        raise FootprintError(f"{name} must be finite, got {describe(value)}")
    return float(value)
