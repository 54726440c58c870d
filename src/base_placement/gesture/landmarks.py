"""Hand landmarks from RGB frames with MediaPipe's bundled hand models, offline.

``mediapipe==0.10.21`` bundles ``palm_detection_full.tflite`` and ``hand_landmark_full.tflite``;
the Tasks API's ``HandLandmarker`` wants a ``.task`` bundle (an uncompressed zip holding them as
``hand_detector.tflite`` and ``hand_landmarks_detector.tflite``), which is assembled here in memory
and handed over as a buffer: nothing is downloaded and nothing is written to disk.

Pixels: u right (column), v down (row), in the frame's own resolution. MediaPipe names handedness
as if the frame were mirrored (a selfie camera); ``mirrored=False`` (a robot's camera) swaps its
labels so that ``handedness`` is the person's real hand. Mediapipe's native logging is silenced
(GLOG/TF environment variables before import, and its stderr chatter while models load).
"""

from __future__ import annotations

import io
import os
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from base_placement.core.errors import BasePlacementError, InvalidInputError, InvalidParameterError

os.environ.setdefault("GLOG_minloglevel", "2")
os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "3")

MEDIAPIPE_PIN = "mediapipe==0.10.21"
_BUNDLED = {"hand_detector.tflite": "modules/palm_detection/palm_detection_full.tflite",
            "hand_landmarks_detector.tflite": "modules/hand_landmark/hand_landmark_full.tflite"}


class MissingDependencyError(BasePlacementError):
    """An optional third-party package (or its bundled model files) is not available."""


@dataclass(frozen=True, eq=False)
class HandLandmarks:
    """One detected hand: ``points`` (21, 2) pixels (u right, v down; MediaPipe's landmark order),
    ``handedness`` ("left" or "right", the person's hand), the detector's ``score`` in [0, 1] and
    MediaPipe's ``world`` landmarks (21, 3): metres about the hand's centre, x right, y down, z
    away from the camera (None if MediaPipe gave none)."""

    points: np.ndarray
    handedness: str
    score: float
    world: np.ndarray | None = None


def _mediapipe():
    try:
        import mediapipe as mp
    except ImportError as exc:
        raise MissingDependencyError(
            f"hand landmarks need MediaPipe: pip install '{MEDIAPIPE_PIN}' ({exc})") from None
    return mp


def hand_task_bundle() -> bytes:
    """The HandLandmarker ``.task`` bundle (bytes) built from MediaPipe's bundled models."""
    mp = _mediapipe()
    root = Path(mp.__file__).parent
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as z:
        for name, rel in _BUNDLED.items():
            if not (root / rel).is_file():
                raise MissingDependencyError(
                    f"mediapipe {getattr(mp, '__version__', '?')} ships no {rel}; "
                    f"pip install '{MEDIAPIPE_PIN}' (the newest release that bundles the hand models)")
            z.write(root / rel, name)
    return buf.getvalue()


@contextmanager
def _quiet_stderr():
    """Silence native (C++) writes to stderr, e.g. TFLite's 'Created delegate' lines."""
    try:
        fd = os.dup(2)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(fd, 2)
    finally:
        os.close(fd)


def as_rgb_frame(image: np.ndarray) -> np.ndarray:
    """Validate an (H, W, 3) uint8 RGB frame (an alpha channel is dropped)."""
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] not in (3, 4) or a.dtype != np.uint8 or min(a.shape[:2]) < 8:
        raise InvalidInputError(f"expected an (H, W, 3) uint8 RGB image, got {a.shape} {a.dtype}")
    return np.ascontiguousarray(a[..., :3])


class HandDetector:
    """MediaPipe HandLandmarker over RGB uint8 frames.

    ``mode="image"``: independent photographs (:meth:`detect`); ``mode="video"``: frames of one
    stream with increasing timestamps (:meth:`detect_video`), which lets MediaPipe track hands.
    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, mode: Literal["image", "video"] = "image", *, max_hands: int = 2,
                 min_detection_confidence: float = 0.5, min_presence_confidence: float = 0.5,
                 min_tracking_confidence: float = 0.5, mirrored: bool = False) -> None:
        if mode not in ("image", "video"):
            raise InvalidParameterError(f"mode must be image or video, got {mode!r}")
        if max_hands < 1:
            raise InvalidParameterError(f"max_hands must be >= 1, got {max_hands}")
        for name, v in (("min_detection_confidence", min_detection_confidence),
                        ("min_presence_confidence", min_presence_confidence),
                        ("min_tracking_confidence", min_tracking_confidence)):
            if not 0.0 <= v <= 1.0:
                raise InvalidParameterError(f"{name} must be in [0, 1], got {v}")
        mp = _mediapipe()
        from mediapipe.tasks.python import BaseOptions, vision

        self._mp, self.mode, self.mirrored = mp, mode, mirrored
        running = vision.RunningMode.IMAGE if mode == "image" else vision.RunningMode.VIDEO
        options = vision.HandLandmarkerOptions(
            base_options=BaseOptions(model_asset_buffer=hand_task_bundle()), running_mode=running,
            num_hands=max_hands, min_hand_detection_confidence=min_detection_confidence,
            min_hand_presence_confidence=min_presence_confidence,
            min_tracking_confidence=min_tracking_confidence)
        with _quiet_stderr():
            self._landmarker = vision.HandLandmarker.create_from_options(options)
        self._first = True
        self._last_ts = -1

    def __enter__(self) -> HandDetector:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._landmarker is not None:
            self._landmarker.close()
            self._landmarker = None

    def _run(self, image: np.ndarray, timestamp_ms: int | None) -> list[HandLandmarks]:
        if self._landmarker is None:
            raise InvalidParameterError("the hand detector is closed")
        rgb = as_rgb_frame(image)
        mp_image = self._mp.Image(image_format=self._mp.ImageFormat.SRGB, data=rgb)
        with _quiet_stderr() if self._first else _null():
            if timestamp_ms is None:
                result = self._landmarker.detect(mp_image)
            else:
                result = self._landmarker.detect_for_video(mp_image, timestamp_ms)
        self._first = False
        h, w = rgb.shape[:2]
        hands = []
        worlds = list(getattr(result, "hand_world_landmarks", None) or [])
        for i, (marks, cats) in enumerate(zip(result.hand_landmarks, result.handedness)):
            pts = np.array([[p.x * w, p.y * h] for p in marks], dtype=np.float64)
            side = cats[0].category_name.lower()
            if not self.mirrored:
                side = {"left": "right", "right": "left"}.get(side, side)
            world = (np.array([[p.x, p.y, p.z] for p in worlds[i]], dtype=np.float64)
                     if i < len(worlds) and len(worlds[i]) == 21 else None)
            hands.append(HandLandmarks(pts, side, float(cats[0].score), world))
        return hands

    def detect(self, image: np.ndarray) -> list[HandLandmarks]:
        """Hands in one RGB uint8 image (``mode="image"``)."""
        if self.mode != "image":
            raise InvalidParameterError("detect() needs mode='image'; use detect_video() for streams")
        return self._run(image, None)

    def detect_video(self, image: np.ndarray, timestamp_ms: int) -> list[HandLandmarks]:
        """Hands in one frame of a stream (``mode="video"``); timestamps must increase."""
        if self.mode != "video":
            raise InvalidParameterError("detect_video() needs mode='video'")
        ts = int(timestamp_ms)
        if ts <= self._last_ts:
            ts = self._last_ts + 1  # MediaPipe refuses repeated timestamps (e.g. rounded video times)
        self._last_ts = ts
        return self._run(image, ts)


@contextmanager
def _null():
    yield
