"""A tf buffer without ROS: samples kept as arrays per edge, for bags and for live nodes.

Frames form a tree: each child frame has one parent (the latest one added wins: a sample with
another parent, or static where the edge was dynamic or the reverse, replaces the edge). Each
edge keeps its samples as arrays (stamp in ns, translation in m, quaternion x, y, z, w in the
parent frame), appended in chunks and sorted (stably, by stamp) only when a lookup needs them.

A lookup of ``target <- source`` at a time walks both frames up to their common ancestor and
composes only the edges on that path, converting only the samples around the requested time
(vectorised over requested times). Static edges hold at every time (their last sample). A
dynamic edge is evaluated at the requested time by interpolating between the two samples around
it (linear in translation, spherical linear in rotation, as tf2 does); before the first or after
the last sample it takes that nearest sample if it is at most the tolerance away, and fails
otherwise (tf2 would refuse to extrapolate at all; the tolerance covers the usual small offsets
between sensor stamps and transform stamps). Frame names are compared without a leading ``/``.

Errors (:class:`TransformLookupError`) fit on a line: they name the nearest frames by spelling
and at most a few of the known ones ("and N more").
"""

from __future__ import annotations

import difflib
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from base_placement.core.errors import BasePlacementError, InvalidInputError
from base_placement.ros.convert import (
    MessageError,
    _field,
    _number,
    frame_id,
    header_stamp_ns,
    quaternions_to_matrices,
)

#: Frame names an error message lists at most (then "and N more").
MAX_NAMES = 5


class TransformLookupError(BasePlacementError):
    """No transform between two frames at the requested time (unknown frame, gap, too old)."""


def name_list(names: Sequence[str], limit: int = MAX_NAMES, *, quote: bool = True) -> str:
    """``'a', 'b', 'c' and 4 more``: at most ``limit`` names (quoted), in the given order."""
    shown = ", ".join(repr(n) if quote else n for n in list(names)[:limit])
    rest = len(names) - limit
    return f"{shown} and {rest} more" if rest > 0 else (shown or "none")


def nearest_names(name: str, names: Sequence[str], limit: int = 3) -> list[str]:
    """The ``names`` spelt most like ``name`` (difflib's ratio of at least 0.5), best first."""
    return difflib.get_close_matches(name, list(names), n=limit, cutoff=0.5)


@dataclass(frozen=True)
class TransformSamples:
    """Transform samples in arrival order (row ``k`` is ``T_parent_child`` at ``stamp_ns[k]``).

    ``frames`` names the frames; ``parent`` and ``child`` index it. Translations are metres in
    the parent frame, rotations quaternions ``(x, y, z, w)`` (any non-zero norm), stamps
    nanoseconds of ROS time; ``static`` marks ``/tf_static`` samples.
    """

    frames: tuple[str, ...]
    parent: np.ndarray        # (N,) int
    child: np.ndarray         # (N,) int
    stamp_ns: np.ndarray      # (N,) int64
    translation: np.ndarray   # (N, 3) float64
    rotation: np.ndarray      # (N, 4) float64, x y z w
    static: np.ndarray        # (N,) bool

    def __len__(self) -> int:
        return len(self.stamp_ns)


