"""The world description: table and cells as the paper's, validation, seeded generation, the
compiled world's names and ids, and the start pose."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from base_placement.core.errors import BasePlacementError, InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.sim.scene import (
    BASELINE_GOAL,
    CHAIR_SLOTS,
    Chair,
    Clutter,
    GraspObject,
    Scene,
    Table,
    cell_position,
    default_scene,
    start_pose,
)
from base_placement.sim.world import World, build_world, compile_scene, world_xml


def test_cell_positions_are_the_contract_coordinates() -> None:
    xs = [cell_position(cx, 0)[0] for cx in range(3)]
    ys = [cell_position(0, cy)[1] for cy in range(4)]
    assert xs == pytest.approx([-0.2, 0.0, 0.2])
    assert ys == pytest.approx([-0.8, -0.6, -0.4, -0.2])
    assert cell_position(2, 3)[2] == pytest.approx(0.74)
    # Cell centres lie 20/40/60 cm from the long edge x = -0.4 and 10..70 cm from the short edge.
    t = Table()
    assert np.array(xs) - t.bounds[0] == pytest.approx([0.2, 0.4, 0.6])
    assert np.array(ys) - t.bounds[2] == pytest.approx([0.1, 0.3, 0.5, 0.7])


@pytest.mark.parametrize("cell", [(3, 0), (-1, 0), (0, 4), (1.5, 0), (True, 0)])
def test_bad_cells_are_rejected_with_a_clear_error(cell) -> None:
    with pytest.raises(InvalidParameterError, match=r"cell c[xy]"):
        cell_position(*cell)
    with pytest.raises(BasePlacementError):
        default_scene(cell=cell)


def test_table_geometry_matches_the_paper() -> None:
    parts = {p.name: p for p in Table().parts()}
    top = parts["table_top"]
    assert top.centre[2] + top.half[2] == pytest.approx(0.74)
    assert 2 * top.half[0] == pytest.approx(0.80) and 2 * top.half[1] == pytest.approx(1.80)
    legs = [parts[f"table_leg_{i}"] for i in range(4)]
    assert all(leg.centre[2] - leg.half[2] == pytest.approx(0.0) for leg in legs)
    assert all(leg.centre[2] + leg.half[2] == pytest.approx(0.71) for leg in legs)
    assert sorted({abs(leg.centre[0]) for leg in legs}) == pytest.approx([0.325])
    assert sorted({abs(leg.centre[1]) for leg in legs}) == pytest.approx([0.825])


def test_default_scene_puts_the_object_on_its_cell() -> None:
    scene = default_scene(cell=(2, 3), object_kind="cylinder")
    assert scene.target.kind == "cylinder"
    x, y, z = scene.target.position
    assert (x, y) == pytest.approx((0.2, -0.2))
    assert z == pytest.approx(0.74 + scene.target.size[2] / 2)
    box = default_scene()
    assert box.target.size == pytest.approx((0.05, 0.05, 0.10)) and box.target.mass == pytest.approx(0.1)


def test_invalid_descriptions_raise() -> None:
    with pytest.raises(InvalidParameterError, match="kind"):
        GraspObject(kind="sphere")
    with pytest.raises(InvalidParameterError, match="diameter"):
        GraspObject(kind="cylinder", size=(0.05, 0.06, 0.1))
    with pytest.raises(InvalidParameterError, match="mass"):
        GraspObject(mass=0.0)
    with pytest.raises(InvalidParameterError, match="unique"):
        Scene(objects=(GraspObject(name="target"),))
    with pytest.raises(InvalidParameterError, match="chair"):
        default_scene(chairs=("kitchen",))
    with pytest.raises(InvalidParameterError, match="jitter"):
        default_scene(jitter=0.5)


def test_seeded_generation_is_reproducible_and_keeps_clutter_apart() -> None:
    a = default_scene(chairs=3, clutter=4, seed=7, jitter=0.05)
    b = default_scene(chairs=3, clutter=4, seed=7, jitter=0.05)
    c = default_scene(chairs=3, clutter=4, seed=8, jitter=0.05)
    assert a == b
    assert a != c
    assert len(a.chairs) == 3 and len(a.clutter) == 4
    xy = np.array([a.target.position[:2]] + [k.position[:2] for k in a.clutter])
    d = np.linalg.norm(xy[:, None] - xy[None], axis=2) + np.eye(len(xy))
    assert d.min() >= 0.15
    x0, x1, y0, y1 = a.table.bounds
    assert np.all((xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1))


def test_scene_mjcf_compiles_with_contract_names() -> None:
    scene = default_scene(chairs=("east_south",), clutter=2, seed=1)
    model, data = compile_scene(scene)
    names = {model.geom(i).name for i in range(model.ngeom)}
    assert {"floor", "table_top", "object_target", "clutter_0", "clutter_1"} <= names
    assert {f"table_leg_{i}" for i in range(4)} <= names
    assert {f"wall_{s}" for s in ("east", "west", "north", "south")} <= names
    assert {"chair_0_seat", "chair_0_back"} | {f"chair_0_leg_{i}" for i in range(4)} <= names
    obj = model.geom("object_target")
    assert obj.condim[0] == 4
    assert model.body("object_target").jntnum[0] == 1  # a free joint
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "overview") >= 0
    assert all(model.light_castshadow[i] == 0 for i in range(model.nlight))
    # The object rests on the table: after a second of physics it has not moved.
    p0 = data.xpos[model.body("object_target").id].copy()
    mujoco.mj_step(model, data, nstep=500)
    assert np.linalg.norm(data.xpos[model.body("object_target").id] - p0) < 2e-3


@pytest.fixture(scope="module")
def world() -> World:
    return build_world(default_scene(clutter=1, seed=2), seed=2)


def test_world_has_contract_physics_and_ids(world: World) -> None:
    m = world.model
    assert m.opt.timestep == pytest.approx(0.002)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.impratio == pytest.approx(10)
    robot_names = {world.geom_name(g) for g in world.robot_geom_ids}
    assert robot_names and all(n.startswith("hsr_") for n in robot_names)
    assert {world.geom_name(g) for g in world.table_geom_ids} == {"table_top"} | {f"table_leg_{i}" for i in range(4)}
    assert world.geom_name(world.object_geom_ids["target"]) == "object_target"
    assert world.object_position() == pytest.approx(np.array(world.scene.target.position), abs=3e-3)
    assert {"base_x", "base_y", "base_yaw", "head_pan_joint"} <= set(world.qpos_adr)
    assert world.robot_contacts() == []
    with pytest.raises(InvalidParameterError, match="no object"):
        world.object_position("mug")


def test_world_base_pose_is_the_start_pose_and_read_from_physics(world: World) -> None:
    start = start_pose(2, world.scene)
    pose = world.base_pose()
    assert pose.distance_to(start) < 1e-3 and abs(pose.yaw - start.yaw) < 1e-3
    w2 = build_world(world.scene, robot_start=Pose2D(1.0, -2.0, 0.5))
    w2.set_base_velocity(0.2, 0.0, 0.0)
    w2.step(500)
    moved = w2.base_pose()
    assert moved.x == pytest.approx(1.2, abs=0.01) and moved.y == pytest.approx(-2.0, abs=1e-3)


def test_same_seed_same_world_and_trajectory() -> None:
    scene = default_scene(clutter=2, seed=5)
    a, b = build_world(scene, seed=5), build_world(scene, seed=5)
    assert world_xml(scene) == world_xml(default_scene(clutter=2, seed=5))
    for w in (a, b):
        w.set_base_velocity(0.3, 0.1, 0.2)
        w.step(300)
    assert np.array_equal(a.data.qpos, b.data.qpos)


@pytest.mark.parametrize("seed", range(8))
def test_start_pose_is_seeded_near_the_table_and_faces_it(seed: int) -> None:
    scene = default_scene(chairs=2, seed=seed)
    pose = start_pose(seed, scene)
    assert pose == start_pose(seed, scene)
    r = math.hypot(pose.x, pose.y)
    assert 1.8 <= r <= 2.4
    facing = math.atan2(-pose.y, -pose.x)
    assert abs(math.remainder(pose.yaw - facing, 2 * math.pi)) <= 0.1 + 1e-9
    assert abs(pose.x) <= 2.1 and abs(pose.y) <= 2.6
    assert all(math.hypot(pose.x - c.position[0], pose.y - c.position[1]) >= 0.7 for c in scene.chairs)


def test_baseline_goal_faces_the_short_edge() -> None:
    assert BASELINE_GOAL.y < Table().bounds[2] - 0.3
    assert BASELINE_GOAL.yaw == pytest.approx(math.pi / 2)
    assert set(CHAIR_SLOTS)  # no slot blocks the baseline goal
    assert all(math.hypot(x - BASELINE_GOAL.x, y - BASELINE_GOAL.y) > 0.8 for x, y, _ in CHAIR_SLOTS.values())
    assert Chair((0.0, 0.0)).parts(0)[0].name == "chair_0_seat"
    assert Clutter().mjcf(3).startswith('<body name="clutter_3"')
