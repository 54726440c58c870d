"""Conversions between ROS messages and the core's types, shared by the ROS 1 node and the bags.

Messages are duck-typed: anything with the fields of the ROS message works, so the same code
reads rospy messages (``secs``/``nsecs`` stamps, ``bytes`` data) and ``rosbags``' deserialised
ROS 1 and ROS 2 messages (``sec``/``nanosec`` stamps, NumPy arrays). Building messages goes
through a small :class:`MessageFactory` that each side implements.

* ``nav_msgs/OccupancyGrid`` <-> :class:`~base_placement.core.grid.OccupancyGrid` (same row-major
  layout, cell (0, 0) at ``info.origin``, the grid turned by the origin's yaw as map_server and
  Nav2 place it). An origin with roll or pitch (a grid not in the floor plane) is refused with a
  :class:`~base_placement.core.errors.MapError`.
* ``sensor_msgs/PointCloud2`` -> (N, 3) points, for any field layout: x/y/z float32 or float64 at
  any offsets, any ``point_step`` and ``row_step`` padding, either endianness. The points are read
  through a NumPy structured dtype laid over the message's buffer (no copy); when x, y, z are
  adjacent fields of one type and rows are unpadded, :func:`cloud_xyz_view` is a plain (N, 3)
  view of the buffer. Invalid points (NaN, inf, as in ``is_dense: false`` clouds) are kept as
  rows for the planner to drop and count.
* ``geometry_msgs`` poses and transforms <-> 4x4 homogeneous matrices and
  :class:`~base_placement.core.pose.Pose2D`.

Every malformed message raises :class:`MessageError` (a :class:`BasePlacementError`) naming the
field; nothing else escapes.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from base_placement.core.errors import InvalidInputError, MapError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D


class MessageError(InvalidInputError):
    """A ROS message is malformed or not of the expected type (the message names the field)."""


# sensor_msgs/PointField datatypes -> NumPy type codes (without byte order)
POINT_FIELD_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
FLOAT32, FLOAT64 = 7, 8
#: Largest cloud accepted (points); guards against headers that claim absurd sizes.
MAX_POINTS = 200_000_000


class MessageFactory(Protocol):
    """Builds messages of one ROS flavour (rospy classes, a ``rosbags`` typestore, ...)."""

    def new(self, msgtype: str, **fields: Any) -> Any:
        """A message of ``msgtype`` (``"pkg/Name"``) with every field given."""

    def time(self, stamp_ns: int) -> Any:
        """A time stamp of ``stamp_ns`` nanoseconds."""

    def header(self, frame_id: str, stamp_ns: int) -> Any:
        """A ``std_msgs/Header``."""

    def uint8s(self, data: np.ndarray) -> Any:
        """A ``uint8[]`` field from a uint8 array."""

    def int8s(self, data: np.ndarray) -> Any:
        """An ``int8[]`` field from an int8 array."""


def _field(msg: Any, name: str, what: str) -> Any:
    try:
        return getattr(msg, name)
    except AttributeError:
        raise MessageError(f"{what} has no field {name!r} (got {type(msg).__name__})") from None


def _number(msg: Any, name: str, what: str) -> float:
    value = _field(msg, name, what)
    try:
        out = float(value)
    except (TypeError, ValueError, OverflowError):
        raise MessageError(f"{what}.{name} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise MessageError(f"{what}.{name} must be finite, got {out}")
    return out


def _count(msg: Any, name: str, what: str, maximum: int = 2**32) -> int:
    value = _field(msg, name, what)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise MessageError(f"{what}.{name} must be an integer, got {value!r}")
    if not 0 <= int(value) <= maximum:
        raise MessageError(f"{what}.{name} must be in 0..{maximum}, got {value}")
    return int(value)


def frame_id(msg: Any, what: str = "message") -> str:
    """The message's ``header.frame_id`` without a leading ``/`` (ROS 1 style ``/map`` == ``map``)."""
    frame = _field(_field(msg, "header", what), "frame_id", f"{what}.header")
    if not isinstance(frame, str):
        raise MessageError(f"{what}.header.frame_id must be a string, got {frame!r}")
    return frame.lstrip("/")


