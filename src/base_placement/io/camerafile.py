"""Camera files: ``camera.json`` as ``base-placement sim export`` writes it, and RGB-D frames
loaded against it.

``camera.json`` holds ``width``, ``height`` (pixels), ``fx``, ``fy``, ``cx``, ``cy`` (pixels) and
``T_map_camera``: the 4x4 transform, row-major (a list of 4 rows), taking points from the camera's
optical frame (x right, y down, z forward) into ``map``. Other keys (``frame``) are ignored.

Depth images are a 16-bit PNG in millimetres (as RGB-D drivers publish 16UC1) or a float32
``.npy`` in metres; 0, NaN and inf mark invalid pixels (left as they are: the consumer drops and
counts them), and so do depths beyond :data:`MAX_DEPTH_M`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from base_placement.core import validate
from base_placement.core.camera import CameraIntrinsics, PinholeCamera
from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.io import validate as files

CAMERA_KEYS = ("width", "height", "fx", "fy", "cx", "cy", "T_map_camera")


def camera_to_dict(camera: PinholeCamera) -> dict:
    """The ``camera.json`` document of ``camera``."""
    return {**camera.intrinsics.as_dict(), "frame": "optical (x right, y down, z forward)",
            "T_map_camera": np.asarray(camera.T_map_camera).tolist()}


def save_camera(camera: PinholeCamera, path: str | Path) -> Path:
    """Write ``camera`` as ``camera.json``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(camera_to_dict(camera), indent=2))
    return path


#: Bounds on a camera file's values: image sides in pixels, focal lengths and principal point in
#: pixels (beyond any real camera; they keep the back-projection's arithmetic finite).
MAX_IMAGE_SIDE = 65_535
MAX_PIXEL_VALUE = 1e6
#: Depth (m) beyond which no camera measures; larger values (float sentinels such as FLT_MAX)
#: count as invalid, like 0, NaN and inf.
MAX_DEPTH_M = 1000.0


def _number(doc: dict, key: str, path: Path, *, integer: bool = False) -> float:
    try:
        if integer:
            return validate.integer(doc[key], f"key {key!r}", minimum=1, maximum=MAX_IMAGE_SIDE)
        if key in ("fx", "fy"):
            return validate.positive(doc[key], f"key {key!r}", maximum=MAX_PIXEL_VALUE)
        return validate.real(doc[key], f"key {key!r}", minimum=-MAX_PIXEL_VALUE, maximum=MAX_PIXEL_VALUE)
    except InvalidParameterError as exc:
        raise FileFormatError(f"{path}: {exc}") from None


def load_camera(path: str | Path) -> PinholeCamera:
    """Read ``camera.json``; a missing file, missing key or malformed value is a
    :class:`FileFormatError` naming the key and the file."""
    path = Path(path)
    text = files.read_text(path, "camera file")
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise FileFormatError(f"{path} is not valid JSON: {str(exc) or 'nested too deeply'}") from None
    if not isinstance(doc, dict):
        raise FileFormatError(f"{path} must hold a JSON object with keys {', '.join(CAMERA_KEYS)}")
    missing = [k for k in CAMERA_KEYS if k not in doc]
    if missing:
        raise FileFormatError(f"{path}: missing key(s) {', '.join(missing)} "
                              f"(a camera file needs {', '.join(CAMERA_KEYS)})")
    w, h = (_number(doc, k, path, integer=True) for k in ("width", "height"))
    fx, fy, cx, cy = (_number(doc, k, path) for k in ("fx", "fy", "cx", "cy"))
    try:
        T = np.array(doc["T_map_camera"], dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        T = np.empty(0)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise FileFormatError(f"{path}: key 'T_map_camera' must be a 4x4 row-major list of finite numbers")
    try:
        return PinholeCamera(CameraIntrinsics(w, h, fx, fy, cx, cy), T)
    except ValueError as exc:
        raise FileFormatError(f"{path}: key 'T_map_camera': {exc}") from None


def load_depth(path: str | Path) -> np.ndarray:
    """A depth image as float32 metres (H, W): a 16-bit millimetre PNG or a float32 ``.npy`` in
    metres. Invalid pixels (0, NaN, inf) are kept for the consumer to drop and count."""
    from base_placement.io.images import load_depth_mm

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".png":
        return load_depth_mm(path)
    if suffix != ".npy":
        raise FileFormatError(f"depth image {path} must be a 16-bit .png (millimetres) or a .npy (metres)")
    files.input_file(path, "depth image")
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise FileFormatError(f"{path} is not a NumPy array file: {exc}") from None
    if not isinstance(arr, np.ndarray) or arr.ndim != 2 or not np.issubdtype(arr.dtype, np.floating):
        raise FileFormatError(f"{path} must hold a 2D float array of metres, got "
                              f"{getattr(arr, 'dtype', type(arr).__name__)} {getattr(arr, 'shape', '')}")
    depth = arr.astype(np.float32)
    with np.errstate(invalid="ignore"):
        depth[np.abs(depth) > MAX_DEPTH_M] = np.inf  # sentinels: invalid, like inf
    return depth


def load_rgb(path: str | Path) -> np.ndarray:
    """An RGB image (H, W, 3) uint8 (grey or RGBA images are converted)."""
    from base_placement.io.images import read_image

    return np.asarray(read_image(path, "RGB image", "RGB"), dtype=np.uint8)


def check_frame(rgb: np.ndarray | None, depth: np.ndarray, camera: PinholeCamera,
                names: tuple[str, str] = ("rgb", "depth")) -> None:
    """Raise a :class:`FileFormatError` when an image's size differs from the camera's."""
    want = camera.shape
    for name, img in zip(names, (rgb, depth)):
        if img is not None and tuple(np.shape(img)[:2]) != want:
            h, w = np.shape(img)[:2]
            raise FileFormatError(f"{name} image is {w} x {h} pixels but the camera is "
                                  f"{want[1]} x {want[0]}")
