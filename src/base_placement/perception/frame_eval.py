"""``base-placement eval perception --frames DIR...``: detection accuracy on recorded RGB-D frames
with measured truth (real sensors, frames recorded by others).

A frame is a folder with ``rgb.png``, ``depth.png`` (16-bit mm) or ``depth.npy`` (float32 m),
``camera.json`` (as ``sim export`` writes it) and ``truth.json``: ``objects`` (trusted: ``name``,
``kind``, ``x``, ``y`` in map metres, ``tolerance_xy``, ``height_range``, ``width_range``,
``hull_xy`` the top view of their points, ``bbox`` pixels), ``untrusted`` (things a detection may
lie on without being a phantom: ``name``, ``hull_xy``, ``bbox``) and ``clusters`` (everything that
stands on the plane: ``hull_xy``, ``bbox``, ``objects`` naming the entries they hold). The rule is
the one of the frames' own scorer: a trusted object is *found* when one detection lies within
``tolerance_xy`` of it and has its height and width within the ranges; every other detection is
classed by what it lies on (within ``ON_M`` of an entry's hull in map xy, or half its image box
inside the entry's): a *split* of a trusted object, an *untrusted* object, an *unlisted* cluster,
or a *phantom* when it lies on none of them. The limits are met when every trusted object is
found and no detection is a phantom.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from base_placement.core.errors import FileFormatError, InvalidInputError

ON_M = 0.03
HALF_BOX = 0.5
TRUTH = "truth.json"


@dataclass(frozen=True)
class TruthEntry:
    """One entry of ``truth.json``: a trusted object (with its limits), an untrusted one or a
    cluster. Map metres; ``hull`` (K, 2) the top view of its points; ``bbox`` pixels."""

    name: str
    kind: str
    hull: np.ndarray
    bbox: tuple[int, int, int, int] | None
    xy: tuple[float, float] | None = None
    height: float | None = None
    width: float | None = None
    tolerance_xy: float | None = None
    height_range: tuple[float, float] | None = None
    width_range: tuple[float, float] | None = None


@dataclass(frozen=True)
class FrameTruth:
    """A frame's truth: trusted objects, untrusted ones and unnamed clusters."""

    objects: tuple[TruthEntry, ...]
    untrusted: tuple[TruthEntry, ...]
    clusters: tuple[TruthEntry, ...]


@dataclass(frozen=True)
class ObjectResult:
    """A trusted object: ``status`` found | wrong (the best detection misses a limit) | missed
    (no detection on it), the errors of the best detection (m: horizontal distance, detected
    minus true height and width) and why it is not found."""

    name: str
    kind: str
    status: str
    horizontal: float | None = None
    height: float | None = None
    width: float | None = None
    why: str = ""


@dataclass(frozen=True)
class FrameResult:
    """One evaluated frame: its objects, the other detections by class, the phantoms' positions
    and heights, and detection seconds."""

    frame: str
    objects: tuple[ObjectResult, ...]
    others: dict[str, int]
    phantoms: tuple[dict, ...]
    detect_s: float


