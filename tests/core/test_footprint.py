"""Footprints: Nav2's parameters and padding, and the polygon queries against brute force."""

import math

import numpy as np
import pytest
from matplotlib.path import Path
from scipy.spatial import ConvexHull

from base_placement.core import footprint as fp_module
from base_placement.core.errors import InvalidParameterError
from base_placement.core.footprint import (
    Footprint,
    FootprintError,
    points_in_footprints,
    polygons_free,
)
from base_placement.core.grid import OccupancyGrid

STRETCH = "[[0.048, 0.171], [0.048, -0.170], [-0.276, -0.170], [-0.276, 0.171]]"
STRETCH_BOX = ((0.048, 0.171), (0.048, -0.170), (-0.276, -0.170), (-0.276, 0.171))
# An L: the origin is inside the lower arm; the notch (x > -0.1, y > 0.05) is outside.
L_SHAPE = ((-0.3, -0.2), (0.1, -0.2), (0.1, 0.05), (-0.1, 0.05), (-0.1, 0.25), (-0.3, 0.25))


# -- references: plain loops ---------------------------------------------------------------
def ref_pad(vertices, padding):
    """Nav2's padFootprint, vertex by vertex."""
    def sign0(v):
        return -1.0 if v < 0 else (1.0 if v > 0 else 0.0)
    return [(x + sign0(x) * padding, y + sign0(y) * padding) for x, y in vertices]


def ref_turn(vertices, x, y, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return [(x + c * px - s * py, y + s * px + c * py) for px, py in vertices]


def ref_polygon_free(grid, x, y, yaw, fp, unknown_is_free):
    """Inside the extent and no blocked cell centre inside: every blocked cell, one pose."""
    verts = ref_turn(ref_pad(fp.polygon, fp.padding), x, y, yaw)
    x_min, x_max, y_min, y_max = grid.extent
    if any(not (x_min <= vx <= x_max and y_min <= vy <= y_max) for vx, vy in verts):
        return False
    rows, cols = np.nonzero(grid.blocked(unknown_is_free))
    centres = [(grid.origin[0] + (c + 0.5) * grid.resolution,
                grid.origin[1] + (r + 0.5) * grid.resolution) for r, c in zip(rows, cols)]
    return not (len(centres) and Path(verts).contains_points(centres).any())


def ref_points_in(points, x, y, yaw, fp, padded):
    if fp.is_circle:
        r = fp.radius + (fp.padding if padded else 0.0)
        return sum(math.hypot(px - x, py - y) <= r for px, py in points)
    verts = ref_turn(ref_pad(fp.polygon, fp.padding if padded else 0.0), x, y, yaw)
    return int(Path(verts).contains_points(points).sum())


def ref_even_odd(px, py, verts):
    """A hand even-odd test with the boundary counted inside (within 1e-9 m)."""
    inside = False
    for k in range(len(verts)):
        (ax, ay), (bx, by) = verts[k], verts[(k + 1) % len(verts)]
        if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
            inside = not inside
        ex, ey = bx - ax, by - ay
        t = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)))
        if math.hypot(px - ax - t * ex, py - ay - t * ey) <= 1e-9:
            return True
    return inside


# -- random inputs -------------------------------------------------------------------------
def random_convex(rng, scale):
    centre = rng.uniform(-0.5, 0.5, 2) * scale
    pts = rng.uniform(-scale, scale, (int(rng.integers(3, 12)), 2)) + centre
    hull = pts[ConvexHull(pts).vertices]
    return hull[::-1] if rng.random() < 0.5 else hull


def random_star(rng, scale):
    n = int(rng.integers(5, 13))
    angles = (np.arange(n) + rng.uniform(-0.4, 0.4, n)) * 2 * np.pi / n
    radii = rng.uniform(0.25, 1.0, n) * scale
    centre = rng.uniform(-0.6, 0.6, 2) * scale  # sometimes leaves the origin outside
    poly = centre + np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    return poly[::-1] if rng.random() < 0.5 else poly


def random_footprint(rng, polygon):
    padding = float(rng.choice([0.0, 0.01, 0.05]))
    try:
        return Footprint(polygon=polygon, padding=padding)
    except FootprintError:  # padding can fold a sharp star; the outline itself must be valid
        return Footprint(polygon=polygon)


def random_grid(rng):
    h, w = rng.integers(12, 30, 2)
    p = rng.uniform(0.01, 0.15)
    blocked = rng.choice(np.array([100, 60, -1], np.int8), (h, w))  # -1 is free if unknown is
    free = rng.choice(np.array([0, 20], np.int8), (h, w))
    data = np.where(rng.random((h, w)) < p, blocked, free)
    return OccupancyGrid(data, float(rng.uniform(0.05, 0.15)), tuple(rng.uniform(-2, 2, 2)))


