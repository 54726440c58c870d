"""Gesture-based target selection (an adapter at the edge): hand landmarks from RGB frames
(MediaPipe, offline), a Scan / Point / Stop / none classifier (a small NumPy MLP trained on a
synthetic 3D hand), the pointing ray, the first box it hits, and the selection loop.

MediaPipe is imported only when a :class:`HandDetector` is created.
"""

from base_placement.gesture.landmarks import HandDetector, HandLandmarks, MissingDependencyError
from base_placement.gesture.mlp import GestureClassifier
from base_placement.gesture.pointing import Ray2D, pointing_ray, select_target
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
    "Ray2D",
    "SelectionLoop",
    "SelectionResult",
    "pointing_ray",
    "select_target",
]
