"""Ranking stand points by a motion cost (the paper's MotionCost in Algorithm 2)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from base_placement.core.pose import Pose2D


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
