"""A robot's reachability model as data: from where its base can grasp an object, and how well.

The model is a regular grid over four numbers that decide whether the pickup finds a clear grasp
(see :mod:`base_placement.robots.hsr.reach_model`, which computes it from the simulated robot's
kinematics and collision model with the pickup's own static check):

* ``surface_height``: the supporting surface's top above the floor (m);
* ``object_height``: the object's height (m), standing on that surface;
* ``gap``: horizontal distance (m) from the base centre to the surface's near edge, along the
  approach (the table top reaches at most this close to the robot);
* ``distance``: horizontal distance (m) from the base centre to the object's centre.

The bearing needs no axis: the base turns in place to put its arm plane through the object
(the arm's reach heading ``bearing - asin(arm_offset / distance)``, the base's yaw that less the
arm's ``direction`` in the base frame), after which the arm's geometry no longer depends
on the bearing; the only bearing rule is the pickup's turn limit ``max_turn`` (stored with the arm),
which a stand point posed at :meth:`ReachabilityMap.arm_plane_yaw` never needs.

Per cell and grasp kind (``top``, ``side``) the model holds a *signed margin* (m): for a feasible
cell the distance along the ``distance`` axis to the nearest infeasible cell, less half a step (so
the feasibility boundary lies midway between cells), for an infeasible one minus the distance to
the nearest feasible one, less half a step. A margin is positive exactly where the grasp is
feasible. Between cells it is interpolated linearly along the distance and conservatively
across the other axes (the smaller of the two bracketing heights' values, the smaller gap), so
the model never claims a reach that a neighbouring modelled case does not have; a height within
:data:`HEIGHT_TOLERANCE` (5 mm, about what perception measures it to) of a row is taken on that
row alone. It also holds
the approach pitch and arm branch of the grasp the pickup chose there, from which the arm's
kind builds its swept volume (:mod:`base_placement.core.arms`). The arm is one of the kinds
there: a planar lift-and-flex chain (the HSR's) or a lift with a telescoping arm (Stretch's).

Frames: the arm plane is vertical, ``arm_offset`` to the left of the arm's reach direction
(``direction`` rad in ``base_link``: 0 forward); plane coordinates are ``s`` along the reach
direction from the base origin and ``z`` up from the floor (metres); pitch ``beta`` is the
approach direction below horizontal (radians). Everything here is pure NumPy/SciPy.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from base_placement.core.arms import arm_arrays, arm_from_arrays
from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.core.params import DEFAULT_ROBOT
from base_placement.core.planar_arm import ArmGeometry
from base_placement.core.telescoping import TelescopingArm

KINDS = ("top", "side")
AXES = ("surface_height", "object_height", "gap", "distance")
#: A shipped robot's model: ``base_placement/robots/<name>/`` holds it under this name.
MODEL_FILE = "reach.npz"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class GraspChoice:
    """The grasp the model expects at a stand point: kind, pitch (rad) and arm branch
    (0: shoulder below the wrist, 1: above), and the signed reach margin (m) there."""

    kind: str
    pitch: float
    branch: int
    margin: float


@dataclass(frozen=True, eq=False)
class ReachabilityMap:
    """Where a robot's base may stand to grasp an object (see the module docstring).

    ``axes`` holds the four grid axes (ascending, metres) in :data:`AXES` order; ``margin``,
    ``pitch`` and ``branch`` map each kind to an array of shape ``(S, H, G, D)``: signed margin
    (m), pitch (rad, NaN where infeasible) and branch (int8, -1 where infeasible). ``object_width``
    is the object width (m) the model assumed (the gripper keep-out), ``source`` how it was made.
    """

    robot: str
    axes: tuple[np.ndarray, ...]
    margin: dict[str, np.ndarray]
    pitch: dict[str, np.ndarray]
    branch: dict[str, np.ndarray]
    arm: ArmGeometry | TelescopingArm
    object_width: float
    source: str = ""

    def __post_init__(self) -> None:
        if len(self.axes) != len(AXES):
            raise InvalidParameterError(f"a reachability map needs {len(AXES)} axes ({', '.join(AXES)})")
        shape = tuple(len(a) for a in self.axes)
        for name, axis in zip(AXES, self.axes):
            if axis.ndim != 1 or len(axis) < 2 or not np.all(np.diff(axis) > 0):
                raise InvalidParameterError(f"reachability axis {name} must be ascending with >= 2 values")
        for kind in KINDS:
            for table in (self.margin, self.pitch, self.branch):
                if table[kind].shape != shape:
                    raise InvalidParameterError(
                        f"reachability {kind} table has shape {table[kind].shape}, axes give {shape}")
        any_ = signed_margin((self.margin["top"] > 0) | (self.margin["side"] > 0), self.distance_step)
        # one (S, H, G, D, 3) table: top, side, any; interpolated together
        object.__setattr__(self, "_table", np.stack(
            [self.margin["top"], self.margin["side"], any_], axis=-1).astype(np.float64))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @property
    def distance_step(self) -> float:
        return float(np.min(np.diff(self.axes[3])))

    def margins(self, kind: str, surface_height, object_height, gap, distance) -> np.ndarray:
        """Signed reach margin (m) of ``kind`` grasps (``"top"``, ``"side"``, or ``"any"``: one
        of them), interpolated; arrays broadcast.

        Heights outside the model's range, distances outside its axis and gaps below its
        smallest (the surface nearer than any modelled case) give ``-inf``: not known to be
        reachable. Gaps beyond the largest count as the largest (the surface too far to matter).
        """
        if kind not in _TABLE_KINDS:
            raise InvalidParameterError(f"grasp kind must be one of {', '.join(KINDS)} or any, got {kind!r}")
        return self.all_margins(surface_height, object_height, gap, distance)[..., _TABLE_KINDS.index(kind)]

    def all_margins(self, surface_height, object_height, gap, distance) -> np.ndarray:
        """The top, side and any margins at once: shape (..., 3) (see :meth:`margins`)."""
        if np.ndim(surface_height) == 0 and np.ndim(object_height) == 0:
            return self._margins_at(float(surface_height), float(object_height), gap, distance)
        s, h, g, d = np.broadcast_arrays(*(np.asarray(v, float) for v in
                                           (surface_height, object_height, gap, distance)))
        inside = g >= self.axes[2][0] - 1e-9
        g = np.clip(g, self.axes[2][0], self.axes[2][-1])
        for value, axis in ((s, self.axes[0]), (h, self.axes[1]), (d, self.axes[3])):
            inside &= (value >= axis[0]) & (value <= axis[-1])
        pts = np.stack([s, h, g, d], axis=-1).reshape(-1, 4)
        out = np.full((len(pts), 3), -np.inf)
        keep = inside.reshape(-1)
        if keep.any():
            out[keep] = _conservative(self.axes, self._table, pts[keep])
        return out.reshape(*s.shape, 3)

    def _margins_at(self, surface_height: float, object_height: float, gap, distance) -> np.ndarray:
        """:meth:`all_margins` at one surface and object height (a plan's tries): the same
        values, without stacking the heights beside every gap and distance."""
        g, d = np.broadcast_arrays(np.asarray(gap, float), np.asarray(distance, float))
        (s_lo, s_hi), (h_lo, h_hi) = (self.axes[0][[0, -1]], self.axes[1][[0, -1]])
        out = np.full((*g.shape, 3), -np.inf)
        if not (s_lo <= surface_height <= s_hi and h_lo <= object_height <= h_hi):
            return out
        inside = (g >= self.axes[2][0] - 1e-9) & (d >= self.axes[3][0]) & (d <= self.axes[3][-1])
        if inside.any():
            g = np.clip(g[inside], self.axes[2][0], self.axes[2][-1])
            out[inside] = _rows_margins(self.axes, self._table, np.array([[surface_height, object_height]]),
                                        g, d[inside])
        return out

    def best_margin(self, surface_height, object_height, gap, distance) -> np.ndarray:
        """Signed margin (m) of *some* grasp being feasible (top or side: the pickup falls back
        from one to the other by itself), from the union of the two kinds' feasible cells."""
        return self.margins("any", surface_height, object_height, gap, distance)

    def robust_margin(self, surface_height: float, object_height: float, gap, distance,
                      reach: float = 0.08) -> np.ndarray:
        """How far (m) the base may end up off along the approach, towards or away from the
        object, before no grasp is feasible: the object and its surface stay put, so distance
        and gap change together, ``(distance + e, gap + e)``. Sampled every distance step up
        to ``reach``; where the stand point itself is infeasible, its (negative) margin."""
        step = self.distance_step
        e = np.arange(-reach, reach + step / 2, step)
        gap, distance = np.broadcast_arrays(np.asarray(gap, float), np.asarray(distance, float))
        m = self.best_margin(surface_height, object_height, gap[..., None] + e, distance[..., None] + e)
        bad = np.where(m <= 0, np.abs(e), np.inf)
        robust = np.minimum(bad.min(axis=-1) - step / 2, reach)
        here = self.best_margin(surface_height, object_height, gap, distance)
        return np.where(here > 0, np.maximum(robust, 0.0), here)

    def choose(self, surface_height: float, object_height: float, gap: float, distance: float) -> GraspChoice | None:
        """The grasp the pickup would choose here (top first, as it does), or None if neither is
        feasible. Pitch and branch come from the nearest grid cell that is feasible for that kind
        on the same row (same heights and gap, nearest distance)."""
        for kind in KINDS:
            m = float(self.margins(kind, surface_height, object_height, gap, distance))
            if m <= 0:
                continue
            i, j, k = (int(np.argmin(np.abs(ax - v))) for ax, v in zip(
                self.axes[:3], (surface_height, object_height, np.clip(gap, self.axes[2][0], self.axes[2][-1]))))
            row = self.branch[kind][i, j, k]
            ok = np.flatnonzero(row >= 0)
            if ok.size == 0:
                continue
            n = ok[int(np.argmin(np.abs(self.axes[3][ok] - distance)))]
            return GraspChoice(kind, float(self.pitch[kind][i, j, k, n]), int(row[n]), m)
        return None

    def distance_range(self, surface_height: float, object_height: float) -> tuple[float, float] | None:
        """Smallest and largest distance (m) feasible for some gap and kind at these heights,
        or None if the object cannot be reached from anywhere."""
        d = self.axes[3]
        gaps = self.axes[2]
        m = self.best_margin(surface_height, object_height, gaps[:, None], d[None, :])
        ok = np.any(m > 0, axis=0)
        if not ok.any():
            return None
        idx = np.flatnonzero(ok)
        return float(d[idx[0]]), float(d[idx[-1]])

    def arm_heading(self, base_xy: np.ndarray, object_xy: np.ndarray) -> np.ndarray:
        """Heading (rad, map) of the arm's reach direction that puts its plane through the object:
        ``bearing - asin(off / D)``, ``off`` the plane's offset to the left of the reach direction.
        ``base_xy`` (..., 2) and ``object_xy`` (2,) in ``map``; D must exceed the arm offset."""
        delta = np.asarray(object_xy, float)[:2] - np.asarray(base_xy, float)
        dist = np.hypot(delta[..., 0], delta[..., 1])
        return np.arctan2(delta[..., 1], delta[..., 0]) - np.arcsin(
            np.clip(self.arm.offset_y / np.maximum(dist, 1e-9), -1.0, 1.0))

    def arm_plane_yaw(self, base_xy: np.ndarray, object_xy: np.ndarray) -> np.ndarray:
        """Base yaw (rad, map) that puts the arm plane through the object: the
        :meth:`arm_heading` less the arm's reach direction in the base frame (0 for an arm that
        reaches forward, ``-pi/2`` for one that reaches to the base's right)."""
        return self.arm_heading(base_xy, object_xy) - self.arm.direction

    # --- files ------------------------------------------------------------------------------

    def save(self, path: Path) -> None:
        """Write the model as a compressed ``.npz`` (float32 tables; a few hundred kB)."""
        arrays = {f"axis_{n}": a for n, a in zip(AXES, self.axes)}
        for kind in KINDS:
            arrays[f"margin_{kind}"] = self.margin[kind].astype(np.float32)
            arrays[f"pitch_{kind}"] = self.pitch[kind].astype(np.float32)
            arrays[f"branch_{kind}"] = self.branch[kind].astype(np.int8)
        arrays.update(arm_arrays(self.arm))
        arrays["meta"] = np.array([self.robot, str(FORMAT_VERSION), repr(self.object_width), self.source])
        with open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)

    @classmethod
    def load(cls, path: Path | str) -> ReachabilityMap:
        """Read a model written by :meth:`save`; a missing or malformed file is a ``FileFormatError``."""
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError) as exc:
            raise FileFormatError(f"cannot read reachability model {path}: {exc}") from None
        try:
            robot, version, width, source = (str(v) for v in data["meta"])
            if int(version) != FORMAT_VERSION:
                raise FileFormatError(f"reachability model {path} has format {version}, expected {FORMAT_VERSION}")
            arm = arm_from_arrays(data)
            return cls(robot, tuple(np.asarray(data[f"axis_{n}"], np.float64) for n in AXES),
                       {k: data[f"margin_{k}"] for k in KINDS}, {k: data[f"pitch_{k}"] for k in KINDS},
                       {k: data[f"branch_{k}"] for k in KINDS}, arm, float(width), source)
        except (KeyError, TypeError, ValueError, InvalidParameterError) as exc:
            if isinstance(exc, FileFormatError):
                raise
            raise FileFormatError(f"reachability model {path} is malformed: {exc}") from None


