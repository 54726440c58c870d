"""map_server map files: a YAML description plus a PGM/PNG image.

YAML keys (ROS map_server): ``image`` (path, relative to the YAML file), ``resolution``
(m/cell), ``origin`` ([x, y, yaw]: the lower-left pixel of the image, the image turned by
yaw about it as map_server and Nav2 place it),
``occupied_thresh``, ``free_thresh``, ``negate`` (0/1) and optional ``mode``
(``trinary`` (default), ``scale`` or ``raw``). Image row 0 is the *top* of the map, so rows are
flipped into nav_msgs order (row 0 = lowest y).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError

from base_placement.core import validate
from base_placement.core.errors import FileFormatError, InvalidParameterError, MapError
from base_placement.core.grid import OccupancyGrid
from base_placement.io import validate as files

REQUIRED_KEYS = ("image", "resolution", "origin", "occupied_thresh", "free_thresh")
#: Bounds on the map's geometry (metres): a cell at most 100 m, an origin within 10,000 km.
MAX_RESOLUTION = 100.0
MAX_ORIGIN = 1e7


#: The largest map image read (pixels): 5000 x 5000, a 250 m square at 5 cm. Larger headers are
#: refused before any pixel is decoded.
MAX_MAP_PIXELS = 25_000_000


def _read_yaml(path: Path) -> dict:
    meta = files.load_yaml_mapping(path, "map file")
    missing = [k for k in REQUIRED_KEYS if k not in meta]
    if missing:
        raise FileFormatError(f"map file {path} is missing key(s): {', '.join(missing)}")
    return meta


def _number(meta: dict, key: str, path: Path) -> float:
    try:
        return validate.real(meta[key], key)
    except InvalidParameterError as exc:
        raise FileFormatError(f"map file {path}: {exc}") from None


def _read_image(image_path: Path, yaml_path: Path) -> np.ndarray:
    """Grey values (uint8, image row order) of a map image, with every Pillow failure named."""
    try:
        files.input_file(image_path, "map image")
    except FileFormatError as exc:
        raise FileFormatError(f"{exc} (named in {yaml_path})") from None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(image_path) as img:
                width, height = img.size
                if width * height > MAX_MAP_PIXELS:
                    raise FileFormatError(
                        f"map image {image_path} is {width} x {height} pixels; at most "
                        f"{MAX_MAP_PIXELS:,} pixels are read (a 250 m square at 5 cm)")
                pixels = np.asarray(img.convert("L"))
    except FileFormatError:
        raise
    except (UnidentifiedImageError, Image.DecompressionBombError, Image.DecompressionBombWarning,
            OSError, ValueError, SyntaxError, EOFError, MemoryError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FileFormatError(f"map image {image_path} cannot be read: {reason}") from None
    if pixels.ndim != 2 or pixels.size == 0:
        raise FileFormatError(f"map image {image_path} has no pixels")
    return pixels


def pixels_to_occupancy(
    pixels: np.ndarray, *, occupied_thresh: float, free_thresh: float, negate: bool,
    mode: str = "trinary",
) -> np.ndarray:
    """Convert image grey values (uint8, image row order kept) to occupancy values (int8)."""
    v = pixels.astype(np.float64)
    if mode == "raw":
        return np.where(v > 100, -1, v).astype(np.int8)
    p = v / 255.0 if negate else (255.0 - v) / 255.0
    out = np.full(p.shape, -1, dtype=np.int8)
    out[p > occupied_thresh] = 100
    out[p < free_thresh] = 0
    if mode == "scale":
        between = (p >= free_thresh) & (p <= occupied_thresh)
        scaled = 99.0 * (p - free_thresh) / max(occupied_thresh - free_thresh, 1e-12)
        out[between] = np.clip(np.rint(scaled[between]), 0, 99).astype(np.int8)
    return out


def load_map(yaml_path: str | Path) -> OccupancyGrid:
    """Load a map_server YAML + image into an :class:`OccupancyGrid` (nav_msgs row order)."""
    path = Path(yaml_path)
    meta = _read_yaml(path)
    resolution = _number(meta, "resolution", path)
    if not 0 < resolution <= MAX_RESOLUTION:
        raise FileFormatError(
            f"map file {path}: resolution must be in (0, {MAX_RESOLUTION:g}] m per cell, got {resolution:g}")
    occ = _number(meta, "occupied_thresh", path)
    free = _number(meta, "free_thresh", path)
    if not 0.0 <= free <= occ <= 1.0:
        raise FileFormatError(
            f"map file {path}: need 0 <= free_thresh <= occupied_thresh <= 1, got {free}, {occ}"
        )
    origin = meta["origin"]
    if not (isinstance(origin, (list, tuple)) and len(origin) == 3):
        raise FileFormatError(f"map file {path}: origin must be [x, y, yaw], got {validate.describe(origin)}")
    try:
        ox, oy, oyaw = (validate.real(v, f"origin[{i}]", minimum=-MAX_ORIGIN, maximum=MAX_ORIGIN)
                        for i, v in enumerate(origin))
        negate = validate.boolean(meta.get("negate", 0), "negate", allow_01=True)
    except InvalidParameterError as exc:
        raise FileFormatError(f"map file {path}: {exc}") from None
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise FileFormatError(f"map file {path}: unknown mode (trinary, scale or raw), "
                              f"got {validate.describe(mode)}")
    image = meta["image"]
    if not isinstance(image, str) or not image.strip():
        raise FileFormatError(f"map file {path}: image must be a file name, got {validate.describe(image)}")
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    pixels = _read_image(image_path, path)
    values = pixels_to_occupancy(
        pixels, occupied_thresh=occ, free_thresh=free, negate=negate, mode=mode,
    )
    try:
        return OccupancyGrid(values[::-1], resolution, (ox, oy), origin_yaw=oyaw)
    except MapError as exc:
        raise MapError(f"map file {path}: {exc}") from None


def save_map(grid: OccupancyGrid, yaml_path: str | Path, image_name: str | None = None) -> Path:
    """Write ``grid`` as map_server YAML + PGM (trinary: free 254, occupied 0, unknown 205).

    Returns the path of the image written. Values strictly between 0 and 100 are written as free
    below 50 and occupied from 50 on, so a trinary load returns the same blocked cells.
    """
    path = Path(yaml_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    image_path = path.with_name(image_name or path.with_suffix(".pgm").name)
    data = grid.data[::-1]
    pixels = np.full(data.shape, 205, dtype=np.uint8)
    pixels[(data >= 0) & (data < grid.occupied_threshold)] = 254
    pixels[data >= grid.occupied_threshold] = 0
    Image.fromarray(pixels).save(image_path)
    meta = {
        "image": image_path.name,
        "resolution": grid.resolution,
        "origin": [grid.origin[0], grid.origin[1], grid.origin_yaw],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "mode": "trinary",
    }
    path.write_text(yaml.safe_dump(meta, sort_keys=False))
    return image_path
