"""Planner configuration files: a YAML mapping of :class:`PlannerParams` fields."""

from __future__ import annotations

import re
from dataclasses import fields
from pathlib import Path

from base_placement.core.errors import InvalidParameterError
from base_placement.core.params import PlannerParams
from base_placement.io import validate as files


def load_params_dict(path: str | Path) -> dict:
    """Read a YAML mapping of planner parameters (not yet validated)."""
    return files.load_yaml_mapping(path, "config file", empty_ok=True)


def params_with_overrides(config: str | Path | None, overrides: dict,
                          flags: dict[str, str] | None = None, base: dict | None = None) -> PlannerParams:
    """Parameters from ``base`` (a robot's, :meth:`~base_placement.core.robot.RobotProfile.planner_values`;
    default: the planner's defaults), then ``config`` (if any), then ``overrides`` (entries that
    are None are skipped).

    An invalid parameter is reported with where it came from: the flag that set it (``flags`` maps
    parameter names to flag names; by default ``d_min`` -> ``--d-min``) or the config file.
    """
    from_file = load_params_dict(config) if config else {}
    given = {k: v for k, v in overrides.items() if v is not None}
    values = {**(base or {}), **from_file, **given}
    known = {f.name for f in fields(PlannerParams)}
    unknown = [repr(k) if not k.isidentifier() else k for k in from_file if k not in known]
    if unknown:
        raise InvalidParameterError(f"config file {config}: unknown parameter(s) {', '.join(unknown)} "
                                    f"(known: {', '.join(sorted(known))})")
    try:
        return PlannerParams.from_dict(values)
    except InvalidParameterError as exc:
        sources = [(flags or {}).get(k, "--" + k.replace("_", "-")) if k in given
                   else f"{k} in config file {config}"
                   for k in _mentioned(str(exc), {**from_file, **given})]
        prefix = (", ".join(sources) + ": ") if sources else ""
        raise InvalidParameterError(prefix + str(exc)) from None


def _mentioned(message: str, values: dict) -> list[str]:
    """The parameter names that ``message`` mentions, in the order they appear in it."""
    words = re.findall(r"[A-Za-z_]+", message)
    return list(dict.fromkeys(w for w in words if w in values))
