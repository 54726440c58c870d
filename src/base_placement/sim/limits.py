"""What a user may ask of a simulated scene, as plain numbers: importable without NumPy or
MuJoCo, so the CLI can state them in its help without loading the simulator."""

from __future__ import annotations

import math

#: The largest seeded offset (m) of the target within its 20 cm cell: it stays inside the cell.
MAX_JITTER = 0.075
#: The most seeded clutter items :func:`~base_placement.sim.scene.default_scene` places on the table.
MAX_CLUTTER = 8
#: Chair slots around the table: name -> (x, y, yaw the seated person faces). None blocks the
#: baseline goal at the short edge y = -0.9.
CHAIR_SLOTS: dict[str, tuple[float, float, float]] = {
    "west_south": (-0.62, -0.45, 0.0),
    "west_north": (-0.62, 0.45, 0.0),
    "east_south": (0.62, -0.45, math.pi),
    "east_north": (0.62, 0.45, math.pi),
    "north": (0.0, 1.12, -math.pi / 2.0),
}
