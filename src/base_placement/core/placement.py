"""A plan's records (:class:`PlacementPlan`): every direction (:class:`DirectionResult`) with
every stand point tried along it (:class:`PlacementTry`), the checks each failed, and the
candidates; ablations cut from a plan (:meth:`PlacementPlan.with_checks`). Map frame, metres,
radians."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from base_placement.core.errors import InvalidInputError
from base_placement.core.params import PlannerParams
from base_placement.core.planar_arm import ArmGeometry
from base_placement.core.pose import Pose2D

#: The paper's checks (Algorithm 1), in the order a try lists them.
REASONS = ("map", "body", "arm")
#: The ``reach`` strategy's checks, in the order a try lists them.
REACH_REASONS = ("map", "body", "reach", "arm")


@dataclass(frozen=True)
class PlacementTry:
    """One stand point tried along a direction (map frame, metres).

    ``reasons`` lists the failed checks (``"map"``, ``"body"``, ``"arm"``, and ``"reach"`` for
    the ``reach`` strategy); empty if accepted. ``body_points``/``arm_points`` count the cloud
    points found in the body box / arm corridor (``reach``: the arm's swept volume). The
    ``reach`` strategy also fills ``yaw`` (the stand point's heading, rad, map), ``margin``
    (signed reach margin, m), ``grasp`` (``"top"``/``"side"``, None if none is feasible) and
    the grasp's ``pitch`` (rad) and arm ``branch``, and ``gap`` (m): how far ahead of the base
    centre the supporting surface begins in the arm's lane (the reachability model's gap). A
    try the map or body check refused was not checked further: its ``margin``, ``gap`` and
    ``grasp`` are None and its reasons do not say ``reach`` or ``arm``.
    """

    x: float
    y: float
    distance: float
    reasons: tuple[str, ...]
    body_points: int
    arm_points: int
    yaw: float | None = None
    margin: float | None = None
    grasp: str | None = None
    pitch: float | None = None
    branch: int | None = None
    gap: float | None = None

    @property
    def accepted(self) -> bool:
        return not self.reasons


@dataclass(frozen=True)
class DirectionResult:
    """The tries made along one radial direction (``angle`` in radians, map frame).

    ``kept`` (``reach`` strategy) indexes the tries that became candidates, best margin first;
    None means the paper's rule (the last try, if accepted). ``edge`` (``reach``) is the measured
    near edge of the supporting surface, metres from the object along the direction.
    """

    angle: float
    tries: tuple[PlacementTry, ...]
    kept: tuple[int, ...] | None = None
    edge: float | None = None

    @property
    def accepted(self) -> PlacementTry | None:
        """The (best) try that became a candidate, if any (paper: always the last one tried)."""
        if self.kept is not None:
            return self.tries[self.kept[0]] if self.kept else None
        return self.tries[-1] if self.tries and self.tries[-1].accepted else None

    @property
    def kept_tries(self) -> list[PlacementTry]:
        """Every try that became a candidate (paper: at most one)."""
        if self.kept is not None:
            return [self.tries[k] for k in self.kept]
        return [self.tries[-1]] if self.accepted is not None else []


@dataclass(frozen=True)
class PlacementPlan:
    """Result of :func:`~base_placement.core.planner.plan_placements`.

    Attributes:
        object_position: (x, y, z) of the object's centre, map frame.
        object_size: (width, height) of the object, metres.
        params: the planner parameters used (with the derived ``angle_step``).
        directions: every direction with every try, in angle order.
        cloud_points: finite cloud points used; ``dropped_points``: NaN/inf rows removed.
        own_radius: horizontal radius (m) around the object within which cloud points were taken
            as its own and left out of the arm corridors (:func:`~base_placement.core.regions.own_radius`).
        arm: the reach model's arm (``reach`` strategy).
        checks: the checks (of :data:`REASONS`) a stand point had to pass. The ``reach``
            strategy runs its reach and arm checks only on the tries whose map and body checks
            (those of them in ``checks``) passed: the other tries have no margin, gap or grasp.
    """

    object_position: tuple[float, float, float]
    object_size: tuple[float, float]
    params: PlannerParams
    directions: tuple[DirectionResult, ...]
    cloud_points: int
    dropped_points: int
    own_radius: float = 0.0
    arm: ArmGeometry | None = None
    checks: tuple[str, ...] = REASONS

    @property
    def candidates(self) -> list[Pose2D]:
        """Accepted stand points: one per direction that has one, facing the object (paper), or
        up to ``reach_keep`` per direction, arm plane through the object (``reach``)."""
        ox, oy = self.object_position[:2]
        return [
            Pose2D(t.x, t.y, math.atan2(oy - t.y, ox - t.x) - self.params.arm_direction if t.yaw is None else t.yaw)
            for _, t in self.candidate_directions
        ]

    def with_checks(self, checks: frozenset[str] | set[str] | tuple[str, ...]) -> PlacementPlan:
        """The plan Algorithm 1 would have made with only ``checks`` (a subset of :data:`REASONS`),
        for ablations such as "no RGB-D checks" (``{"map"}``) or "no map check"
        (``{"body", "arm"}``).

        Exact, not approximate: every try lists all the checks it failed, and with fewer checks a
        direction's first acceptable try comes at or before the one taken with all of them, so
        each direction is cut at its first try that passes ``checks``; reasons outside ``checks``
        are dropped.
        """
        checks = frozenset(checks)
        unknown = sorted(checks - set(REASONS))
        if unknown:
            raise InvalidInputError(f"unknown check(s) {', '.join(unknown)} (known: {', '.join(REASONS)})")
        if self.params.strategy == "reach":
            return replace(self._reach_with_checks(checks | {"reach"}),
                           checks=tuple(c for c in REASONS if c in checks))
        directions = []
        for d in self.directions:
            tries = []
            for t in d.tries:
                kept = tuple(r for r in t.reasons if r in checks)
                tries.append(replace(t, reasons=kept))
                if not kept:
                    break
            directions.append(DirectionResult(d.angle, tuple(tries)))
        return replace(self, directions=tuple(directions))

    def _reach_with_checks(self, checks: frozenset[str]) -> PlacementPlan:
        """:meth:`with_checks` of a ``reach`` plan: each try keeps its reasons in ``checks`` and
        the candidates are chosen again by margin. Exact when the plan's own map and body checks
        are all in ``checks`` (every try they let through was evaluated); otherwise refused:
        plan with ``checks`` instead (:func:`~base_placement.core.planner.plan_placements`)."""
        skipped = sorted({"map", "body"} & set(self.checks) - checks)
        if skipped and any(t.margin is None for d in self.directions for t in d.tries):
            raise InvalidInputError(
                f"this reach plan checked reach and arm only where {' and '.join(skipped)} passed; "
                f"plan with checks={tuple(sorted(checks - {'reach'}))} instead")
        directions = []
        for d in self.directions:
            tries = tuple(replace(t, reasons=tuple(r for r in t.reasons if r in checks)) for t in d.tries)
            ok = [k for k, t in enumerate(tries) if t.accepted]
            kept = tuple(sorted(ok, key=lambda k: (-tries[k].margin, k))[:self.params.reach_keep])
            directions.append(replace(d, tries=tries, kept=kept))
        return replace(self, directions=tuple(directions))

    @property
    def candidate_directions(self) -> list[tuple[DirectionResult, PlacementTry]]:
        """``(direction, accepted try)`` pairs, in the same order as :attr:`candidates`."""
        return [(d, t) for d in self.directions for t in d.kept_tries]

    @property
    def candidate_margins(self) -> dict[Pose2D, float]:
        """Reach margin (m) of each candidate (``reach`` strategy; empty for the paper's)."""
        return {c: t.margin for c, (_, t) in zip(self.candidates, self.candidate_directions)
                if t.margin is not None}
