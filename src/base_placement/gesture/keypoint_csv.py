"""Reading recorded hand keypoints in the common ``keypoint.csv`` layout.

One hand per row: the class id (an integer index into the user's labels), then 42 numbers, the 21
landmarks' (x, y) relative to the wrist (so the first pair is 0, 0), flattened and divided by
their largest magnitude (the layout of Kazuhito00/hand-gesture-recognition-using-mediapipe's
``keypoint.csv``). x right, y down. No header.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from base_placement.core.errors import FileFormatError
from base_placement.io import validate as files


def load_keypoint_csv(path: str | Path, n_labels: int) -> tuple[np.ndarray, np.ndarray]:
    """``(landmarks (N, 21, 2), class ids (N,))``; any bad row raises FileFormatError naming the
    file and line."""
    text = files.read_text(path, "keypoint CSV", max_bytes=1 << 30)
    try:
        return _parse(Path(path), csv.reader(io.StringIO(text, newline="")), n_labels)
    except csv.Error as exc:
        raise FileFormatError(f"keypoint CSV {path} is not CSV: {exc}") from None


def _parse(path: Path, reader, n_labels: int) -> tuple[np.ndarray, np.ndarray]:
    """One recorded hand per row (a loop over rows: each is checked and named by its line)."""
    ids, rows = [], []
    for line, row in enumerate(reader, start=1):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != 43:
            raise FileFormatError(f"{path}:{line}: expected 43 values (class id + 21 x, y), got {len(row)}")
        try:
            cid = int(row[0])
            vals = [float(c) for c in row[1:]]
        except ValueError:
            raise FileFormatError(f"{path}:{line}: not a class id and 42 numbers") from None
        if not 0 <= cid < n_labels:
            raise FileFormatError(f"{path}:{line}: class id {cid} is not an index into the "
                                  f"{n_labels} labels given")
        v = np.array(vals)
        if not np.all(np.isfinite(v)) or np.abs(v).max() > 1.0 + 1e-6 or np.abs(v).max() == 0.0:
            raise FileFormatError(f"{path}:{line}: coordinates must be finite, in [-1, 1] and not all 0")
        ids.append(cid)
        rows.append(v.reshape(21, 2))
    if not rows:
        raise FileFormatError(f"{path}: no data rows")
    return np.stack(rows), np.array(ids)
