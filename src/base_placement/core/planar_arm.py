"""The planar lift-and-flex arm (the HSR's) as data: the chain and the pickup's grasp rules a
reachability model was computed with.

Arm frame: ``s`` (m) forward along the arm's reach direction from the base origin, the arm's
vertical plane ``offset_y`` (m) to the left of it, ``z`` (m) up from the floor; angles in radians.
The volume this arm sweeps is built in :mod:`base_placement.core.swept`; the other arm kind, a
lift with a telescoping arm, is :mod:`base_placement.core.telescoping`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmGeometry:
    """The planar arm chain and the pickup's grasp rules that the model was computed with.

    Lengths in metres, angles in radians. The chain: a lift carrying the shoulder (``arm_flex``
    axis) at ``s = flex_x``, ``z = lift_base_height + lift``; a link of ``arm_length`` to the
    wrist; a hand of ``hand_length`` from the wrist to the grasp site, whose fingertips reach
    ``tip_beyond_site`` further. The hand is ``2 hand_half_width`` wide across the arm plane
    (open fingers) and ``2 hand_half_thickness`` thick within it; links are ``arm_radius`` thick.
    Grasp rules (as in the pickup): top grasps put the site ``top_grasp_depth`` below the object's
    top but at least ``top_min_height`` above the surface; side grasps at ``side_grasp_height``
    of the object's height; the approach starts ``pregrasp_distance`` back along the pitch.
    After the grasp the pickup lifts ``lift_distance`` straight up and retracts to a carry pose
    (the arm as upright as the wrist's lower limit ``wrist_flex_min`` allows with the hand
    keeping its pitch). The stowed arm is upright at the bottom of the lift with the hand rolled
    across the arm plane towards the base centre (the HSR's "go" pose), its gripper closed:
    ``closed_half_width`` is the closed hand's half-width (the palm's or the closed fingers',
    whichever is wider; 0: not known, the open hand's ``hand_half_width`` is taken). The closed
    fingers, ``finger_length`` from the palm's face to the tips, are narrower than the palm:
    ``closed_finger_half_width`` along the closing direction and ``finger_half_thickness``
    across it, both about the palm's centre (0: not known, the hand is one box of the palm's
    size to the tips). Models written before the last fields existed load with their defaults
    (the HSR's; no closed width, no fingers).
    """

    flex_x: float
    offset_y: float
    lift_base_height: float
    lift_range: tuple[float, float]
    arm_length: float
    hand_length: float
    tip_beyond_site: float
    hand_half_width: float
    hand_half_thickness: float
    arm_radius: float
    pregrasp_distance: float
    top_grasp_depth: float
    top_min_height: float
    side_grasp_height: float
    max_turn: float
    lift_distance: float = 0.10
    wrist_flex_min: float = -1.92
    direction: float = 0.0
    closed_half_width: float = 0.0
    finger_length: float = 0.0
    closed_finger_half_width: float = 0.0
    finger_half_thickness: float = 0.0

    #: The arm kind; see :mod:`base_placement.core.arms`.
    kind = "planar"

    @property
    def stowed_half_width(self) -> float:
        """Half-width (m) of the stowed, closed hand: ``closed_half_width``, or the open hand's
        ``hand_half_width`` when the model does not know it."""
        return self.closed_half_width if self.closed_half_width > 0.0 else self.hand_half_width

    @property
    def fingers_known(self) -> bool:
        """Whether the closed fingers' own size is known (the stowed hand is then two boxes)."""
        return min(self.finger_length, self.closed_finger_half_width, self.finger_half_thickness) > 0.0

    def top_height(self) -> float:
        """The highest the arm can reach (m above the floor): lift at the top, arm and hand upright."""
        return self.lift_base_height + self.lift_range[1] + self.arm_length + self.hand_length

    def grasp_height(self, kind: str, support: np.ndarray, object_height: np.ndarray) -> np.ndarray:
        """Height (m above the floor) of the grasp site for objects on ``support`` (arrays broadcast)."""
        return grasp_height(self, kind, support, object_height)


def grasp_height(arm, kind: str, support: np.ndarray, object_height: np.ndarray) -> np.ndarray:
    """The pickup's grasp rule, for any arm kind with ``top_grasp_depth``, ``top_min_height``
    and ``side_grasp_height``: the grasp site's height (m above the floor) for objects of
    ``object_height`` on ``support`` (arrays broadcast); top grasps ``top_grasp_depth`` below the
    object's top but ``top_min_height`` above the surface, side grasps at ``side_grasp_height``
    of the object's height."""
    support = np.asarray(support, float)
    h = np.asarray(object_height, float)
    if kind == "top":
        return np.maximum(support + h - arm.top_grasp_depth, support + arm.top_min_height)
    return support + arm.side_grasp_height * h
