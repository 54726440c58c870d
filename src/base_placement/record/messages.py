"""Plain data to Foxglove messages (``foxglove.messages``): frames, the grid, images, the cloud
coloured by height, boxes, lines and texts. Map frame, metres, radians; times in seconds.

Each function builds one message from NumPy arrays and core types, and knows nothing of where
they came from. Colours: accepted green, rejected red, detections blue, the route orange.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from foxglove import messages as fm

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D

MAP, BASE, CAMERA = "map", "base_link", "head_camera_optical_frame"
GREEN, RED, BLUE, ORANGE, WHITE, GREY = ((0.1, 0.8, 0.2, 1.0), (0.9, 0.15, 0.15, 1.0), (0.2, 0.45, 0.95, 1.0),
                                          (1.0, 0.55, 0.0, 1.0), (1.0, 1.0, 1.0, 1.0), (0.6, 0.6, 0.6, 1.0))


def stamp(t: float) -> fm.Timestamp:
    """``t`` seconds (>= 0) as a Foxglove timestamp."""
    ns = max(0, int(round(t * 1e9)))
    return fm.Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def color(rgba: Sequence[float], alpha: float | None = None) -> fm.Color:
    r, g, b, a = rgba
    return fm.Color(r=r, g=g, b=b, a=a if alpha is None else alpha)


def vec(x: float, y: float, z: float = 0.0) -> fm.Vector3:
    return fm.Vector3(x=float(x), y=float(y), z=float(z))


def yaw_quaternion(yaw: float) -> fm.Quaternion:
    return fm.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def matrix_quaternion(R: np.ndarray) -> fm.Quaternion:
    """The unit quaternion of a rotation matrix (3, 3), as a message."""
    x, y, z, w = quaternion_xyzw(R)
    return fm.Quaternion(x=x, y=y, z=z, w=w)


def quaternion_xyzw(R: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of a rotation matrix (3, 3) (SciPy's ``Rotation``)."""
    from scipy.spatial.transform import Rotation

    return tuple(float(v) for v in Rotation.from_matrix(np.asarray(R, dtype=float)).as_quat())


def pose(x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> fm.Pose:
    return fm.Pose(position=vec(x, y, z), orientation=yaw_quaternion(yaw))


def base_transform(t: float, p: Pose2D) -> fm.FrameTransform:
    """``map`` -> ``base_link`` for the base at ``p``."""
    return fm.FrameTransform(timestamp=stamp(t), parent_frame_id=MAP, child_frame_id=BASE,
                             translation=vec(p.x, p.y), rotation=yaw_quaternion(p.yaw))


def camera_transform(t: float, T_map_camera: np.ndarray) -> fm.FrameTransform:
    """``map`` -> the camera's optical frame (x right, y down, z forward)."""
    T = np.asarray(T_map_camera, dtype=float)
    return fm.FrameTransform(timestamp=stamp(t), parent_frame_id=MAP, child_frame_id=CAMERA,
                             translation=vec(*T[:3, 3]), rotation=matrix_quaternion(T[:3, :3]))


def grid(t: float, g: OccupancyGrid) -> fm.Grid:
    """The occupancy grid as a ``Grid`` of one uint8 field ``occupancy`` (0..100, 255 unknown):
    row-major from cell (0, 0) at the origin, turned by the origin's yaw, as nav_msgs/OccupancyGrid."""
    data = np.where(g.data < 0, 255, np.clip(g.data, 0, 100)).astype(np.uint8)
    return fm.Grid(timestamp=stamp(t), frame_id=MAP, pose=pose(g.origin[0], g.origin[1], yaw=g.origin_yaw),
                   column_count=int(g.width), cell_size=fm.Vector2(x=g.resolution, y=g.resolution),
                   row_stride=int(g.width), cell_stride=1,
                   fields=[fm.PackedElementField(name="occupancy", offset=0,
                                                 type=fm.PackedElementFieldNumericType.Uint8)],
                   data=data.tobytes())


def rgb_image(t: float, rgb: np.ndarray) -> fm.RawImage:
    img = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w = img.shape[:2]
    return fm.RawImage(timestamp=stamp(t), frame_id=CAMERA, width=w, height=h, encoding="rgb8",
                       step=3 * w, data=img.tobytes())


def depth_image(t: float, depth: np.ndarray) -> fm.RawImage:
    """Depth in metres as ``32FC1`` (invalid pixels NaN)."""
    d = np.asarray(depth, dtype=np.float32)
    d = np.where(np.isfinite(d) & (d > 0), d, np.nan).astype(np.float32)
    h, w = d.shape
    return fm.RawImage(timestamp=stamp(t), frame_id=CAMERA, width=w, height=h, encoding="32FC1",
                       step=4 * w, data=np.ascontiguousarray(d).tobytes())


def calibration(t: float, k: CameraIntrinsics) -> fm.CameraCalibration:
    """The pinhole model, no distortion (``plumb_bob`` with zeros)."""
    return fm.CameraCalibration(
        timestamp=stamp(t), frame_id=CAMERA, width=int(k.width), height=int(k.height),
        distortion_model="plumb_bob", D=[0.0] * 5, K=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P=[k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0])


def height_colours(z: np.ndarray) -> np.ndarray:
    """(N, 4) uint8 RGBA by height: blue at the lowest point through green to red at the
    highest (a perceptual ramp, so the table top and the objects on it stand apart)."""
    z = np.asarray(z, dtype=float)
    lo, hi = (float(z.min()), float(z.max())) if len(z) else (0.0, 1.0)
    u = (z - lo) / (hi - lo) if hi > lo else np.zeros_like(z)
    r = np.clip(1.5 - np.abs(4.0 * u - 3.0), 0.0, 1.0)
    g = np.clip(1.5 - np.abs(4.0 * u - 2.0), 0.0, 1.0)
    b = np.clip(1.5 - np.abs(4.0 * u - 1.0), 0.0, 1.0)
    rgba = np.column_stack([r, g, b, np.ones_like(u)])
    return (rgba * 255).round().astype(np.uint8)


_F32, _U8 = fm.PackedElementFieldNumericType.Float32, fm.PackedElementFieldNumericType.Uint8
_CLOUD_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                         ("blue", "u1"), ("alpha", "u1")])


