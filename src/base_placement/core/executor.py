"""Algorithm 2 of the paper: navigate to the best stand point, fall back on failure, pick up;
optionally look at the object again from the stand point before the pickup (closed loop)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from base_placement.core.pose import Pose2D
from base_placement.core.ranking import (
    CostFunction,
    candidate_costs,
    travel_and_reach_cost,
)


class Robot(Protocol):
    """What the executor needs from a robot backend (simulation, ROS, or a test fake)."""

    def current_pose(self) -> Pose2D:
        """The base's pose in ``map``."""

    def navigate(self, goal: Pose2D) -> bool:
        """Drive to ``goal`` (map frame); True if the base got there."""

    def pickup(self, object_position: np.ndarray) -> Any:
        """Pick the object at ``object_position`` (map frame, metres); truthy on success."""


@dataclass(frozen=True)
class Sighting:
    """What a look at the object from the stand point found (map frame, metres).

    ``position`` (3,) is the object's re-measured centre (None when it was not found again);
    ``reason`` is None when the pickup may go ahead from here, else why not (``object_lost``, or
    the stand point is no good for the re-measured object, e.g. ``unreachable``): the attempt then
    fails with that reason and Algorithm 2 moves on to the next stand point. ``detail`` says why
    in words; ``record`` is the backend's account of the look (plain data, for reports).
    """

    position: np.ndarray | None
    reason: str | None = None
    detail: str = ""
    record: Any = None


#: A look from the stand point: called with the object's expected centre (3,) (map frame) after
#: every successful navigation, before the pickup.
Look = Callable[[np.ndarray], Sighting]


@dataclass(frozen=True)
class Attempt:
    """One navigation attempt: the goal, where the robot started, the goal's cost then, whether
    navigation succeeded, what the pickup from there returned (None if none was run) and what
    the look from there found (None without a look)."""

    goal: Pose2D
    navigated: bool
    start: Pose2D
    cost: float
    pickup_result: Any = None
    sighting: Sighting | None = None


@dataclass(frozen=True)
class PickOutcome:
    """Result of :func:`pick_with_fallback`.

    ``failure_reason`` is None on success, ``"no_candidates"``, ``"navigation_failed"`` (every
    candidate's navigation failed), the look's reason (e.g. ``"object_lost"``), or the pickup's own
    ``reason`` (``"pickup_failed"`` if the robot gives none). ``pickup_result`` is whatever the
    robot's ``pickup`` returned.
    """

    success: bool
    attempts: tuple[Attempt, ...]
    failure_reason: str | None = None
    pickup_result: Any = None


def pick_with_fallback(
    candidates: Sequence[Pose2D],
    object_position: np.ndarray,
    robot: Robot,
    *,
    cost: CostFunction = travel_and_reach_cost,
    retry_pickup_reasons: frozenset[str] = frozenset(),
    fallback: bool = True,
    on_attempt: Callable[[Attempt], None] | None = None,
    look: Look | None = None,
) -> PickOutcome:
    """Algorithm 2: while candidates remain, read the robot's pose, take the cheapest candidate
    from there, remove it and navigate; on failure re-rank the rest from the new pose; on success
    run the pickup once and return its result. No candidate is tried twice.

    ``retry_pickup_reasons`` extends the paper: a pickup that fails with one of these reasons
    (e.g. ``{"unreachable"}``, where the arm never moved) sends the robot on to the next
    candidate instead of ending the run. The default, empty, is the paper's algorithm.
    ``fallback=False`` is the ablation without Algorithm 2's re-ranking: the run gives up with
    ``"navigation_failed"`` after the first failed navigation.
    ``on_attempt`` is called after every attempt (for progress display).

    ``look`` closes the loop (an extension of the paper): after every arrival it is asked where
    the object is now; its re-measured position replaces the expected one (for this pickup and
    for ranking the rest), and a look that says no (:attr:`Sighting.reason`) fails the attempt
    without a pickup and moves on to the next stand point, whatever ``retry_pickup_reasons``
    says (the arm never moved). Without ``look`` (the default) the pickup gets the position
    measured before the drive, as in the paper.
    """
    remaining = list(candidates)
    attempts: list[Attempt] = []
    position = np.asarray(object_position, dtype=float)
    outcome = None
    while remaining:
        pose = robot.current_pose()
        costs = candidate_costs(remaining, position, pose, cost)
        best = min(range(len(remaining)), key=costs.__getitem__)
        goal = remaining.pop(best)
        navigated = bool(robot.navigate(goal))
        sighting = look(position) if navigated and look is not None else None
        if sighting is not None and sighting.position is not None:
            position = np.asarray(sighting.position, dtype=float)
        refused = sighting is not None and sighting.reason is not None
        result = robot.pickup(position) if navigated and not refused else None
        attempts.append(Attempt(goal, navigated, pose, costs[best], result, sighting))
        if on_attempt is not None:
            on_attempt(attempts[-1])
        if refused:
            outcome = PickOutcome(False, tuple(attempts), sighting.reason, None)
            continue
        if not navigated:
            if not fallback:
                break
            continue
        success = bool(result)
        reason = None if success else (getattr(result, "reason", None) or "pickup_failed")
        outcome = PickOutcome(success, tuple(attempts), reason, result)
        if success or reason not in retry_pickup_reasons:
            return outcome
    if outcome is not None:  # every pickup failed with a retryable reason: report the last one
        return PickOutcome(False, tuple(attempts), outcome.failure_reason, outcome.pickup_result)
    return PickOutcome(False, tuple(attempts), "navigation_failed" if attempts else "no_candidates")
