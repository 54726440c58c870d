"""The swept-volume builders of each arm kind, looked up by the arm's ``kind``.

A reachability model's arm (:attr:`~base_placement.core.reachability.ReachabilityMap.arm`) is
one of the arm kinds the project models: the planar lift-and-flex chain of
:class:`~base_placement.core.reachability.ArmGeometry` (``"planar"``, the HSR's; boxes in
:mod:`base_placement.core.swept`) or the lift and telescoping arm of
:class:`~base_placement.core.telescoping.TelescopingArm` (``"telescoping"``, Stretch's; boxes in
:mod:`base_placement.core.telescoping`). Each kind's three builders share one signature, so the
``reach`` strategy (:mod:`base_placement.core.reach_planner`) names no kind.

All builders work in the arm's frame, whatever the arm's direction in the base: the arm plane
passes through the object at the plane's lateral offset, and ``heading`` (for the stowed arm) is
the map heading of the arm's reach direction (the base's yaw plus the arm's direction).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from base_placement.core import swept, telescoping
from base_placement.core.errors import InvalidParameterError


@dataclass(frozen=True)
class ArmBoxes:
    """One arm kind's builders: ``approach`` and ``lift_retract`` take ``(arm, base_xy (T, 2),
    object_position (3,), object_height, pitch (T,), branch (T,), top (T,))``, ``stowed`` takes
    ``(arm, base_xy (T, 2), heading (T,))``; each returns
    :class:`~base_placement.core.swept.SweptBoxes` of shape (T, B, ...) in ``map``."""

    approach: Callable
    lift_retract: Callable
    stowed: Callable


KINDS = {
    "planar": ArmBoxes(swept.approach_boxes, swept.lift_retract_boxes, swept.stowed_hand_box),
    "telescoping": ArmBoxes(telescoping.approach_boxes, telescoping.lift_retract_boxes,
                            telescoping.stowed_hand_box),
}


def arm_boxes(arm) -> ArmBoxes:
    """The builders of ``arm``'s kind (its ``kind`` attribute)."""
    try:
        return KINDS[arm.kind]
    except (AttributeError, KeyError):
        raise InvalidParameterError(
            f"unknown arm kind {getattr(arm, 'kind', None)!r} (known: {', '.join(KINDS)})") from None