def random_poses(rng, grid, n=30):
    x_min, x_max, y_min, y_max = grid.extent
    xy = np.column_stack([rng.uniform(x_min - 0.3, x_max + 0.3, n),
                          rng.uniform(y_min - 0.3, y_max + 0.3, n)])
    return xy, rng.uniform(-np.pi, np.pi, n)


# -- queries against brute force -----------------------------------------------------------
@pytest.mark.parametrize("shape", ["convex", "star"])
def test_polygons_free_matches_brute_force(shape):
    rng = np.random.default_rng(7 if shape == "convex" else 8)
    outcomes = {"free": 0, "blocked": 0, "exact free": 0, "exact blocked": 0}
    for _ in range(150):
        scale = rng.uniform(0.15, 0.6)
        poly = random_convex(rng, scale) if shape == "convex" else random_star(rng, scale)
        fp = random_footprint(rng, poly)
        grid = random_grid(rng)
        xy, yaw = random_poses(rng, grid)
        unknown_is_free = bool(rng.random() < 0.3)
        fast = polygons_free(grid, xy, yaw, fp, unknown_is_free)
        slow = [ref_polygon_free(grid, x, y, t, fp, unknown_is_free) for (x, y), t in zip(xy, yaw)]
        assert fast.dtype == bool and fast.tolist() == slow
        outcomes["free"] += int(fast.sum())
        outcomes["blocked"] += int((~fast).sum())
        # the poses neither radius decides reached the exact test
        exact = (~grid.discs_free(xy, fp.circumscribed_radius(), unknown_is_free)
                 & grid.discs_free(xy, fp.inscribed_radius(), unknown_is_free))
        outcomes["exact free"] += int((exact & fast).sum())
        outcomes["exact blocked"] += int((exact & ~fast).sum())
    assert min(outcomes.values()) >= 50, outcomes


def test_small_chunks_agree(monkeypatch):
    rng = np.random.default_rng(3)
    grid = random_grid(rng)
    xy, yaw = random_poses(rng, grid, 400)
    fp = Footprint(polygon=L_SHAPE, padding=0.01)
    whole = polygons_free(grid, xy, yaw, fp)
    points = rng.uniform(-2, 2, (500, 2))
    counts = points_in_footprints(points, xy, yaw, fp)
    monkeypatch.setattr(fp_module, "_CHUNK", 7)
    monkeypatch.setattr(fp_module, "_POSE_CHUNK", 3)
    assert np.array_equal(polygons_free(grid, xy, yaw, fp), whole)
    assert np.array_equal(points_in_footprints(points, xy, yaw, fp), counts)
    assert counts.sum() > 0


@pytest.mark.parametrize("shape", ["convex", "star", "circle"])
def test_points_in_footprints_matches_brute_force(shape):
    rng = np.random.default_rng({"convex": 11, "star": 12, "circle": 13}[shape])
    for _ in range(100):
        scale = rng.uniform(0.15, 0.6)
        if shape == "circle":
            fp = Footprint(radius=scale, padding=float(rng.choice([0.0, 0.05])))
        else:
            poly = random_convex(rng, scale) if shape == "convex" else random_star(rng, scale)
            fp = random_footprint(rng, poly)
        points = rng.uniform(-1.5, 1.5, (int(rng.integers(0, 300)), 2))
        xy = rng.uniform(-1.5, 1.5, (20, 2))
        yaw = rng.uniform(-np.pi, np.pi, 20)
        padded = bool(rng.random() < 0.5)
        fast = points_in_footprints(points, xy, yaw, fp, padded=padded)
        slow = [ref_points_in(points, x, y, t, fp, padded) for (x, y), t in zip(xy, yaw)]
        assert fast.dtype == np.int64 and fast.tolist() == slow


def test_hand_even_odd_agrees_with_matplotlib_and_the_module():
    rng = np.random.default_rng(5)
    for _ in range(40):
        poly = random_star(rng, 0.5)
        pts = rng.uniform(-0.8, 0.8, (60, 2))
        hand = [ref_even_odd(x, y, [tuple(v) for v in poly]) for x, y in pts]
        assert hand == Path(poly).contains_points(pts).tolist()
        fp = Footprint(polygon=poly)
        counts = points_in_footprints(pts, np.zeros((1, 2)), np.zeros(1), fp)
        assert counts.tolist() == [sum(hand)]


