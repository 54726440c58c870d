"""The ``reach`` placement strategy's own checks: reach margin from the robot's model and the
arm's swept volume through the whole pickup (:func:`reach_checks`).

:func:`~base_placement.core.planner.plan_placements` with ``strategy="reach"`` tries, along every
direction of Algorithm 1, the distances :func:`reach_distances` (every ``reach_step`` metres over
the band the model marks feasible for the object's heights) with the same map and body checks as
the paper; instead of the paper's arm corridor it asks the model for the grasp the pickup would
choose there (reason ``reach`` if none) and counts cloud points in the volume the arm sweeps for
that grasp, from the stowed pose through approach, lift and retract (reason ``arm``). The camera
sees only the tops of things, so for the stowed hand (where it rests as the base parks) a point
up to :data:`SURFACE_DEPTH` above it counts, and the supporting surface (never an obstacle point)
is taken as a slab that deep: the hand under it, where the model does not know the surface
(nearer the base than the measured edge: a wing, a corner), is ``arm`` too. Every try the map
and body checks pass is evaluated (the planner asks only for those: the others cannot become
candidates); up to ``reach_keep`` accepted tries per direction with
the largest margins become candidates, each posed at the yaw that puts the arm plane through the
object (no turn left for the pickup).

The supporting surface is found in the cloud (the connected region of points within 2 cm of the
support height under the object, :func:`~base_placement.core.surface.supporting_surface`). The
model's third axis, the gap, was computed with a straight edge square to the base's heading and
ahead of the whole arm; each try's gap is measured where its arm goes: the smallest distance
ahead of the base centre of the surface's rim points (the cloud's own points, not the raster's
grown cells) in the arm's lane, ``hand_half_width`` about the arm plane
(:func:`~base_placement.core.surface.lane_gaps`). At a corner or an edge running askew that is
where the arm meets the surface, whatever lies beside the base on its other side; where no rim
point lies in the lane, ``gap = d - edge`` with the edge where a lane about the ray leaves the
raster. The stowed hand's check leaves the surface beyond that gap (ahead of the model's slab
edge) to the model and rules out a try whose stowed hand, widened by ``stow_margin`` (where the
base may park), meets the surface nearer than it; given the looks the cloud came from, also the
surface's bays no look saw past (:func:`~base_placement.core.surface.under_surface`). The margin is that of *any*
grasp (the pickup falls back from top to side by itself) under an error along the approach, with
the surface fixed (distance and gap change together); the swept volume is that of the grasp the
pickup would choose (top first).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from base_placement.core.arms import arm_boxes
from base_placement.core.params import PlannerParams
from base_placement.core.reachability import ReachabilityMap
from base_placement.core.carving import DepthView
from base_placement.core.box_counts import points_in_boxes, voxel_centroids
from base_placement.core.surface import lane_gaps, obstacle_mask, supporting_surface, under_surface
from base_placement.core.swept import CLEARANCE, SweptBoxes

#: Half-width (m) of the lane in which the surface edge is measured along each direction.
EDGE_LANE = 0.10
#: Cell size (m) of the supporting surface's raster.
SURFACE_CELL = 0.02
#: The points near the object are binned into cubes of this size (m) first; the surface, the
#: obstacles and the swept-volume test then work on the cubes' centroids, and a cube counts with
#: all its points when its centroid lies in the volume (a dense cloud shrinks ~10x).
VOXEL = 0.02
#: The supporting surface is taken this deep (m) below its top where the stowed hand might meet
#: it (the camera sees only its upper face): a table top and its apron.
SURFACE_DEPTH = 0.05


@dataclass(frozen=True)
class ReachChecks:
    """The ``reach`` strategy's verdicts, each (directions, tries) unless noted.

    ``margin`` reach margin (m): how far the base may end up off along the approach before no
    grasp is feasible (:meth:`~base_placement.core.reachability.ReachabilityMap.robust_margin`;
    <= 0: the model rules the try out);
    ``top`` True where that grasp is a top grasp; ``pitch`` (rad) and ``branch`` (0/1) of it;
    ``arm_points`` cloud points in its swept volume (0 where there is no grasp); ``stow_blocked``
    True where the stowed hand meets the supporting surface; ``yaw`` the stand point's heading
    (rad, map: the arm plane through the object); ``edge`` (directions,) the measured surface
    edge (m from the object along the direction, in a lane about it); ``gap`` the model's gap
    of each try (m, measured in the arm's lane; ``d - edge`` where no rim point lies there).
    """

    margin: np.ndarray
    top: np.ndarray
    pitch: np.ndarray
    branch: np.ndarray
    arm_points: np.ndarray
    yaw: np.ndarray
    edge: np.ndarray
    stow_blocked: np.ndarray | None = None
    gap: np.ndarray | None = None

    def arm_blocked(self, k_obs: int) -> np.ndarray:
        """Where the swept volume rules a feasible try out: more than ``k_obs`` points in it, or
        the stowed hand under the surface."""
        blocked = self.arm_points > k_obs
        return blocked if self.stow_blocked is None else blocked | self.stow_blocked


def reach_distances(model: ReachabilityMap, support: float, object_height: float,
                    step: float) -> np.ndarray:
    """Distances (m) to try: every ``step`` over the model's feasible band for these heights
    (over all gaps and both kinds), or over its whole distance axis if none is feasible (so that
    every try is rejected, and says why)."""
    band = model.distance_range(support, object_height)
    lo, hi = band if band is not None else (float(model.axes[3][0]), float(model.axes[3][-1]))
    n = int(math.floor((hi - lo) / step + 1e-9)) + 1
    return lo + step * np.arange(n, dtype=np.float64)


def window_distances(model: ReachabilityMap, support: float, object_height: float) -> np.ndarray:
    """Distances (m) to try when the ``reach_step`` tries find nothing: every value of the
    model's own distance axis over its feasible band for these heights (as
    :func:`reach_distances`), so that no feasible cell of the model, however narrow its window,
    lies between two tries."""
    band = model.distance_range(support, object_height)
    d = model.axes[3]
    lo, hi = band if band is not None else (float(d[0]), float(d[-1]))
    return d[(d >= lo) & (d <= hi)].astype(np.float64)


def stand_yaw(model: ReachabilityMap, object_position: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Heading (rad, map) of every stand point ``(xs, ys)`` (any shape, map): the arm plane
    through the object (:meth:`~base_placement.core.reachability.ReachabilityMap.arm_heading`
    less the arm's direction in the base frame)."""
    base = np.stack([xs, ys], axis=-1)
    return model.arm_heading(base, np.asarray(object_position, float)[:2]) - model.arm.direction


