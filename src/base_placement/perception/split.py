"""Splitting a part made of objects that touch: distinct tops and walls in the top view.

Objects that touch (a canister with a bag lying against its foot, a cup pressed against a toy
brick) have continuous depth where they meet, so image connectivity and the merge rules make
them one part. Seen from above they are not one shape: each has its own top, and between two
tops the part's height dips, or falls down a wall, before it rises again. A part is cut there
on its height map, and the pieces that are not objects by themselves are joined again:

0. **Range.** Only a part whose depth noise at its range (detection's join tolerance) is below
   ``min_height`` is split: farther away, the sensor alone makes valleys and steps of an
   object's height (under the simulator's stereo model, beyond about 1.4 m with the default
   tolerance, a jug's smeared foot and its handle came apart).
1. **Height map.** The top-view grid (cells of ``CELL_M``, or ``CELL_PX`` pixels at the part's
   range if coarser) of the part's core, solid points (an edge's mixed pixels make false tops)
   holds in each cell the height above the plane of the highest point over it.
2. **Tops and valleys.** The regional maxima of the map that rise at least ``DYNAMIC_M`` above
   the highest pass to a higher one (its h-maxima: the regional maxima of the morphological
   reconstruction of the map lowered by ``DYNAMIC_M`` under it) flood the map downward, level by
   level (``LEVEL_M``; a watershed), into basins that meet in the valleys between tops.
3. **Walls.** Within a basin, neighbouring cells whose heights differ by ``STEP_M`` or more
   (steeper than 63 degrees over a 1 cm cell) are cut apart: a low object against a tall one's
   side has no top of its own when its top is flat and meets the wall. The pieces are the
   connected cells of one basin without a wall between; the part's other points go with the
   piece of the nearest cell.
4. **Objects, or not.** A piece is an object by itself only if it stands on the plane (the
   ``FOOT_QUANTILE`` height of its core points is below ``min_height``: a handle, a spout, a
   lid, a bottle's neck, the top of a box cut from its faces do not), shows at least
   ``MIN_AREA_M2`` of surface (its pixels times a pixel's footprint at its range: not a few
   pixels at an edge), has ``min_pixels`` pixels and lies in the part's largest stretch of
   touching cells (a gap in the top view, where depth is missing, parts nothing: the image
   joined what lies across it). Each piece that is not joins the neighbour it meets at the
   highest pass, the smallest first. Two pieces only a wall parts (in one basin)
   are joined unless the lower one's top is at most ``WALL_SHARE`` of the higher one's and it is
   flat (its cells' median height at least ``FLAT_SHARE`` of its top): the steps of one object's
   top (a dome, a lid) are smaller, and the ramp of mixed depths a translucent cup leaves
   behind its rim has no top of its own. Then a piece with ``INSIDE_SHARE`` of its cells inside another's top-view convex hull joins it (a marker in
   a mug, fruit in a bowl, a mug's inside cut from its rim by the inner wall).

One object with a handle, a lid or a spout has one top and one foot; two objects that touch have
two of each. Two objects of one height pressed together with no dip between their tops (two
equal boxes side by side) stay one part, and so does an object whose foot the other hides. Map frame, metres; heights above the supporting plane.
Parts are integer labels (N,) over the candidate points; :func:`split_touching` returns new
labels.
"""

from __future__ import annotations

import heapq

import numpy as np

from base_placement.perception.columns import row_norms
from base_placement.perception.components import grid_components
from base_placement.perception.robust import median, quantile

CELL_M = 0.01
CELL_PX = 2.0
DYNAMIC_M = 0.02
LEVEL_M = 0.01
STEP_M = 0.02
WALL_SHARE = 0.6
FLAT_SHARE = 0.7
MIN_AREA_M2 = 0.0016
INSIDE_SHARE = 0.5
FOOT_QUANTILE = 0.01
FOOT_MIN_CORE = 10

_K3 = np.ones((3, 3), dtype=np.uint8)


