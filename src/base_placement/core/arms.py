"""The arm kinds a reachability model can hold, by ``kind``: their swept-volume builders, and
their fields as ``.npz`` arrays and back.

The kinds: the planar lift-and-flex chain (``"planar"``, the HSR's:
:class:`~base_placement.core.planar_arm.ArmGeometry`, boxes in :mod:`base_placement.core.swept`)
and a lift with a telescoping arm (``"telescoping"``, Stretch's:
:class:`~base_placement.core.telescoping.TelescopingArm`, boxes in
:mod:`base_placement.core.telescoping`). Each kind's three builders share one signature
(:class:`ArmBoxes`), so the ``reach`` strategy names no kind. They work in the arm's frame,
whatever the arm's direction in the base: the arm plane passes through the object at the plane's
lateral offset, and the stowed arm's ``heading`` is the map heading of the arm's reach direction
(the base's yaw plus the arm's ``direction``).

:meth:`~base_placement.core.reachability.ReachabilityMap.save` writes the arm's kind
(``arm_kind``), its scalar fields (``arm_names``, ``arm_values``; tuples as NaN there), its
``lift_range`` and every other tuple field ``<name>`` as ``arm_<name>``. A file without
``arm_kind`` holds a planar arm (models written before other kinds existed); fields missing from
a file take their defaults.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import MISSING, asdict, dataclass, fields

import numpy as np

from base_placement.core import swept, telescoping
from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.core.planar_arm import ArmGeometry
from base_placement.core.telescoping import TelescopingArm

#: Arm classes by their ``kind``.
ARMS = {cls.kind: cls for cls in (ArmGeometry, TelescopingArm)}


@dataclass(frozen=True)
class ArmBoxes:
    """One arm kind's builders: ``approach`` and ``lift_retract`` take ``(arm, base_xy (T, 2),
    object_position (3,), object_height, pitch (T,), branch (T,), top (T,))``, ``stowed`` takes
    ``(arm, base_xy (T, 2), heading (T,))``; each returns
    :class:`~base_placement.core.swept.SweptBoxes` of shape (T, B, ...) in ``map``. ``lane``
    takes ``(arm, boxes, object_position, c, sn)`` and returns the lane ``(s_min, t_min, t_max)``
    (m) about the direction ``(c, sn)`` from the object outside which no obstacle point is tested."""

    approach: Callable
    lift_retract: Callable
    stowed: Callable
    lane: Callable


#: Each kind's builders.
BOXES = {
    ArmGeometry.kind: ArmBoxes(swept.approach_boxes, swept.lift_retract_boxes, swept.stowed_hand_box,
                               swept.lane),
    TelescopingArm.kind: ArmBoxes(telescoping.approach_boxes, telescoping.lift_retract_boxes,
                                  telescoping.stowed_hand_box, telescoping.lane),
}


def arm_boxes(arm: ArmGeometry | TelescopingArm) -> ArmBoxes:
    """The swept-volume builders of ``arm``'s kind."""
    try:
        return BOXES[arm.kind]
    except (AttributeError, KeyError):
        raise InvalidParameterError(
            f"unknown arm kind {getattr(arm, 'kind', None)!r} (known: {', '.join(BOXES)})") from None


def arm_arrays(arm: ArmGeometry | TelescopingArm) -> dict[str, np.ndarray]:
    """The arrays that store ``arm`` in a model file."""
    values = asdict(arm)
    arrays = {
        "arm_kind": np.array(arm.kind),
        "arm_names": np.array(list(values)),
        "arm_values": np.array([np.nan if isinstance(v, tuple) else v for v in values.values()], float),
        "lift_range": np.array(arm.lift_range, float),
    }
    for name, value in values.items():
        if isinstance(value, tuple) and name != "lift_range":
            arrays[f"arm_{name}"] = np.array(value, float)
    return arrays


def arm_from_arrays(data: dict[str, np.ndarray]) -> ArmGeometry | TelescopingArm:
    """The arm stored in ``data`` (a model file's arrays); KeyError if one is missing."""
    kind = str(data["arm_kind"]) if "arm_kind" in data else ArmGeometry.kind
    if kind not in ARMS:
        raise FileFormatError(f"unknown arm kind {kind!r} (known: {', '.join(ARMS)})")
    cls = ARMS[kind]
    values = dict(zip((str(n) for n in data["arm_names"]), data["arm_values"].tolist()))
    values["lift_range"] = tuple(float(v) for v in data["lift_range"])
    for f in fields(cls):
        if str(f.type).startswith("tuple") and f"arm_{f.name}" in data:
            values[f.name] = tuple(float(v) for v in data[f"arm_{f.name}"])
    return cls(**{f.name: values[f.name] for f in fields(cls) if f.name in values or f.default is MISSING})
