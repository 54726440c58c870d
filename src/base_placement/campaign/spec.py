"""What a campaign runs: :class:`CampaignSpec`, and the identity of each of its trials."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field

from base_placement.campaign.approaches import APPROACHES, Approach
from base_placement.campaign.paper import CELLS
from base_placement.campaign.scenarios import SCENARIOS, cell_unit, units
from base_placement.campaign.seeds import derive_seed, trial_seed
from base_placement.core.errors import InvalidParameterError

#: Refuse campaigns larger than this many trials (a typo such as --trials 50000 would run for weeks).
MAX_TRIALS = 200_000


@dataclass(frozen=True, order=True)
class TrialKey:
    """One trial's identity: the approach, the unit (cell ``"x,y"`` or ``"scene-N"``), the trial
    index within the unit, and its seed (derived from the rest and the campaign's seed)."""

    unit_index: int
    trial: int
    approach_index: int
    approach: str
    unit: str
    seed: int

    def as_dict(self) -> dict:
        return {"approach": self.approach, "unit": self.unit, "trial": self.trial, "seed": self.seed}


@dataclass(frozen=True)
class CampaignSpec:
    """Everything that decides a campaign's results (and nothing that does not: workers, engine
    and output directory are not part of it).

    ``approaches``: names from :data:`~base_placement.campaign.approaches.APPROACHES`;
    ``scenario``: paper, clutter or random; ``cells`` (paper, clutter) or ``scenes`` (random);
    ``trials`` per cell or scene; ``seed``; the simulation's ``localization_noise`` (m, rad),
    ``object_jitter`` (m), ``depth_noise`` model, ``nav_failure_rate``, the pickup's
    ``base_slack`` (m), ``object_kind``
    (paper, clutter); ``params``: planner parameters as a dict (``PlannerParams`` fields);
    ``demo``: further :class:`~base_placement.sim.workflow.DemoConfig` fields, as a sorted tuple
    of (name, value) pairs, passed to every trial; ``robot``: the simulated robot (its profile's
    planner parameters under ``params``).
    """

    approaches: tuple[str, ...] = ("proposed", "baseline")
    scenario: str = "paper"
    cells: tuple[tuple[int, int], ...] = CELLS
    scenes: int = 0
    trials: int = 5
    seed: int = 0
    localization_noise: tuple[float, float] = (0.02, 0.02)
    object_jitter: float = 0.03
    depth_noise: str = "structured-light"
    nav_failure_rate: float = 0.0
    base_slack: float = 0.0
    object_kind: str = "box"
    params: dict = field(default_factory=dict)
    demo: tuple[tuple[str, object], ...] = ()
    robot: str = "hsr"

    def __post_init__(self) -> None:
        from base_placement.sim.robot_models import sim_robot_names

        if self.robot not in sim_robot_names():
            raise InvalidParameterError(
                f"--robot must be a simulated robot ({', '.join(sim_robot_names())}), got {self.robot!r}")
        object.__setattr__(self, "approaches", tuple(self.approaches))
        object.__setattr__(self, "cells", tuple(tuple(int(v) for v in c) for c in self.cells))
        object.__setattr__(self, "demo", tuple(sorted((str(k), v) for k, v in dict(self.demo).items())))
        unknown = [a for a in self.approaches if a not in APPROACHES]
        if unknown or not self.approaches:
            raise InvalidParameterError(f"approaches must be some of {', '.join(APPROACHES)}, got {self.approaches!r}")
        if self.scenario not in SCENARIOS:
            raise InvalidParameterError(f"--scenario must be one of {', '.join(SCENARIOS)}, got {self.scenario!r}")
        if self.scenario == "random":
            if not (isinstance(self.scenes, int) and 1 <= self.scenes <= MAX_TRIALS):
                raise InvalidParameterError(f"--scenes must be an integer in 1..{MAX_TRIALS} for --scenario random, got {self.scenes!r}")
        elif not self.cells:
            raise InvalidParameterError("--cells selects no cell")
        if not (isinstance(self.trials, int) and not isinstance(self.trials, bool) and self.trials >= 1):
            raise InvalidParameterError(f"--trials must be a positive integer, got {self.trials!r}")
        if not (isinstance(self.seed, int) and 0 <= self.seed < 2**32):
            raise InvalidParameterError(f"--seed must be an integer in 0..{2**32 - 1}, got {self.seed!r}")
        if not (math.isfinite(self.nav_failure_rate) and 0.0 <= self.nav_failure_rate <= 1.0):
            raise InvalidParameterError(
                f"--nav-failure-rate must be a probability in [0, 1], got {self.nav_failure_rate!r}")
        if not (math.isfinite(self.base_slack) and 0.0 <= self.base_slack <= 0.5):
            raise InvalidParameterError(f"--base-slack must be in 0..0.5 m, got {self.base_slack!r}")
        n = self.n_trials
        if n > MAX_TRIALS:
            raise InvalidParameterError(
                f"the campaign would run {n} trials ({len(self.approaches)} approaches x "
                f"{len(self.units)} units x {self.trials} trials); the limit is {MAX_TRIALS}")

    @property
    def units(self) -> tuple[str, ...]:
        return units(self.scenario, self.cells, self.scenes)

    @property
    def n_trials(self) -> int:
        return len(self.approaches) * len(self.units) * self.trials

    def approach(self, name: str) -> Approach:
        return APPROACHES[name]

    def settings(self) -> dict:
        """The spec as plain JSON data (what ``manifest.json`` records)."""
        doc = asdict(self)
        doc["cells"] = [cell_unit(c) for c in self.cells] if self.scenario != "random" else []
        doc["localization_noise"] = list(self.localization_noise)
        doc["demo"] = {k: v for k, v in self.demo}
        if self.robot == "hsr":  # the default robot: the fingerprints of campaigns made before robots existed
            del doc["robot"]
        return json.loads(json.dumps(doc, sort_keys=True, default=_jsonable))

    def fingerprint(self) -> str:
        """SHA-256 of :meth:`settings`: two campaigns with the same fingerprint give the same results."""
        text = json.dumps(self.settings(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def keys(self) -> list[TrialKey]:
        """Every trial, in canonical order: unit, then trial, then approach (paired trials adjacent)."""
        out = []
        for u, unit in enumerate(self.units):
            for t in range(self.trials):
                seed = trial_seed(self.seed, self.scenario, unit, t)
                for a, name in enumerate(self.approaches):
                    out.append(TrialKey(u, t, a, name, unit, seed))
        return out

    def scene_seed(self, unit: str) -> int:
        """The seed of a random scenario's scene (shared by the unit's trials)."""
        return derive_seed(self.seed, self.scenario, unit, "scene")


def _jsonable(value):
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"not JSON data: {type(value).__name__}")
