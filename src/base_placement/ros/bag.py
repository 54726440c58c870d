"""Planner inputs from ROS 1 and ROS 2 bags, without a ROS installation (PyPI ``rosbags``).

:func:`read_bag_scene` opens a ROS 1 ``.bag`` file or a ROS 2 bag (a directory with
``metadata.yaml``, or a bare ``.db3`` / ``.mcap`` storage file) and picks:

* the cloud: the last message on the cloud topic, or with ``at_ns`` the one whose recording
  time is nearest ``at_ns``;
* the map: the last message on the map topic recorded at or before the chosen cloud (maps are
  latched, so a bag usually holds one near its start); if every map came later, the first one.
  The map's ``header.frame_id`` is the planning frame (``map`` if empty);
* when the cloud's frame is not the map's: the transform from ``/tf`` and ``/tf_static`` at the
  cloud's ``header.stamp`` (``tf2_msgs/TFMessage`` and ROS 1 ``tf/tfMessage`` connections, see
  :mod:`base_placement.ros.bag_tf`; :mod:`base_placement.ros.tf` for interpolation and tolerance).

Only the chosen messages are deserialised. Every problem with the bag (missing, truncated or
corrupt, a topic that is not there or has another type, no transform to the map) raises
:class:`BagError` or another :class:`~base_placement.core.errors.BasePlacementError` with one
line naming the bag and topic.

:class:`RosbagsFactory` builds ``rosbags`` messages for :mod:`base_placement.ros.convert`, so the
same conversions write bags (the tests record scenes with it).
"""

from __future__ import annotations

import sqlite3
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from base_placement.core.carving import DepthView
from base_placement.core.cloud import transform_points
from base_placement.core.errors import BasePlacementError, FileFormatError
from base_placement.core.grid import OccupancyGrid
from base_placement.ros.convert import (
    cloud_from_msg,
    frame_id,
    grid_from_msg,
    header_stamp_ns,
)
from base_placement.ros.bag_tf import TF_TOPICS, TfConnection, read_tf, tf_connection_verdict
from base_placement.ros.node_core.organised import cloud_view
from base_placement.ros.tf import name_list, nearest_names

MAP_TYPE = "nav_msgs/msg/OccupancyGrid"
CLOUD_TYPE = "sensor_msgs/msg/PointCloud2"
TF_TYPE = "tf2_msgs/msg/TFMessage"
#: Topics an error message lists at most (used ones first, then "and N more").
MAX_TOPICS = 8
#: ``tf2_msgs/TFMessage`` for typestores that lack it (rosbags' ROS 1 Noetic store).
TF_MESSAGE_DEF = "geometry_msgs/TransformStamped[] transforms\n"


class BagError(FileFormatError):
    """A bag cannot be read, or lacks what the planner needs."""


@dataclass(frozen=True)
class BagScene:
    """What :func:`read_bag_scene` found: the grid and the cloud in the map frame, and where from.

    Stamps are nanoseconds of ROS time; ``transformed`` says whether tf was applied.
    """

    grid: OccupancyGrid
    cloud: np.ndarray
    map_frame: str
    cloud_frame: str
    cloud_stamp_ns: int
    cloud_recorded_ns: int
    map_recorded_ns: int
    transformed: bool
    tf_connections: tuple[TfConnection, ...] = ()
    view: DepthView | None = None

    @property
    def views(self) -> tuple[DepthView, ...]:
        """The look the cloud was taken in, for ``plan_placements(views=...)``: one when the
        recorded cloud is organised and a pinhole camera's
        (:func:`~base_placement.ros.node_core.organised.cloud_view`), else none."""
        return () if self.view is None else (self.view,)

    def as_dict(self) -> dict:
        """Provenance for JSON output (seconds); ``tf_connections`` says which ``/tf`` and
        ``/tf_static`` connections fed the tf buffer (``used``) and why the others did not."""
        return {"map_frame": self.map_frame, "cloud_frame": self.cloud_frame,
                "cloud_stamp": self.cloud_stamp_ns / 1e9,
                "cloud_recorded": self.cloud_recorded_ns / 1e9,
                "map_recorded": self.map_recorded_ns / 1e9, "transformed": self.transformed,
                "tf_connections": [c.as_dict() for c in self.tf_connections],
                "organised": self.view is not None}


