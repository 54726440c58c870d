"""The paper's own results (Table 1), kept beside the simulated ones for reference, never as a target."""

from __future__ import annotations

from base_placement.sim.scene import CELLS  # noqa: F401  (the grid, re-exported beside the table)

#: Table 1 of the paper: successes out of 5 per cell on the real HSR, (proposed, baseline).
PAPER_SUCCESSES = {
    (0, 0): (4, 4), (1, 0): (4, 2), (2, 0): (5, 2), (0, 1): (4, 2), (1, 1): (4, 4), (2, 1): (5, 3),
    (0, 2): (3, 3), (1, 2): (3, 3), (2, 2): (4, 1), (0, 3): (5, 0), (1, 3): (4, 0), (2, 3): (4, 0),
}
PAPER_TRIALS = 5