def test_turned_vertices():
    fp = Footprint(polygon=STRETCH_BOX, padding=0.01)
    xy, yaw = np.array([[1.0, 2.0], [-0.5, 0.3]]), np.array([0.3, -2.0])
    out = fp.turned(xy, yaw)
    assert out.shape == (2, 4, 2)
    for k, ((x, y), t) in enumerate(zip(xy, yaw)):
        assert np.allclose(out[k], ref_turn(ref_pad(STRETCH_BOX, 0.01), x, y, t), atol=1e-12)


# -- circles are discs ---------------------------------------------------------------------
def test_circle_footprint_is_discs_free_bit_for_bit():
    rng = np.random.default_rng(21)
    for _ in range(50):
        grid = random_grid(rng)
        xy, yaw = random_poses(rng, grid, 200)
        r, pad = rng.uniform(0.05, 0.5), float(rng.choice([0.0, 0.01, 0.1]))
        fp = Footprint(radius=r, padding=pad)
        for unknown_is_free in (False, True):
            expected = grid.discs_free(xy, r + pad, unknown_is_free)
            assert np.array_equal(polygons_free(grid, xy, yaw, fp, unknown_is_free), expected)


# -- hand-made cases -----------------------------------------------------------------------
def empty_grid():
    return OccupancyGrid(np.zeros((30, 30), np.int8), 0.1, (0.0, 0.0))  # 3 m x 3 m


def test_boundary_counts_as_inside():
    data = np.zeros((30, 30), np.int8)
    data[10, 20] = 100  # centre (2.05, 1.05)
    grid = OccupancyGrid(data, 0.1)
    fp = Footprint.from_nav2(footprint=STRETCH, footprint_padding=0.0)
    on_edge = np.array([[2.05 - 0.048, 1.05]])  # the front edge passes through the centre
    assert not polygons_free(grid, on_edge, [0.0], fp)[0]
    assert polygons_free(grid, on_edge - [1e-6, 0], [0.0], fp)[0]
    assert points_in_footprints([[2.05, 1.05]], on_edge, [0.0], fp).tolist() == [1]
    assert points_in_footprints([[2.05, 1.05]], on_edge - [1e-6, 0], [0.0], fp).tolist() == [0]


def test_polygon_must_stay_inside_the_map():
    fp = Footprint(polygon=STRETCH_BOX)
    grid = empty_grid()
    # rear at x = 0.3 - 0.276 = 0.024 >= 0 inside; at x = 0.27 the rear leaves the map
    assert polygons_free(grid, [[0.3, 1.5], [0.27, 1.5]], [0.0, 0.0], fp).tolist() == [True, False]
    # turned by pi the front is behind: x = 0.05 + 0.276 stays inside, 0.05 - 0.048 too
    assert polygons_free(grid, [[0.05, 1.5]], [np.pi], fp).tolist() == [True]


def test_l_shape_notch_is_outside():
    data = np.zeros((30, 30), np.int8)
    data[16, 15] = 100  # centre (1.55, 1.65): in the notch of an L at (1.5, 1.5), yaw 0
    grid = OccupancyGrid(data, 0.1)
    fp = Footprint(polygon=L_SHAPE)
    pose = np.array([[1.5, 1.5]])
    assert not grid.discs_free(pose, fp.circumscribed_radius())[0]  # the disc alone would refuse
    assert polygons_free(grid, pose, [0.0], fp).tolist() == [True]
    assert polygons_free(grid, pose, [np.pi], fp).tolist() == [False]  # turned: the lower arm
    notch, arm = [1.55, 1.65], [1.35, 1.65]
    assert points_in_footprints([notch, arm], pose, [0.0], fp).tolist() == [1]
    assert points_in_footprints([notch], pose, [0.0], fp).tolist() == [0]


def test_origin_outside_polygon_skips_the_inscribed_disc():
    data = np.zeros((30, 30), np.int8)
    data[15, 15] = 100  # centre (1.55, 1.55)
    grid = OccupancyGrid(data, 0.1)
    ring_side = Footprint(polygon=((0.3, -0.2), (0.6, -0.2), (0.6, 0.2), (0.3, 0.2)))  # ahead only
    assert ring_side.inscribed_radius() == pytest.approx(0.3)  # Nav2's, origin outside or not
    pose = np.array([[1.55, 1.55]])  # the obstacle sits at the origin, outside the polygon
    assert polygons_free(grid, pose, [0.0], ring_side).tolist() == [True]
    assert polygons_free(grid, pose - [0.45, 0], [0.0], ring_side).tolist() == [False]


