"""Today's bag tf reader, kept as the reference for the tf benchmark (:mod:`.tf_bench`).

This is the buffer :mod:`base_placement.ros.tf` had before it kept samples as arrays, verbatim in
what it computes: every ``tf2_msgs/TFMessage`` on ``/tf`` and ``/tf_static`` is deserialised with
``rosbags``, every transform converted to a 4x4 matrix on arrival (one SciPy call each), and a
lookup interpolates between matrices. The new buffer must give the same matrices to the last bit;
the benchmark and ``tests/ros/test_tf_bench.py`` check it. Only ``tf2_msgs/TFMessage``
connections are read, as then.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from base_placement.ros.convert import MessageError, _field, _number, frame_id, header_stamp_ns
from base_placement.ros.tf import TransformLookupError

TF_TYPE = "tf2_msgs/msg/TFMessage"
TF_TOPICS = {"/tf": False, "/tf_static": True}


def quaternion_to_matrix(q: Any, what: str = "orientation") -> np.ndarray:
    """3x3 rotation of a ``geometry_msgs/Quaternion``, one sample at a time (as before)."""
    xyzw = np.array([_number(q, k, what) for k in ("x", "y", "z", "w")])
    scale = np.abs(xyzw).max()
    if not scale > 1e-9:
        raise MessageError(f"{what} is not a rotation (zero quaternion)")
    xyzw = xyzw / scale
    return Rotation.from_quat(xyzw / np.linalg.norm(xyzw)).as_matrix()


def transform_to_matrix(transform: Any, what: str = "transform") -> np.ndarray:
    """4x4 matrix of a ``geometry_msgs/Transform``: child -> parent."""
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(_field(transform, "rotation", what), f"{what}.rotation")
    T[:3, 3] = np.array([_number(_field(transform, "translation", what), k, f"{what}.translation")
                         for k in ("x", "y", "z")])
    return T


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


class ReferenceTransformBuffer:
    """Transforms by child frame, one matrix per sample; :meth:`lookup` composes them."""

    def __init__(self, tolerance_s: float = 0.5) -> None:
        self.tolerance_ns = int(round(tolerance_s * 1e9))
        self._edges: dict[str, _Edge] = {}

    @property
    def frames(self) -> set[str]:
        return set(self._edges) | {e.parent for e in self._edges.values()}

    def add(self, parent: str, child: str, stamp_ns: int, T_parent_child: np.ndarray,
            *, static: bool = False) -> None:
        parent, child = parent.lstrip("/"), child.lstrip("/")
        edge = self._edges.get(child)
        if edge is None or edge.parent != parent or edge.static != static:
            edge = self._edges[child] = _Edge(parent, static)
        edge.add(stamp_ns, np.asarray(T_parent_child, dtype=float))

    def add_message(self, tf_message: Any, *, static: bool = False) -> None:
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
            if parent in chain:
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


def reference_read_tf(reader: Any, tolerance_s: float = 0.5) -> ReferenceTransformBuffer:
    """Today's tf loading from an open ``rosbags`` ``AnyReader``: deserialise every message."""
    buffer = ReferenceTransformBuffer(tolerance_s)
    tf_conns = [c for c in reader.connections if c.topic in TF_TOPICS and c.msgtype == TF_TYPE]
    for conn, _, raw in reader.messages(connections=tf_conns) if tf_conns else ():
        buffer.add_message(reader.deserialize(raw, conn.msgtype), static=TF_TOPICS[conn.topic])
    return buffer
