"""Labelled hand rows from a video: the user says which gesture each stretch of time shows.

``segments`` are ``(start_s, label)`` pairs, in increasing time: from each start until the next
(the last until the video ends) every frame with a hand gives one row, the landmarks (21, 2) in
pixels (u right, v down) of the hand MediaPipe is surest of, labelled with that segment's label.
Frames before the first start are skipped. Times are the container's (frame index / fps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from base_placement.core.errors import FileFormatError, InvalidParameterError


def parse_segments(text: str, known: tuple[str, ...]) -> tuple[tuple[float, str], ...]:
    """``"0:scan,4.5:point,9:none"`` -> ((0.0, "scan"), (4.5, "point"), (9.0, "none")); the
    labels must be among ``known`` and the times finite, non-negative and increasing."""
    segs = []
    for part in text.split(","):
        t, sep, label = part.strip().partition(":")
        try:
            start = float(t)
        except ValueError:
            start = float("nan")
        label = label.strip()
        if not sep or not np.isfinite(start) or start < 0.0 or not label:
            raise InvalidParameterError(f"--segments {text!r}: give START_S:LABEL,... e.g. 0:scan,4.5:point")
        if label not in known:
            raise InvalidParameterError(f"--segments: label {label!r} is not among {', '.join(known)}")
        segs.append((start, label))
    if any(b[0] <= a[0] for a, b in zip(segs, segs[1:])):
        raise InvalidParameterError(f"--segments {text!r}: the start times must increase")
    return tuple(segs)


def label_at(segments: tuple[tuple[float, str], ...], t: float) -> str | None:
    """The label of the segment that time ``t`` (s) falls in, None before the first."""
    label = None
    for start, name in segments:
        if t >= start:
            label = name
    return label


def video_rows(path: str | Path, segments: tuple[tuple[float, str], ...], *,
               mirrored: bool = False) -> tuple[np.ndarray, list[str]]:
    """``(landmarks (N, 21, 2) pixels, labels (N,))`` of the video's frames that show a hand."""
    import cv2

    from base_placement.gesture.landmarks import HandDetector
    from base_placement.io import validate as files
    from base_placement.io.quiet import captured_c_output

    files.input_file(Path(path), "--video")
    with captured_c_output():
        cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise FileFormatError(f"--video {path}: cannot be opened as a video")
    fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
    pts, names, frames = [], [], 0
    try:
        with HandDetector("video", mirrored=mirrored, max_hands=1) as detector:
            while True:
                with captured_c_output():
                    ok, bgr = cap.read()
                if not ok:
                    break
                t = frames / fps
                frames += 1
                label = label_at(segments, t)
                hands = detector.detect_video(np.ascontiguousarray(bgr[..., ::-1]), int(round(t * 1000)))
                if label is None or not hands:
                    continue
                best = max(hands, key=lambda h: h.score)
                pts.append(best.points)
                names.append(label)
    finally:
        cap.release()
    if frames == 0:
        raise FileFormatError(f"--video {path}: no frames could be decoded")
    if not pts:
        raise FileFormatError(f"--video {path}: no hand found in the labelled segments ({frames} frames)")
    return np.stack(pts), names