def reach_checks(points: np.ndarray, object_position: np.ndarray, object_height: float,
                 own_r: float, params: PlannerParams, model: ReachabilityMap,
                 cos_a: np.ndarray, sin_a: np.ndarray, dists: np.ndarray,
                 columns: tuple[np.ndarray, ...], views: Sequence[DepthView] = (),
                 todo: np.ndarray | None = None) -> ReachChecks:
    """Reach margins, chosen grasps and swept-volume point counts for the tries (see the module).

    ``columns`` = ``(z, dx, dy, rho2)`` of the points relative to the object
    (:func:`~base_placement.core.polar.relative_columns`); ``views``: the looks the points
    came from, if known (the stowed hand then also keeps off the parts of the surface they did
    not see, :func:`~base_placement.core.surface.under_surface`); ``todo`` (directions, tries)
    bool: the tries to check (None: all), e.g. those whose map and body checks passed. The
    others get NaN margins and gaps, no grasp and no swept-volume count; each checked try's
    verdicts are those it gets when every try is checked, to the bit.

    One pass over the cloud keeps the points within the arm's reach of the object (NaN rows fail
    the test and drop out) and bins them into :data:`VOXEL` cubes; the supporting surface is
    rasterised once; per direction only the obstacle cubes in the arm's lane are tested against
    that direction's swept boxes.
    """
    pos = np.asarray(object_position, float)
    support = pos[2] - object_height / 2.0
    n_dir, n_try = len(cos_a), len(dists)
    arm = model.arm
    reach_r = float(dists[-1]) + arm.hand_half_width + abs(arm.offset_y)
    z_top = arm.top_height()
    z, _, _, rho2 = columns
    # np.take of the rows, not points[index]: the same rows, ~3x faster on (N, 3)
    near = np.take(points, np.flatnonzero((z > params.floor_clearance) & (z <= z_top) & (rho2 <= reach_r * reach_r)),
                   axis=0)
    cand, weight = voxel_centroids(near, VOXEL)
    surface = supporting_surface(cand, pos, support, reach_r, cell=SURFACE_CELL)
    edge = surface.edges(pos[:2], cos_a, sin_a, float(dists[-1]), EDGE_LANE)
    rim = surface.rim_points(near, support)
    keep = obstacle_mask(cand, pos, own_r, support, surface, params.surface_clearance, params.floor_clearance)
    obstacles, weight = np.compress(keep, cand, axis=0), np.compress(keep, weight)

    xs = pos[0] + dists[None, :] * cos_a[:, None]
    ys = pos[1] + dists[None, :] * sin_a[:, None]
    base = np.stack([xs, ys], axis=-1)
    heading = model.arm_heading(base, pos[:2])  # of the arm's reach direction; the base's is below
    todo = np.ones((n_dir, n_try), dtype=bool) if todo is None else np.asarray(todo, dtype=bool)
    gap = _arm_lane_gaps(rim, pos[:2], arm, base, heading, cos_a, sin_a, dists, todo)
    gap = np.where(np.isfinite(gap), gap, dists[None, :] - edge[:, None])  # no rim seen: the lane's edge
    gap[~todo] = np.nan
    # the model's verdicts of the checked tries (elementwise: the same bits as over every try)
    g, d = gap[todo], np.broadcast_to(dists[None, :], gap.shape)[todo]
    top = np.zeros((n_dir, n_try), dtype=bool)
    margin = np.full((n_dir, n_try), np.nan)
    pitch = np.zeros((n_dir, n_try))
    branch = np.zeros((n_dir, n_try), dtype=np.int64)
    top[todo] = model.margins("top", support, object_height, g, d) > 0
    margin[todo] = model.robust_margin(support, object_height, g, d)
    pitch[todo], branch[todo] = _grasp_shape(model, support, object_height, g, d, top[todo])

    arm_points = np.zeros((n_dir, n_try), dtype=np.int64)
    stow_blocked = np.zeros((n_dir, n_try), dtype=bool)
    feasible = margin > 0  # NaN (not checked): False
    boxes_of = arm_boxes(arm)
    if feasible.any():
        stowed = boxes_of.stowed(arm, base[feasible], heading[feasible])
        back = -np.stack([np.cos(heading[feasible]), np.sin(heading[feasible])], axis=-1)
        stow_blocked[feasible] = under_surface(_wider(stowed, params.stow_margin), surface, support, SURFACE_DEPTH,
                                               beyond=(base[feasible], back, -gap[feasible]), views=views,
                                               rim=rim)
    if len(obstacles) and feasible.any():
        grasp = (arm, base[feasible], pos, object_height, pitch[feasible], branch[feasible], top[feasible])
        boxes = _concat(boxes_of.approach(*grasp), boxes_of.lift_retract(*grasp), _raised(stowed, SURFACE_DEPTH))
        counts = np.zeros(int(feasible.sum()), dtype=np.int64)
        first = np.concatenate([[0], np.cumsum(feasible.sum(axis=1))])
        ox, oy = obstacles[:, 0] - pos[0], obstacles[:, 1] - pos[1]
        for i in np.flatnonzero(feasible.any(axis=1)):
            part = slice(first[i], first[i + 1])
            s_lo, t_lo, t_hi = boxes_of.lane(arm, SweptBoxes(boxes.centre[part], boxes.axes[part], boxes.half[part]),
                                             pos, cos_a[i], sin_a[i])
            s = ox * cos_a[i] + oy * sin_a[i]
            t = oy * cos_a[i] - ox * sin_a[i]
            lane = (t >= t_lo) & (t <= t_hi) & (s >= s_lo)
            counts[part] = points_in_boxes(np.compress(lane, obstacles, axis=0), SweptBoxes(
                boxes.centre[part], boxes.axes[part], boxes.half[part]), np.compress(lane, weight))
        arm_points[feasible] = counts
    yaw = heading - arm.direction
    return ReachChecks(margin, top, pitch, branch, arm_points, yaw, edge, stow_blocked, gap)


