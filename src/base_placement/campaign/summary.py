"""Summaries of a campaign's records: success rates with 95 % intervals, per cell, per reason,
the paper's Table 1 layout and the heatmap."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

from base_placement.campaign.paper import CELLS, PAPER_SUCCESSES, PAPER_TRIALS
from base_placement.campaign.scenarios import unit_cell
from base_placement.second_look import KINDS as SECOND_LOOKS
from base_placement.sim.oracle import UNNAVIGABLE


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval (95 % by default) of a success rate; (0, 1) for n = 0."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarize(records: list[dict], approaches: tuple[str, ...]) -> dict:
    """Per approach: successes, trials, rate, its 95 % Wilson interval, per unit, failure reasons."""
    out = {}
    for a in approaches:
        mine = [r for r in records if r["approach"] == a]
        ok = sum(r["success"] for r in mine)
        per_unit: dict[str, list[int]] = {}
        for r in mine:
            s = per_unit.setdefault(r["unit"], [0, 0])
            s[0] += int(r["success"])
            s[1] += 1
        reasons = Counter(r["failure_reason"] or "unknown" for r in mine if not r["success"])
        lo, hi = wilson_interval(ok, len(mine))
        out[a] = {"successes": ok, "trials": len(mine), "rate": ok / len(mine) if mine else None,
                  "ci95": [lo, hi], "per_unit": {u: {"successes": s[0], "trials": s[1]}
                                                  for u, s in per_unit.items()},
                  "failure_reasons": dict(sorted(reasons.items())),
                  "oracle": oracle_summary(mine), "second_looks": second_look_summary(mine),
                  "replans": replan_summary(mine)}
    return out


def second_look_summary(records: list[dict]) -> dict:
    """Per kind of second look (``hidden``, ``partly_seen``, ``closer``:
    :mod:`base_placement.second_look`): in how many trials the robot drove to look again
    (``trials``), found the target there (``found``), and picked it in the end (``picked``)."""
    out = {}
    for why in SECOND_LOOKS:
        mine = [r for r in records if any(v["why"] == why for v in r.get("second_looks") or ())]
        out[why] = {"trials": len(mine),
                    "found": sum(any(v["why"] == why and v["found"] for v in r["second_looks"]) for r in mine),
                    "picked": sum(bool(r["success"]) for r in mine)}
    return out


def replan_summary(records: list[dict]) -> dict:
    """In how many trials the stand points were planned again around the re-measured target
    (``trials``: every stand point was refused for it) and how many of those picked it."""
    mine = [r for r in records if r.get("replans")]
    return {"trials": len(mine), "picked": sum(bool(r["success"]) for r in mine)}


def oracle_summary(records: list[dict]) -> dict:
    """How many failures the stand-point oracle was asked about (``asked``: ending
    ``no_candidates`` or ``unreachable``), and for how many a feasible stand point existed
    (``feasible``), one the robot's navigation also accepts (``avoidable``: failures the
    planner could have avoided) and one of those that stays feasible under the trial's
    localisation error (``robust``: :mod:`base_placement.sim.oracle`); of the feasible ones the
    navigation would not take, how many had no route there (``no_route``) and how many it
    refused as a goal (``goal_refused``); per failure reason."""
    asked = [r for r in records if r.get("oracle")]
    out = {**_oracle_counts(asked), "by_reason": {}}
    for reason in sorted({r["failure_reason"] for r in asked}):
        out["by_reason"][reason] = _oracle_counts([r for r in asked if r["failure_reason"] == reason])
    return out


def _oracle_counts(asked: list[dict]) -> dict:
    """The oracle's counts over the records ``asked`` (see :func:`oracle_summary`)."""
    return {"asked": len(asked), "feasible": sum(r["oracle"]["feasible"] for r in asked),
            "avoidable": sum(r["oracle"]["navigable"] for r in asked),
            "robust": sum(bool(r["oracle"].get("robust")) for r in asked),
            **{why: sum(r["oracle"].get("unnavigable") == why for r in asked) for why in UNNAVIGABLE}}


def table_markdown(summary: dict, scenario: str, trials: int) -> str:
    """The paper's Table 1 layout (cell, success, failure per approach), with the paper's real-HSR
    figures beside ours for the paper scenario; a totals row with rates and intervals."""
    approaches = list(summary)
    head = ["Cell"] + [f"{a} {k}" for a in approaches for k in ("success", "failure")]
    paper = scenario == "paper"
    if paper:
        head += ["paper proposed success", "paper baseline success"]
    lines = [f"<!-- {scenario} scenario, {trials} trials per unit -->",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    units = list(dict.fromkeys(u for a in approaches for u in summary[a]["per_unit"]))
    for u in units:
        cell = unit_cell(u)
        row = [f"({u.replace(',', ', ')})" if cell else u]
        for a in approaches:
            s = summary[a]["per_unit"].get(u, {"successes": 0, "trials": 0})
            row += [str(s["successes"]), str(s["trials"] - s["successes"])]
        if paper:
            ref = PAPER_SUCCESSES.get(cell, (None, None))
            row += [f"{ref[0]}/{PAPER_TRIALS}", f"{ref[1]}/{PAPER_TRIALS}"]
        lines.append("| " + " | ".join(row) + " |")
    total = ["**total**"]
    for a in approaches:
        s = summary[a]
        lo, hi = s["ci95"]
        total += [f"**{s['successes']}/{s['trials']}** ({100 * (s['rate'] or 0):.1f} %, 95 % CI "
                  f"{100 * lo:.0f}-{100 * hi:.0f} %)", str(s["trials"] - s["successes"])]
    if paper:
        cells = [unit_cell(u) for u in units]
        for k in (0, 1):
            ok = sum(PAPER_SUCCESSES[c][k] for c in cells if c in PAPER_SUCCESSES)
            n = PAPER_TRIALS * sum(c in PAPER_SUCCESSES for c in cells)
            total.append(f"{ok}/{n} ({100 * ok / max(n, 1):.1f} %)")
    lines.append("| " + " | ".join(total) + " |")
    return "\n".join(lines) + "\n"


def write_heatmap(summary: dict, path: Path, title: str) -> Path | None:
    """One heatmap panel per approach over the grid (cells only; None for the random scenario)."""
    from base_placement.viz.heatmap import plot_success_heatmaps

    panels = {}
    for a, s in summary.items():
        cells = {unit_cell(u): (v["successes"], v["trials"]) for u, v in s["per_unit"].items()
                 if unit_cell(u) is not None and unit_cell(u) in CELLS}
        if cells:
            panels[a] = cells
    if not panels:
        return None
    return plot_success_heatmaps(panels, path, title=title)
