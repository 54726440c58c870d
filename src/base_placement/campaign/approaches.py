"""The placement approaches a campaign compares: the paper's two, ablations and extensions.

Each is data (:class:`Approach`) that becomes options of the one simulated pipeline
(:class:`~base_placement.sim.workflow.DemoConfig`); nothing is re-implemented per approach.
"""

from __future__ import annotations

from dataclasses import dataclass

from base_placement.core.errors import InvalidParameterError


@dataclass(frozen=True)
class Approach:
    """A named way of choosing the stand point and running Algorithm 2.

    ``planned``: stand points from Algorithm 1 (False: the paper's fixed goal by the short edge);
    ``checks``: Algorithm 1's checks in use; ``fallback``: Algorithm 2 re-ranks after a failed
    navigation; ``retry_unreachable``: go on after a pickup that found no reachable grasp;
    ``distance_step``: spacing of the tries (None: r_r as in the paper); ``strategy``: the
    placement strategy (``paper``, or ``reach``: :mod:`base_placement.core.reach_planner`).
    """

    name: str
    description: str
    planned: bool = True
    checks: tuple[str, ...] = ("map", "body", "arm")
    fallback: bool = True
    retry_unreachable: bool = False
    distance_step: float | None = None
    strategy: str | None = None

    def demo_options(self) -> dict:
        """The :class:`~base_placement.sim.workflow.DemoConfig` fields this approach sets."""
        return {"approach": "proposed" if self.planned else "baseline", "checks": self.checks,
                "fallback": self.fallback, "retry_unreachable": self.retry_unreachable}


APPROACHES: dict[str, Approach] = {a.name: a for a in (
    Approach("proposed", "Algorithms 1 + 2 (placement strategy from --strategy: reach by default, "
             "paper for the paper's Algorithm 1)"),
    Approach("baseline", "the paper's baseline: a fixed goal by the table's short edge", planned=False),
    Approach("proposed-nocloud", "ablation: Algorithm 1 without the RGB-D checks (map only)",
             checks=("map",)),
    Approach("proposed-nomap", "ablation: Algorithm 1 without the occupancy-grid check",
             checks=("body", "arm")),
    Approach("proposed-nofallback", "ablation: Algorithm 2 gives up after the first failed navigation",
             fallback=False),
    Approach("proposed+retry", "extension: go on to the next stand point when no grasp is reachable",
             retry_unreachable=True),
    Approach("proposed+fine", "extension: tries every 5 cm instead of every r_r", distance_step=0.05),
    Approach("proposed+reach", "the reach strategy whatever --strategy says (reachability model, the "
             "arm's swept volume, navigation path cost)", strategy="reach"),
)}


def parse_approaches(text: str) -> tuple[Approach, ...]:
    """A comma list of approach names (``--approaches``), in the order given, without repeats."""
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    if not names:
        raise InvalidParameterError(f"--approaches needs at least one of {', '.join(APPROACHES)}")
    unknown = [n for n in names if n not in APPROACHES]
    if unknown:
        raise InvalidParameterError(
            f"--approaches: unknown {', '.join(repr(n) for n in unknown)} (known: {', '.join(APPROACHES)})")
    if len(set(names)) != len(names):
        raise InvalidParameterError(f"--approaches lists a name twice: {text!r}")
    return tuple(APPROACHES[n] for n in names)