def cloud(t: float, points: np.ndarray) -> fm.PointCloud:
    """Points (N, 3) in ``map`` with x, y, z (float32) and red, green, blue, alpha (uint8) by
    height (:func:`height_colours`)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    rows = np.zeros(len(pts), dtype=_CLOUD_DTYPE)
    rows["x"], rows["y"], rows["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    rgba = height_colours(pts[:, 2])
    rows["red"], rows["green"], rows["blue"], rows["alpha"] = rgba.T
    fields = [fm.PackedElementField(name=n, offset=_CLOUD_DTYPE.fields[n][1], type=_F32 if n in "xyz" else _U8)
              for n in _CLOUD_DTYPE.names]
    return fm.PointCloud(timestamp=stamp(t), frame_id=MAP, pose=pose(0.0, 0.0),
                         point_stride=_CLOUD_DTYPE.itemsize, fields=fields, data=rows.tobytes())


def cube(x: float, y: float, z: float, size: Sequence[float], rgba: Sequence[float], yaw: float = 0.0) -> fm.CubePrimitive:
    return fm.CubePrimitive(pose=pose(x, y, z, yaw), size=vec(*size), color=color(rgba))


def text(x: float, y: float, z: float, words: str, rgba: Sequence[float] = WHITE, size: float = 14.0) -> fm.TextPrimitive:
    return fm.TextPrimitive(pose=pose(x, y, z), billboard=True, font_size=size, scale_invariant=True,
                            color=color(rgba), text=words)


def polyline(points_xyz: np.ndarray, rgba: Sequence[float], thickness: float = 0.02,
             closed: bool = False) -> fm.LinePrimitive:
    pts = np.asarray(points_xyz, dtype=float).reshape(-1, 3)
    kind = fm.LinePrimitiveLineType.LineLoop if closed else fm.LinePrimitiveLineType.LineStrip
    return fm.LinePrimitive(type=kind, pose=pose(0.0, 0.0), thickness=thickness, scale_invariant=False,
                            points=[fm.Point3(x=p[0], y=p[1], z=p[2]) for p in pts], color=color(rgba))


def entity(t: float, ident: str, *, frame: str = MAP, **primitives) -> fm.SceneEntity:
    """A scene entity in ``frame`` holding the given primitive lists (cubes=[...], texts=[...])."""
    return fm.SceneEntity(timestamp=stamp(t), frame_id=frame, id=ident, **primitives)


def log(t: float, message: str, *, level: str = "info", name: str = "base_placement") -> fm.Log:
    levels = {"info": fm.LogLevel.Info, "warning": fm.LogLevel.Warning, "error": fm.LogLevel.Error}
    return fm.Log(timestamp=stamp(t), level=levels[level], message=message, name=name)


def image_points(t: float, points: np.ndarray, rgba: Sequence[float], *, kind: str = "points",
                 thickness: float = 2.0) -> fm.PointsAnnotation:
    """Pixels (N, 2) as points, a line strip or a closed polygon on the camera image."""
    types = {"points": fm.PointsAnnotationType.Points, "strip": fm.PointsAnnotationType.LineStrip,
             "loop": fm.PointsAnnotationType.LineLoop, "list": fm.PointsAnnotationType.LineList}
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return fm.PointsAnnotation(timestamp=stamp(t), type=types[kind],
                               points=[fm.Point2(x=p[0], y=p[1]) for p in pts],
                               outline_color=color(rgba), thickness=thickness)


def image_text(t: float, u: float, v: float, words: str, rgba: Sequence[float] = WHITE) -> fm.TextAnnotation:
    return fm.TextAnnotation(timestamp=stamp(t), position=fm.Point2(x=float(u), y=float(v)), text=words,
                             font_size=14.0, text_color=color(rgba), background_color=color((0, 0, 0, 0.6)))