def _reader_errors() -> tuple[type[BaseException], ...]:
    """Exceptions ``rosbags`` and its storage back-ends raise on unreadable or corrupt bags."""
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError
    from rosbags.typesys import TypesysError

    return (AnyReaderError, Reader1Error, Reader2Error, SerdeError, TypesysError, sqlite3.Error,
            struct.error, EOFError, KeyError, IndexError, ValueError, TypeError, AssertionError,
            UnicodeDecodeError, OSError)


def topics_summary(reader: Any, roles: dict[str, str], limit: int = MAX_TOPICS) -> str:
    """``/points (sensor_msgs/msg/PointCloud2) [cloud], ..., /rosout (...) [ignored] and N more``:
    the bag's connections, marked with what reads them (``roles``: topic -> role for the map and
    cloud; usable tf connections are ``tf``), used ones first."""
    ros2 = bool(getattr(reader, "is2", False))
    entries: dict[tuple[str, str], str] = {}
    for c in reader.connections:
        if c.topic in TF_TOPICS:
            role = "ignored" if tf_connection_verdict(c, ros2) else "tf"
        else:
            wanted = {"map": MAP_TYPE, "cloud": CLOUD_TYPE}.get(roles.get(c.topic, ""))
            role = roles[c.topic] if wanted == c.msgtype else "ignored"
        entries.setdefault((c.topic, c.msgtype), role)
    ordered = sorted(entries.items(), key=lambda e: (e[1] == "ignored", e[0]))
    shown = ", ".join(f"{t} ({m}) [{r}]" for (t, m), r in ordered[:limit])
    rest = len(ordered) - limit
    return (f"{shown} and {rest} more" if rest > 0 else shown) or "none"


def _topic(reader: Any, topic: str, msgtype: str, path: Path, role: str,
           roles: dict[str, str]) -> list[Any]:
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        near = nearest_names(topic, sorted({c.topic for c in reader.connections}))
        hint = f"; nearest by name: {name_list(near)}" if near else ""
        raise BagError(f"bag {path} has no {role} topic {topic!r} "
                       f"(topics: {topics_summary(reader, roles)}){hint}")
    wrong = [c.msgtype for c in conns if c.msgtype != msgtype]
    if wrong:
        raise BagError(f"bag {path}: topic {topic!r} carries {wrong[0]}, expected {msgtype}")
    return conns


def _one(reader: Any, conns: list[Any], stamp: int) -> bytes:
    """Raw data of the message on ``conns`` recorded at ``stamp`` (the first such)."""
    for _, t, raw in reader.messages(connections=conns, start=stamp, stop=stamp + 1):
        return raw
    raise BagError("message vanished while reading")  # only if the bag changes under us


