"""Detection figure: the camera image with each object's box and id, and a top view of the
objects on the supporting plane (map frame, metres), with the camera's position and view."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon, Rectangle

from base_placement.core.camera import PinholeCamera
from base_placement.perception.types import Detections

MAX_POINTS_PER_OBJECT = 3000


def plot_detections(rgb: np.ndarray | None, detections: Detections, camera: PinholeCamera,
                    path: str | Path, *, title: str | None = None) -> Path:
    """Write the two-panel detection figure to ``path`` (PNG) and return the path."""
    path = Path(path)
    fig, (ax_img, ax_top) = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [1.25, 1]})
    colours = plt.get_cmap("tab10")
    h, w = camera.shape
    ax_img.imshow(rgb if rgb is not None else np.full((h, w, 3), 200, np.uint8))
    for o in detections.objects:
        u0, v0, u1, v1 = o.bbox
        c = colours(o.id % 10)
        ax_img.add_patch(Rectangle((u0 - 0.5, v0 - 0.5), u1 - u0 + 1, v1 - v0 + 1, fill=False, lw=1.8, ec=c))
        ax_img.text(u0, v0 - 3, str(o.id), color="white", fontsize=9, va="bottom",
                    bbox={"facecolor": c, "edgecolor": "none", "pad": 1.5})
    ax_img.set_title(f"{len(detections.objects)} object(s); {detections.dropped_pixels} invalid pixels dropped")
    ax_img.axis("off")

    plane = detections.plane
    ax_top.add_patch(Polygon(plane.hull, closed=True, fc=(0.85, 0.75, 0.6), ec=(0.5, 0.4, 0.3),
                             label=f"plane at z = {plane.height:.3f} m"))
    rng = np.random.default_rng(0)
    for o in detections.objects:
        c = colours(o.id % 10)
        pts = o.points
        if len(pts) > MAX_POINTS_PER_OBJECT:
            pts = pts[rng.choice(len(pts), MAX_POINTS_PER_OBJECT, replace=False)]
        ax_top.scatter(pts[:, 0], pts[:, 1], s=1, color=c, alpha=0.4)
        fp = o.footprint
        if fp is None:
            ax_top.add_patch(Circle(o.position[:2], o.width / 2, fill=False, ec=c, lw=1.5))
        elif fp.kind == "circle":
            ax_top.add_patch(Circle(fp.centre, fp.length / 2, fill=False, ec=c, lw=1.5))
        else:
            ax_top.add_patch(Polygon(fp.corners(), closed=True, fill=False, ec=c, lw=1.5))
        ax_top.plot(*o.position[:2], "+", color=c, ms=8)
        ax_top.annotate(f"{o.id}: w {o.width * 100:.1f} cm, h {o.height * 100:.1f} cm",
                        o.position[:2], xytext=(6, 6), textcoords="offset points", fontsize=8, color=c)
    eye = camera.position
    ax_top.plot(eye[0], eye[1], "k^", ms=8, label="camera")
    fwd = camera.T_map_camera[:3, 2][:2]
    if np.linalg.norm(fwd) > 1e-6:
        fwd = fwd / np.linalg.norm(fwd)
        ax_top.annotate("", eye[:2] + 0.3 * fwd, eye[:2], arrowprops={"arrowstyle": "->"})
    xy = np.vstack([plane.hull, eye[None, :2]])
    lo, hi = xy.min(axis=0) - 0.15, xy.max(axis=0) + 0.15
    ax_top.set_xlim(lo[0], hi[0])
    ax_top.set_ylim(lo[1], hi[1])
    ax_top.set_aspect("equal")
    ax_top.set_xlabel("x (m, map)")
    ax_top.set_ylabel("y (m, map)")
    ax_top.set_title("top view: footprints (rectangle or circle) and centres")
    ax_top.legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
