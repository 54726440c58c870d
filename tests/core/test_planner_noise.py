"""Algorithm 1 on noisy clouds: the target's own points, smeared by sensor noise and outliers,
must not block its arm corridors, while real clutter still does (property tests)."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from base_placement import OccupancyGrid, PlannerParams, plan_placements
from base_placement.benchmark.reference import plan_as_records, reference_plan

OBJ = np.array([0.0, 0.0, 0.79])          # a 5 x 5 x 10 cm box standing on a 0.74 m table
SIZE = (0.05, 0.10)
TABLE_TOP = 0.74


def grid(size=6.0, res=0.05):
    n = int(size / res)
    return OccupancyGrid(np.zeros((n, n), np.int8), res, (-size / 2, -size / 2))


def box_surface(centre, half, spacing, rng):
    """Dense points on the faces of an axis-aligned box (what a close camera sees, and more)."""
    c, h = np.asarray(centre, float), np.asarray(half, float)
    faces = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        n = [max(2, int(2 * h[a] / spacing)) for a in others]
        u, v = np.meshgrid(np.linspace(-h[others[0]], h[others[0]], n[0]),
                           np.linspace(-h[others[1]], h[others[1]], n[1]))
        for sign in (-1.0, 1.0):
            f = np.zeros((u.size, 3))
            f[:, others[0]], f[:, others[1]], f[:, axis] = u.ravel(), v.ravel(), sign * h[axis]
            faces.append(f + c)
    return np.vstack(faces)


def scene(rng, clutter=True):
    """A small table top (0.3 x 0.5 m, 5 mm spacing: no body box reaches it), the target, and a
    clutter item 0.2 m along +y."""
    xs, ys = np.meshgrid(np.arange(-0.15, 0.15, 0.005), np.arange(-0.25, 0.25, 0.005))
    table = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, TABLE_TOP)])
    target = box_surface(OBJ, (0.025, 0.025, 0.05), 0.003, rng)
    parts = [target, table]
    if clutter:
        parts.append(box_surface((0.0, 0.2, 0.80), (0.02, 0.02, 0.06), 0.004, rng))
    return np.vstack(parts), len(target)


def add_noise(cloud, rng, sigma, outliers):
    noisy = cloud + rng.normal(0.0, sigma, cloud.shape)
    k = rng.random(len(cloud)) < outliers
    noisy[k] += rng.uniform(-0.05, 0.05, (int(k.sum()), 3))
    return noisy


def accepted(plan):
    return [d.accepted is not None for d in plan.directions]


def arm_rejections(plan):
    return sum("arm" in t.reasons for d in plan.directions for t in d.tries)


PARAMS = PlannerParams(angle_step=np.pi / 8, strategy="paper")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), sigma=st.floats(0.0, 0.006),
       outliers=st.floats(0.0, 0.005), with_points=st.booleans())
def test_noisy_cloud_gives_the_same_stand_points_as_the_clean_one(seed, sigma, outliers, with_points):
    rng = np.random.default_rng(seed)
    clean, n_target = scene(rng)
    noisy = add_noise(clean, rng, sigma, outliers)
    g = grid()
    kw = dict(object_position=OBJ, object_size=SIZE, grid=g, params=PARAMS)
    ref = plan_placements(cloud=clean, **kw)
    got = plan_placements(cloud=noisy, object_points=noisy[:n_target] if with_points else None, **kw)
    assert accepted(got) == accepted(ref)
    # the clutter item still blocks the corridor that runs through it (direction +y)
    assert got.directions[4].tries[0].reasons == ("arm",)


def test_without_the_noise_margin_the_targets_own_points_block_its_corridors():
    """The defect this margin fixes: 4 mm of noise, the bare footprint circumcircle."""
    rng = np.random.default_rng(0)
    clean, _ = scene(rng, clutter=False)
    noisy = add_noise(clean, rng, 0.004, 0.005)
    kw = dict(object_position=OBJ, object_size=SIZE, cloud=noisy, grid=grid())
    bare = plan_placements(params=PlannerParams(angle_step=np.pi / 8, own_margin=0.0, strategy="paper"), **kw)
    robust = plan_placements(params=PARAMS, **kw)
    assert arm_rejections(bare) > 8 and arm_rejections(robust) == 0
    assert all(accepted(robust))


def test_points_assigned_to_the_target_widen_its_own_region():
    """An object wider than its stated width (or a centre estimate off by 2 cm): its assigned
    points say how far it reaches, so its own surface is not an obstacle."""
    rng = np.random.default_rng(1)
    big = box_surface((0.02, 0.0, 0.79), (0.05, 0.05, 0.05), 0.003, rng)
    cloud = np.vstack([scene(rng, clutter=False)[0], big])
    kw = dict(object_position=OBJ, object_size=SIZE, cloud=cloud, grid=grid(), params=PARAMS)
    assert arm_rejections(plan_placements(**kw)) > 0
    plan = plan_placements(object_points=big, **kw)
    assert arm_rejections(plan) == 0
    assert plan.own_radius >= np.hypot(0.07, 0.05) + PARAMS.own_margin - 1e-9
    assert plan_as_records(plan) == reference_plan(OBJ, SIZE, cloud, grid(), PARAMS, object_points=big)
