"""Output directories, checked before any work is done so a bad path fails fast."""

from __future__ import annotations

import os
from pathlib import Path

from base_placement.core.errors import FileFormatError


def ensure_output_dir(path: str | Path) -> Path:
    """Create ``path`` (and parents) if needed and check that it is a writable directory."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileFormatError(f"cannot create output directory {path}: {exc.strerror}") from None
    if not os.access(path, os.W_OK):
        raise FileFormatError(f"output directory {path} is not writable")
    return path