def test_empty_scalar_and_nan_inputs():
    grid = empty_grid()
    fp = Footprint(polygon=STRETCH_BOX)
    assert polygons_free(grid, np.zeros((0, 2)), np.zeros(0), fp).shape == (0,)
    assert polygons_free(grid, [1.5, 1.5], 0.3, fp).tolist() == [True]
    assert points_in_footprints(np.zeros((0, 2)), [[0, 0]], [0], fp).tolist() == [0]
    pts = [[0.0, 0.0], [np.nan, 0.0], [0.01, 0.0]]
    assert points_in_footprints(pts, [[0, 0], [np.nan, 0], [0, 0]], [0, 0, np.nan], fp).tolist() \
        == [2, 0, 0]
    assert not polygons_free(grid, [[np.nan, 1.5], [1.5, 1.5]], [0.0, np.nan], fp).any()
    with pytest.raises(ValueError, match="yaws must have shape"):
        polygons_free(grid, [[1.0, 1.0], [2.0, 2.0]], [0.0, 0.0, 0.0], fp)


# -- Nav2 conventions ----------------------------------------------------------------------
def test_padding_as_nav2_pad_footprint():
    fp = Footprint(polygon=STRETCH_BOX, padding=0.01)
    assert np.allclose(fp.padded_polygon(),
                       [[0.058, 0.181], [0.058, -0.180], [-0.286, -0.180], [-0.286, 0.181]])
    diamond = Footprint(polygon=((0.3, 0.0), (0.0, 0.2), (-0.3, 0.0), (0.0, -0.2)), padding=0.05)
    assert np.allclose(diamond.padded_polygon(),  # sign0(0) = 0: on-axis vertices move outward only
                       [[0.35, 0.0], [0.0, 0.25], [-0.35, 0.0], [0.0, -0.25]])
    assert np.allclose(fp.padded_polygon(), ref_pad(STRETCH_BOX, 0.01))
    assert fp.unpadded() == Footprint(polygon=STRETCH_BOX)
    assert Footprint(radius=0.3, padding=0.02).padded_radius == pytest.approx(0.32)


def test_stretch_radii():
    fp = Footprint.from_nav2(footprint=STRETCH)  # Nav2's default padding, 0.01
    assert fp.padding == 0.01
    assert fp.inscribed_radius(padded=False) == pytest.approx(0.048)  # the front edge
    assert fp.circumscribed_radius(padded=False) == pytest.approx(math.hypot(0.276, 0.171))
    assert fp.inscribed_radius() == pytest.approx(0.058)
    assert fp.circumscribed_radius() == pytest.approx(math.hypot(0.286, 0.181))
    tri = Footprint(polygon=((1.0, 1.0), (1.0, -1.0), (-1.0, 0.0)))  # nearest point mid-edge
    assert tri.inscribed_radius() == pytest.approx(1 / math.sqrt(5))
    circle = Footprint(radius=0.25, padding=0.05)
    assert (circle.inscribed_radius(), circle.circumscribed_radius()) == pytest.approx((0.3, 0.3))
    assert circle.inscribed_radius(padded=False) == pytest.approx(0.25)


def test_as_dict():
    d = Footprint.from_nav2(footprint=STRETCH, footprint_padding=0.0).as_dict()
    assert d["polygon"] == [list(v) for v in STRETCH_BOX]
    assert d["padding"] == 0.0 and d["inscribed_radius"] == pytest.approx(0.048)
    assert d["circumscribed_radius"] == pytest.approx(math.hypot(0.276, 0.171))
    c = Footprint(radius=0.3).as_dict()
    assert c == {"radius": 0.3, "padding": 0.0,
                 "inscribed_radius": 0.3, "circumscribed_radius": 0.3}


def test_from_nav2_footprint_wins_and_falls_back():
    fp = Footprint.from_nav2(robot_radius=0.5, footprint=STRETCH)
    assert fp.polygon == STRETCH_BOX and not fp.is_circle
    for empty in ("[]", "", "  [] ", None, [], ()):
        fp = Footprint.from_nav2(robot_radius=0.3, footprint=empty, footprint_padding=0.02)
        assert fp == Footprint(radius=0.3, padding=0.02) and fp.is_circle
    assert Footprint.from_nav2(footprint=list(STRETCH_BOX)).polygon == STRETCH_BOX
    assert Footprint.from_nav2(footprint=np.array(STRETCH_BOX)).polygon == STRETCH_BOX
    compact = Footprint.from_nav2(footprint="[[1e3,.5],[+1,2],[3,-4]]")  # C++ float syntax
    assert compact.polygon == ((1000.0, 0.5), (1.0, 2.0), (3.0, -4.0))
    with pytest.raises(FootprintError, match="robot_radius"):
        Footprint.from_nav2(footprint="[]")