def stamp_to_ns(stamp: Any, what: str = "stamp") -> int:
    """Nanoseconds of a ROS time: rospy ``Time`` (``secs``, ``nsecs``) or ``rosbags``' (``sec``, ``nanosec``)."""
    for sec_name, nsec_name in (("sec", "nanosec"), ("secs", "nsecs")):
        if hasattr(stamp, sec_name) and hasattr(stamp, nsec_name):
            sec, nsec = getattr(stamp, sec_name), getattr(stamp, nsec_name)
            if not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                       for v in (sec, nsec)):
                raise MessageError(f"{what} must hold integer seconds and nanoseconds")
            return int(sec) * 1_000_000_000 + int(nsec)
    raise MessageError(f"{what} is not a ROS time (got {type(stamp).__name__})")


def header_stamp_ns(msg: Any, what: str = "message") -> int:
    """Nanoseconds of the message's ``header.stamp``."""
    return stamp_to_ns(_field(_field(msg, "header", what), "stamp", f"{what}.header"),
                       f"{what}.header.stamp")


# -- poses and transforms ---------------------------------------------------------------------

def quaternion_to_matrix(q: Any, what: str = "orientation") -> np.ndarray:
    """3x3 rotation of a ``geometry_msgs/Quaternion`` (x, y, z, w); normalised, must be non-zero."""
    xyzw = np.array([_number(q, k, what) for k in ("x", "y", "z", "w")])
    if not np.abs(xyzw).max() > 1e-9:
        raise MessageError(f"{what} is not a rotation (zero quaternion)")
    return quaternions_to_matrices(xyzw[None])[0]


