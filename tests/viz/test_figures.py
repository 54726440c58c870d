import numpy as np
from PIL import Image

from base_placement import Attempt, PlannerParams, Pose2D, plan_placements
from base_placement.viz.heatmap import plot_success_heatmaps
from base_placement.viz.planning_figure import plot_plan


def test_planning_figure_is_written(small_scene, tmp_path):
    scene, cloud, grid = small_scene
    plan = plan_placements(object_position=scene.object_position, object_size=scene.object_size,
                           cloud=cloud, grid=grid, params=PlannerParams(strategy="paper"))
    start = Pose2D(1.5, -2.0, 2.0)
    attempt = Attempt(plan.candidates[0], False, start, 1.0)
    path = plot_plan(plan, grid, cloud, tmp_path / "sub" / "plan.png", robot_pose=start,
                     best=plan.candidates[0], attempts=[attempt],
                     routes=[np.array([[1.5, -2.0], [plan.candidates[0].x, plan.candidates[0].y]])])
    with Image.open(path) as img:
        rgb = np.asarray(img.convert("RGB"))
    assert rgb.shape[0] > 400 and rgb.shape[1] > 400
    # accepted stand points are drawn in matplotlib's green, rejected tries in its red
    assert (np.abs(rgb.astype(int) - [44, 160, 44]).sum(axis=2) < 30).sum() > 50
    assert (np.abs(rgb.astype(int) - [214, 39, 40]).sum(axis=2) < 30).sum() > 50


def test_heatmap(tmp_path):
    cells = {(cx, cy): (cx + cy, 5) for cx in range(3) for cy in range(4)}
    path = plot_success_heatmaps({"a": cells, "b": cells}, tmp_path / "h.png", title="t")
    assert path.stat().st_size > 5_000