_TABLE_KINDS = (*KINDS, "any")
#: A surface or object height (m) this close to one of the model's rows is looked up on that
#: row alone: perception measures them to a few millimetres, and a table measured 0.2 mm above
#: a row would otherwise be taken as low as the row 10 cm higher allows.
HEIGHT_TOLERANCE = 0.005


def _conservative(axes: tuple[np.ndarray, ...], table: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Look ``table`` (S, H, G, D, K) up at ``pts`` (N, 4), every point inside the axes' ranges
    (the gap already clamped), erring on the side of "not reachable": linear along the distance,
    the smaller gap of the bracketing two (less room to the surface never helps the arm), and the
    smaller value of the two bracketing surface and object heights. Returns (N, K)."""
    heights = pts[:, :2]
    if len(pts) > 1 and (heights == heights[0]).all():
        return _rows_margins(axes, table, heights[:1], pts[:, 2], pts[:, 3])
    g_lo, g_hi, g_f = _bracket(axes[2], pts[:, 2])
    g = np.where(g_f >= 1.0 - 1e-9, g_hi, g_lo)  # on a grid value: that one; between: the smaller
    d_lo, d_hi, d_f = _bracket(axes[3], pts[:, 3])
    out = np.full((len(pts), table.shape[-1]), np.inf)
    for s_i, h_i in _height_rows(axes, heights, _bracket):
        along = ((1.0 - d_f)[:, None] * table[s_i, h_i, g, d_lo] + d_f[:, None] * table[s_i, h_i, g, d_hi])
        out = np.minimum(out, along)
    return out


def _bracket(axis: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The grid cells about ``v``: lower and upper index and the fraction between them."""
    i = np.clip(np.searchsorted(axis, v, side="right") - 1, 0, len(axis) - 2)
    return i, i + 1, (v - axis[i]) / (axis[i + 1] - axis[i])


def _rows_margins(axes: tuple[np.ndarray, ...], table: np.ndarray, heights: np.ndarray, gap: np.ndarray,
                  distance: np.ndarray) -> np.ndarray:
    """:func:`_conservative` of points at one surface and object height (``heights`` (1, 2)),
    gaps (clamped) and distances (N,): the (at most four) bracketing rows once, each a (G, D, K)
    slice, and the smallest of their values. Returns (N, K)."""
    g_lo, g_hi, g_f = _bracket(axes[2], gap)
    g = np.where(g_f >= 1.0 - 1e-9, g_hi, g_lo)  # on a grid value: that one; between: the smaller
    d_lo, d_hi, d_f = _bracket(axes[3], distance)
    rows = []  # in the general path's order, each once (the minimum of a value with itself is it)
    for si, hi in _height_rows(axes, heights, _bracket):
        if (int(si[0]), int(hi[0])) not in rows:
            rows.append((int(si[0]), int(hi[0])))
    out = None
    for si, hi in rows:
        sub = table[si, hi]
        along = (1.0 - d_f)[:, None] * sub[g, d_lo] + d_f[:, None] * sub[g, d_hi]
        out = along if out is None else np.minimum(out, along)
    return out


def _height_rows(axes: tuple[np.ndarray, ...], heights: np.ndarray, bracket):
    """The (surface, object) height rows :func:`_conservative` takes the smaller value of, per
    point of ``heights`` (N, 2): within :data:`HEIGHT_TOLERANCE` of a grid value that row,
    between two values both."""
    s_lo, s_hi, s_on_lo, s_on_hi = _bracket_rows(axes[0], heights[:, 0], bracket)
    h_lo, h_hi, h_on_lo, h_on_hi = _bracket_rows(axes[1], heights[:, 1], bracket)
    for s_i in (np.where(s_on_lo, s_lo, s_hi), s_lo):
        s_i = np.where(s_on_hi, s_hi, s_i)
        for h_i in (np.where(h_on_lo, h_lo, h_hi), h_lo):
            yield s_i, np.where(h_on_hi, h_hi, h_i)


def _bracket_rows(axis: np.ndarray, v: np.ndarray, bracket) -> tuple[np.ndarray, ...]:
    """The two grid rows about the heights ``v`` (m) and whether each height counts as on the
    lower or the upper one (within :data:`HEIGHT_TOLERANCE` of it)."""
    lo, hi, _ = bracket(axis, v)
    return lo, hi, v - axis[lo] <= HEIGHT_TOLERANCE, axis[hi] - v <= HEIGHT_TOLERANCE


def signed_margin(feasible: np.ndarray, step: float) -> np.ndarray:
    """Signed margin (m) along the last axis of a boolean grid with spacing ``step`` (m).

    Feasible cells: distance to the nearest infeasible cell on the same row, less ``step / 2``;
    infeasible cells: minus the distance to the nearest feasible one, less ``step / 2``. A row
    with no cell of the other kind gets the row's length. Vectorised over all rows.
    """
    feasible = np.asarray(feasible, bool)
    n = feasible.shape[-1]
    idx = np.arange(n, dtype=float)

    def nearest(mask: np.ndarray) -> np.ndarray:
        """Distance in cells to the nearest True of ``mask`` along the last axis (inf if none)."""
        left = np.maximum.accumulate(np.where(mask, idx, -np.inf), axis=-1)
        right = np.flip(np.minimum.accumulate(np.flip(np.where(mask, idx, np.inf), axis=-1), axis=-1), axis=-1)
        return np.minimum(idx - left, right - idx)

    to_bad = np.minimum(nearest(~feasible), n)
    to_good = np.minimum(nearest(feasible), n)
    return np.where(feasible, to_bad, -to_good) * step - np.where(feasible, 0.5, -0.5) * step


def robot_names() -> tuple[str, ...]:
    """Robots whose reachability model ships with the package (a ``robots/<name>/`` folder
    holding :data:`MODEL_FILE`), sorted."""
    folder = resources.files("base_placement") / "robots"
    return tuple(sorted(d.name for d in folder.iterdir() if d.is_dir() and (d / MODEL_FILE).is_file()))


@lru_cache(maxsize=None)
def shipped_map(robot: str = DEFAULT_ROBOT) -> ReachabilityMap:
    """The shipped model of ``robot`` (default: the robot whose values
    :class:`~base_placement.core.params.PlannerParams` defaults to), loaded once per process."""
    known = robot_names()
    if robot not in known:
        raise InvalidParameterError(f"no reachability model for robot {robot!r} (known: {', '.join(known)})")
    ref = resources.files("base_placement") / "robots" / robot / MODEL_FILE
    with resources.as_file(ref) as path:
        return ReachabilityMap.load(path)
