"""base-placement: plan where a mobile manipulator parks its base to pick up an object.

The core (pure NumPy/SciPy, no I/O) lives in :mod:`base_placement.core`; adapters at the edge:
:mod:`base_placement.io` (files), :mod:`base_placement.viz` (figures),
:mod:`base_placement.sim` (MuJoCo backend) and :mod:`base_placement.cli`.
"""

from base_placement.core.camera import CameraIntrinsics, depth_to_points
from base_placement.core.errors import BasePlacementError
from base_placement.core.executor import Attempt, PickOutcome, Robot, pick_with_fallback
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.planner import (
    DirectionResult,
    PlacementPlan,
    PlacementTry,
    plan_placements,
)
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import (
    CostFunction,
    rank_candidates,
    travel_and_reach_cost,
)

__version__ = "0.1.0"

__all__ = [
    "Attempt", "BasePlacementError", "CameraIntrinsics", "CostFunction", "DirectionResult",
    "OccupancyGrid", "PickOutcome", "PlacementPlan", "PlacementTry", "PlannerParams", "Pose2D",
    "Robot", "depth_to_points", "pick_with_fallback", "plan_placements", "rank_candidates",
    "travel_and_reach_cost",
]
