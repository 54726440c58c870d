"""Top-down planning figure in the spirit of the paper's Fig. 3 (Matplotlib, no display needed).

Map in grey levels, the cloud coloured by height, the object, every try: accepted stand points in
green with their heading, body box and arm corridor, rejected tries in red, the best candidate
ringed, and the robot's pose if known. For ``reach`` plans, the band of distances the
reachability model marks feasible along each direction, out-of-reach tries in purple, and the
footprint of the arm's swept volume (pre-grasp to grasp) instead of the corridor. All
coordinates are ``map`` frame metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.patches import Polygon
from matplotlib.transforms import Affine2D

from base_placement.core.executor import Attempt
from base_placement.core.grid import OccupancyGrid
from base_placement.core.planner import PlacementPlan
from base_placement.core.pose import Pose2D
from base_placement.core.regions import arm_rectangle, body_rectangle
from base_placement.core.arms import arm_boxes
from base_placement.core.footprint import Footprint

MAX_CLOUD_POINTS = 40_000


def plot_plan(
    plan: PlacementPlan, grid: OccupancyGrid, cloud: np.ndarray, path: str | Path, *,
    robot_pose: Pose2D | None = None, best: Pose2D | None = None, title: str | None = None,
    attempts: Sequence[Attempt] = (), routes: Sequence[np.ndarray] = (),
    best_label: str = "best stand point", margin: float = 0.6, seed: int = 0,
) -> Path:
    """Write the planning figure to ``path`` (PNG) and return the path.

    ``attempts`` (Algorithm 2's navigation attempts) are numbered in order, failed ones in orange;
    ``routes`` are the planned paths ((K, 2) waypoints each) of those attempts, drawn dashed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    o = np.array(plan.object_position[:2])
    reach = plan.params.d_max + plan.params.base_footprint.circumscribed_radius() + margin
    lo, hi = o - reach, o + reach
    for extra in ([robot_pose.xy] if robot_pose is not None else []) + [a.goal.xy for a in attempts]:
        lo = np.minimum(lo, extra - 0.4)
        hi = np.maximum(hi, extra + 0.4)

    aspect = float(np.clip((hi[1] - lo[1]) / (hi[0] - lo[0]), 0.25, 4.0))  # a far robot pose stays drawable
    fig, ax = plt.subplots(figsize=(8, 8 * aspect), dpi=110)
    shade = np.where(grid.data < 0, 0.75, 1.0 - grid.data / 100.0 * 0.85)
    # the map's image in its own frame, turned by the origin's yaw about the origin
    placed = Affine2D().rotate(grid.origin_yaw).translate(*grid.origin) + ax.transData
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower", interpolation="nearest", zorder=0,
              extent=(0.0, grid.width * grid.resolution, 0.0, grid.height * grid.resolution),
              transform=placed)

    pts = np.asarray(cloud, dtype=float)
    pts = pts[np.isfinite(pts).all(axis=1)]
    view = (pts[:, 0] >= lo[0]) & (pts[:, 0] <= hi[0]) & (pts[:, 1] >= lo[1]) & (pts[:, 1] <= hi[1])
    view &= pts[:, 2] > plan.params.floor_clearance
    pts = pts[view]
    if len(pts) > MAX_CLOUD_POINTS:
        pts = pts[np.random.default_rng(seed).choice(len(pts), MAX_CLOUD_POINTS, replace=False)]
    order = np.argsort(pts[:, 2])
    sc = ax.scatter(pts[order, 0], pts[order, 1], c=pts[order, 2], s=1.0, cmap="viridis",
                    linewidths=0, zorder=1)
    fig.colorbar(sc, ax=ax, fraction=0.035, pad=0.02, label="point height z (m)")

    width = plan.object_size[0]
    if plan.params.strategy == "reach":
        _draw_reach_tries(ax, plan)
    else:
        _draw_tries(ax, plan, o, width)
    cands = plan.candidates
    if cands:
        xy = np.array([[c.x, c.y] for c in cands])
        yaw = np.array([c.yaw for c in cands])
        ax.quiver(xy[:, 0], xy[:, 1], np.cos(yaw), np.sin(yaw), color="darkgreen", scale=18,
                  width=0.005, zorder=5)
    if best is not None:
        ax.plot(best.x, best.y, "o", ms=16, mfc="none", mec="gold", mew=2.5, zorder=6,
                label=best_label)
    for i, route in enumerate(routes):
        route = np.asarray(route, dtype=float)
        ax.plot(route[:, 0], route[:, 1], "--", color="tab:blue", lw=1.5, zorder=6,
                label="planned route" if i == 0 else None)
    for i, a in enumerate(attempts, 1):
        colour = "tab:blue" if a.navigated else "tab:orange"
        ax.plot(a.goal.x, a.goal.y, "s", ms=9, mfc="none", mec=colour, mew=2, zorder=6)
        ax.annotate(str(i), (a.goal.x, a.goal.y), xytext=(6, 6), textcoords="offset points",
                    color=colour, fontsize=9, fontweight="bold", zorder=8)
    if any(not a.navigated for a in attempts):
        ax.plot([], [], "s", mfc="none", mec="tab:orange", mew=2, label="navigation failed")
    ax.plot(*o, "*", color="magenta", ms=16, mec="k", zorder=7, label="object")
    if robot_pose is not None:
        ax.quiver([robot_pose.x], [robot_pose.y], [np.cos(robot_pose.yaw)], [np.sin(robot_pose.yaw)],
                  color="tab:blue", scale=12, width=0.008, zorder=7)
        ax.plot(robot_pose.x, robot_pose.y, "o", color="tab:blue", ms=8, zorder=7, label="robot")
    ax.plot([], [], "o", color="tab:green", label=f"accepted ({len(cands)})")
    ax.plot([], [], "x", color="tab:red", label="rejected try")
    if plan.params.strategy == "reach":
        ax.plot([], [], "-", color="tab:cyan", lw=5, alpha=0.5, label="reachable band (model)")
        ax.plot([], [], "x", color="tab:purple", label="rejected: out of reach")
        ax.add_patch(Polygon(np.zeros((3, 2)), fc="tab:green", alpha=0.3, label="swept arm volume"))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.set_title(title or ("Stand-point candidates (reach strategy)" if plan.params.strategy == "reach"
                           else "Stand-point candidates (Algorithm 1)"))
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def body_outline(object_xy: np.ndarray, angle: float, t, params) -> np.ndarray:
    """The outline (K, 2, map) drawn for a try's body: the paper's body box, or for a polygon
    footprint the polygon (unpadded) turned to the try's heading."""
    if params.footprint is None or t.yaw is None:
        return body_rectangle(object_xy, angle, t.distance, params)
    return Footprint(polygon=params.footprint).turned(np.array([[t.x, t.y]]), np.array([t.yaw]))[0]


