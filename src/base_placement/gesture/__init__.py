"""Gesture-based target selection (an adapter at the edge): hand landmarks from RGB frames
(MediaPipe, offline), a Scan / Point / Stop / none classifier (a small NumPy MLP trained on a
synthetic 3D hand and real recordings), the pointing ray in the image and in 3D (lifted with the
depth image), the object it points at, and the selection loop.

MediaPipe is imported only when a :class:`HandDetector` is created.
"""

from base_placement.gesture.landmarks import HandDetector, HandLandmarks, MissingDependencyError
from base_placement.gesture.mlp import GestureClassifier
from base_placement.gesture.pointing import Ray2D, pointing_ray, select_target
from base_placement.gesture.pointing3d import Pointer3D, Ray3D, lift_hand, pointing_ray_3d, select_target_3d
from base_placement.gesture.selection import (
    ClassifiedHand,
    GestureFrame,
    SelectionLoop,
    SelectionResult,
)

__all__ = [
    "ClassifiedHand",
    "GestureClassifier",
    "GestureFrame",
    "HandDetector",
    "HandLandmarks",
    "MissingDependencyError",
    "Pointer3D",
    "Ray2D",
    "Ray3D",
    "SelectionLoop",
    "SelectionResult",
    "lift_hand",
    "pointing_ray",
    "pointing_ray_3d",
    "select_target",
    "select_target_3d",
]