def _arm_lane_gaps(rim: np.ndarray, object_xy: np.ndarray, arm, base: np.ndarray, yaw: np.ndarray,
                   cos_a: np.ndarray, sin_a: np.ndarray, dists: np.ndarray, todo: np.ndarray) -> np.ndarray:
    """:func:`~base_placement.core.surface.lane_gaps` of the tries ``todo`` (directions, tries;
    inf elsewhere), the arm's lane ``hand_half_width`` (and the clearance) about its plane,
    ``yaw`` the arm's reach heading (rad, map); per direction only the rim points in a band
    about the direction that holds every try's lane are looked at."""
    gap = np.full(yaw.shape, np.inf)
    if len(rim) == 0:
        return gap
    ahead = np.sqrt(np.maximum(dists ** 2 - arm.offset_y ** 2, 0.0))  # the object, along the heading
    half = arm.hand_half_width + CLEARANCE
    rx, ry = rim[:, 0] - object_xy[0], rim[:, 1] - object_xy[1]
    for i in np.flatnonzero(todo.any(axis=1)):
        s = rx * cos_a[i] + ry * sin_a[i]
        t = ry * cos_a[i] - rx * sin_a[i]
        band = (s >= -half) & (s <= dists[-1]) & (np.abs(t) <= abs(arm.offset_y) + 2.0 * half)
        k = todo[i]
        gap[i, k] = lane_gaps(np.compress(band, rim, axis=0), base[i, k], yaw[i, k], arm.offset_y, half, ahead[k])
    return gap


