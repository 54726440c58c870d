"""The gesture selection loop: Scan -> detect objects -> Point -> the pointed-at detection.

A pure state machine over classified frames (no MediaPipe, no camera): each
:class:`GestureFrame` carries a time stamp and the hands seen in it (label, confidence,
landmarks). A gesture counts once it is *stable*: at least ``min_count`` of the last ``window``
frames show it, so one misclassified frame neither triggers nor resets anything.

States: ``wait_scan`` -> (stable scan: ``detect()`` is called back) -> ``wait_point`` -> (stable
point whose ray hits a box: the ray of the pointing hand's landmarks averaged over the window's
pointing frames) -> ``selected``.
With a :class:`~base_placement.gesture.pointing3d.Pointer3D` the point is aimed in 3D instead:
the pointing frames' depth images (and the hands' MediaPipe world landmarks) lift the index
finger to 3D and the object whose points the 3D ray passes closest to by angle, with a margin
against the second, is selected; with no depth at the hand the loop falls back to the image ray.
The result says which was used (``pointing``: ``"3d"`` or ``"image"``).
A stable stop cancels in any state; no selection within ``timeout_s`` of the first frame ends it
(``timeout``); a stream that runs out ends it too (``ended``). If ``detect()`` finds nothing, or
the pointing rays hit no box, the loop says so in its events and keeps waiting.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from base_placement.core.errors import InvalidParameterError
from base_placement.gesture.mlp import DEFAULT_THRESHOLD
from base_placement.gesture.pointing import Ray2D, pointing_ray, select_target
from base_placement.gesture.pointing3d import Pointer3D, Ray3D

Status = Literal["selected", "cancelled", "timeout", "ended"]


@dataclass(frozen=True, eq=False)
class ClassifiedHand:
    """One hand in a frame: its gesture ``label``, ``confidence`` and ``landmarks`` (21, 2) pixels;
    optionally MediaPipe's ``world`` landmarks (21, 3), metres about the hand's centre."""

    label: str
    confidence: float
    landmarks: np.ndarray
    world: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class GestureFrame:
    """A frame at ``time_s`` (seconds, any monotonic clock) with its classified hands and,
    from an RGB-D camera, its ``depth`` image (H, W) metres registered to the RGB (0 = none)."""

    time_s: float
    hands: tuple[ClassifiedHand, ...] = ()
    depth: np.ndarray | None = None

    @property
    def label(self) -> str:
        """The frame's gesture: "stop" if any hand shows it, else the most confident other
        gesture, else "none"."""
        return self.command(0.0)

    def command(self, min_confidence: float) -> str:
        """The frame's gesture counting only hands at least ``min_confidence`` sure of theirs:
        "stop" if any shows it, else the most confident other gesture, else "none"."""
        labels = [h for h in self.hands if h.label != "none" and h.confidence >= min_confidence]
        if any(h.label == "stop" for h in labels):
            return "stop"
        return max(labels, key=lambda h: h.confidence).label if labels else "none"

    def pointing_hand(self, min_confidence: float = 0.0) -> ClassifiedHand | None:
        pts = [h for h in self.hands if h.label == "point" and h.confidence >= min_confidence]
        return max(pts, key=lambda h: h.confidence) if pts else None


@dataclass(frozen=True)
class SelectionEvent:
    """A state change or notice: ``time_s``, the ``state`` after it and what happened."""

    time_s: float
    state: str
    message: str


@dataclass(frozen=True, eq=False)
class SelectionResult:
    """How the loop ended. ``detection``/``index`` are the selected detection and its index in
    the detections (None unless ``status == "selected"``); ``ray`` the pointing ray used and
    ``landmarks`` the (window-averaged) pointing hand it came from; ``detections`` what ``detect()`` returned; ``events`` the whole history.
    ``pointing`` says how the target was aimed at (``"3d"``: the depth-lifted finger's ray
    ``ray3d``, in ``map``; ``"image"``: the image ray), None when nothing was selected."""

    status: Status
    reason: str
    detection: Any = None
    index: int | None = None
    ray: Ray2D | None = None
    landmarks: np.ndarray | None = None
    detections: tuple = ()
    events: tuple[SelectionEvent, ...] = ()
    pointing: str | None = None
    ray3d: Ray3D | None = None

    @property
    def selected(self) -> bool:
        return self.status == "selected"


def _bbox(d) -> tuple[float, float, float, float]:
    return tuple(d.bbox) if hasattr(d, "bbox") else tuple(d)


@dataclass
class SelectionLoop:
    """Feed frames with :meth:`step`; it returns a :class:`SelectionResult` once the loop ends.

    ``detect()`` returns the detections (anything with a ``bbox`` (u0, v0, u1, v1), or the box
    itself); ``image_size`` = (width, height) bounds the pointing ray. A hand counts only when
    its classifier confidence is at least ``min_confidence`` (the shipped model's threshold,
    chosen by leave-one-source-out on real recordings): anything less is a ``none`` hand, which
    never commands the robot.
    """

    detect: Callable[[], Sequence[Any]]
    image_size: tuple[int, int]
    window: int = 6
    min_count: int = 5
    timeout_s: float = 30.0
    min_confidence: float = DEFAULT_THRESHOLD
    bbox_of: Callable[[Any], tuple[float, float, float, float]] = _bbox
    pointer: Pointer3D | None = None
    state: str = field(default="wait_scan", init=False)
    events: list[SelectionEvent] = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        if self.window < 1 or not 1 <= self.min_count <= self.window:
            raise InvalidParameterError(f"need 1 <= min_count <= window, got min_count={self.min_count}, window={self.window}")
        if not 0.0 <= self.min_confidence < 1.0:
            raise InvalidParameterError(f"min_confidence must be in [0, 1), got {self.min_confidence}")
        if self.timeout_s <= 0:
            raise InvalidParameterError(f"timeout_s must be positive, got {self.timeout_s}")
        self._recent: deque[GestureFrame] = deque(maxlen=self.window)
        self._start: float | None = None
        self._detections: tuple = ()
        self._boxes = np.zeros((0, 4))

    def _event(self, t: float, state: str, message: str) -> None:
        self.state = state
        self.events.append(SelectionEvent(t, state, message))

    def _stable(self) -> str | None:
        if len(self._recent) < self.min_count:
            return None
        label, count = Counter(f.command(self.min_confidence) for f in self._recent).most_common(1)[0]
        return label if count >= self.min_count and label != "none" else None

    def _end(self, status: Status, reason: str, t: float, **kw) -> SelectionResult:
        self._event(t, status, reason)
        return SelectionResult(status, reason, detections=self._detections, events=tuple(self.events), **kw)

    def _aim(self) -> dict:
        """What the window's pointing frames select: in 3D when a :attr:`pointer` is set and
        the frames have depth at the hand, else the box hit by the image ray of the pointing
        hand's landmarks averaged over the window's pointing frames (averaging beats voting on
        a small, noisy hand). Keys: index, ray, landmarks, pointing, ray3d, note."""
        frames = [f for f in self._recent if f.command(self.min_confidence) == "point"]
        hands = [(f, f.pointing_hand(self.min_confidence)) for f in frames]
        hands = [(f, h) for f, h in hands if h is not None]
        if not hands:
            return {"index": None}
        mean = np.mean([h.landmarks for _, h in hands], axis=0)
        ray = pointing_ray(mean)
        note = ""
        if self.pointer is not None:
            aim = self.pointer.aim([(f.depth, h) for f, h in hands], self._detections)
            if aim is not None:
                k = aim.index
                return {"index": k, "ray": ray, "landmarks": mean, "pointing": "3d", "ray3d": aim.ray,
                        "note": "" if k is not None else "pointing in 3D, but " + (
                            aim.note or f"no object is clearly closest to the ray (margin "
                                        f"{aim.margin_deg:.1f} degrees)")}
            note = "no depth at the hand: "
        return {"index": select_target(ray, self._boxes, self.image_size), "ray": ray, "landmarks": mean,
                "pointing": "image", "note": note + "pointing, but the image ray hit no object"}

    def step(self, frame: GestureFrame) -> SelectionResult | None:
        """Advance by one frame; the result once the loop has ended, else None."""
        t = float(frame.time_s)
        if self._start is None:
            self._start = t
            self._event(t, "wait_scan", "waiting for a stable scan (open palm)")
        self._recent.append(frame)
        stable = self._stable()
        if stable == "stop":
            return self._end("cancelled", f"stop gesture in {self.state}", t)
        if self.state == "wait_scan" and stable == "scan":
            self._detections = tuple(self.detect())
            self._boxes = np.array([self.bbox_of(d) for d in self._detections], float).reshape(-1, 4)
            if len(self._detections) == 0:
                self._event(t, "wait_scan", "scan seen, but no objects detected; still waiting for a scan")
            else:
                self._event(t, "wait_point", f"scan: {len(self._detections)} objects detected; waiting for a point")
            self._recent.clear()
        elif self.state == "wait_point" and stable == "point":
            aim = self._aim()
            k = aim["index"]
            if k is not None:
                return self._end("selected", f"pointed at detection {k} ({aim['pointing']} ray)", t,
                                 detection=self._detections[k], index=k, ray=aim["ray"],
                                 landmarks=aim["landmarks"], pointing=aim["pointing"], ray3d=aim.get("ray3d"))
            if "note" in aim and (not self.events or self.events[-1].message != aim["note"]):
                self._event(t, "wait_point", aim["note"])
        if t - self._start > self.timeout_s:
            return self._end("timeout", f"no selection within {self.timeout_s:g} s (in {self.state})", t)
        return None

    def run(self, frames: Iterable[GestureFrame]) -> SelectionResult:
        """Run over a stream until the loop ends (or the stream does: status ``ended``)."""
        t = 0.0
        for frame in frames:
            t = frame.time_s
            result = self.step(frame)
            if result is not None:
                return result
        return self._end("ended", f"the stream ended (in {self.state})", t)
