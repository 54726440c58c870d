"""The body check of a polygon base by height: the footprint up to the upper body, each upper
tier's polygon above it (a box base whose low part stands under a table top)."""

import math

import numpy as np
import pytest

from base_placement import OccupancyGrid, PlannerParams, plan_placements
from base_placement.core.footprint_checks import body_tiers, facing_yaw, footprint_points

BOX = ((0.048, 0.171), (0.048, -0.170), (-0.276, -0.170), (-0.276, 0.171))
#: A mast on the base's left half (away from the arm, which reaches along base -y).
MAST = ((0.048, 0.171), (0.048, 0.05), (-0.276, 0.05), (-0.276, 0.171))
ONE_TIER = PlannerParams(footprint=BOX, footprint_padding=0.02, robot_height=1.4, d_min=0.40, d_max=0.9,
                         arm_direction=-math.pi / 2, strategy="paper", k_obs=3, angle_step=math.pi / 2)
TWO_TIERS = PlannerParams(**{**ONE_TIER.as_dict(), "upper_body": [[0.30, MAST]]})
OBJECT = np.array([0.30, 0.0, 0.79])


def table_top(z: float = 0.74) -> np.ndarray:
    """Points every 1 cm over a table top x 0..1, y -0.5..0.5 (map, m)."""
    xs, ys = np.meshgrid(np.arange(0.0, 1.0, 0.01), np.arange(-0.5, 0.5, 0.01))
    return np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, z)])


def counts_west_of_object(cloud: np.ndarray, d: float, params: PlannerParams) -> int:
    """Body points of the stand point ``d`` m west of the object, its arm reaching east."""
    xs, ys = np.array([[OBJECT[0] - d]]), np.array([[OBJECT[1]]])
    yaw = facing_yaw(OBJECT, xs, ys, params.arm_direction)
    return int(footprint_points(cloud, xs, ys, yaw, params, OBJECT[:2])[0, 0])


def test_tiers_split_the_height_between_the_footprint_and_the_upper_body():
    (low, high, base), = body_tiers(ONE_TIER)
    assert (low, high, base.polygon) == (ONE_TIER.floor_clearance, 1.4, BOX)
    (l0, h0, t0), (l1, h1, t1) = body_tiers(TWO_TIERS)
    assert (l0, h0, t0.polygon, l1, h1, t1.polygon) == (ONE_TIER.floor_clearance, 0.30, BOX, 0.30, 1.4, MAST)


def test_a_base_under_a_table_edge_is_refused_by_one_tier_and_accepted_below_its_upper_body():
    cloud = table_top()
    d = 0.42  # the base's arm side (0.170 m from its origin) reaches 5 cm under the table's edge
    assert counts_west_of_object(cloud, d, ONE_TIER) > 100
    assert counts_west_of_object(cloud, d, TWO_TIERS) == 0
    # a low obstacle under the base still counts: the footprint holds the body up to the mast
    box = np.column_stack([np.full(20, 0.03), np.linspace(-0.10, 0.0, 20), np.full(20, 0.2)])
    assert counts_west_of_object(np.vstack([cloud, box]), d, TWO_TIERS) == 20


def test_an_upper_tier_that_meets_the_table_top_is_refused():
    cloud = table_top()
    d = 0.20  # the mast's side (0.05..0.171 m left of the origin) now reaches 3 cm under the edge
    assert counts_west_of_object(cloud, d, TWO_TIERS) > 50
    assert counts_west_of_object(table_top(z=1.6), d, TWO_TIERS) == 0  # above the body: nothing


def test_the_planner_stands_a_low_base_under_the_table_edge_when_its_mast_is_clear():
    grid = OccupancyGrid(np.zeros((80, 80), np.int8), 0.05, (-2.0, -2.0))  # the top is no map obstacle
    cloud = table_top()
    west = {}
    for name, params in (("one", ONE_TIER), ("two", TWO_TIERS)):
        plan = plan_placements(object_position=OBJECT, object_size=(0.05, 0.1), cloud=cloud, grid=grid,
                               params=params)
        west[name] = next(d for d in plan.directions if abs(math.remainder(d.angle - math.pi, 2 * math.pi)) < 1e-9)
    first_one, first_two = west["one"].tries[0], west["two"].tries[0]
    assert first_one.distance == pytest.approx(0.40) and first_two.distance == pytest.approx(0.40)
    assert first_one.reasons == ("body",) and first_one.body_points > 100
    assert first_two.reasons == () and first_two.body_points == 0


def test_upper_body_round_trips_checks_its_tiers_and_a_round_base_has_none():
    from base_placement.core.errors import InvalidParameterError

    assert PlannerParams.from_dict(TWO_TIERS.as_dict()) == TWO_TIERS
    assert PlannerParams(upper_body=[[0.3, MAST]]).upper_body is None  # the disc's own body check
    values = {**TWO_TIERS.as_dict()}
    for tiers, words in (([[0.3, MAST], [0.3, BOX]], "bottoms must increase"),
                         ([[1.5, MAST]], "below robot_height"),
                         ([[0.3, ()]], "tier 0: footprint polygon needs at least three vertices"),
                         ([[0.3]], "must be \\(bottom, polygon\\)")):
        with pytest.raises(InvalidParameterError, match=words):
            PlannerParams(**{**values, "upper_body": tiers})
