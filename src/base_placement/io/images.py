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


#: The largest image read (pixels), checked from the header before decoding: 64 megapixels.
MAX_IMAGE_PIXELS = 64_000_000


def read_image(path: str | Path, what: str, mode: str | None = None) -> np.ndarray:
    """The pixels of an image file (converted to ``mode`` if given), every failure a
    :class:`FileFormatError` naming ``what`` and the file: missing, a directory, not an image,
    truncated, too large (more than :data:`MAX_IMAGE_PIXELS`)."""
    import warnings

    from PIL import UnidentifiedImageError

    from base_placement.io import validate as files

    path = files.input_file(path, what)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(path) as img:
                if img.size[0] * img.size[1] > MAX_IMAGE_PIXELS:
                    raise FileFormatError(f"{what} {path} is {img.size[0]} x {img.size[1]} pixels; "
                                          f"at most {MAX_IMAGE_PIXELS:,} are read")
                return np.asarray(img.convert(mode) if mode else img)
    except FileFormatError:
        raise
    except (UnidentifiedImageError, Image.DecompressionBombError, Image.DecompressionBombWarning,
            OSError, ValueError, SyntaxError, EOFError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FileFormatError(f"{what} {path} cannot be read as an image: {reason}") from None


def load_depth_mm(path: str | Path) -> np.ndarray:
    """Read a 16-bit millimetre depth PNG as float32 metres (0 = invalid)."""
    path = Path(path)
    arr = read_image(path, "depth image")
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