def _pair(value, what: str, path: Path) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise FileFormatError(f"{path}: {what} must be two numbers, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise FileFormatError(f"{path}: {what} must be finite with low <= high, got {value!r}")
    return lo, hi


def _entry(doc, kind: str, path: Path, trusted: bool) -> TruthEntry:
    where = f"{kind} entry {doc.get('name', doc.get('label', '?'))!r}" if isinstance(doc, dict) else kind
    if not isinstance(doc, dict):
        raise FileFormatError(f"{path}: every {kind} entry must be an object, got {type(doc).__name__}")
    try:
        hull = np.asarray(doc.get("hull_xy", []), dtype=np.float64).reshape(-1, 2)
        bbox = None if doc.get("bbox") is None else tuple(int(v) for v in doc["bbox"])
        if bbox is not None and len(bbox) != 4:
            raise ValueError
    except (TypeError, ValueError):
        raise FileFormatError(f"{path}: {where}: hull_xy must be [[x, y], ...] and bbox 4 pixels") from None
    name = str(doc.get("name", f"cluster #{doc.get('label', '?')}"))
    if not trusted:
        return TruthEntry(name, str(doc.get("kind", kind)), hull, bbox)
    try:
        xy = (float(doc["x"]), float(doc["y"]))
        tol = float(doc["tolerance_xy"])
        height, width = float(doc["height"]), float(doc["width"])
    except KeyError as exc:
        raise FileFormatError(f"{path}: {where} has no {exc.args[0]!r}") from None
    except (TypeError, ValueError):
        raise FileFormatError(f"{path}: {where}: x, y, height, width and tolerance_xy must be numbers") from None
    if not all(math.isfinite(v) for v in (*xy, tol, height, width)) or tol <= 0:
        raise FileFormatError(f"{path}: {where}: x, y, height, width must be finite, tolerance_xy positive")
    return TruthEntry(name, str(doc.get("kind", "object")), hull, bbox, xy, height, width, tol,
                      _pair(doc.get("height_range"), f"{where}: height_range", path),
                      _pair(doc.get("width_range"), f"{where}: width_range", path))


def load_truth(path: str | Path) -> FrameTruth:
    """Read a frame's ``truth.json`` (see the module docstring)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except OSError as exc:
        raise InvalidInputError(f"cannot read {path}: {exc.strerror or exc}") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"{path} is not JSON: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("objects"), list):
        raise FileFormatError(f"{path}: a truth file is an object with a list 'objects'")
    lists = {}
    for key in ("untrusted", "clusters"):
        lists[key] = doc.get(key, [])
        if not isinstance(lists[key], list):
            raise FileFormatError(f"{path}: {key!r} must be a list")
    return FrameTruth(tuple(_entry(o, "objects", path, True) for o in doc["objects"]),
                      tuple(_entry(o, "untrusted", path, False) for o in lists["untrusted"]),
                      tuple(_entry(c, "clusters", path, False) for c in lists["clusters"]
                            if isinstance(c, dict) and not c.get("objects")))


def find_frames(dirs: Iterable[str | Path], marker: str = TRUTH) -> list[Path]:
    """The frame folders among ``dirs``: each a folder holding ``marker`` (``truth.json``), or a
    folder whose sub-folders do (sorted). Raises :class:`InvalidInputError` for a path that is
    neither."""
    frames: list[Path] = []
    for d in dirs:
        d = Path(d)
        if not d.is_dir():
            raise InvalidInputError(f"--frames {d}: no such folder")
        if (d / marker).is_file():
            frames.append(d)
            continue
        found = sorted(p for p in d.iterdir() if (p / marker).is_file())
        if not found:
            raise InvalidInputError(f"--frames {d}: neither it nor a folder in it holds a {marker}")
        frames.extend(found)
    return frames


def _hull_distance(p: np.ndarray, hull: np.ndarray) -> float:
    """Distance (m) from map xy ``p`` to the convex polygon ``hull`` (K, 2); 0 inside."""
    if len(hull) == 0:
        return math.inf
    if len(hull) < 3:
        return float(np.min(np.linalg.norm(hull - p, axis=1)))
    a, b = hull, np.roll(hull, -1, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[0] - a[:, 0])
    if np.all(cross >= 0) or np.all(cross <= 0):
        return 0.0
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))


def _box_inside(b: Sequence[int], B: Sequence[int]) -> float:
    """Share of image box ``b`` (u0, v0, u1, v1, inclusive) inside box ``B``."""
    iu = max(0, min(b[2], B[2]) - max(b[0], B[0]) + 1)
    iv = max(0, min(b[3], B[3]) - max(b[1], B[1]) + 1)
    return iu * iv / max(1, (b[2] - b[0] + 1) * (b[3] - b[1] + 1))


def _on(det, entry: TruthEntry) -> bool:
    return (_hull_distance(det.position[:2], entry.hull) <= ON_M
            or (entry.bbox is not None and _box_inside(det.bbox, entry.bbox) >= HALF_BOX))


def _misses(det, t: TruthEntry) -> tuple[float, list[str]]:
    e = float(np.hypot(det.position[0] - t.xy[0], det.position[1] - t.xy[1]))
    bad = []
    if e > t.tolerance_xy:
        bad.append(f"{e * 100:.1f} cm off (tolerance {t.tolerance_xy * 100:.1f})")
    if not t.height_range[0] <= det.height <= t.height_range[1]:
        bad.append(f"height {det.height * 100:.1f} vs {t.height * 100:.1f} cm")
    if not t.width_range[0] <= det.width <= t.width_range[1]:
        bad.append(f"width {det.width * 100:.1f} outside [{t.width_range[0] * 100:.1f}, "
                   f"{t.width_range[1] * 100:.1f}] cm")
    return e, bad


def match_frame(detections, truth: FrameTruth) -> tuple[list[ObjectResult], dict[str, int], list[dict]]:
    """Score ``detections`` against ``truth`` (see the module docstring): per trusted object its
    result; the other detections counted by class; the phantoms."""
    dets = list(detections.objects)
    used: set[int] = set()
    results = []
    for t in truth.objects:
        scored = [(bool(bad), e, i, bad) for i, d in enumerate(dets) for e, bad in [_misses(d, t)]]
        if not scored:
            results.append(ObjectResult(t.name, t.kind, "missed", why="no detections"))
            continue
        _, e, i, bad = min(scored, key=lambda s: (s[0], s[1]))
        d = dets[i]
        if bad and _hull_distance(d.position[:2], t.hull) > ON_M and e > t.tolerance_xy:
            results.append(ObjectResult(t.name, t.kind, "missed",
                                        why=f"the nearest detection is {e * 100:.1f} cm away"))
            continue
        used.add(i)
        results.append(ObjectResult(t.name, t.kind, "wrong" if bad else "found", e, d.height - t.height,
                                    d.width - t.width, "; ".join(bad)))
    others: dict[str, int] = {}
    phantoms = []
    for i, d in enumerate(dets):
        if i in used:
            continue
        if any(_on(d, t) for t in truth.objects):
            cls = "split"
        elif any(_on(d, t) for t in truth.untrusted):
            cls = "untrusted"
        elif any(_on(d, t) for t in truth.clusters):
            cls = "unlisted"
        else:
            cls = "phantom"
            phantoms.append({"position": [float(v) for v in d.position], "height": float(d.height),
                             "width": float(d.width), "bbox": [int(v) for v in d.bbox]})
        others[cls] = others.get(cls, 0) + 1
    return results, others, phantoms


def evaluate_frame(folder: str | Path) -> FrameResult:
    """Detect the objects in one frame folder and score them against its ``truth.json``."""
    from base_placement.io.camerafile import check_frame, load_camera, load_depth, load_rgb
    from base_placement.perception import detect_objects

    folder = Path(folder)
    truth = load_truth(folder / TRUTH)
    depth_path = folder / "depth.png" if (folder / "depth.png").is_file() else folder / "depth.npy"
    camera = load_camera(folder / "camera.json")
    depth = load_depth(depth_path)
    rgb = load_rgb(folder / "rgb.png") if (folder / "rgb.png").is_file() else None
    check_frame(rgb, depth, camera, names=(f"rgb ({folder / 'rgb.png'})", f"depth ({depth_path})"))
    t0 = time.perf_counter()
    detections = detect_objects(rgb, depth, camera)
    seconds = time.perf_counter() - t0
    objects, others, phantoms = match_frame(detections, truth)
    return FrameResult(folder.name, tuple(objects), others, tuple(phantoms), seconds)


@dataclass(frozen=True)
class FramesEval:
    """All evaluated frames and the summary (per truth kind: counts, median and max errors)."""

    frames: tuple[FrameResult, ...]

    def rows(self) -> dict[str, dict]:
        """Per kind of trusted object (as ``truth.json`` names it): objects, found, missed, and
        the median / max of the absolute errors of the objects matched (found or wrong)."""
        rows: dict[str, dict] = {}
        kinds = dict.fromkeys(o.kind for f in self.frames for o in f.objects)
        for kind in kinds:
            rs = [o for f in self.frames for o in f.objects if o.kind == kind]
            row = {"objects": len(rs), "found": sum(o.status == "found" for o in rs),
                   "missed": sum(o.status != "found" for o in rs),
                   "measured": sum(o.horizontal is not None for o in rs)}
            for err in ("horizontal", "height", "width"):
                vals = np.array([getattr(o, err) for o in rs if getattr(o, err) is not None])
                row[err] = ({"median": float(np.median(np.abs(vals))), "max": float(np.abs(vals).max()),
                             "bias": float(np.median(vals))} if len(vals) else None)
            rows[kind] = row
        return rows

    def as_dict(self) -> dict:
        objects = [o for f in self.frames for o in f.objects]
        phantoms = sum(len(f.phantoms) for f in self.frames)
        found = sum(o.status == "found" for o in objects)
        return {"frames": len(self.frames), "objects": len(objects), "found": found,
                "phantoms": phantoms, "kinds": self.rows(),
                "meets_limits": bool(found == len(objects) and phantoms == 0),
                "detect_s": {"median": float(np.median([f.detect_s for f in self.frames])),
                             "max": float(max(f.detect_s for f in self.frames))},
                "per_frame": [{"frame": f.frame, "found": sum(o.status == "found" for o in f.objects),
                               "objects": len(f.objects), "others": f.others,
                               "phantoms": list(f.phantoms), "detect_s": f.detect_s} for f in self.frames],
                "failures": [{"frame": f.frame, "object": o.name, "status": o.status, "why": o.why}
                             for f in self.frames for o in f.objects if o.status != "found"]}


def run_frames_eval(dirs: Iterable[str | Path],
                    on_frame: Callable[[FrameResult], None] | None = None) -> FramesEval:
    """Evaluate every frame folder in ``dirs`` (see :func:`find_frames`)."""
    results = []
    for folder in find_frames(dirs):
        result = evaluate_frame(folder)
        results.append(result)
        if on_frame is not None:
            on_frame(result)
    return FramesEval(tuple(results))
