"""Scenarios: which scenes a campaign's trials are run in.

* ``paper``: one object on the paper's empty table, in a grid cell (offset within it by the
  object jitter), as in the paper's experiment.
* ``clutter``: the same cells with two to four other items around the target (0.12-0.35 m
  from it) and one to four chairs around the table: the experiment the paper names as missing.
* ``random``: a scene per unit, everything drawn: room, the table's size, height, yaw and place,
  the target's kind and place anywhere on the top, clutter and chairs
  (:func:`base_placement.sim.scene.random_scene`); a test of generality beyond one table.

Units are cells ``"x,y"`` (paper, clutter) or scenes ``"scene-N"`` (random); every draw comes
from the trial's seed (:mod:`~base_placement.campaign.seeds`).
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.campaign.paper import CELLS
from base_placement.core.errors import InvalidParameterError

SCENARIOS = ("paper", "clutter", "random")


def cell_unit(cell: tuple[int, int]) -> str:
    return f"{int(cell[0])},{int(cell[1])}"


def unit_cell(unit: str) -> tuple[int, int] | None:
    """The cell of a ``"x,y"`` unit, None for a scene unit."""
    if unit.startswith("scene-"):
        return None
    x, y = unit.split(",")
    return (int(x), int(y))


def parse_cells(text: str) -> tuple[tuple[int, int], ...]:
    """``--cells``: ``all`` or ``"x,y;x,y"`` (cells of the paper's 3 x 4 grid), in grid order."""
    text = str(text).strip()
    if text == "all":
        return CELLS
    cells = []
    for item in text.split(";"):
        parts = item.strip().split(",")
        try:
            cell = (int(parts[0]), int(parts[1])) if len(parts) == 2 else None
        except ValueError:
            cell = None
        if cell is None or cell not in CELLS:
            raise InvalidParameterError(
                f"--cells: {item.strip()!r} is not a cell x,y of the 3 x 4 grid (x 0..2, y 0..3); "
                "give 'all' or e.g. '0,0;2,3'")
        if cell not in cells:
            cells.append(cell)
    return tuple(c for c in CELLS if c in cells)


def units(scenario: str, cells: tuple[tuple[int, int], ...], scenes: int) -> tuple[str, ...]:
    """The units of a scenario: its cells, or ``scene-0 .. scene-(scenes-1)``."""
    if scenario not in SCENARIOS:
        raise InvalidParameterError(f"--scenario must be one of {', '.join(SCENARIOS)}, got {scenario!r}")
    if scenario == "random":
        return tuple(f"scene-{i}" for i in range(scenes))
    return tuple(cell_unit(c) for c in cells)


def build_scene(scenario: str, unit: str, seed: int, *, object_kind: str = "box",
                jitter: float = 0.03, scene_seed: int | None = None):
    """The :class:`~base_placement.sim.scene.Scene` of one trial.

    ``seed`` is the trial's seed; ``scene_seed`` (random scenario) the seed of the unit's scene,
    shared by its trials so that they differ only in start pose and noise.
    """
    from base_placement.sim.scene import (
        Clutter,
        default_scene,
        random_scene,
    )

    if scenario == "random":
        return random_scene(seed if scene_seed is None else scene_seed)
    cell = unit_cell(unit)
    base = default_scene(cell=cell, object_kind=object_kind, seed=seed, jitter=jitter)
    if scenario == "paper":
        return base
    rng = np.random.default_rng([seed, 0xC1077E2])
    target = np.asarray(base.target.position[:2])
    table = base.table
    x0, x1, y0, y1 = table.bounds
    items: list[Clutter] = []
    placed = [target]
    want = int(rng.integers(2, 5))
    for _ in range(400):  # rejection sampling over <= 400 placements, not over points
        if len(items) == want:
            break
        r, phi = rng.uniform(0.12, 0.35), rng.uniform(-math.pi, math.pi)
        xy = target + r * np.array([math.cos(phi), math.sin(phi)])
        if not (x0 + 0.06 <= xy[0] <= x1 - 0.06 and y0 + 0.06 <= xy[1] <= y1 - 0.06):
            continue
        if min(np.linalg.norm(np.asarray(placed) - xy, axis=1)) < 0.1:
            continue
        kind = ("box", "cylinder")[int(rng.integers(2))]
        w = float(rng.uniform(0.05, 0.08))
        h = float(rng.uniform(0.06, 0.16))
        size = (w, w if kind == "cylinder" else float(rng.uniform(0.05, 0.08)), h)
        items.append(Clutter(kind, size, (float(xy[0]), float(xy[1]), table.height + h / 2.0),
                             yaw=float(rng.uniform(-math.pi, math.pi))))
        placed.append(xy)
    chairs = int(rng.integers(1, 5))
    return default_scene(cell=cell, object_kind=object_kind, seed=seed, jitter=jitter,
                         chairs=chairs, clutter=tuple(items))
