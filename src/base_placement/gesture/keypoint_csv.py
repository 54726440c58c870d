"""Reading recorded hand keypoints: the common ``keypoint.csv`` layout and its labelled variant.

Both hold one hand per row as 42 numbers, the 21 landmarks' (x, y) relative to the wrist (so the
first pair is 0, 0), flattened and divided by their largest magnitude (the layout of
Kazuhito00/hand-gesture-recognition-using-mediapipe's ``keypoint.csv``), x right, y down.

- **Class ids** (:func:`load_keypoint_csv`): no header; each row is an integer class id (an index
  into the user's labels), then the 42 numbers.
- **Labelled** (:func:`load_labelled_csv`): a header whose columns include ``label`` and
  ``x0, y0, ..., x20, y20`` and optionally ``source`` (who recorded the row); the labels are names
  (``scan``, ``stop``, ``point``, ``none``, ...). The real recordings in
  ``shared/data/gesture/real_keypoints_dev.csv`` use it.

Row order is kept: it is the recording order, which a time-ordered validation split relies on.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from base_placement.core.errors import FileFormatError
from base_placement.io import validate as files

_COORDS = [f"{a}{i}" for i in range(21) for a in "xy"]


@dataclass(frozen=True, eq=False)
class Recordings:
    """Recorded hands: ``landmarks`` (N, 21, 2) wrist-relative and max-normalised (x right, y
    down), ``labels`` (N,) class names, ``sources`` (N,) who recorded each row ("" if unknown)."""

    landmarks: np.ndarray
    labels: np.ndarray
    sources: np.ndarray

    def __len__(self) -> int:
        return len(self.labels)

    def subset(self, mask: np.ndarray) -> Recordings:
        return Recordings(self.landmarks[mask], self.labels[mask], self.sources[mask])


def _read(path: str | Path) -> list[list[str]]:
    text = files.read_text(path, "keypoint CSV", max_bytes=1 << 30)
    try:
        return list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise FileFormatError(f"keypoint CSV {path} is not CSV: {exc}") from None


def _coordinates(path: Path, line: int, cells: list[str]) -> np.ndarray:
    try:
        v = np.array([float(c) for c in cells])
    except ValueError:
        raise FileFormatError(f"{path}:{line}: the 42 coordinates must be numbers") from None
    if not np.all(np.isfinite(v)) or np.abs(v).max() > 1.0 + 1e-6 or np.abs(v).max() == 0.0:
        raise FileFormatError(f"{path}:{line}: coordinates must be finite, in [-1, 1] and not all 0")
    return v.reshape(21, 2)


def is_labelled_csv(path: str | Path) -> bool:
    """Whether the file's first line is a header with a ``label`` column (the labelled layout)."""
    rows = _read(path)
    first = next((r for r in rows if r and any(c.strip() for c in r)), [])
    return "label" in [c.strip() for c in first]


def load_keypoint_csv(path: str | Path, n_labels: int) -> tuple[np.ndarray, np.ndarray]:
    """``(landmarks (N, 21, 2), class ids (N,))`` of a class-id keypoint CSV; any bad row raises
    FileFormatError naming the file and line."""
    path = Path(path)
    ids, rows = [], []
    for line, row in enumerate(_read(path), start=1):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != 43:
            raise FileFormatError(f"{path}:{line}: expected 43 values (class id + 21 x, y), got {len(row)}")
        try:
            cid = int(row[0])
        except ValueError:
            raise FileFormatError(f"{path}:{line}: not a class id and 42 numbers") from None
        if not 0 <= cid < n_labels:
            raise FileFormatError(f"{path}:{line}: class id {cid} is not an index into the "
                                  f"{n_labels} labels given")
        ids.append(cid)
        rows.append(_coordinates(path, line, row[1:]))
    if not rows:
        raise FileFormatError(f"{path}: no data rows")
    return np.stack(rows), np.array(ids)


def load_labelled_csv(path: str | Path) -> Recordings:
    """The rows of a labelled keypoint CSV (header with ``label``, ``x0..y20``, optional
    ``source``); a missing column or a bad row raises FileFormatError naming it."""
    path = Path(path)
    rows = [(i, r) for i, r in enumerate(_read(path), start=1) if r and any(c.strip() for c in r)]
    if not rows:
        raise FileFormatError(f"{path}: empty file")
    header = [c.strip() for c in rows[0][1]]
    missing = [c for c in ["label", *_COORDS] if c not in header]
    if missing:
        raise FileFormatError(f"{path}: the header lacks column(s) {', '.join(missing[:4])}"
                              f"{' ...' if len(missing) > 4 else ''} (need label, x0, y0, ..., x20, y20)")
    col = {c: header.index(c) for c in header}
    xy = [col[c] for c in _COORDS]
    pts, labels, sources = [], [], []
    for line, row in rows[1:]:
        if len(row) != len(header):
            raise FileFormatError(f"{path}:{line}: expected {len(header)} values, got {len(row)}")
        label = row[col["label"]].strip()
        if not label:
            raise FileFormatError(f"{path}:{line}: empty label")
        labels.append(label)
        sources.append(row[col["source"]].strip() if "source" in col else "")
        pts.append(_coordinates(path, line, [row[j] for j in xy]))
    if not pts:
        raise FileFormatError(f"{path}: no data rows")
    return Recordings(np.stack(pts), np.array(labels), np.array(sources))
