"""Ranking stand points by a motion cost (the paper's MotionCost in Algorithm 2), and the costs
beyond the paper: the navigation's path length with the turn at the goal, and the reach margin.

Weights of the costs beyond the paper (all in metres of travel, so they add up):

* :data:`TURN_WEIGHT` per radian the base turns at the goal after arriving: the simulated base
  turns at up to 2 rad/s and drives at up to 1 m/s, the real HSR at ~0.22 m/s and ~1 rad/s,
  so a radian costs about as long as 0.1-0.2 m of driving.
* :data:`MARGIN_WEIGHT` per metre that a candidate's reach margin falls short of
  :data:`MARGIN_TARGET`: the margin is how far the base may end up off along the approach
  before the grasp fails, and the localisation error is a few centimetres, so a stand point
  with 5 cm of margin is worth a detour; 1 cm short costs as much as 10 cm of travel.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import COSTMAP_INSCRIBED
from base_placement.core.pose import Pose2D
from base_placement.core.travel import DistanceField, distance_field, turn_at_goal

TURN_WEIGHT = 0.1
MARGIN_TARGET = 0.05
MARGIN_WEIGHT = 10.0


class CostFunction(Protocol):
    """Cost of standing at ``candidate`` to pick ``object_position`` when the robot is at
    ``robot_pose`` (all in ``map``). Lower is better."""

    def __call__(self, candidate: Pose2D, object_position: np.ndarray, robot_pose: Pose2D) -> float:
        ...


def travel_and_reach_cost(candidate: Pose2D, object_position: np.ndarray, robot_pose: Pose2D) -> float:
    """The paper's cost: ``|candidate - robot| + |candidate - object|``, horizontal, metres."""
    return math.hypot(candidate.x - robot_pose.x, candidate.y - robot_pose.y) + math.hypot(
        candidate.x - object_position[0], candidate.y - object_position[1]
    )


@dataclass
class PathLengthCost:
    """Travel cost from the navigation's grid: the shortest 8-connected path length (m) over the
    map inflated by ``robot_radius`` from the robot to the candidate, plus ``turn_weight`` times
    the turn (rad) from the path's arrival heading to the candidate's yaw. One Dijkstra pass per
    robot pose serves every candidate (:func:`~base_placement.core.travel.distance_field`);
    unreachable candidates cost ``inf``."""

    grid: OccupancyGrid
    robot_radius: float
    unknown_is_free: bool = False
    turn_weight: float = TURN_WEIGHT
    _field: DistanceField | None = field(default=None, init=False, repr=False)

    def field_from(self, robot_pose: Pose2D) -> DistanceField:
        """The distance field from ``robot_pose`` (cached until the robot moves)."""
        f = self._field
        if f is None or not np.array_equal(f.start, robot_pose.xy):
            f = self._field = distance_field(self.grid, robot_pose.xy, self.robot_radius, self.unknown_is_free)
        return f

    def __call__(self, candidate: Pose2D, object_position: np.ndarray, robot_pose: Pose2D) -> float:
        f = self.field_from(robot_pose)
        length = float(f.path_length(candidate.xy[None, :])[0])
        return length + self.turn_weight * float(turn_at_goal(f, [candidate])[0])


@dataclass(frozen=True)
class ReachAwareCost:
    """``travel`` (any :class:`CostFunction`; the paper's straight-line cost by default) plus
    ``margin_weight`` times how far the candidate's reach margin (m, from ``margins``, e.g.
    :attr:`~base_placement.core.planner.PlacementPlan.candidate_margins`) falls short of
    ``margin_target``. A candidate without a margin counts as having none."""

    margins: Mapping[Pose2D, float]
    travel: CostFunction = travel_and_reach_cost
    margin_target: float = MARGIN_TARGET
    margin_weight: float = MARGIN_WEIGHT

    def __call__(self, candidate: Pose2D, object_position: np.ndarray, robot_pose: Pose2D) -> float:
        margin = self.margins.get(candidate, 0.0)
        shortfall = max(0.0, self.margin_target - margin)
        return float(self.travel(candidate, object_position, robot_pose)) + self.margin_weight * shortfall


def motion_cost(plan, grid: OccupancyGrid) -> CostFunction:
    """The executor's cost for a :class:`~base_placement.core.planner.PlacementPlan`: the
    paper's straight-line :func:`travel_and_reach_cost` for the paper's strategy; for ``reach``,
    :class:`ReachAwareCost` over :class:`PathLengthCost` on ``grid`` inflated by the
    navigation's radius (:attr:`~base_placement.core.params.PlannerParams.navigation_radius`:
    the navigation's path length and the turn at the goal, plus the reach-margin shortfall)."""
    if plan.params.strategy != "reach":
        return travel_and_reach_cost
    if plan.params.map_kind == "costmap":  # already inflated: its known cells below inscribed
        travel = PathLengthCost(grid.with_threshold(COSTMAP_INSCRIBED), 0.0, False)
    else:
        travel = PathLengthCost(grid, plan.params.navigation_radius, plan.params.unknown_is_free)
    return ReachAwareCost(plan.candidate_margins, travel=travel)


def candidate_costs(
    candidates: Sequence[Pose2D], object_position: np.ndarray, robot_pose: Pose2D,
    cost: CostFunction = travel_and_reach_cost,
) -> list[float]:
    """``cost`` of each candidate, in input order."""
    return [float(cost(c, object_position, robot_pose)) for c in candidates]


def rank_candidates(
    candidates: Sequence[Pose2D], object_position: np.ndarray, robot_pose: Pose2D,
    cost: CostFunction = travel_and_reach_cost,
) -> list[Pose2D]:
    """Candidates sorted by ascending ``cost`` (ties keep input order)."""
    costs = candidate_costs(candidates, object_position, robot_pose, cost)
    order = sorted(range(len(candidates)), key=costs.__getitem__)
    return [candidates[i] for i in order]
