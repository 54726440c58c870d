"""The reachability model's figure and the planning figure of a reach plan are written."""

import numpy as np

from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.planner import plan_placements
from base_placement.core.reachability import shipped_map
from base_placement.viz.planning_figure import plot_plan
from base_placement.viz.reach_figure import plot_reach_map


def test_reach_model_figure(tmp_path):
    path = plot_reach_map(shipped_map("hsr"), tmp_path / "reach.png")
    assert path.stat().st_size > 20_000


def test_planning_figure_of_a_reach_plan(tmp_path):
    xs, ys = np.meshgrid(np.arange(-0.4, 0.4, 0.01), np.arange(-0.5, 0.5, 0.01))
    cloud = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.74)])
    grid = OccupancyGrid(np.zeros((60, 60), np.int8), 0.05, (-1.5, -1.5))
    plan = plan_placements(object_position=np.array([0.3, 0.0, 0.79]), object_size=(0.05, 0.1),
                           cloud=cloud, grid=grid, params=PlannerParams(strategy="reach"))
    assert plan.candidates
    path = plot_plan(plan, grid, cloud, tmp_path / "plan.png", best=plan.candidates[0])
    assert path.stat().st_size > 20_000
