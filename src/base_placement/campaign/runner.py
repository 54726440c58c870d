"""Running a campaign: pending trials out to an engine, records back to the store, summaries out."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from base_placement.campaign import engines, store
from base_placement.campaign.paper import PAPER_SUCCESSES, PAPER_TRIALS
from base_placement.campaign.spec import CampaignSpec
from base_placement.campaign.summary import summarize, table_markdown, write_heatmap
from base_placement.campaign.trial import run_trial

SUMMARY, TABLE, HEATMAP = "summary.json", "table.md", "heatmap.png"


@dataclass(frozen=True)
class CampaignResult:
    """What a run produced: every record (canonical order), the summary, the files written, the
    trials run now (the rest came from an earlier, interrupted run) and the wall time (s)."""

    spec: CampaignSpec
    records: tuple[dict, ...]
    summary: dict
    files: tuple[str, ...]
    ran: int
    resumed: int
    wall_s: float

    def as_dict(self) -> dict:
        return {"settings": self.spec.settings(), "fingerprint": self.spec.fingerprint(),
                "summary": self.summary, "files": list(self.files), "trials_run": self.ran,
                "trials_resumed": self.resumed, "wall_s": self.wall_s,
                "trials_per_minute": 60.0 * self.ran / self.wall_s if self.wall_s > 0 else None}


def run_campaign(spec: CampaignSpec, out: Path | None, *, workers: int = 1, engine: str = "local",
                 address: str | None = None, resume: bool = False,
                 on_record: Callable[[dict], None] | None = None,
                 trial_fn: engines.TrialFn = run_trial) -> CampaignResult:
    """Run every trial of ``spec`` not yet in ``out`` and write the campaign's files there.

    ``out`` None keeps everything in memory. ``on_record`` is called with each record as its
    trial ends (for progress bars). ``trial_fn`` runs one trial (default: the simulated
    pipeline; a module-level function, so worker processes can import it). Raises before
    creating anything when ``out`` holds another campaign, or this one without ``resume``, or
    when the engine cannot be brought up (no Ray cluster at ``address``).
    """
    engines.check_engine(engine, address, workers)
    keys = spec.keys()
    if out is not None:
        store.check_out_dir(Path(out), spec, resume)
    with engines.open_engine(engine, address, workers) as run_trials:  # up before --out is created
        done = store.open_store(Path(out), spec) if out is not None else []
        wanted = {(k.approach, k.unit, k.trial) for k in keys}
        done = [r for r in done if store.record_key(r) in wanted]
        have = {store.record_key(r) for r in done}
        pending = [k for k in keys if (k.approach, k.unit, k.trial) not in have]
        records = list(done)
        writer = store.ResultWriter(Path(out) / store.RESULTS) if out is not None else None
        t0 = time.perf_counter()
        try:
            for rec in run_trials(spec, pending, trial_fn):
                if writer is not None:
                    writer.write(rec)
                records.append(rec)
                if on_record is not None:
                    on_record(rec)
        finally:
            if writer is not None:
                writer.close()
    wall = time.perf_counter() - t0
    order = {(k.approach, k.unit, k.trial): i for i, k in enumerate(keys)}
    records.sort(key=lambda r: order[store.record_key(r)])
    summary = summarize(records, spec.approaches)
    files: list[str] = []
    if out is not None:
        files = _write_outputs(Path(out), spec, records, summary)
    return CampaignResult(spec, tuple(records), summary, tuple(files), len(pending), len(done), wall)


def _write_outputs(out: Path, spec: CampaignSpec, records: list[dict], summary: dict) -> list[str]:
    store.rewrite_sorted(out / store.RESULTS, records)
    doc = {"settings": spec.settings(), "fingerprint": spec.fingerprint(), "summary": summary}
    if spec.scenario == "paper":
        doc["paper"] = {"trials_per_cell": PAPER_TRIALS,
                        "proposed": {f"{c[0]},{c[1]}": v[0] for c, v in PAPER_SUCCESSES.items()},
                        "baseline": {f"{c[0]},{c[1]}": v[1] for c, v in PAPER_SUCCESSES.items()}}
    (out / SUMMARY).write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    (out / TABLE).write_text(table_markdown(summary, spec.scenario, spec.trials), encoding="utf-8")
    files = [str(out / store.RESULTS), str(out / SUMMARY), str(out / TABLE)]
    title = (f"{spec.scenario}: {spec.trials} trials per cell; localisation noise "
             f"{spec.localization_noise[0]:g} m / {spec.localization_noise[1]:g} rad, jitter "
             f"{spec.object_jitter:g} m, depth {spec.depth_noise}, nav faults {spec.nav_failure_rate:g}")
    heat = write_heatmap(summary, out / HEATMAP, title)
    if heat is not None:
        files.append(str(heat))
    return files
