"""What the pipeline observes: an RGB-D :class:`Frame` as a camera gives it, and the
:class:`Target` perception (or the caller, with ground truth) makes of it.

Plain data shared by the pipeline (:mod:`base_placement.pipeline`) and the look from the stand
point (:mod:`base_placement.reobserve`). Map frame, metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from base_placement.core.camera import CameraIntrinsics
from base_placement.perception import DetectedObject


class Frame(Protocol):
    """An RGB-D frame: ``rgb`` (H, W, 3), ``depth`` (H, W) metres (0/NaN/inf invalid), the
    intrinsics and ``T_map_camera`` (optical frame -> map)."""

    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray


@dataclass(frozen=True, eq=False)
class Target:
    """The object to pick: centre ``position`` (3,), ``size`` (width across the camera's line of
    sight, depth along it, height), the points that belong to it (or None), where it came from
    (``detect`` | ``truth``), the detection, and its ``footprint`` (length, width, yaw: the sides
    of its oriented rectangle, the length side at ``yaw`` rad in map) when it is known to be one."""

    position: np.ndarray
    size: tuple[float, float, float]
    points: np.ndarray | None = None
    source: str = "truth"
    detection: DetectedObject | None = None
    footprint: tuple[float, float, float] | None = None

    @classmethod
    def from_detection(cls, obj: DetectedObject) -> Target:
        """A detected object as a target, sized by its measured footprint (width across and
        depth along the line of sight); a rectangular footprint also gives its sides and yaw."""
        fp = obj.footprint
        rect = None if fp is None or fp.kind != "rectangle" else (fp.length, fp.width, fp.yaw)
        return cls(np.asarray(obj.position, float), tuple(float(v) for v in obj.extent), obj.points,
                   "detect", obj, rect)

    def pickup_options(self) -> dict:
        """The size the pickup is told: the footprint's (length, width, height) and its yaw when
        the footprint is a rectangle (a top grasp then closes across its narrow side), else
        (width, depth, height)."""
        if self.footprint is None:
            return {"object_size": tuple(self.size)}
        length, width, yaw = self.footprint
        return {"object_size": (length, width, float(self.size[2])), "object_yaw": yaw}

    @property
    def planner_size(self) -> tuple[float, float]:
        """(width, height), as Algorithm 1 takes it."""
        return (float(self.size[0]), float(self.size[2]))
