"""A small tf buffer without ROS, for transforms recorded in bags (``/tf`` and ``/tf_static``).

Frames form a tree: each child frame has one parent (the latest one seen wins). A lookup of
``target <- source`` at a time walks both frames up to their common ancestor and composes the
edges. Static edges hold at every time. A dynamic edge is evaluated at the requested time by
interpolating between the two recorded samples around it (linear in translation, spherical
linear in rotation, as tf2 does); before the first or after the last sample it takes that
nearest sample if it is at most ``tolerance_ns`` away, and fails otherwise (tf2 would refuse to
extrapolate at all; the tolerance covers the usual small offsets between sensor stamps and
transform stamps). Frame names are compared without a leading ``/``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from base_placement.core.errors import BasePlacementError
from base_placement.ros.convert import (
    MessageError,
    frame_id,
    header_stamp_ns,
    transform_to_matrix,
)


class TransformLookupError(BasePlacementError):
    """No transform between two frames at the requested time (unknown frame, gap, too old)."""


@dataclass
class _Edge:
    parent: str
    static: bool
    stamps: list[int] = field(default_factory=list)
    matrices: list[np.ndarray] = field(default_factory=list)
    _sorted: tuple[np.ndarray, np.ndarray] | None = None

    def add(self, stamp_ns: int, T: np.ndarray) -> None:
        self.stamps.append(int(stamp_ns))
        self.matrices.append(T)
        self._sorted = None

    def at(self, stamp_ns: int, tolerance_ns: int, child: str) -> np.ndarray:
        if self.static:
            return self.matrices[-1]
        if self._sorted is None:
            order = np.argsort(self.stamps, kind="stable")
            self._sorted = (np.asarray(self.stamps, dtype=np.int64)[order],
                            np.stack(self.matrices)[order])
        stamps, mats = self._sorted
        i = int(np.searchsorted(stamps, stamp_ns))
        if i < len(stamps) and stamps[i] == stamp_ns:
            return mats[i]
        if i == 0 or i == len(stamps):
            j = 0 if i == 0 else len(stamps) - 1
            gap = abs(int(stamps[j]) - stamp_ns)
            if gap > tolerance_ns:
                raise TransformLookupError(
                    f"transform {self.parent} -> {child} is known from {stamps[0] / 1e9:.3f} to "
                    f"{stamps[-1] / 1e9:.3f} s, {gap / 1e9:.3f} s away from the requested "
                    f"{stamp_ns / 1e9:.3f} s (tolerance {tolerance_ns / 1e9:.3f} s)"
                )
            return mats[j]
        t0, t1 = int(stamps[i - 1]), int(stamps[i])
        a = (stamp_ns - t0) / (t1 - t0)
        T = np.eye(4)
        T[:3, 3] = (1.0 - a) * mats[i - 1][:3, 3] + a * mats[i][:3, 3]
        slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([mats[i - 1][:3, :3], mats[i][:3, :3]])))
        T[:3, :3] = slerp([a]).as_matrix()[0]
        return T


class TransformBuffer:
    """Transforms by child frame; :meth:`lookup` composes them along the tree."""

    def __init__(self, tolerance_s: float = 0.5) -> None:
        self.tolerance_ns = int(round(tolerance_s * 1e9))
        self._edges: dict[str, _Edge] = {}

    @property
    def frames(self) -> set[str]:
        """Every frame named by a transform (parents and children)."""
        return set(self._edges) | {e.parent for e in self._edges.values()}

    def add(self, parent: str, child: str, stamp_ns: int, T_parent_child: np.ndarray,
            *, static: bool = False) -> None:
        """Record ``T_parent_child`` (4x4, child coordinates -> parent coordinates)."""
        parent, child = parent.lstrip("/"), child.lstrip("/")
        edge = self._edges.get(child)
        if edge is None or edge.parent != parent or edge.static != static:
            edge = self._edges[child] = _Edge(parent, static)
        edge.add(stamp_ns, np.asarray(T_parent_child, dtype=float))

    def add_message(self, tf_message: Any, *, static: bool = False) -> None:
        """Record every ``geometry_msgs/TransformStamped`` of a ``tf2_msgs/TFMessage``."""
        for i, t in enumerate(getattr(tf_message, "transforms", ())):
            what = f"TFMessage.transforms[{i}]"
            child = getattr(t, "child_frame_id", None)
            if not isinstance(child, str):
                raise MessageError(f"{what}.child_frame_id must be a string")
            self.add(frame_id(t, what), child, header_stamp_ns(t, what),
                     transform_to_matrix(getattr(t, "transform", None), f"{what}.transform"),
                     static=static)

    def _chain(self, frame: str) -> list[str]:
        chain = [frame]
        while chain[-1] in self._edges:
            parent = self._edges[chain[-1]].parent
            if parent in chain:  # a loop in the recorded tree: stop at the repeat
                break
            chain.append(parent)
        return chain

    def _to_root(self, chain: list[str], upto: str, stamp_ns: int) -> np.ndarray:
        T = np.eye(4)
        for child in chain:
            if child == upto:
                break
            T = self._edges[child].at(stamp_ns, self.tolerance_ns, child) @ T
        return T

    def lookup(self, target: str, source: str, stamp_ns: int) -> np.ndarray:
        """``T_target_source`` (4x4: source coordinates -> target coordinates) at ``stamp_ns``."""
        target, source = target.lstrip("/"), source.lstrip("/")
        if target == source:
            return np.eye(4)
        up_source, up_target = self._chain(source), self._chain(target)
        common = next((f for f in up_source if f in up_target), None)
        if common is None:
            known = ", ".join(sorted(self.frames)) or "none"
            raise TransformLookupError(
                f"no transform from {source!r} to {target!r} (frames with transforms: {known})"
            )
        T_common_source = self._to_root(up_source, common, stamp_ns)
        T_common_target = self._to_root(up_target, common, stamp_ns)
        return np.linalg.inv(T_common_target) @ T_common_source
