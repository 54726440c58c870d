"""Perception from RGB-D: the supporting plane and the objects standing on it (an adapter at the
edge: OpenCV's labelling and morphology are used here, never in ``core``)."""

from base_placement.perception.detect import FrameInputError, detect_objects, localize_in_bbox
from base_placement.perception.params import DetectionParams
from base_placement.perception.types import DetectedObject, Detections, SupportPlane

__all__ = ["DetectedObject", "DetectionParams", "Detections", "FrameInputError", "SupportPlane",
           "detect_objects", "localize_in_bbox"]
