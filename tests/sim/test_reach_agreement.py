"""The reach model against the pickup it was computed for: from the stand points the model
calls reachable, the simulated robot's pickup picks (a middle cell of the paper's grid)."""

import pytest


def test_stretch_picks_from_the_stand_points_its_model_calls_reachable():
    pytest.importorskip("stretch_urdf")
    from base_placement.sim.reach_agreement import cell_agreement

    result = cell_agreement("stretch3", (1, 2), per_cell=2)
    assert result.tried == 2 and result.picked == 2, result.failures
