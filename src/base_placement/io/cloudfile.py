"""Point-cloud files: PLY and PCD (headers checked here, see cloudformat) and NumPy ``.npy`` (N, 3) arrays.

Non-finite rows are kept on reading (the planner drops and counts them), so that the caller can
report how many there were.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from base_placement.core.cloud import as_cloud
from base_placement.core.errors import FileFormatError, InvalidInputError
from base_placement.io import validate as files
from base_placement.io.cloudformat import parse_header, read_fixed_records
from base_placement.io.quiet import open3d_quiet

CLOUD_SUFFIXES = (".ply", ".pcd", ".npy")


def load_cloud(path: str | Path) -> np.ndarray:
    """Read an (N, 3) float64 cloud (map frame) from ``.ply``, ``.pcd`` or ``.npy``.

    PLY and PCD headers are parsed here and checked against the data (see
    :mod:`base_placement.io.cloudformat`): a truncated or corrupt file is an error, never a
    partial cloud.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in CLOUD_SUFFIXES:
        raise FileFormatError(
            f"cloud file {path} has unknown extension {path.suffix!r} (use {', '.join(CLOUD_SUFFIXES)})"
        )
    files.input_file(path, "cloud file")
    arr = _load_npy(path) if suffix == ".npy" else _load_ply_pcd(path)
    try:
        return as_cloud(arr, name=f"cloud in {path}")
    except InvalidInputError as exc:
        raise FileFormatError(str(exc)) from None


def _load_npy(path: Path) -> np.ndarray:
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FileFormatError(f"cloud file {path} is not a readable .npy array: {reason}") from None
    if not isinstance(arr, np.ndarray) or not (np.issubdtype(arr.dtype, np.integer)
                                               or np.issubdtype(arr.dtype, np.floating)):
        raise FileFormatError(f"cloud file {path} must hold real numbers, got dtype "
                              f"{getattr(arr, 'dtype', type(arr).__name__)}")
    return arr


def _load_ply_pcd(path: Path) -> np.ndarray:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise FileFormatError(f"cloud file {path} cannot be read: {exc.strerror or exc}") from None
    header = parse_header(path, data)
    arr = read_fixed_records(path, data, header)
    if arr is not None:
        return arr
    import open3d as o3d

    with open3d_quiet() as messages:
        pcd = o3d.io.read_point_cloud(str(path), remove_nan_points=False,
                                      remove_infinite_points=False)
    arr = np.asarray(pcd.points).reshape(-1, 3)
    if len(arr) != header.points:
        said = f" (Open3D: {messages[0].strip()})" if messages else ""
        raise FileFormatError(f"cloud file {path} is corrupt or truncated: its header declares "
                              f"{header.points:,} points, {len(arr):,} could be read{said}")
    return arr


def save_cloud(points: np.ndarray, path: str | Path) -> Path:
    """Write an (N, 3) cloud as ``.ply``/``.pcd`` (binary, via Open3D) or ``.npy``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in CLOUD_SUFFIXES:
        raise FileFormatError(f"cannot write cloud with extension {path.suffix!r}")
    pts = as_cloud(points)
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".npy":
        np.save(path, pts)
    else:
        import open3d as o3d

        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        with open3d_quiet():
            written = o3d.io.write_point_cloud(str(path), pcd, write_ascii=False)
        if not written:
            raise FileFormatError(f"could not write cloud file {path}")
    return path