@dataclass
class _Edge:
    """Samples of one edge ``parent -> child``: chunks as added, merged (sorted) on demand."""

    parent: str
    static: bool
    chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    stamps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    translations: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rotations: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))

    def add(self, stamps: np.ndarray, translations: np.ndarray, rotations: np.ndarray) -> None:
        self.chunks.append((stamps, translations, rotations))

    def merged(self, max_age_ns: int | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(stamps, translations, rotations)``, sorted by stamp (stable: arrival order among
        equal stamps); a static edge keeps only its last sample. Samples older than
        ``max_age_ns`` before the newest are dropped."""
        if self.chunks:
            parts = [(self.stamps, self.translations, self.rotations), *self.chunks]
            stamps, trans, rots = (np.concatenate([p[i] for p in parts]) for i in range(3))
            self.chunks = []
            if self.static:
                stamps, trans, rots = stamps[-1:], trans[-1:], rots[-1:]
            elif not np.all(stamps[1:] >= stamps[:-1]):  # live samples mostly arrive in order
                order = np.argsort(stamps, kind="stable")
                stamps, trans, rots = stamps[order], trans[order], rots[order]
            if max_age_ns is not None and not self.static and len(stamps):
                keep = int(np.searchsorted(stamps, stamps[-1] - max_age_ns))
                stamps, trans, rots = stamps[keep:], trans[keep:], rots[keep:]
            self.stamps, self.translations, self.rotations = stamps, trans, rots
        return self.stamps, self.translations, self.rotations

    def at(self, stamps_ns: np.ndarray, tolerance_ns: int, child: str,
           max_age_ns: int | None) -> np.ndarray:
        """``T_parent_child`` (N, 4, 4) at each of ``stamps_ns`` (int64 ns)."""
        stamps, trans, rots = self.merged(max_age_ns)
        n = len(stamps_ns)
        if self.static:
            return np.repeat(_matrices(trans[-1:], rots[-1:]), n, axis=0)
        i = np.searchsorted(stamps, stamps_ns)
        exact = (i < len(stamps)) & (stamps[np.minimum(i, len(stamps) - 1)] == stamps_ns)
        outside = ~exact & ((i == 0) | (i == len(stamps)))
        nearest = np.where(exact, i, np.where(i == 0, 0, len(stamps) - 1))
        if outside.any():
            gaps = np.abs(stamps[nearest[outside]] - stamps_ns[outside])
            if (gaps > tolerance_ns).any():
                k = int(np.argmax(gaps > tolerance_ns))
                gap, stamp = int(gaps[k]), int(stamps_ns[outside][k])
                raise TransformLookupError(
                    f"transform {self.parent} -> {child} is known from {stamps[0] / 1e9:.3f} to "
                    f"{stamps[-1] / 1e9:.3f} s, {gap / 1e9:.3f} s away from the requested "
                    f"{stamp / 1e9:.3f} s (tolerance {tolerance_ns / 1e9:.3f} s)"
                )
        T = np.empty((n, 4, 4))
        held = exact | outside
        if held.any():
            T[held] = _matrices(trans[nearest[held]], rots[nearest[held]])
        between = ~held
        if between.any():
            T[between] = _interpolate(stamps, trans, rots, i[between], stamps_ns[between])
        return T


def _matrices(translations: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """(N, 4, 4) homogeneous matrices of translations (N, 3) and quaternions (N, 4)."""
    T = np.zeros((len(translations), 4, 4))
    T[:, 3, 3] = 1.0
    T[:, :3, :3] = quaternions_to_matrices(rotations)
    T[:, :3, 3] = translations
    return T


def _interpolate(stamps: np.ndarray, trans: np.ndarray, rots: np.ndarray, i: np.ndarray,
                 at_ns: np.ndarray) -> np.ndarray:
    """(N, 4, 4) between samples ``i - 1`` and ``i`` at ``at_ns``: linear translation, slerp
    rotation (the operations of SciPy's ``Slerp`` over those two samples' matrices)."""
    t0, t1 = stamps[i - 1], stamps[i]
    a = (at_ns - t0) / (t1 - t0)  # exact int64 differences, then one rounding, as Python's int / int
    r0 = Rotation.from_matrix(quaternions_to_matrices(rots[i - 1]))
    r1 = Rotation.from_matrix(quaternions_to_matrices(rots[i]))
    step = (r0.inv() * r1).as_rotvec()
    T = np.zeros((len(i), 4, 4))
    T[:, 3, 3] = 1.0
    T[:, :3, 3] = (1.0 - a)[:, None] * trans[i - 1] + a[:, None] * trans[i]
    T[:, :3, :3] = (r0 * Rotation.from_rotvec(step * a[:, None])).as_matrix()
    return T


class TransformBuffer:
    """Transforms by child frame; :meth:`lookup` composes them along the tree.

    ``tolerance_s`` is how far (s) outside an edge's samples a lookup may take the nearest one;
    with ``max_age_s`` a dynamic edge keeps only its samples that recent before its newest (a
    live node's cache); ``None`` keeps everything (bags). Adding and looking up may happen on
    different threads (a subscriber's callback and a planner): each call holds the buffer's lock.
    """

    def __init__(self, tolerance_s: float = 0.5, max_age_s: float | None = None) -> None:
        self.tolerance_ns = int(round(tolerance_s * 1e9))
        self.max_age_ns = None if max_age_s is None else int(round(max_age_s * 1e9))
        self._edges: dict[str, _Edge] = {}
        self._lock = threading.RLock()

    @property
    def frames(self) -> set[str]:
        """Every frame named by a transform (parents and children)."""
        with self._lock:
            return set(self._edges) | {e.parent for e in self._edges.values()}

    def __len__(self) -> int:
        """The number of samples held (pending chunks of a static edge count until merged)."""
        with self._lock:
            return sum(len(e.stamps) + sum(len(c[0]) for c in e.chunks) for e in self._edges.values())

    def compact(self) -> None:
        """Merge the samples added since the last lookup, dropping those older than ``max_age_s``
        (a live node calls this now and then, so that a buffer nobody looks up stays bounded)."""
        with self._lock:
            for edge in self._edges.values():
                edge.merged(self.max_age_ns)

    def add(self, parent: str, child: str, stamps_ns: Any, translations: Any, rotations: Any,
            *, static: bool = False) -> None:
        """Record samples of ``T_parent_child``: one (a stamp, a 3-vector, a quaternion x, y, z, w)
        or many (N stamps, N x 3, N x 4), in arrival order."""
        stamps = np.atleast_1d(np.asarray(stamps_ns, dtype=np.int64))
        trans = np.asarray(translations, dtype=np.float64).reshape(-1, 3)
        rots = np.asarray(rotations, dtype=np.float64).reshape(-1, 4)
        if not (stamps.ndim == 1 and len(stamps) == len(trans) == len(rots)):
            raise InvalidInputError(
                f"transform {parent} -> {child}: {stamps.shape} stamps, {trans.shape} translations "
                f"and {rots.shape} rotations do not match (N, N x 3, N x 4)")
        _check_samples(parent, child, stamps, trans, rots)
        if len(stamps) == 0:
            return
        self._add(parent.lstrip("/"), child.lstrip("/"), stamps, trans, rots, bool(static))

    def add_matrix(self, parent: str, child: str, stamp_ns: int, T_parent_child: np.ndarray,
                   *, static: bool = False) -> None:
        """Record one ``T_parent_child`` given as a 4x4 matrix (child -> parent coordinates)."""
        T = np.asarray(T_parent_child, dtype=float)
        if T.shape != (4, 4):
            raise InvalidInputError(f"transform {parent} -> {child} must be a 4x4 matrix, got {T.shape}")
        self.add(parent, child, stamp_ns, T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat(),
                 static=static)

    def add_samples(self, samples: TransformSamples) -> None:
        """Record many samples of many edges at once (as if added one by one, in order)."""
        if len(samples) == 0:
            return
        _check_samples("(several)", "(several)", samples.stamp_ns, samples.translation,
                       samples.rotation, samples=samples)
        with self._lock:
            self._add_samples(samples)

    def _add_samples(self, samples: TransformSamples) -> None:
        order = np.argsort(samples.child, kind="stable")
        child_sorted = samples.child[order]
        starts = np.flatnonzero(np.r_[True, child_sorted[1:] != child_sorted[:-1]])
        for rows in np.split(order, starts[1:]):
            parents, statics = samples.parent[rows], samples.static[rows]
            changed = np.flatnonzero((parents != parents[-1]) | (statics != statics[-1]))
            if changed.size:  # the edge was replaced within the batch: keep the last run only
                self._edges.pop(samples.frames[samples.child[rows[0]]].lstrip("/"), None)
                rows = rows[changed[-1] + 1:]
            self._add(samples.frames[parents[-1]].lstrip("/"),
                      samples.frames[samples.child[rows[0]]].lstrip("/"),
                      samples.stamp_ns[rows], samples.translation[rows], samples.rotation[rows],
                      bool(statics[-1]))

    def add_message(self, tf_message: Any, *, static: bool = False) -> None:
        """Record every ``geometry_msgs/TransformStamped`` of a ``tf2_msgs/TFMessage`` (any
        flavour: rospy, rclpy or ``rosbags`` objects)."""
        self.add_samples(samples_from_message(tf_message, static=static))

    def _add(self, parent: str, child: str, stamps: np.ndarray, trans: np.ndarray,
             rots: np.ndarray, static: bool) -> None:
        with self._lock:
            edge = self._edges.get(child)
            if edge is None or edge.parent != parent or edge.static != static:
                edge = self._edges[child] = _Edge(parent, static)
            edge.add(stamps, trans, rots)

    def _chain(self, frame: str) -> list[str]:
        chain = [frame]
        while chain[-1] in self._edges:
            parent = self._edges[chain[-1]].parent
            if parent in chain:  # a loop in the recorded tree: stop at the repeat
                break
            chain.append(parent)
        return chain

    def _to_root(self, chain: list[str], upto: str, stamps: np.ndarray, tolerance_ns: int) -> np.ndarray:
        T = np.tile(np.eye(4), (len(stamps), 1, 1))
        for child in chain:
            if child == upto:
                break
            T = self._edges[child].at(stamps, tolerance_ns, child, self.max_age_ns) @ T
        return T

    def lookup(self, target: str, source: str, stamp_ns: int,
               tolerance_s: float | None = None) -> np.ndarray:
        """``T_target_source`` (4x4: source coordinates -> target coordinates) at ``stamp_ns``;
        ``tolerance_s`` overrides the buffer's tolerance."""
        return self.lookup_many(target, source, np.array([stamp_ns], dtype=np.int64), tolerance_s)[0]

    def lookup_many(self, target: str, source: str, stamps_ns: Any,
                    tolerance_s: float | None = None) -> np.ndarray:
        """``T_target_source`` (N, 4, 4) at each of ``stamps_ns`` (N int ns), vectorised."""
        stamps = np.atleast_1d(np.asarray(stamps_ns, dtype=np.int64))
        tolerance_ns = self.tolerance_ns if tolerance_s is None else int(round(tolerance_s * 1e9))
        target, source = target.lstrip("/"), source.lstrip("/")
        if target == source:
            return np.tile(np.eye(4), (len(stamps), 1, 1))
        with self._lock:
            up_source, up_target = self._chain(source), self._chain(target)
            common = next((f for f in up_source if f in up_target), None)
            if common is None:
                raise TransformLookupError(self._unconnected(target, source, up_target, up_source))
            T_common_source = self._to_root(up_source, common, stamps, tolerance_ns)
            T_common_target = self._to_root(up_target, common, stamps, tolerance_ns)
        return np.linalg.inv(T_common_target) @ T_common_source

    def _unconnected(self, target: str, source: str, up_target: list[str],
                     up_source: list[str]) -> str:
        """One line: which frame is unknown (and the nearest names), or the two trees' roots."""
        frames = sorted(self.frames)
        head = f"no transform from {source!r} to {target!r}"
        if not frames:
            return f"{head}: no transforms were recorded"
        unknown = [f for f in (source, target) if f not in self.frames]
        parts = []
        for frame in unknown:
            near = nearest_names(frame, frames)
            parts.append(f"{frame!r} is not in the tf tree"
                         + (f" (nearest: {name_list(near)})" if near else ""))
        if not unknown:
            parts.append(f"they are in separate trees (rooted at {up_source[-1]!r} and "
                         f"{up_target[-1]!r})")
        return f"{head}: {'; '.join(parts)}; {len(frames)} frames known: {name_list(frames)}"


def _check_samples(parent: str, child: str, stamps: np.ndarray, trans: np.ndarray,
                   rots: np.ndarray, samples: TransformSamples | None = None) -> None:
    """Refuse non-finite samples and zero quaternions, naming the first bad one."""
    rotation = np.abs(rots).max(axis=1, initial=0.0) > 1e-9
    if np.isfinite(trans).all() and np.isfinite(rots).all() and rotation.all():
        return
    finite = np.isfinite(trans).all(axis=1) & np.isfinite(rots).all(axis=1)
    bad = np.flatnonzero(~(finite & rotation))
    if bad.size:
        k = int(bad[0])
        if samples is not None:
            parent, child = samples.frames[samples.parent[k]], samples.frames[samples.child[k]]
        what = "is not finite" if not finite[k] else "has a zero quaternion (not a rotation)"
        raise InvalidInputError(
            f"transform {parent} -> {child} at {int(stamps[k]) / 1e9:.3f} s {what}"
            + (f" ({bad.size} bad samples)" if bad.size > 1 else ""))


def samples_from_message(tf_message: Any, *, static: bool = False) -> TransformSamples:
    """The transforms of a ``tf2_msgs/TFMessage`` object (duck-typed) as :class:`TransformSamples`;
    a malformed field raises :class:`MessageError` naming it."""
    frames: dict[str, int] = {}
    parent, child, stamps, trans, rots = [], [], [], [], []
    for i, t in enumerate(getattr(tf_message, "transforms", ())):
        what = f"TFMessage.transforms[{i}]"
        name = getattr(t, "child_frame_id", None)
        if not isinstance(name, str):
            raise MessageError(f"{what}.child_frame_id must be a string")
        transform = _field(t, "transform", what)
        v = _field(transform, "translation", f"{what}.transform")
        q = _field(transform, "rotation", f"{what}.transform")
        parent.append(frames.setdefault(frame_id(t, what), len(frames)))
        child.append(frames.setdefault(name.lstrip("/"), len(frames)))
        stamps.append(header_stamp_ns(t, what))
        trans.append([_number(v, k, f"{what}.transform.translation") for k in "xyz"])
        rots.append([_number(q, k, f"{what}.transform.rotation") for k in "xyzw"])
    n = len(stamps)
    return TransformSamples(tuple(frames), np.array(parent, dtype=np.int64),
                            np.array(child, dtype=np.int64), np.array(stamps, dtype=np.int64),
                            np.array(trans, dtype=np.float64).reshape(n, 3),
                            np.array(rots, dtype=np.float64).reshape(n, 4),
                            np.full(n, bool(static)))
