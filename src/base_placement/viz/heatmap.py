"""Success heatmaps over the paper's 3 x 4 table grid (in the spirit of the paper's Fig. 5)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def plot_success_heatmaps(panels: dict[str, dict[tuple[int, int], tuple[int, int]]],
                          path: str | Path, title: str | None = None) -> Path:
    """One heatmap per panel name; each maps cell (cx, cy) to (successes, trials).

    Cells are laid out as on the table seen from its short edge: cx across (columns), cy along
    (rows, cy = 0 nearest the baseline's goal at the bottom). Empty cells are grey.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 4.2), dpi=110, squeeze=False)
    for ax, (name, cells) in zip(axes[0], panels.items()):
        rate = np.full((4, 3), np.nan)
        for (cx, cy), (ok, n) in cells.items():
            if n:
                rate[cy, cx] = ok / n
        ax.imshow(np.ma.masked_invalid(rate), cmap="RdYlGn", vmin=0, vmax=1, origin="lower")
        for (cx, cy), (ok, n) in cells.items():
            ax.text(cx, cy, f"{ok}/{n}", ha="center", va="center", fontsize=11, fontweight="bold")
        total_ok = sum(v[0] for v in cells.values())
        total = sum(v[1] for v in cells.values())
        ax.set_title(f"{name}\n{total_ok}/{total} ({100 * total_ok / max(total, 1):.1f} %)", fontsize=10)
        ax.set_xticks(range(3))
        ax.set_yticks(range(4))
        ax.set_xlabel("cell x (across)")
        ax.set_ylabel("cell y (along; 0 = short edge)")
        ax.set_facecolor("0.85")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
