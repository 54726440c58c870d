"""Image files: RGB PNGs, 16-bit millimetre depth PNGs (as RGB-D drivers publish 16UC1) and a
colourised depth preview for people."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from base_placement.core.errors import FileFormatError


def save_rgb(rgb: np.ndarray, path: str | Path) -> Path:
    """Write an (H, W, 3) uint8 image as PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(rgb, dtype=np.uint8)).save(path)
    return path


def save_depth_mm(depth_m: np.ndarray, path: str | Path) -> Path:
    """Write depth (metres, 0 = invalid) as a 16-bit PNG in millimetres (0 stays invalid)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    d = np.nan_to_num(np.asarray(depth_m, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)
    if d.max(initial=0.0) > 65.535:
        raise FileFormatError("depth beyond 65.535 m cannot be stored as 16-bit millimetres")
    Image.fromarray(np.rint(np.clip(d, 0.0, None) * 1000.0).astype(np.uint16)).save(path)
    return path


def load_depth_mm(path: str | Path) -> np.ndarray:
    """Read a 16-bit millimetre depth PNG as float32 metres (0 = invalid)."""
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(f"depth image not found: {path}")
    with Image.open(path) as img:
        arr = np.asarray(img)
    if arr.dtype not in (np.uint16, np.int32, np.uint32) or arr.ndim != 2:
        raise FileFormatError(f"{path} is not a 16-bit single-channel depth PNG (got {arr.dtype}, {arr.shape})")
    return (arr.astype(np.float32) / 1000.0)


def save_depth_preview(depth_m: np.ndarray, path: str | Path) -> Path:
    """Write a colourised depth image (turbo colour map, invalid pixels black) for viewing."""
    import matplotlib

    d = np.asarray(depth_m, dtype=np.float64)
    valid = np.isfinite(d) & (d > 0)
    lo, hi = (np.percentile(d[valid], [1, 99]) if valid.any() else (0.0, 1.0))
    norm = np.clip((d - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
    rgb = (matplotlib.colormaps["turbo"](norm)[..., :3] * 255).astype(np.uint8)
    rgb[~valid] = 0
    return save_rgb(rgb, path)
