"""Where the reach strategy's time goes (bench --profile) and its first plan in a fresh process:
the figures' shape on a tiny scene, not their values."""

import numpy as np

from base_placement.benchmark.first_call import measure, save_scene
from base_placement.benchmark.profile import OWN_WORK, TOP, first_profile, profile_plans, stages, warm_profile
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams


def _scene():
    grid = OccupancyGrid(np.zeros((24, 24), np.int8), 0.25, (-3.0, -3.0))
    rng = np.random.default_rng(0)
    top = np.column_stack([rng.uniform(-0.4, 0.4, (400, 2)), np.full(400, 0.74)])
    return top, grid, (0.0, 0.0, 0.79), (0.05, 0.1)


def test_a_profile_lists_the_top_functions_and_the_rest_summing_to_the_whole():
    cloud, grid, pos, size = _scene()
    rows = warm_profile(dict(object_position=pos, object_size=size, cloud=cloud, grid=grid,
                             params=PlannerParams(strategy="reach")), plans=2)
    assert len(rows) == TOP + 1 and rows[-1]["function"] == "everything else"
    assert abs(sum(r["share"] for r in rows) - 1.0) < 1e-9
    assert [r["ms"] for r in rows[:-1]] == sorted((r["ms"] for r in rows[:-1]), reverse=True)
    assert any("core/" in r["function"] for r in rows)  # the package's own functions, by file


def test_the_stages_split_the_plan_and_the_route_check_appears_with_a_start():
    from base_placement.core.pose import Pose2D

    cloud, grid, pos, size = _scene()
    kwargs = dict(object_position=pos, object_size=size, cloud=cloud, grid=grid,
                  params=PlannerParams(strategy="reach"))
    rows = stages(profile_plans(kwargs, plans=2), 2)
    names = [r["stage"] for r in rows]
    assert names == ["core/reach_planner.py:reach_distances", "core/reach_strategy.py:near_cloud",
                     "core/reach_planner.py:reach_checks",
                     "core/map_checks.py:stand_points_free", "core/reach_strategy.py:body_counts", OWN_WORK]
    assert abs(sum(r["share"] for r in rows) - 1.0) < 1e-9 and min(r["ms"] for r in rows) > 0
    routed = stages(profile_plans({**kwargs, "start": Pose2D(-2.0, -2.0, 0.0)}, plans=2), 2)
    assert "core/map_checks.py:reachable" in [r["stage"] for r in routed]


def test_the_first_plan_is_measured_and_profiled_in_a_fresh_process(tmp_path):
    cloud, grid, pos, size = _scene()
    save_scene(tmp_path / "scene.npz", cloud, grid, pos, size)
    doc = measure(tmp_path / "scene.npz", "reach")
    assert set(doc) == {"import_s", "setup_s", "first_s", "warm_s"} and min(doc.values()) > 0
    rows = first_profile(cloud, grid, pos, size, "hsr")
    assert rows[-1]["function"] == "everything else" and abs(sum(r["share"] for r in rows) - 1.0) < 1e-9