def _wider(boxes: SweptBoxes, margin: float) -> SweptBoxes:
    """``boxes`` (third axis vertical) ``margin`` metres larger along their two horizontal axes:
    where they may be when the base parks that far off."""
    if margin <= 0.0:
        return boxes
    half = boxes.half.copy()
    half[..., :2] += margin
    return SweptBoxes(boxes.centre, boxes.axes, half)


def _raised(boxes: SweptBoxes, depth: float) -> SweptBoxes:
    """``boxes`` (third axis vertical) reaching ``depth`` metres higher: a point seen that little
    above them is the top of something whose underside may reach down into them."""
    centre = boxes.centre.copy()
    half = boxes.half.copy()
    centre[..., 2] += depth / 2.0
    half[..., 2] += depth / 2.0
    return SweptBoxes(centre, boxes.axes, half)


def _concat(*parts: SweptBoxes) -> SweptBoxes:
    """The boxes of ``parts`` (each (T, B_i, ...)) side by side: (T, sum B_i, ...)."""
    return SweptBoxes(np.concatenate([p.centre for p in parts], axis=1),
                      np.concatenate([p.axes for p in parts], axis=1),
                      np.concatenate([p.half for p in parts], axis=1))


def _grasp_shape(model: ReachabilityMap, support: float, object_height: float, gap: np.ndarray,
                 d: np.ndarray, top: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pitch (rad) and branch of the chosen grasp per try (``gap``, distance ``d`` and ``top``
    of one shape, m), from the nearest grid row (nearest surface and object height, the
    modelled gap at or below the try's, as the margins use) at the nearest distance where that
    kind is feasible."""
    s_axis, h_axis, g_axis, d_axis = model.axes
    i = int(np.argmin(np.abs(s_axis - support)))
    j = int(np.argmin(np.abs(h_axis - object_height)))
    k = np.clip(np.searchsorted(g_axis, gap + 1e-9, side="right") - 1, 0, len(g_axis) - 1)
    pitch = np.zeros(gap.shape)
    branch = np.zeros(gap.shape, dtype=np.int64)
    for kind, mask in (("top", top), ("side", ~top)):
        rows_b = model.branch[kind][i, j][k]            # (tries, D)
        rows_p = model.pitch[kind][i, j][k]
        far = np.where(rows_b >= 0, np.abs(d_axis - d[..., None]), np.inf)
        n = np.argmin(far, axis=-1)
        p = np.take_along_axis(rows_p, n[..., None], axis=-1)[..., 0]
        b = np.take_along_axis(rows_b, n[..., None], axis=-1)[..., 0]
        pitch = np.where(mask, np.nan_to_num(p), pitch)
        branch = np.where(mask, np.maximum(b, 0), branch)
    return pitch, branch