def quaternions_to_matrices(xyzw: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations of (N, 4) quaternions ``x, y, z, w`` (finite, non-zero, any norm).

    Each row is scaled by its largest component first (so huge components do not overflow the
    norm), then normalised; the norm is a dot product per row, as ``np.linalg.norm`` of one row
    computes it, so a row gives the same bits alone or in a batch.
    """
    q = np.asarray(xyzw, dtype=np.float64).reshape(-1, 4)
    q = q / np.abs(q).max(axis=1, keepdims=True)
    norms = np.sqrt(np.matmul(q[:, None, :], q[:, :, None])[:, 0])
    return Rotation.from_quat(q / norms).as_matrix().reshape(-1, 3, 3)


def _vector(v: Any, what: str) -> np.ndarray:
    return np.array([_number(v, k, what) for k in ("x", "y", "z")])


def pose_to_matrix(pose: Any, what: str = "pose") -> np.ndarray:
    """4x4 homogeneous matrix of a ``geometry_msgs/Pose`` (``position``, ``orientation``)."""
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(_field(pose, "orientation", what), f"{what}.orientation")
    T[:3, 3] = _vector(_field(pose, "position", what), f"{what}.position")
    return T


def transform_to_matrix(transform: Any, what: str = "transform") -> np.ndarray:
    """4x4 matrix of a ``geometry_msgs/Transform`` (``translation``, ``rotation``): child -> parent."""
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(_field(transform, "rotation", what), f"{what}.rotation")
    T[:3, 3] = _vector(_field(transform, "translation", what), f"{what}.translation")
    return T


def matrix_to_pose2d(T: np.ndarray) -> Pose2D:
    """The planar pose (x, y, yaw of the x axis) of a 4x4 matrix, REP 103 (z up)."""
    T = np.asarray(T, dtype=float)
    return Pose2D(T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0]))


def pose2d_to_matrix(pose: Pose2D, z: float = 0.0) -> np.ndarray:
    """4x4 matrix of a planar pose at height ``z``."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = (pose.x, pose.y, z)
    return T


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of a rotation by ``yaw`` radians about z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def matrix_to_pose(T: np.ndarray, factory: MessageFactory) -> Any:
    """A ``geometry_msgs/Pose`` of a 4x4 matrix."""
    T = np.asarray(T, dtype=float)
    x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
    return factory.new(
        "geometry_msgs/Pose",
        position=factory.new("geometry_msgs/Point", x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
        orientation=factory.new("geometry_msgs/Quaternion", x=float(x), y=float(y), z=float(z), w=float(w)),
    )


def pose2d_to_pose(pose: Pose2D, factory: MessageFactory, z: float = 0.0) -> Any:
    """A ``geometry_msgs/Pose`` of a planar pose at height ``z``."""
    qx, qy, qz, qw = yaw_to_quaternion(pose.yaw)
    return factory.new(
        "geometry_msgs/Pose",
        position=factory.new("geometry_msgs/Point", x=pose.x, y=pose.y, z=float(z)),
        orientation=factory.new("geometry_msgs/Quaternion", x=qx, y=qy, z=qz, w=qw),
    )


def matrix_to_transform(T: np.ndarray, factory: MessageFactory) -> Any:
    """A ``geometry_msgs/Transform`` of a 4x4 matrix."""
    T = np.asarray(T, dtype=float)
    x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
    return factory.new(
        "geometry_msgs/Transform",
        translation=factory.new("geometry_msgs/Vector3", x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
        rotation=factory.new("geometry_msgs/Quaternion", x=float(x), y=float(y), z=float(z), w=float(w)),
    )


# -- occupancy grids --------------------------------------------------------------------------

def grid_from_msg(msg: Any) -> OccupancyGrid:
    """An :class:`OccupancyGrid` from a ``nav_msgs/OccupancyGrid`` (row-major, row 0 lowest y).

    The grid is turned by the origin's yaw; the origin must not roll or pitch; its z is ignored.
    """
    what = "OccupancyGrid"
    info = _field(msg, "info", what)
    width = _count(info, "width", f"{what}.info")
    height = _count(info, "height", f"{what}.info")
    resolution = _number(info, "resolution", f"{what}.info")
    origin = pose_to_matrix(_field(info, "origin", f"{what}.info"), f"{what}.info.origin")
    R = origin[:3, :3]
    if not np.allclose(R[2], [0.0, 0.0, 1.0], atol=1e-6):
        raise MapError(f"{what}.info.origin rolls or pitches the grid out of the floor plane "
                       "(only a yaw about z is a map's rotation)")
    yaw = math.atan2(R[1, 0], R[0, 0]) if not np.allclose(R, np.eye(3), atol=1e-12) else 0.0
    if width * height == 0:
        raise MapError(f"{what} is empty ({width} x {height} cells)")
    if width * height > MAX_POINTS:
        raise MapError(f"{what} is too large ({width} x {height} cells)")
    data = _field(msg, "data", what)
    try:
        values = np.asarray(data)
        if values.dtype.kind not in "iu":
            values = np.asarray(data, dtype=np.int64)
    except (TypeError, ValueError, OverflowError):
        raise MessageError(f"{what}.data must be a sequence of integers") from None
    if values.ndim != 1 or values.size != width * height:
        raise MessageError(
            f"{what}.data holds {values.size} values, but info says {width} x {height} = "
            f"{width * height} cells"
        )
    values = values.astype(np.int64, copy=False)
    if values.size and (values.min() < -1 or values.max() > 100):
        bad = values[(values < -1) | (values > 100)][0]
        raise MapError(f"{what}.data values must be -1 (unknown) or 0..100, got {bad}")
    return OccupancyGrid(values.reshape(height, width), resolution, (origin[0, 3], origin[1, 3]),
                         origin_yaw=yaw)


def grid_to_msg(grid: OccupancyGrid, factory: MessageFactory, *, frame: str = "map",
                stamp_ns: int = 0) -> Any:
    """A ``nav_msgs/OccupancyGrid`` of ``grid`` (frame ``frame``; the origin's yaw the grid's turn)."""
    info = factory.new(
        "nav_msgs/MapMetaData",
        map_load_time=factory.time(stamp_ns), resolution=float(grid.resolution),
        width=grid.width, height=grid.height,
        origin=pose2d_to_pose(Pose2D(*grid.origin, grid.origin_yaw), factory),
    )
    return factory.new("nav_msgs/OccupancyGrid", header=factory.header(frame, stamp_ns), info=info,
                       data=factory.int8s(np.ascontiguousarray(grid.data, dtype=np.int8).ravel()))


# -- point clouds -----------------------------------------------------------------------------

def _buffer(data: Any, what: str) -> memoryview:
    if isinstance(data, np.ndarray):
        if data.dtype.itemsize != 1:
            raise MessageError(f"{what} must be bytes (uint8[]), got dtype {data.dtype}")
        data = np.ascontiguousarray(data)
    elif isinstance(data, (list, tuple)):
        try:
            data = np.asarray(data, dtype=np.uint8)
        except (TypeError, ValueError, OverflowError):
            raise MessageError(f"{what} must hold bytes (0..255)") from None
    try:
        return memoryview(data).cast("B")
    except (TypeError, ValueError):
        raise MessageError(f"{what} must be bytes (uint8[]), got {type(data).__name__}") from None


def cloud_dtype(msg: Any) -> np.dtype:
    """The structured dtype (fields ``x``, ``y``, ``z``; itemsize ``point_step``) of a PointCloud2."""
    what = "PointCloud2"
    point_step = _count(msg, "point_step", what)
    if point_step == 0:
        raise MessageError(f"{what}.point_step must be positive")
    big = _field(msg, "is_bigendian", what)
    if not isinstance(big, (bool, int, np.bool_, np.integer)):
        raise MessageError(f"{what}.is_bigendian must be a bool, got {big!r}")
    order = ">" if big else "<"
    fields = _field(msg, "fields", what)
    try:
        fields = list(fields)
    except TypeError:
        raise MessageError(f"{what}.fields must be a list of PointField") from None
    found: dict[str, tuple[str, int]] = {}
    for i, f in enumerate(fields):
        name = _field(f, "name", f"{what}.fields[{i}]")
        if name not in ("x", "y", "z"):
            continue
        if name in found:
            raise MessageError(f"{what}.fields names {name!r} twice")
        fw = f"{what}.fields[{i}] ({name})"
        datatype = _count(f, "datatype", fw, 255)
        offset = _count(f, "offset", fw)
        count = _count(f, "count", fw)
        if datatype not in (FLOAT32, FLOAT64):
            raise MessageError(f"{fw} must be FLOAT32 (7) or FLOAT64 (8), got datatype {datatype}")
        if count > 1:
            raise MessageError(f"{fw} must have count 1, got {count}")
        code = POINT_FIELD_TYPES[datatype]
        if offset + int(code[1]) > point_step:
            raise MessageError(f"{fw} at offset {offset} does not fit in point_step {point_step}")
        found[name] = (order + code, offset)
    missing = [n for n in ("x", "y", "z") if n not in found]
    if missing:
        names = [getattr(f, "name", "?") for f in fields]
        raise MessageError(f"{what} has no field(s) {', '.join(missing)} (fields: {names})")
    names = ("x", "y", "z")
    try:
        return np.dtype({"names": list(names), "formats": [found[n][0] for n in names],
                         "offsets": [found[n][1] for n in names], "itemsize": point_step})
    except ValueError as exc:  # overlapping fields
        raise MessageError(f"{what} fields x, y, z overlap: {exc}") from None


def _cloud_layout(msg: Any) -> tuple[np.dtype, int, int, int, memoryview]:
    """``(dtype, height, width, row_step, buffer)`` of a PointCloud2, checked against its data."""
    what = "PointCloud2"
    dtype = cloud_dtype(msg)
    height = _count(msg, "height", what)
    width = _count(msg, "width", what)
    row_step = _count(msg, "row_step", what)
    if height * width > MAX_POINTS:
        raise MessageError(f"{what} claims {height} x {width} points, more than {MAX_POINTS}")
    buf = _buffer(_field(msg, "data", what), f"{what}.data")
    if height * width == 0:
        return dtype, height, width, row_step, buf
    if height > 1 and row_step < width * dtype.itemsize:
        raise MessageError(
            f"{what}.row_step {row_step} is shorter than width x point_step = "
            f"{width} x {dtype.itemsize}"
        )
    needed = (height - 1) * row_step + width * dtype.itemsize
    if len(buf) < needed:
        raise MessageError(f"{what}.data holds {len(buf)} bytes, the layout needs {needed}")
    return dtype, height, width, row_step, buf


def cloud_structured_view(msg: Any) -> np.ndarray:
    """Zero-copy structured view (height, width) of a PointCloud2's points (fields x, y, z)."""
    dtype, height, width, row_step, buf = _cloud_layout(msg)
    if height * width == 0:
        return np.zeros((height, width), dtype=dtype)
    return np.ndarray((height, width), dtype=dtype, buffer=buf,
                      strides=(row_step if height > 1 else width * dtype.itemsize, dtype.itemsize))


def cloud_xyz_view(msg: Any) -> np.ndarray:
    """The cloud's points as an (N, 3) array in the fields' own type (N = height x width).

    A read-only view of the message's buffer (no copy) when x, y, z are adjacent fields of one
    type in that order and rows are unpadded (or there is one row); otherwise a compact copy
    gathered through the structured view.
    """
    dtype, height, width, row_step, buf = _cloud_layout(msg)
    types = [dtype.fields[n][0] for n in "xyz"]
    offs = [dtype.fields[n][1] for n in "xyz"]
    size = types[0].itemsize
    same_type = types[0] == types[1] == types[2]
    adjacent = offs == [offs[0], offs[0] + size, offs[0] + 2 * size]
    compact_rows = height <= 1 or row_step == width * dtype.itemsize
    n = height * width
    if n and same_type and adjacent and compact_rows:
        return np.ndarray((n, 3), dtype=types[0], buffer=buf, offset=offs[0],
                          strides=(dtype.itemsize, size))
    view = cloud_structured_view(msg).reshape(-1)
    out = np.empty((n, 3), dtype=np.result_type(*types).newbyteorder("="))
    for i, name in enumerate("xyz"):
        out[:, i] = view[name]
    return out


def cloud_from_msg(msg: Any) -> np.ndarray:
    """A ``sensor_msgs/PointCloud2`` as an (N, 3) float64 array (message frame, metres).

    Non-finite points (``is_dense: false`` clouds mark invalid returns with NaN) are kept; the
    planner drops and counts them.
    """
    return np.asarray(cloud_xyz_view(msg), dtype=np.float64)


def cloud_in_frame(msg: Any, T: np.ndarray) -> np.ndarray:
    """A ``sensor_msgs/PointCloud2``'s points (N, 3) float64 under the 4 x 4 transform ``T``
    (``T_target_msgframe``; metres): the values of
    ``transform_points(cloud_from_msg(msg), T)``, the rotation as one matrix product and the
    translation added column by column (NumPy's broadcast add over rows of three is about 5x
    slower), into one array."""
    T = np.asarray(T, dtype=np.float64)
    points = cloud_from_msg(msg) @ T[:3, :3].T
    for j in range(3):
        points[:, j] += T[j, 3]
    return points


def cloud_to_msg(points: np.ndarray, factory: MessageFactory, *, frame: str = "map",
                 stamp_ns: int = 0, float64: bool = False) -> Any:
    """A ``sensor_msgs/PointCloud2`` of (N, 3) points in one row: x, y, z float32 padded to
    16 bytes a point (PCL's layout), or with ``float64`` three doubles (24 bytes, exact)."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InvalidInputError(f"cloud must be an N x 3 array, got shape {pts.shape}")
    code, size, step = ("<f8", 8, 24) if float64 else ("<f4", 4, 16)
    packed = np.zeros((len(pts), step // size), dtype=code)
    packed[:, :3] = pts
    fields = [factory.new("sensor_msgs/PointField", name=n, offset=size * i,
                          datatype=FLOAT64 if float64 else FLOAT32, count=1)
              for i, n in enumerate("xyz")]
    return factory.new(
        "sensor_msgs/PointCloud2", header=factory.header(frame, stamp_ns), height=1,
        width=len(pts), fields=fields, is_bigendian=False, point_step=step, row_step=step * len(pts),
        data=factory.uint8s(packed.view(np.uint8).ravel()),
        is_dense=bool(np.isfinite(pts).all()),
    )
