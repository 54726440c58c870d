"""Planner configuration files: a YAML mapping of :class:`PlannerParams` fields."""

from __future__ import annotations

from pathlib import Path

import yaml

from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.core.params import PlannerParams


def load_params_dict(path: str | Path) -> dict:
    """Read a YAML mapping of planner parameters (not yet validated)."""
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(f"config file not found: {path}")
    try:
        values = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise FileFormatError(f"config file {path} is not valid YAML: {exc}".splitlines()[0]) from None
    if not isinstance(values, dict):
        raise FileFormatError(f"config file {path} must hold a mapping of parameter names to values")
    return values


def params_with_overrides(config: str | Path | None, overrides: dict) -> PlannerParams:
    """Parameters from ``config`` (if any), then ``overrides`` (entries that are None are skipped)."""
    values = load_params_dict(config) if config else {}
    values.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return PlannerParams.from_dict(values)
    except TypeError as exc:  # e.g. a YAML list where a number belongs
        raise InvalidParameterError(str(exc)) from None