def read_bag_scene(
    path: str | Path, *, map_topic: str = "/map", cloud_topic: str = "/points",
    at_ns: int | None = None, tf_tolerance_s: float = 0.5,
) -> BagScene:
    """Read the map and one cloud from a bag and bring the cloud into the map's frame."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"bag not found: {path}")
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover - rosbags is a dependency
        raise BagError("reading bags needs the 'rosbags' package (pip install rosbags)") from None
    errors = _reader_errors()
    try:
        fallback = get_typestore(Stores.ROS1_NOETIC if path.suffix == ".bag" else Stores.ROS2_HUMBLE)
        with AnyReader([path], default_typestore=fallback) as reader:
            return _read(reader, path, map_topic, cloud_topic, at_ns, tf_tolerance_s)
    except BasePlacementError:
        raise
    except errors as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BagError(f"bag {path} cannot be read ({type(exc).__name__}: {detail})") from None


def _read(reader: Any, path: Path, map_topic: str, cloud_topic: str, at_ns: int | None,
          tf_tolerance_s: float) -> BagScene:
    roles = {map_topic: "map", cloud_topic: "cloud"}
    map_conns = _topic(reader, map_topic, MAP_TYPE, path, "map", roles)
    cloud_conns = _topic(reader, cloud_topic, CLOUD_TYPE, path, "cloud", roles)

    cloud_times = np.array([t for _, t, _ in reader.messages(connections=cloud_conns)], dtype=np.int64)
    if cloud_times.size == 0:
        raise BagError(f"bag {path}: cloud topic {cloud_topic!r} has no messages")
    chosen = int(cloud_times[-1] if at_ns is None else cloud_times[np.argmin(np.abs(cloud_times - at_ns))])

    map_times = np.array([t for _, t, _ in reader.messages(connections=map_conns)], dtype=np.int64)
    if map_times.size == 0:
        raise BagError(f"bag {path}: map topic {map_topic!r} has no messages")
    before = map_times[map_times <= chosen]
    map_time = int(before.max() if before.size else map_times.min())

    where = f"bag {path}"
    try:
        grid_msg = reader.deserialize(_one(reader, map_conns, map_time), map_conns[0].msgtype)
        grid = grid_from_msg(grid_msg)
        map_frame = frame_id(grid_msg, "OccupancyGrid") or "map"
        cloud_msg = reader.deserialize(_one(reader, cloud_conns, chosen), cloud_conns[0].msgtype)
        points = cloud_from_msg(cloud_msg)
        cloud_frame = frame_id(cloud_msg, "PointCloud2") or map_frame
        stamp = header_stamp_ns(cloud_msg, "PointCloud2")
    except BasePlacementError as exc:
        raise type(exc)(f"{where}: {exc}") from None

    transformed = cloud_frame != map_frame
    if not transformed:
        ros2 = bool(getattr(reader, "is2", False))
        unread = tuple(TfConnection(c.topic, c.msgtype, False,
                                    reason=tf_connection_verdict(c, ros2) or "not needed: the cloud is in the map frame")
                       for c in reader.connections if c.topic in TF_TOPICS)
        return BagScene(grid, points, map_frame, cloud_frame, stamp, chosen, map_time, False, unread,
                        cloud_view(cloud_msg, np.eye(4)))
    buffer, connections = read_tf(reader, where, tf_tolerance_s)
    try:
        T = buffer.lookup(map_frame, cloud_frame, stamp)
    except BasePlacementError as exc:
        raise type(exc)(f"{where}: cloud at {stamp / 1e9:.3f} s in frame {cloud_frame!r}: {exc}; "
                        f"{_tf_sources(connections)}") from None
    points = transform_points(points, T)
    return BagScene(grid, points, map_frame, cloud_frame, stamp, chosen, map_time, True,
                    tuple(connections), cloud_view(cloud_msg, T))


def _tf_sources(connections: list[TfConnection]) -> str:
    """``tf from /tf (tf2_msgs/msg/TFMessage, 120 messages); ignored: ...``, a few of each."""
    def entries(conns: list[TfConnection], what) -> str:
        return name_list([f"{c.topic} ({c.msgtype}, {what(c)})" for c in conns], 4, quote=False)

    used = [c for c in connections if c.used]
    ignored = [c for c in connections if not c.used]
    text = f"tf from {entries(used, lambda c: f'{c.messages} messages')}" if used else \
        "no tf connection was read"
    return text + (f"; ignored {entries(ignored, lambda c: c.reason)}" if ignored else "")


class RosbagsFactory:
    """Builds ``rosbags`` message objects of a typestore (ROS 1 or ROS 2 flavour) for
    :mod:`base_placement.ros.convert`; ``"pkg/Name"`` maps to ``"pkg/msg/Name"``."""

    def __init__(self, typestore: Any) -> None:
        self.store = typestore
        self.ros1 = any(name == "seq" for name, _ in typestore.fielddefs["std_msgs/msg/Header"][1])

    def _type(self, msgtype: str) -> Any:
        pkg, name = msgtype.split("/")[0], msgtype.split("/")[-1]
        return self.store.types[f"{pkg}/msg/{name}"]

    def new(self, msgtype: str, **fields: Any) -> Any:
        return self._type(msgtype)(**fields)

    def time(self, stamp_ns: int) -> Any:
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        return self._type("builtin_interfaces/Time")(sec=sec, nanosec=nsec)

    def header(self, frame_id: str, stamp_ns: int) -> Any:
        extra = {"seq": 0} if self.ros1 else {}
        return self._type("std_msgs/Header")(**extra, stamp=self.time(stamp_ns), frame_id=frame_id)

    def uint8s(self, data: np.ndarray) -> Any:
        return np.ascontiguousarray(data, dtype=np.uint8)

    def int8s(self, data: np.ndarray) -> Any:
        return np.ascontiguousarray(data, dtype=np.int8)

    def tf_message(self, transforms: list[Any], msgtype: str = TF_TYPE) -> Any:
        """A ``tf2_msgs/TFMessage``, or with ``msgtype="tf/msg/tfMessage"`` ROS 1's legacy type of
        the same definition (registering the type in the store when it lacks it)."""
        if msgtype not in self.store.types:
            from rosbags.typesys import get_types_from_msg

            self.store.register(get_types_from_msg(TF_MESSAGE_DEF, msgtype))
        return self.store.types[msgtype](transforms=transforms)


def write_bag(path: str | Path, records: list[tuple[str, int, Any]], *, storage: str,
              factory: RosbagsFactory, compression: str = "none",
              chunk_bytes: int | None = None) -> Path:
    """Write ``(topic, recorded_ns, message)`` records to a new bag; ``storage`` is ``"bag"``
    (ROS 1 file at ``path``), ``"db3"`` or ``"mcap"`` (a ROS 2 bag directory at ``path``).
    A ROS 1 bag's chunks are compressed with ``compression`` (``none``, ``bz2`` or ``lz4``) and
    closed once they hold ``chunk_bytes`` (rosbags' default, 1 MiB, if ``None``).

    Message types are taken from the message objects (``__msgtype__``); the bag embeds their
    definitions, so readers need no type store. Returns ``path``.
    """
    path = Path(path)
    if storage == "bag":
        from rosbags.rosbag1 import Writer

        writer, serialize = Writer(path), factory.store.serialize_ros1
        if compression not in ("none", "bz2", "lz4"):
            raise BagError(f"unknown ROS 1 bag compression {compression!r} (none, bz2 or lz4)")
        if compression != "none":
            writer.set_compression(Writer.CompressionFormat[compression.upper()])
        if chunk_bytes is not None:
            writer.chunk_threshold = int(chunk_bytes)
        add = lambda topic, typ: writer.add_connection(  # noqa: E731
            topic, typ, typestore=factory.store, latching=1 if topic in ("/map", "/tf_static") else None)
    elif storage in ("db3", "mcap"):
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer, serialize = Writer(path, version=9, storage_plugin=plugin), factory.store.serialize_cdr
        add = lambda topic, typ: writer.add_connection(topic, typ, typestore=factory.store)  # noqa: E731
    else:
        raise BagError(f"unknown bag storage {storage!r} (bag, db3 or mcap)")
    conns: dict[tuple[str, str], Any] = {}  # one connection per topic and type
    with writer:
        for topic, stamp, msg in sorted(records, key=lambda r: r[1]):
            typ = msg.__msgtype__
            if (topic, typ) not in conns:
                conns[topic, typ] = add(topic, typ)
            writer.write(conns[topic, typ], int(stamp), serialize(msg, typ))
    return path
