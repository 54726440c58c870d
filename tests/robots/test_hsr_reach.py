"""The shipped reachability model agrees with the simulated arm (the pickup's own static check,
in the bench world with a real table and legs, not the model's slab), and the command that
computes it reproduces it."""

import math

import mujoco
import numpy as np
import pytest

from base_placement.cli.main import main
from base_placement.core.pose import Pose2D
from base_placement.core.reachability import shipped_map
from base_placement.sim import hsr
from base_placement.sim.pickup import pickup, static_grasp
from base_placement.robots.hsr.reach_model import compute_map

SPEC = hsr.HSRSpec()
TABLE_EDGE = 0.4  # the bench table spans x in [-0.4, 0.4] with its top at 0.74 m
BOX = (0.05, 0.05, 0.10)


class _World:
    def __init__(self, object_xy):
        self.model = mujoco.MjModel.from_xml_string(hsr.bench_world_xml(object_xy=object_xy, object_size=BOX))
        self.data = mujoco.MjData(self.model)


def _stand(distance: float, gap: float):
    """The bench world with the box placed so that a base ``distance`` from it, facing -x with
    the arm plane through it, has the table edge ``gap`` ahead of its centre."""
    along = math.sqrt(distance ** 2 - SPEC.arm_offset_y ** 2)
    obj = (TABLE_EDGE + gap - along, 0.0)
    world = _World(obj)
    hsr.reset_robot(world.model, world.data, Pose2D(obj[0] + along, obj[1] + SPEC.arm_offset_y, math.pi))
    return world, np.array([obj[0], obj[1], 0.74 + BOX[2] / 2])


def _cells(model, rng, count, sign):
    """Cells on the 0.74 m surface, 10 cm objects, with the object on the table, whose margin
    of some grasp has ``sign`` and is at least 2 cm from the boundary."""
    i = int(np.argmin(np.abs(model.axes[0] - 0.74)))
    j = int(np.argmin(np.abs(model.axes[1] - 0.10)))
    union = (model.margin["top"][i, j] > 0) | (model.margin["side"][i, j] > 0)
    from base_placement.core.reachability import signed_margin

    margin = signed_margin(union, model.distance_step)
    gap, dist = model.axes[2], model.axes[3]
    along = np.sqrt(dist[None, :] ** 2 - SPEC.arm_offset_y ** 2)
    on_table = (along - gap[:, None] > 0.05) & (gap[:, None] < 0.5)
    k, n = np.nonzero(on_table & (sign * margin >= 0.02))
    pick = rng.choice(len(k), size=min(count, len(k)), replace=False)
    return [(float(gap[k[p]]), float(dist[n[p]]), model.margin["top"][i, j, k[p], n[p]] > 0) for p in pick]


@pytest.mark.parametrize("sign", [1, -1], ids=["feasible", "infeasible"])
def test_sampled_cells_agree_with_the_pickups_static_check(sign):
    model = shipped_map("hsr")
    cells = _cells(model, np.random.default_rng(7), 6, sign)
    assert len(cells) >= 4
    for gap, distance, top in cells:
        world, target = _stand(distance, gap)
        plan, why = static_grasp(world, target, object_size=BOX)
        assert (plan is not None) == (sign > 0), (gap, distance, why)
        if plan is not None:
            assert plan.kind == ("top" if top else "side"), (gap, distance)


def test_a_feasible_cell_is_picked_in_physics_and_an_infeasible_one_is_unreachable():
    world, target = _stand(0.58, 0.30)
    assert pickup(world, target, object_size=BOX).success
    world, target = _stand(0.80, 0.30)
    result = pickup(world, target, object_size=BOX)
    assert not result.success and result.reason == "unreachable"


def test_compute_map_reproduces_the_shipped_model_on_a_sub_grid():
    shipped = shipped_map("hsr")
    cut = (slice(3, 5), slice(1, 3), slice(1, 3), slice(10, 22))
    small = compute_map(axes=tuple(a[c] for a, c in zip(shipped.axes, cut)))
    for kind in ("top", "side"):
        assert np.array_equal(small.margin[kind] > 0, shipped.margin[kind][cut] > 0)
        np.testing.assert_allclose(small.pitch[kind], shipped.pitch[kind][cut])


def test_reach_command_refuses_bad_flags_before_computing(tmp_path, capsys):
    assert main(["reach", "--robot", "pr2", "--out", str(tmp_path / "m.npz")]) == 2
    assert "--robot" in capsys.readouterr().err
    assert main(["reach", "--out", str(tmp_path / "m.txt")]) == 2
    assert ".npz" in capsys.readouterr().err
    assert main(["reach", "--out", str(tmp_path / "m.npz"), "--figure", str(tmp_path / "f.xyz")]) == 2
    assert not list(tmp_path.iterdir())