def _draw_tries(ax, plan: PlacementPlan, o: np.ndarray, width: float) -> None:
    """Every try: body box outlines (accepted green, rejected faint red), accepted arm corridors,
    and a marker per try; one collection per kind, so thousands of tries draw quickly."""
    tries = [(d.angle, t) for d in plan.directions for t in d.tries]
    ok = [(a, t) for a, t in tries if t.accepted]
    bad = [(a, t) for a, t in tries if not t.accepted]
    if bad:
        ax.add_collection(PolyCollection(
            [body_outline(o, a, t, plan.params) for a, t in bad], closed=True,
            facecolors="none", edgecolors="tab:red", linewidths=0.5, alpha=0.35, zorder=2))
        ax.plot([t.x for _, t in bad], [t.y for _, t in bad], "x", color="tab:red", ms=6, mew=1.5,
                ls="none", zorder=4)
    if ok:
        ax.add_collection(PolyCollection(
            [body_outline(o, a, t, plan.params) for a, t in ok], closed=True,
            facecolors="none", edgecolors="tab:green", linewidths=1.2, alpha=0.9, zorder=2))
        ax.add_collection(PolyCollection(
            [arm_rectangle(o, a, t.distance, width) for a, t in ok], closed=True,
            facecolors="tab:green", edgecolors="darkgreen", linewidths=0.8, alpha=0.35, zorder=2))
        ax.plot([t.x for _, t in ok], [t.y for _, t in ok], "o", color="tab:green", ms=6,
                ls="none", zorder=4)


def _draw_reach_tries(ax, plan: PlacementPlan) -> None:
    """The ``reach`` strategy's tries: per direction the band of distances the reachability model
    marks feasible, every rejected try (purple if out of reach, red otherwise), and for each
    candidate its body box and the footprint of the arm's swept volume along the approach."""
    o = np.array(plan.object_position[:2])
    for direction in plan.directions:
        c, s = np.cos(direction.angle), np.sin(direction.angle)
        reachable = [t.distance for t in direction.tries if "reach" not in t.reasons]
        if reachable:
            ax.plot(o[0] + c * np.array([min(reachable), max(reachable)]),
                    o[1] + s * np.array([min(reachable), max(reachable)]), "-", color="tab:cyan",
                    lw=5, alpha=0.55, solid_capstyle="butt", zorder=3.5)
        for t in direction.tries:
            if not t.accepted:
                ax.plot(t.x, t.y, "x", color="tab:purple" if "reach" in t.reasons else "tab:red",
                        ms=3, mew=0.8, alpha=0.6, zorder=3)
        for t in direction.kept_tries:
            body = body_outline(o, direction.angle, t, plan.params)
            ax.add_patch(Polygon(body, closed=True, fill=False, ec="tab:green", lw=1.0, zorder=2))
            ax.plot(t.x, t.y, "o", color="tab:green", ms=5, zorder=4)
            if plan.arm is not None and t.pitch is not None:
                boxes = arm_boxes(plan.arm).approach(plan.arm, np.array([[t.x, t.y]]), np.array(plan.object_position),
                                       plan.object_size[1], np.array([t.pitch]), np.array([t.branch]),
                                       np.array([t.grasp == "top"]))
                for quad in boxes.corners_xy()[0]:
                    ax.add_patch(Polygon(quad, closed=True, fc="tab:green", ec="darkgreen", alpha=0.25,
                                         lw=0.6, zorder=2))
