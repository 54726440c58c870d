"""Exceptions raised for bad input.

Every error a user can cause (bad parameters, malformed files, an object off the map) is a
:class:`BasePlacementError`, so the CLI can turn it into a one-line message and exit code 2
instead of a traceback. They also subclass :class:`ValueError` so ordinary callers can catch them
the usual way.
"""

from __future__ import annotations


class BasePlacementError(ValueError):
    """Base class for errors caused by the caller's input."""


class InvalidParameterError(BasePlacementError):
    """A planner or robot parameter is out of range (the message names the parameter)."""


class InvalidInputError(BasePlacementError):
    """An input array or value (cloud, object position, pose) is malformed."""


class MapError(BasePlacementError):
    """An occupancy grid or map file is malformed, or a query falls outside the map."""


class FileFormatError(BasePlacementError):
    """A file is missing, has an unknown extension, or cannot be parsed."""


class PerceptionError(BasePlacementError):
    """An RGB-D frame cannot be interpreted: no valid depth, no supporting plane, no object."""
