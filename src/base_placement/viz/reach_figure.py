"""Figure of a reachability model: which grasp is feasible from which base distance."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from base_placement.core.reachability import ReachabilityMap, signed_margin

#: Colours of the four cases: neither grasp, side only, top only, both.
_CASES = ("#f2f2f2", "#9ecae1", "#fdae6b", "#74c476")
_LABELS = ("neither", "side only", "top only", "top and side")


def plot_reach_map(model: ReachabilityMap, path: str | Path, surfaces: int = 3) -> Path:
    """Write a figure: one panel per (surface height, gap), base distance across, object height
    up, coloured by the feasible grasps, with the 2 and 5 cm contours of the margin of some grasp. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    s_axis, h_axis, g_axis, d_axis = model.axes
    rows = np.unique(np.linspace(0, len(s_axis) - 1, min(surfaces, len(s_axis))).round().astype(int))
    fig, axes = plt.subplots(len(rows), len(g_axis), figsize=(3.2 * len(g_axis), 2.4 * len(rows) + 0.8),
                             sharex=True, sharey=True, squeeze=False)
    top, side = model.margin["top"] > 0, model.margin["side"] > 0
    case = side.astype(int) + 2 * top.astype(int)
    step = model.distance_step
    best = signed_margin(top | side, step)  # the margin of some grasp being feasible
    extent = (d_axis[0] - step / 2, d_axis[-1] + step / 2, -0.5, len(h_axis) - 0.5)
    for r, i in enumerate(rows):
        for k, gap in enumerate(g_axis):
            ax = axes[r, k]
            ax.imshow(case[i, :, k, :], origin="lower", aspect="auto", extent=extent,
                      cmap=ListedColormap(_CASES), vmin=0, vmax=3, interpolation="nearest")
            ax.contour(d_axis, np.arange(len(h_axis)), best[i, :, k, :], levels=[0.02, 0.05],
                       colors=["0.35", "0.1"], linewidths=[0.6, 0.9], linestyles=["--", "-"])
            ax.set_yticks(np.arange(len(h_axis)), [f"{h * 100:.0f}" for h in h_axis])
            if r == 0:
                ax.set_title(f"surface edge {gap:.2f} m ahead", fontsize=9)
            if k == 0:
                ax.set_ylabel(f"surface {s_axis[i]:.2f} m\nobject height (cm)", fontsize=9)
            if r == len(rows) - 1:
                ax.set_xlabel("base centre to object (m)", fontsize=9)
    handles = [Patch(color=c, label=lab) for c, lab in zip(_CASES, _LABELS)]
    handles += [plt.Line2D([], [], color="0.35", ls="--", lw=0.6, label="margin 2 cm"),
                plt.Line2D([], [], color="0.1", lw=0.9, label="margin 5 cm")]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle(f"reachability of {model.robot} (pickup's static check; object width "
                 f"{model.object_width * 100:.1f} cm)", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
