"""base-placement: plan where a mobile manipulator parks its base to pick up an object.

The core (pure NumPy/SciPy, no I/O) lives in :mod:`base_placement.core`; adapters at the edge:
:mod:`base_placement.io` (files), :mod:`base_placement.viz` (figures),
:mod:`base_placement.sim` (MuJoCo backend) and :mod:`base_placement.cli`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: The public names and the modules that define them; imported on first use (PEP 562), so that
#: ``import base_placement`` (and every CLI command) pays only for what it touches.
_EXPORTS = {
    "CameraIntrinsics": "core.camera", "depth_to_points": "core.camera",
    "BasePlacementError": "core.errors",
    "Attempt": "core.executor", "PickOutcome": "core.executor", "Robot": "core.executor",
    "pick_with_fallback": "core.executor",
    "OccupancyGrid": "core.grid", "PlannerParams": "core.params",
    "DirectionResult": "core.planner", "PlacementPlan": "core.planner", "PlacementTry": "core.planner",
    "plan_placements": "core.planner", "Pose2D": "core.pose",
    "CostFunction": "core.ranking", "rank_candidates": "core.ranking",
    "travel_and_reach_cost": "core.ranking",
}

if TYPE_CHECKING:
    from base_placement.core.camera import CameraIntrinsics, depth_to_points
    from base_placement.core.errors import BasePlacementError
    from base_placement.core.executor import Attempt, PickOutcome, Robot, pick_with_fallback
    from base_placement.core.grid import OccupancyGrid
    from base_placement.core.params import PlannerParams
    from base_placement.core.planner import DirectionResult, PlacementPlan, PlacementTry, plan_placements
    from base_placement.core.pose import Pose2D
    from base_placement.core.ranking import CostFunction, rank_candidates, travel_and_reach_cost


def __getattr__(name: str):  # noqa: ANN202 - whatever the exported name is
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'base_placement' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"base_placement.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


__version__ = "0.1.0"

__all__ = [
    "Attempt", "BasePlacementError", "CameraIntrinsics", "CostFunction", "DirectionResult",
    "OccupancyGrid", "PickOutcome", "PlacementPlan", "PlacementTry", "PlannerParams", "Pose2D",
    "Robot", "depth_to_points", "pick_with_fallback", "plan_placements", "rank_candidates",
    "travel_and_reach_cost",
]
