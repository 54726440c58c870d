"""The reachability model as data: margins, interpolation, files, the shipped HSR model."""

import numpy as np
import pytest

from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.core.reachability import (
    AXES,
    ReachabilityMap,
    robot_names,
    shipped_map,
    signed_margin,
)


def test_signed_margin_is_positive_exactly_on_feasible_cells_and_counts_distance():
    feasible = np.array([[0, 0, 1, 1, 1, 1, 0], [1, 1, 1, 0, 0, 0, 0]], bool)
    m = signed_margin(feasible, 0.01)
    assert np.array_equal(m > 0, feasible)
    # first row: cells 2..5 feasible; cell 3 is 2 cells from the nearest infeasible one (1 and 6)
    np.testing.assert_allclose(m[0], [-0.015, -0.005, 0.005, 0.015, 0.015, 0.005, -0.005])
    # a run touching the row's end is bounded by the infeasible cell on its other side only
    np.testing.assert_allclose(m[1, :3], [0.025, 0.015, 0.005])


def test_shipped_model_loads_and_knows_the_hsr_reach():
    model = shipped_map("hsr")
    assert "hsr" in robot_names() and model.robot == "hsr"
    assert model.shape == tuple(len(a) for a in model.axes) and len(AXES) == 4
    # the measured facts (DESIGN.md): a small box on the 0.74 m table is reachable from about
    # 0.46-0.73 m, top grasps around 0.5-0.66 m; nothing from 0.40 m or 0.78 m
    lo, hi = model.distance_range(0.74, 0.10)
    assert 0.44 <= lo <= 0.50 and 0.70 <= hi <= 0.75
    assert model.margins("top", 0.74, 0.10, 0.40, 0.58) > 0.03
    assert model.best_margin(0.74, 0.10, 0.40, 0.40) < 0
    assert model.best_margin(0.74, 0.10, 0.40, 0.78) < 0
    # outside the modelled heights: not known to be reachable
    assert model.best_margin(2.0, 0.10, 0.40, 0.6) == -np.inf
    assert model.choose(0.74, 0.10, 0.40, 0.58).kind == "top"


def test_interpolation_is_exact_on_grid_points_and_between_kinds_any_is_the_union():
    model = shipped_map("hsr")
    s, h, g, d = (np.asarray(a) for a in model.axes)
    i, j, k = 3, 1, 2
    got = model.margins("top", s[i], h[j], g[k], d)
    np.testing.assert_allclose(got, model.margin["top"][i, j, k], atol=1e-6)
    union = (model.margin["top"][i, j, k] > 0) | (model.margin["side"][i, j, k] > 0)
    assert np.array_equal(model.best_margin(s[i], h[j], g[k], d) > 0, union)


def test_save_and_load_round_trip(tmp_path):
    model = shipped_map("hsr")
    path = tmp_path / "m.npz"
    model.save(path)
    again = ReachabilityMap.load(path)
    assert again.arm == model.arm and again.object_width == model.object_width
    for kind in ("top", "side"):
        np.testing.assert_array_equal(again.margin[kind], model.margin[kind])
        np.testing.assert_array_equal(again.branch[kind], model.branch[kind])


def test_bad_files_and_names_are_named_errors(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(FileFormatError, match="bad.npz"):
        ReachabilityMap.load(bad)
    np.savez(tmp_path / "partial.npz", meta=np.array(["hsr", "1", "0.05", ""]))
    with pytest.raises(FileFormatError, match="malformed"):
        ReachabilityMap.load(tmp_path / "partial.npz")
    with pytest.raises(InvalidParameterError, match="no reachability model"):
        shipped_map("pr2")
    with pytest.raises(InvalidParameterError, match="grasp kind"):
        shipped_map("hsr").margins("overhand", 0.74, 0.1, 0.3, 0.6)


def test_margins_of_many_tries_at_one_height_equal_each_try_looked_up_alone():
    # a plan's tries share the surface and object heights: that lookup (heights as numbers, or
    # as arrays of one value) takes the bracketing rows once; one point alone takes the general
    # path, point by point
    model = shipped_map("hsr")
    rng = np.random.default_rng(5)
    s_axis, h_axis, g_axis, d_axis = model.axes
    for surface, height in ((0.74, 0.10), (float(s_axis[1]), float(h_axis[0])), (0.6123, 0.0771)):
        gap = rng.uniform(g_axis[0] - 0.05, g_axis[-1] + 0.1, 80)
        dist = rng.uniform(d_axis[0] - 0.05, d_axis[-1] + 0.05, 80)
        many = model.all_margins(surface, height, gap, dist)
        alone = np.stack([model.all_margins(np.array([surface]), np.array([height]), np.array([g]),
                                            np.array([d]))[0] for g, d in zip(gap, dist)])
        np.testing.assert_array_equal(many, alone)
        np.testing.assert_array_equal(many, model.all_margins(np.full(80, surface), np.full(80, height), gap, dist))
        assert np.isfinite(many).any()


def test_a_height_measured_a_few_millimetres_off_a_row_is_looked_up_on_that_row():
    model = shipped_map("hsr")
    s, h, g, d = (np.asarray(a) for a in model.axes)
    i, j, k = 3, 1, 4                      # the 0.74 m table, a 0.10 m object, a 0.30 m gap
    on_row = model.best_margin(s[i], h[j], g[k], d)
    # 0.2 mm above the table's row and 3 mm below the object's: the same row, not the 0.84 m
    # table's and the 0.05 m object's as well
    np.testing.assert_array_equal(model.best_margin(s[i] + 0.0002, h[j] - 0.003, g[k], d), on_row)
    # clearly between rows: the smaller of the bracketing rows' values
    between = model.best_margin(s[i] + 0.05, h[j], g[k], d)
    np.testing.assert_allclose(between, np.minimum(on_row, model.best_margin(s[i + 1], h[j], g[k], d)))
    assert (between <= on_row).all() and (between < on_row).any()
