"""The arm kinds a reachability model can hold, by ``kind``, as ``.npz`` arrays and back.

:meth:`~base_placement.core.reachability.ReachabilityMap.save` writes the arm's kind
(``arm_kind``), its scalar fields (``arm_names``, ``arm_values``; tuples as NaN there), its
``lift_range`` and every other tuple field ``<name>`` as ``arm_<name>``. A file without
``arm_kind`` holds a planar arm (models written before other kinds existed); fields missing from
a file take their defaults. This module imports both arm kinds (and so, through
:mod:`~base_placement.core.swept`, :mod:`~base_placement.core.reachability`), so the latter imports
it only inside ``save`` and ``load``.
"""

from __future__ import annotations

from dataclasses import MISSING, asdict, fields

import numpy as np

from base_placement.core.errors import FileFormatError
from base_placement.core.reachability import ArmGeometry
from base_placement.core.telescoping import TelescopingArm

#: Arm classes by their ``kind``.
ARMS = {cls.kind: cls for cls in (ArmGeometry, TelescopingArm)}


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
