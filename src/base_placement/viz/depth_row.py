"""One row of a depth image with and without the sensor model: what noise, holes and jitter do."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def pick_row(depth_clean: np.ndarray) -> int:
    """The image row (v) with the largest spread of valid depth: usually one crossing objects."""
    d = np.where(depth_clean > 0, depth_clean, np.nan)
    valid = np.isfinite(d).sum(axis=1)
    with np.errstate(all="ignore"):
        spread = np.nanmax(d, axis=1) - np.nanmin(d, axis=1)
    spread = np.where(valid > 0.5 * d.shape[1], np.nan_to_num(spread), 0.0)
    return int(np.argmax(spread))


def plot_depth_row(depth_clean: np.ndarray, depth_noisy: np.ndarray, path: str | Path, *,
                   row: int | None = None, title: str = "") -> Path:
    """Write a PNG: both depth images with the chosen row marked, and that row's depth (metres)
    against the column (pixels), invalid pixels left as gaps. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    clean = np.asarray(depth_clean, dtype=np.float64)
    noisy = np.asarray(depth_noisy, dtype=np.float64)
    v = pick_row(clean) if row is None else int(row)
    fig = plt.figure(figsize=(11, 6.5))
    grid = fig.add_gridspec(2, 2, height_ratios=(1, 1.1))
    valid = clean[clean > 0]
    lo, hi = (np.percentile(valid, [1, 99]) if valid.size else (0.0, 1.0))
    for k, (img, name) in enumerate(((clean, "perfect depth"), (noisy, "sensor model"))):
        ax = fig.add_subplot(grid[0, k])
        ax.imshow(np.where(img > 0, img, np.nan), cmap="turbo", vmin=lo, vmax=hi)
        ax.axhline(v, color="white", lw=0.8, ls="--")
        ax.set_title(f"{name} ({np.mean(img > 0) * 100:.0f} % valid)", fontsize=10)
        ax.set_axis_off()
    ax = fig.add_subplot(grid[1, :])
    u = np.arange(clean.shape[1])
    ax.plot(u, np.where(clean[v] > 0, clean[v], np.nan), color="black", lw=1.2, label="perfect depth")
    ax.plot(u, np.where(noisy[v] > 0, noisy[v], np.nan), ".", color="tab:red", ms=2.5,
            label="sensor model (gaps: no return)")
    ax.set_xlabel("column u (px)")
    ax.set_ylabel("depth z (m)")
    ax.set_title(f"row v = {v}", fontsize=10)
    ax.legend(loc="best", fontsize=9)
    ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
