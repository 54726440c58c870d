"""The paper's grasping experiment in simulation: every cell of the 3 x 4 grid, both approaches,
several trials each, with the same seeds for both approaches so that the comparison is paired.

A trial's seed chooses the robot's start pose, the object's offset within its cell
(``object_jitter``) and the localisation error after each navigation (``localization_noise``);
the physics itself is deterministic. Seeds differ between cells and trials (see
:func:`trial_seed`) and are shared by the two approaches, so trials are independent across cells
and paired across approaches; ``base-placement demo --cell X Y --seed S`` with the same noise and
jitter replays any trial. The paper's real-robot results (Table 1) are kept beside the
simulated ones for reference; they are not a target the simulation is tuned to.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from base_placement.core.errors import InvalidParameterError
from base_placement.core.params import PlannerParams
from base_placement.depth_noise import DepthNoise
from base_placement.sim.workflow import APPROACHES, DemoConfig, run_demo

CELLS = tuple((cx, cy) for cy in range(4) for cx in range(3))

#: Table 1 of the paper: successes out of 5 per cell on the real HSR, (proposed, baseline).
PAPER_SUCCESSES = {
    (0, 0): (4, 4), (1, 0): (4, 2), (2, 0): (5, 2), (0, 1): (4, 2), (1, 1): (4, 4), (2, 1): (5, 3),
    (0, 2): (3, 3), (1, 2): (3, 3), (2, 2): (4, 1), (0, 3): (5, 0), (1, 3): (4, 0), (2, 3): (4, 0),
}
PAPER_TRIALS = 5
#: The most trials per cell and approach one run makes: 12 cells x 2 approaches x 100 trials is
#: 2,400 simulated picks, hours of work; more is a typo, not an experiment.
MAX_TRIALS = 100


def trial_seed(first_seed: int, trial: int, cell: tuple[int, int]) -> int:
    """The seed of trial ``trial`` (0-based) in ``cell``: ``first_seed + 12 trial + cell index``,
    the cell index counting the paper's cells row by row (0 for (0, 0) .. 11 for (2, 3))."""
    return first_seed + len(CELLS) * trial + CELLS.index(tuple(cell))


@dataclass(frozen=True)
class Trial:
    """One simulated pick: which cell, approach and seed, and how it went."""

    cell: tuple[int, int]
    approach: str
    seed: int
    success: bool
    failure_reason: str | None
    attempts: int
    grasp: str | None
    wall_s: float

    def as_dict(self) -> dict:
        return {"cell": list(self.cell), "approach": self.approach, "seed": self.seed,
                "success": self.success, "failure_reason": self.failure_reason,
                "attempts": self.attempts, "grasp": self.grasp, "wall_s": self.wall_s}


@dataclass(frozen=True)
class ExperimentResult:
    """All trials, plus per-cell and overall success counts."""

    trials: tuple[Trial, ...]
    localization_noise: tuple[float, float]
    object_jitter: float
    params: PlannerParams
    retry_unreachable: bool = False
    scene: dict | None = None
    depth_noise: str = "structured-light"

    def approaches(self) -> list[str]:
        return [a for a in APPROACHES if any(t.approach == a for t in self.trials)]

    def cells(self) -> list[tuple[int, int]]:
        return [c for c in CELLS if any(t.cell == c for t in self.trials)]

    def successes(self, approach: str, cell: tuple[int, int] | None = None) -> tuple[int, int]:
        """``(successes, trials)`` for an approach, in one cell or over all cells."""
        chosen = [t for t in self.trials if t.approach == approach and (cell is None or t.cell == cell)]
        return sum(t.success for t in chosen), len(chosen)

    def failure_reasons(self, approach: str) -> dict[str, int]:
        counts: dict[str, int] = {}
        for t in self.trials:
            if t.approach == approach and not t.success:
                counts[t.failure_reason or "unknown"] = counts.get(t.failure_reason or "unknown", 0) + 1
        return dict(sorted(counts.items()))

    def as_dict(self) -> dict:
        summary = {}
        for a in self.approaches():
            ok, n = self.successes(a)
            summary[a] = {"successes": ok, "trials": n, "rate": ok / n if n else None,
                          "failure_reasons": self.failure_reasons(a),
                          "per_cell": {f"{cx},{cy}": self.successes(a, (cx, cy))[0]
                                       for cx, cy in self.cells()}}
        return {"params": self.params.as_dict(), "retry_unreachable": self.retry_unreachable,
                "depth_noise": self.depth_noise,
                "scene": self.scene or {},
                "localization_noise": list(self.localization_noise),
                "object_jitter": self.object_jitter, "summary": summary,
                "paper": {"trials_per_cell": PAPER_TRIALS,
                          "proposed": {f"{c[0]},{c[1]}": v[0] for c, v in PAPER_SUCCESSES.items()},
                          "baseline": {f"{c[0]},{c[1]}": v[1] for c, v in PAPER_SUCCESSES.items()}},
                "trials": [t.as_dict() for t in self.trials]}


def run_experiment(
    *, cells: Sequence[tuple[int, int]] = CELLS, approaches: Sequence[str] = APPROACHES,
    trials: int = 5, first_seed: int = 0, localization_noise: tuple[float, float] = (0.02, 0.02),
    object_jitter: float = 0.03, params: PlannerParams | None = None,
    retry_unreachable: bool = False, scene: dict | None = None,
    depth_noise: str = "structured-light", on_trial: Callable[[Trial], None] | None = None,
) -> ExperimentResult:
    """Run ``trials`` picks per cell and approach (seeds from :func:`trial_seed`, shared by the
    approaches). ``scene`` holds extra :class:`DemoConfig` scene fields (``object_kind``,
    ``chairs``, ``clutter``); ``depth_noise`` names the head camera's depth model."""
    DepthNoise.profile(depth_noise)
    if not 1 <= trials <= MAX_TRIALS:
        raise InvalidParameterError(f"trials must be in 1..{MAX_TRIALS}, got {trials}")
    for a in approaches:
        if a not in APPROACHES:
            raise InvalidParameterError(f"approach must be one of {', '.join(APPROACHES)}, got {a!r}")
    params = params or PlannerParams()
    done = []
    for cell in cells:
        for i in range(trials):
            seed = trial_seed(first_seed, i, cell)
            for approach in approaches:
                report = run_demo(DemoConfig(cell=cell, approach=approach, seed=seed, params=params,
                                             localization_noise=localization_noise,
                                             object_jitter=object_jitter,
                                             retry_unreachable=retry_unreachable,
                                             depth_noise=depth_noise, **(scene or {})))
                pickup = report.outcome.pickup_result
                trial = Trial(tuple(cell), approach, seed, report.success,
                              report.outcome.failure_reason, len(report.outcome.attempts),
                              getattr(pickup, "grasp", None), sum(report.timings_s.values()))
                done.append(trial)
                if on_trial:
                    on_trial(trial)
    return ExperimentResult(tuple(done), tuple(localization_noise), object_jitter, params,
                            retry_unreachable, dict(scene or {}), depth_noise)
