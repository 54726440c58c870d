"""The camera-view figure of gesture selection: image, hand landmarks, pointing rays and boxes."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from base_placement.gesture.hand_model import FINGERS

_PALM = (0, 5, 9, 13, 17, 0)


def _ray_end(origin: np.ndarray, direction: np.ndarray, width: int, height: int) -> np.ndarray:
    """Where a ray leaves the image rectangle (or its origin if it starts outside going away)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = np.concatenate([(np.array([0.0, 0.0]) - origin) / direction,
                             (np.array([width, height], float) - origin) / direction])
    ts = ts[np.isfinite(ts) & (ts > 0)]
    return origin + (ts.min() if ts.size else 0.0) * direction


def draw_gesture(ax, image: np.ndarray | None, hands: Sequence[dict], boxes=(), selected: int | None = None,
                 box_labels: Sequence[str] | None = None, image_size: tuple[int, int] | None = None,
                 zoom: bool = False) -> None:
    """Draw onto a Matplotlib axes. ``hands``: dicts with ``landmarks`` (21, 2), optional
    ``label``, ``confidence`` and ``ray`` (a Ray2D or {"origin", "direction"}). ``zoom`` adds an
    inset magnifying the hands when they are small in the image."""
    if image is not None:
        ax.imshow(image)
        h, w = image.shape[:2]
    else:
        w, h = image_size or (640, 480)
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
    for i, b in enumerate(np.asarray(boxes, float).reshape(-1, 4)):
        chosen = selected is not None and i == selected
        ax.add_patch(__import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
            (b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, lw=2.5 if chosen else 1.2,
            ec="lime" if chosen else "orange"))
        name = box_labels[i] if box_labels else str(i)
        ax.text(b[0], b[1] - 3, name + (" (selected)" if chosen else ""), color="lime" if chosen else "orange",
                fontsize=7, va="bottom")
    for hand in hands:
        p = np.asarray(hand["landmarks"], float)
        for chain in ((0,) + FINGERS[0], *[(f[0],) + f[1:] for f in FINGERS[1:]], _PALM):
            ax.plot(p[list(chain), 0], p[list(chain), 1], "-", color="white", lw=1.5, alpha=0.9)
        ax.plot(p[:, 0], p[:, 1], "o", color="red", ms=2.5)
        ray = hand.get("ray")
        if ray is not None:
            o = np.asarray(ray["origin"] if isinstance(ray, dict) else ray.origin, float)
            d = np.asarray(ray["direction"] if isinstance(ray, dict) else ray.direction, float)
            e = _ray_end(o, d, w, h)
            ax.plot([o[0], e[0]], [o[1], e[1]], "--", color="cyan", lw=1.5)
        if "label" in hand:
            conf = f" {hand['confidence']:.2f}" if "confidence" in hand else ""
            ax.text(p[:, 0].min(), p[:, 1].max() + 12, f"{hand['label']}{conf}",
                    color="yellow", fontsize=8, va="top")
    ax.set_axis_off()
    if zoom and hands:
        _zoom_inset(ax, image, hands, w, h)


def _zoom_inset(ax, image, hands, w: int, h: int) -> None:
    """An inset in the lower right corner showing the hands' neighbourhood magnified."""
    pts = np.concatenate([np.asarray(hd["landmarks"], float) for hd in hands])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    half = max(12.0, 0.6 * float(np.max(hi - lo)))
    c = (lo + hi) / 2
    if 2 * half > 0.4 * min(w, h):
        return  # the hands are large enough already
    inset = ax.inset_axes([0.66, 0.02, 0.32, 0.32])
    if image is not None:
        inset.imshow(image)
    for hand in hands:
        p = np.asarray(hand["landmarks"], float)
        for chain in ((0,) + FINGERS[0], *[(f[0],) + f[1:] for f in FINGERS[1:]], _PALM):
            inset.plot(p[list(chain), 0], p[list(chain), 1], "-", color="white", lw=1.2)
        inset.plot(p[:, 0], p[:, 1], "o", color="red", ms=2)
        ray = hand.get("ray")
        if ray is not None:
            o = np.asarray(ray["origin"] if isinstance(ray, dict) else ray.origin, float)
            d = np.asarray(ray["direction"] if isinstance(ray, dict) else ray.direction, float)
            inset.plot([o[0], o[0] + 3 * half * d[0]], [o[1], o[1] + 3 * half * d[1]], "--", color="cyan", lw=1.2)
    inset.set_xlim(c[0] - half, c[0] + half)
    inset.set_ylim(c[1] + half, c[1] - half)
    inset.set_xticks([])
    inset.set_yticks([])
    inset.set_title("hands, magnified", fontsize=7, color="white", pad=2)


def plot_gesture_figure(path: str | Path, image: np.ndarray | None, hands: Sequence[dict], boxes=(),
                        selected: int | None = None, title: str | None = None,
                        box_labels: Sequence[str] | None = None, zoom: bool = False) -> Path:
    """Write the figure to ``path`` (PNG) and return it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6))
    try:
        draw_gesture(ax, image, hands, boxes, selected, box_labels, zoom=zoom)
        if title:
            ax.set_title(title, fontsize=9)
        fig.tight_layout()
        fig.savefig(path, dpi=100)
    finally:
        plt.close(fig)
    return Path(path)
