"""Point-cloud files: PLY and PCD (through Open3D) and NumPy ``.npy`` arrays of shape (N, 3).

Non-finite rows are kept on reading (the planner drops and counts them), so that the caller can
report how many there were.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from base_placement.core.cloud import as_cloud
from base_placement.core.errors import FileFormatError, InvalidInputError

CLOUD_SUFFIXES = (".ply", ".pcd", ".npy")


def load_cloud(path: str | Path) -> np.ndarray:
    """Read an (N, 3) float64 cloud (map frame) from ``.ply``, ``.pcd`` or ``.npy``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in CLOUD_SUFFIXES:
        raise FileFormatError(
            f"cloud file {path} has unknown extension {path.suffix!r} (use {', '.join(CLOUD_SUFFIXES)})"
        )
    if not path.is_file():
        raise FileFormatError(f"cloud file not found: {path}")
    if suffix == ".npy":
        try:
            arr = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as exc:
            raise FileFormatError(f"cloud file {path} is not a readable .npy array: {exc}") from None
    else:
        import open3d as o3d

        pcd = o3d.io.read_point_cloud(str(path), remove_nan_points=False,
                                      remove_infinite_points=False)
        arr = np.asarray(pcd.points)
        if arr.size == 0 and path.stat().st_size > 0 and not _declares_no_points(path):
            raise FileFormatError(f"cloud file {path} could not be parsed as {suffix[1:].upper()}")
        arr = arr.reshape(-1, 3)
    try:
        return as_cloud(arr, name=f"cloud in {path}")
    except InvalidInputError as exc:
        raise FileFormatError(str(exc)) from None


def _declares_no_points(path: Path) -> bool:
    """True if a PLY/PCD header says the file holds zero points."""
    head = path.read_bytes()[:4096].decode("ascii", errors="replace")
    return "element vertex 0\n" in head or "\nPOINTS 0" in head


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
        if not o3d.io.write_point_cloud(str(path), pcd, write_ascii=False):
            raise FileFormatError(f"could not write cloud file {path}")
    return path