@pytest.mark.parametrize("text, message", [
    ("[[1, 2], [3, 4]]", "You must specify at least three points for the robot footprint"),
    ("[[1, 2], [3, 4], [5]]", "must be pairs of numbers. Found a point with 1 numbers"),
    ("[[1, 2, 3], [3, 4], [5, 6]]", "must be pairs of numbers. Found a point with 3 numbers"),
    ("[1, 2, 3]", "footprint point 0 must be an array of two numbers"),
    ("[[1, 2], 3, [5, 6]]", "footprint point 1 must be an array of two numbers"),
    ("[[1, 2], [3, 4], [5, 6]", "footprint must be an array of \\[x, y\\] points"),
    ("hello", "footprint must be an array of \\[x, y\\] points"),
    ("{x: 1}", "footprint must be an array of \\[x, y\\] points"),
    ("[[a, b], [3, 4], [5, 6]]", "footprint point 0 must be two numbers"),
    ("[[true, 1], [3, 4], [5, 6]]", "footprint point 0 must be two numbers"),
    ("[[0, 0], [1, 0], [.nan, 1]]", "footprint point 2 must be finite"),
    ("[[0, 0], [1, 1], [1, 0], [0, 1]]", "intersects itself"),
    ("[[0, 0], [1, 1], [2, 2]]", "zero area"),
])
def test_from_nav2_rejects(text, message):
    with pytest.raises(FootprintError, match=message) as info:
        Footprint.from_nav2(robot_radius=0.3, footprint=text)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, InvalidParameterError)


@pytest.mark.parametrize("kwargs, message", [
    ({"polygon": ((0, 0), (1, 0))}, "at least three vertices"),
    ({"polygon": ((0, 0), (1, 0), (float("nan"), 1))}, "vertex 2 x must be finite"),
    ({"polygon": ((0, 0), (1, 0), (2, 0))}, "zero area"),
    ({"polygon": ((0, 0), (1, 1), (1, 0), (0, 1))}, "intersects itself"),  # a bow-tie
    ({"polygon": ((0, 0), (1, 0), (1, 1), (0, 0))}, "do not close the ring"),
    ({"polygon": ((0, 0), (1, 0), (1, 0), (0, 1))}, "repeats vertex 1"),
    ({"polygon": ((0, 0), (2, 0), (1, 0), (1, 1))}, "intersects itself"),  # doubles back
    ({"polygon": ((0, 0), (2, 0), (2, 2), (1, 0), (0, 2))}, "intersects itself"),  # touches an edge
    ({"polygon": ((0, 0), (1, 0), (True, 1))}, "vertex 2 x must be a number"),
    ({"polygon": ((0, 0), (1, 0), (1,))}, "vertex 2 must be an \\(x, y\\) pair"),
    ({"polygon": "[[0, 0], [1, 0], [0, 1]]"}, "sequence of \\(x, y\\) pairs"),
    ({"radius": 0.0}, "radius must be positive"),
    ({"radius": float("inf")}, "radius must be finite"),
    ({"radius": 0.3, "padding": -0.01}, "padding must be at least 0"),
    ({"radius": 0.3, "polygon": STRETCH_BOX}, "exactly one of radius or polygon"),
    ({}, "exactly one of radius or polygon"),
])
def test_invalid_footprints(kwargs, message):
    with pytest.raises(FootprintError, match=message) as info:
        Footprint(**kwargs)
    assert "\n" not in str(info.value)


def test_circle_has_no_polygon_and_polygon_no_radius():
    with pytest.raises(FootprintError, match="no polygon"):
        Footprint(radius=0.3).padded_polygon()
    with pytest.raises(FootprintError, match="no radius"):
        _ = Footprint(polygon=STRETCH_BOX).padded_radius


def test_order_is_kept_and_frozen():
    cw = Footprint(polygon=STRETCH_BOX)
    ccw = Footprint(polygon=STRETCH_BOX[::-1])
    assert cw.polygon == STRETCH_BOX and ccw.polygon == STRETCH_BOX[::-1]
    assert np.array_equal(points_in_footprints([[0, 0], [0.1, 0]], [[0, 0]], [0], cw),
                          points_in_footprints([[0, 0], [0.1, 0]], [[0, 0]], [0], ccw))
    with pytest.raises(AttributeError):
        cw.padding = 0.1