def split_touching(labels: np.ndarray, points: np.ndarray, h: np.ndarray, use: np.ndarray,
                   min_height: float, min_pixels: int, eye: np.ndarray, focal: float,
                   noise: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """New labels (N,) with every part (label) of two or more objects split into them.

    ``points`` (N, 3) map-frame points, ``h`` (N,) their heights above the plane, ``use`` (N,)
    the points that shape the height map (core, not flying), ``min_height`` (m) the height an
    object's foot is below, ``min_pixels`` the fewest pixels an object has, camera at ``eye``
    (3,) with focal length ``focal`` px; ``noise`` = (a, b): the depth noise a + b z^2 (m) at
    range z (m; detection's join tolerance): a part where it reaches ``min_height`` is left
    whole (the sensor alone makes valleys and steps of an object's height there)."""
    n = int(labels.max()) + 1 if len(labels) else 0
    out = labels.copy()
    count = np.bincount(labels, weights=use, minlength=n)
    big = np.flatnonzero(count >= 2 * min_pixels)
    if len(big) == 0:
        return out
    order = np.argsort(labels.astype(np.int16) if n < 2 ** 15 else labels, kind="stable")  # radix
    bounds = np.r_[0, np.cumsum(np.bincount(labels, minlength=n))]
    eye = np.asarray(eye, dtype=np.float64)
    x, y = points[:, 0], points[:, 1]  # columns: indexing them is 10 times faster than the rows
    nxt = n
    for part in big:  # a loop over parts (tens), vectorised over their points
        sel = order[bounds[part]:bounds[part + 1]]
        sample = sel[use[sel]][::8]  # the part's range, from a sample of its points
        z = median(row_norms(points[sample] - eye)) if len(sample) else 0.0
        pieces = _split(x[sel], y[sel], z, h[sel], use[sel], min_height, min_pixels, focal, noise)
        if pieces is None:
            continue
        out[sel] = np.where(pieces == 0, part, nxt + pieces - 1)  # the first piece keeps the label
        nxt += int(pieces.max())
    return out


def split_part(points: np.ndarray, h: np.ndarray, use: np.ndarray, min_height: float, min_pixels: int,
               eye: np.ndarray, focal: float, noise: tuple[float, float] = (0.0, 0.0)) -> np.ndarray | None:
    """Piece index (N,) from 0 of each of one part's points, or None when it is one object (see
    the module docstring; arguments as :func:`split_touching`)."""
    points = np.asarray(points, dtype=np.float64)
    z = median(row_norms(points[use] - np.asarray(eye, dtype=np.float64)))
    return _split(points[:, 0], points[:, 1], z, h, use, min_height, min_pixels, focal, noise)


def _split(x: np.ndarray, y: np.ndarray, z: float, h: np.ndarray, use: np.ndarray, min_height: float,
           min_pixels: int, focal: float, noise: tuple[float, float]) -> np.ndarray | None:
    """:func:`split_part` on one part's map x, y (N,) at range ``z`` (m) from the camera."""
    shown = np.flatnonzero(use)
    pixel = z / focal
    if noise[0] + noise[1] * z * z >= min_height:
        return None  # the sensor's noise alone makes valleys and steps of an object's height
    if len(x) * pixel * pixel < 2 * MIN_AREA_M2:
        return None  # too little surface for two objects
    cell = max(CELL_M, CELL_PX * pixel)
    i = ((x - x.min()) / cell).astype(np.int64)  # >= 0: truncation floors
    j = ((y - y.min()) / cell).astype(np.int64)
    shape = (int(i.max()) + 1, int(j.max()) + 1)
    key = i * shape[1] + j
    grid = np.zeros(shape[0] * shape[1], dtype=np.float32)
    np.maximum.at(grid, key[shown], h[shown].astype(np.float32))
    grid = grid.reshape(shape)
    occupied = grid > 0
    tops = top_markers(grid, occupied, DYNAMIC_M)
    basins = flood(grid, occupied, tops, LEVEL_M) if int(tops.max()) >= 2 else occupied.astype(np.int32)
    step = STEP_M
    cells = pieces_of(grid, occupied, basins, step)
    if int(cells.max()) < 2:
        return None
    piece = nearest_label(cells).ravel()[key]
    if _standing(piece, int(cells.max()) + 1, h, use, min_height, min_pixels, pixel) < 2:
        return None  # fewer than two pieces could be objects: no need to join them one by one
    adj = _passes(cells, grid)
    piece = _lift_high_points(piece, cells, grid, adj, h, use, step)
    return _join_non_objects(piece, cells, basins, grid, adj, h, use, min_height, min_pixels, pixel)


def _standing(piece: np.ndarray, n: int, h: np.ndarray, use: np.ndarray, min_height: float, min_pixels: int,
              pixel: float) -> int:
    """How many of the ``n`` pieces may stand on the plane by themselves: enough pixels and
    surface, and a core point below ``min_height`` (a bound on the quantile test of the join)."""
    count = np.bincount(piece, minlength=n)
    core = np.bincount(piece[use], minlength=n)
    low = np.full(n, np.inf)
    np.minimum.at(low, piece[use], h[use])
    big = (count >= min_pixels) & (core >= FOOT_MIN_CORE) & (count * pixel * pixel >= MIN_AREA_M2)
    return int(np.count_nonzero(big & (low < min_height)))


def _lift_high_points(piece: np.ndarray, cells: np.ndarray, grid: np.ndarray, adj: dict, h: np.ndarray,
                      use: np.ndarray, step: float) -> np.ndarray:
    """``piece`` (N,) with each point outside the height map (an edge pixel, a mixed one) that
    stands ``step`` (m) or more above its piece's top given to the tallest piece touching that
    piece: the rim pixels of a tall object fall, in the top view, beyond its side, over the low
    thing beside it."""
    top = _tops(cells, grid)
    high = ~use & (h > top[piece] + step)
    if not high.any():
        return piece
    tallest = np.arange(len(top))
    for k, near in adj.items():
        best = max(near, key=lambda x: top[x])
        if top[best] > top[k]:
            tallest[k] = best
    out = piece.copy()
    out[high] = tallest[piece[high]]
    return out


def _tops(cells: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The highest cell (m) of each piece (label of ``cells``; index 0 the empty cells)."""
    top = np.zeros(int(cells.max()) + 1)
    np.maximum.at(top, cells.ravel(), grid.ravel())
    return top


def _reconstruct(marker: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Morphological reconstruction by dilation of ``marker`` under ``mask`` (float32 (H, W),
    marker <= mask): iterated 3 x 3 dilations clipped by the mask until nothing changes (about
    the grid's diameter of steps)."""
    import cv2

    m = marker
    while True:
        prev = m
        for _ in range(4):
            m = np.minimum(cv2.dilate(m, _K3), mask)
        if np.array_equal(m, prev):
            return m


def top_markers(grid: np.ndarray, occupied: np.ndarray, dynamic: float) -> np.ndarray:
    """Labels (H, W) int32 from 1 of the tops of a height map ``grid`` (float32, > 0 where
    ``occupied``): its h-maxima, the regional maxima that rise at least ``dynamic`` (m) above the
    highest pass to any higher one (the regional maxima of the reconstruction of ``grid -
    dynamic`` under ``grid``), 8-connected; 0 elsewhere."""
    import cv2

    f = np.where(occupied, grid, 0.0).astype(np.float32)
    m = _reconstruct(np.maximum(f - np.float32(dynamic), 0.0).astype(np.float32), f)
    eps = np.float32(1e-4)  # the regional maxima of m: what a reconstruction of m - eps does not reach
    top = occupied & (m - _reconstruct(np.maximum(m - eps, 0.0).astype(np.float32), m) >= eps / 2)
    _, labels = cv2.connectedComponents(top.astype(np.uint8), connectivity=8)
    return labels.astype(np.int32)


def flood(grid: np.ndarray, occupied: np.ndarray, markers: np.ndarray, level: float) -> np.ndarray:
    """Basin labels (H, W) int32 of the occupied cells of the height map ``grid`` flooded from
    ``markers`` (int32 labels from 1) downward in steps of ``level`` (m): at each level, the
    cells at or above it join the adjacent basin (8-neighbours; where two basins meet, the higher
    label) until none is left to join. Cells that no marker reaches stay 0."""
    import cv2

    dtype = np.uint8 if markers.max() < 256 else np.float32  # cv2.dilate takes neither int32
    lab = markers.astype(dtype)
    band = np.where(occupied, np.ceil((float(grid.max()) - grid) / level), -1).astype(np.int64)
    for t in np.unique(band[band >= 0]):  # the levels that hold cells, from the top down
        allowed = (band >= 0) & (band <= t)
        while True:
            grown = cv2.dilate(lab, _K3)
            new = allowed & (lab == 0) & (grown > 0)
            if not new.any():
                break
            lab[new] = grown[new]
    return lab.astype(np.int32)


def pieces_of(grid: np.ndarray, occupied: np.ndarray, basins: np.ndarray, step: float) -> np.ndarray:
    """Labels (H, W) int32 from 1 of the pieces of a height map: 4-connected occupied cells of
    one basin (``basins``, any int labels) whose heights differ by less than ``step`` (m, no
    wall between them); 0 for the empty cells."""
    right = np.zeros(grid.shape, dtype=bool)
    down = np.zeros(grid.shape, dtype=bool)
    right[:, :-1] = (basins[:, 1:] == basins[:, :-1]) & (np.abs(grid[:, 1:] - grid[:, :-1]) < step)
    down[:-1] = (basins[1:] == basins[:-1]) & (np.abs(grid[1:] - grid[:-1]) < step)
    return grid_components(occupied, right, down).astype(np.int32)


def nearest_label(labels: np.ndarray) -> np.ndarray:
    """``labels`` (H, W) int32 with every 0 cell given the label of the nearest labelled cell
    (Euclidean, OpenCV's distance transform with labels); unchanged if no cell is labelled."""
    import cv2

    if not (labels == 0).any() or not (labels > 0).any():
        return labels
    src = (labels == 0).astype(np.uint8)
    _, index = cv2.distanceTransformWithLabels(src, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
    value = np.zeros(int(index.max()) + 1, dtype=np.int32)
    value[index[labels > 0]] = labels[labels > 0]
    return np.where(labels > 0, labels, value[index])


def _apart(cells: np.ndarray, lab: np.ndarray, vv: np.ndarray, uu: np.ndarray, n: int) -> set[int]:
    """The pieces (labels of ``cells``; ``lab`` at the labelled cells ``vv``, ``uu``) that lie
    apart from the part's largest stretch of touching cells (8-neighbours across at most one
    empty cell) in the top view: a gap, where depth is missing, is no evidence of two objects
    (the image and the merge rules joined them), so such a piece never stands apart by itself."""
    import cv2

    near = cv2.dilate((cells > 0).astype(np.uint8), _K3)
    _, comp = cv2.connectedComponents(near, connectivity=8)
    c = comp[vv, uu]
    if c.max() == c.min():
        return set()
    main = int(np.bincount(c).argmax())
    per = np.zeros(n, dtype=np.int64)
    per[lab] = c  # a piece lies in one stretch (its cells touch)
    return {int(k) for k in np.unique(lab) if per[k] != main}


def _passes(cells: np.ndarray, grid: np.ndarray) -> dict[int, dict[int, float]]:
    """Per piece (label of ``cells``), its neighbours (8-neighbour cells) and the highest pass to
    each (the lower of two touching cells' heights, the highest such pair)."""
    hgt, wid = cells.shape
    a, b, p = [], [], []
    for dv, du in ((0, 1), (1, 0), (1, 1), (1, -1)):
        x = cells[:hgt - dv, max(0, -du):wid - max(0, du)]
        y = cells[dv:, max(0, du):wid - max(0, -du)]
        gx = grid[:hgt - dv, max(0, -du):wid - max(0, du)]
        gy = grid[dv:, max(0, du):wid - max(0, -du)]
        meet = (x != y) & (x > 0) & (y > 0)
        a.append(x[meet])
        b.append(y[meet])
        p.append(np.minimum(gx, gy)[meet])
    a, b, p = np.concatenate(a), np.concatenate(b), np.concatenate(p)
    lo, hi = np.minimum(a, b).astype(np.int64), np.maximum(a, b).astype(np.int64)
    pair = lo * (int(cells.max()) + 1) + hi
    uniq, inverse = np.unique(pair, return_inverse=True)
    best = np.full(len(uniq), -np.inf)
    np.maximum.at(best, inverse.reshape(-1), p)
    adj: dict[int, dict[int, float]] = {}
    for q, v in zip(uniq.tolist(), best.tolist()):
        x, y = divmod(q, int(cells.max()) + 1)
        adj.setdefault(x, {})[y] = v
        adj.setdefault(y, {})[x] = v
    return adj


def _join_non_objects(piece: np.ndarray, cells: np.ndarray, basins: np.ndarray, grid: np.ndarray, adj: dict,
                      h: np.ndarray, use: np.ndarray, min_height: float, min_pixels: int,
                      pixel: float) -> np.ndarray | None:
    """Piece index (N,) from 0 of the part's points after the pieces (labels ``piece`` (N,) of
    the cells ``cells``, each within one of the ``basins``) that are not objects by themselves
    are joined to others (see the module docstring), or None if one piece is left."""
    n = int(cells.max()) + 1
    order = np.argsort(piece.astype(np.int16) if n < 2 ** 15 else piece, kind="stable")  # radix
    count = np.bincount(piece, minlength=n)
    bounds = np.r_[0, np.cumsum(count)]
    members = {int(k): order[bounds[k]:bounds[k + 1]] for k in np.flatnonzero(count)}
    vv, uu = np.nonzero(cells)
    lab = cells[vv, uu]
    ncell = np.bincount(lab, minlength=n).astype(np.float64)
    centre = np.stack([np.bincount(lab, vv, n), np.bincount(lab, uu, n)], axis=1) / np.maximum(ncell, 1)[:, None]
    adj = {k: dict(v) for k, v in adj.items()}  # joined below
    apart = _apart(cells, lab, vv, uu, n)
    root = np.arange(n)
    top = np.zeros(n)
    np.maximum.at(top, lab, grid[vv, uu])
    basin = dict(zip(lab.tolist(), basins[vv, uu].tolist()))  # a piece's basin: its larger share's

    def stands(k: int) -> bool:
        idx = members[k]
        core = idx[use[idx]]
        if k in apart:
            return False
        if len(idx) < min_pixels or len(core) < FOOT_MIN_CORE or len(idx) * pixel * pixel < MIN_AREA_M2:
            return False
        low = h[core]
        return bool(low.min() < min_height) and quantile(low, FOOT_QUANTILE) < min_height

    def join(k: int, into: int) -> None:
        members[into] = np.concatenate([members[into], members.pop(k)])
        basin[into] = basin[into] if ncell[into] >= ncell[k] else basin[k]
        centre[into] = (centre[into] * ncell[into] + centre[k] * ncell[k]) / max(ncell[into] + ncell[k], 1.0)
        ncell[into] += ncell[k]
        top[into] = max(top[into], top[k])
        root[root == k] = into
        for x, v in adj.pop(k, {}).items():
            adj[x].pop(k, None)
            if x != into:
                adj.setdefault(into, {})[x] = max(adj.get(into, {}).get(x, -np.inf), v)
                adj[x][into] = adj[into][x]

    ok = {k for k in members if stands(k)}  # a piece that stands keeps standing as others join it
    heap = [(len(members[k]), k) for k in members if k not in ok]
    heapq.heapify(heap)
    while heap and len(members) > 1:  # the smallest piece that is not an object first
        size, k = heapq.heappop(heap)
        if k not in members or size != len(members[k]):
            continue
        near = adj.get(k)
        if near:
            into = max(near, key=near.get)
        else:  # no cell of it touches another piece's: the piece whose cells' centre is nearest
            others = [x for x in members if x != k]
            into = min(others, key=lambda x: float(np.sum((centre[x] - centre[k]) ** 2)))
        join(k, into)
        if into not in ok:
            if stands(into):
                ok.add(into)
            else:
                heapq.heappush(heap, (len(members[into]), into))
    current = root[cells]
    flat = {k: median(grid[current == k]) >= FLAT_SHARE * top[k] for k in members}
    _join_steps(members, adj, top, basin, flat, join)
    if len(members) > 1:
        _join_inside(members, root[cells], join)
    if len(members) < 2:
        return None
    out = np.empty(len(piece), dtype=np.int64)
    for i, k in enumerate(sorted(members)):
        out[members[k]] = i
    return out


def _join_steps(members: dict, adj: dict, top: np.ndarray, basin: dict, flat: dict, join) -> None:
    """Join neighbouring pieces that only a wall parts (no valley: they lie in one basin) unless
    the lower one's top is at most ``WALL_SHARE`` of the higher one's and it is ``flat`` (the
    median height of its cells at least ``FLAT_SHARE`` of its top: a low thing with a top of its
    own against a tall one's side, not a ramp of a sensor's mixed depths), the smaller into the
    larger, until none is left to join."""
    changed = True
    while changed and len(members) > 1:
        changed = False
        for k in sorted(members, key=lambda x: len(members[x])):
            if k not in members:
                continue
            for x in list(adj.get(k, {})):
                low = k if top[k] <= top[x] else x
                if x in members and basin[k] == basin[x] and not (
                        top[low] <= WALL_SHARE * max(top[k], top[x]) and flat.get(low, False)):
                    small, large = sorted((k, x), key=lambda y: len(members[y]))
                    join(small, large)
                    flat[large] = flat.get(large, False) and flat.pop(small, False)
                    changed = True
                    break


def _join_inside(members: dict, cells: np.ndarray, join) -> None:
    """Join every piece with ``INSIDE_SHARE`` of its cells (``cells`` (H, W) labelled by piece)
    inside the top-view convex hull of a larger piece's cells to the largest such piece."""
    import cv2

    hulls = {}
    for k in members:
        vv, uu = np.nonzero(cells == k)
        filled = np.zeros(cells.shape, dtype=np.uint8)
        if len(vv):
            cv2.fillConvexPoly(filled, cv2.convexHull(np.stack([uu, vv], axis=1).astype(np.int32)), 1)
        hulls[k] = (filled > 0, max(1, len(vv)))
    by_size = sorted(members, key=lambda k: hulls[k][1])
    for k in by_size:  # the smallest first, each into the largest piece whose outline holds it
        mine = cells == k
        holders = [x for x in by_size[::-1] if x != k and x in members and hulls[x][1] > hulls[k][1]
                   and np.count_nonzero(mine & hulls[x][0]) >= INSIDE_SHARE * hulls[k][1]]
        if holders:
            join(k, holders[0])
