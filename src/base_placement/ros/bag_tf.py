"""tf from a bag: which ``/tf`` and ``/tf_static`` connections feed the buffer, and reading them.

A connection on ``/tf`` or ``/tf_static`` is read when its type is ``tf2_msgs/TFMessage`` or
ROS 1's ``tf/tfMessage`` (the same definition; every ROS 1 tf2 listener receives both), and, in
a ROS 1 bag, its MD5 is that definition's. Any other connection on those topics is ignored, with
the reason. The raw messages of the read connections, in recording order (from a ROS 1 bag's
chunks in bulk, :mod:`base_placement.ros.bag1_chunks`; from a ROS 2 bag through rosbags), are
decoded in bulk (:mod:`base_placement.ros.tf_wire`) into one
:class:`~base_placement.ros.tf.TransformBuffer`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from base_placement.core.errors import BasePlacementError
from base_placement.ros import tf_wire
from base_placement.ros.bag1_chunks import RawMessages, indexed_reader, read_raw_messages
from base_placement.ros.tf import TransformBuffer

TF_TOPICS = {"/tf": False, "/tf_static": True}
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")


@dataclass(frozen=True)
class TfConnection:
    """One connection on a tf topic: whether it fed the buffer, how much, or why not."""

    topic: str
    msgtype: str
    used: bool
    messages: int = 0
    transforms: int = 0
    reason: str = ""

    def as_dict(self) -> dict:
        out = {"topic": self.topic, "msgtype": self.msgtype, "used": self.used,
               "messages": self.messages, "transforms": self.transforms}
        return {**out, "reason": self.reason} if self.reason else out


def tf_connection_verdict(conn: Any, ros2: bool) -> str:
    """Why a tf-topic connection cannot feed the buffer ("" if it can)."""
    if conn.msgtype not in TF_TYPES:
        return f"not {' or '.join(TF_TYPES)}"
    digest = getattr(conn, "digest", "")
    if not ros2 and digest and digest != tf_wire.ROS1_TF_MD5:
        return f"MD5 {digest} is not the TFMessage definition's ({tf_wire.ROS1_TF_MD5})"
    return ""


def read_tf(reader: Any, where: str, tolerance_s: float) -> tuple[TransformBuffer, list[TfConnection]]:
    """A buffer of every usable tf connection of an open ``rosbags`` ``AnyReader``, and what each
    tf-topic connection contributed. ``where`` prefixes errors ("bag PATH")."""
    ros2 = bool(getattr(reader, "is2", False))
    on_topics = [c for c in reader.connections if c.topic in TF_TOPICS]
    verdicts = {id(c): tf_connection_verdict(c, ros2) for c in on_topics}
    used = [c for c in on_topics if not verdicts[id(c)]]
    index = {id(c): k for k, c in enumerate(used)}
    messages = _raw_messages(reader, used, where)
    sources = messages.connection
    static = np.array([TF_TOPICS[c.topic] for c in used], dtype=bool)[sources] if used else sources
    try:
        samples, per_message = tf_wire.decode_packed(messages.data, messages.offsets,
                                                     messages.lengths, static, cdr=ros2)
    except tf_wire.TfDecodeError as exc:
        conn, recorded = used[sources[exc.index]], int(messages.time_ns[exc.index])
        raise tf_wire.TfDecodeError(f"{where}, topic {conn.topic} ({conn.msgtype}), message "
                                    f"recorded at {recorded / 1e9:.3f} s: {exc}", exc.index) from None
    buffer = TransformBuffer(tolerance_s)
    try:
        buffer.add_samples(samples)
    except BasePlacementError as exc:
        raise type(exc)(f"{where}, tf: {exc}") from None
    counts = np.bincount(sources, minlength=len(used))
    transforms = np.bincount(sources, weights=per_message, minlength=len(used))
    report = [TfConnection(c.topic, c.msgtype, False, reason=verdicts[id(c)]) if verdicts[id(c)]
              else TfConnection(c.topic, c.msgtype, True, int(counts[index[id(c)]]),
                                int(transforms[index[id(c)]]))
              for c in on_topics]
    return buffer, report


def _raw_messages(reader: Any, used: list[Any], where: str) -> RawMessages:
    """The raw messages of ``used`` in rosbags' reading order: from a ROS 1 bag's chunks in bulk
    (:mod:`base_placement.ros.bag1_chunks`), otherwise (ROS 2, several bags, or a rosbags whose
    ROS 1 reader keeps no parsed index: a warning says so) through ``reader.messages``."""
    if not used:
        return RawMessages.from_records([])
    bag1, why_not = indexed_reader(used)
    if bag1 is not None:
        return read_raw_messages(bag1, used, where)
    if why_not:
        warnings.warn(f"{where}: reading tf message by message through rosbags ({why_not})",
                      stacklevel=3)
    index = {id(c): k for k, c in enumerate(used)}
    return RawMessages.from_records([(index[id(conn)], t, raw)
                                     for conn, t, raw in reader.messages(connections=used)])
