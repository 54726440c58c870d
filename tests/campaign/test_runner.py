"""Running campaigns: the JSONL is fsynced per trial, a killed run resumes without losing or
duplicating trials, another campaign's --out is refused, the summary and table agree with the
records, and the engines (1 or 2 workers, Ray) give the same results."""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from base_placement.campaign.runner import run_campaign
from base_placement.campaign.spec import CampaignSpec
from base_placement.campaign.store import read_records
from base_placement.campaign.summary import second_look_summary, wilson_interval
from base_placement.campaign.trial import TIMING_FIELDS
from base_placement.core.errors import InvalidParameterError
from tests.campaign.fake_trial import fake_trial

ROOT = Path(__file__).resolve().parents[2]
SPEC = CampaignSpec(approaches=("proposed", "baseline"), trials=3)  # 72 trials


def untimed(records):
    return [{k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in records]


def test_summary_table_and_jsonl_agree(tmp_path):
    result = run_campaign(SPEC, tmp_path, trial_fn=fake_trial)
    records = read_records(tmp_path / "results.jsonl")
    assert len(records) == 72 and untimed(records) == untimed(result.records)
    summary = json.loads((tmp_path / "summary.json").read_text())["summary"]
    for a in SPEC.approaches:
        mine = [r for r in records if r["approach"] == a]
        ok = sum(r["success"] for r in mine)
        assert summary[a]["successes"] == ok and summary[a]["trials"] == 36
        assert summary[a]["ci95"] == pytest.approx(list(wilson_interval(ok, 36)))
        assert sum(summary[a]["failure_reasons"].values()) == 36 - ok
        assert sum(v["successes"] for v in summary[a]["per_unit"].values()) == ok
    table = (tmp_path / "table.md").read_text()
    assert f"**{summary['proposed']['successes']}/36**" in table and "(2, 3)" in table
    assert "49/60 (81.7 %)" in table  # the paper's figures beside ours
    assert (tmp_path / "heatmap.png").stat().st_size > 0


def test_second_looks_are_counted_per_kind():
    looked = lambda why, found: {"why": why, "found": found}  # noqa: E731
    records = [{"success": True, "second_looks": [looked("hidden", True)]},
               {"success": False, "second_looks": [looked("closer", True)]},
               {"success": False, "second_looks": [looked("closer", False)]},
               {"success": True, "second_looks": [looked("partly_seen", True), looked("closer", False)]},
               {"success": True, "second_looks": []}, {"success": False}]
    assert second_look_summary(records) == {"hidden": {"trials": 1, "found": 1, "picked": 1},
                                            "partly_seen": {"trials": 1, "found": 1, "picked": 1},
                                            "closer": {"trials": 3, "found": 1, "picked": 1}}


def test_wilson_interval():
    lo, hi = wilson_interval(47, 60)
    assert lo == pytest.approx(0.6638, abs=5e-4) and hi == pytest.approx(0.8688, abs=5e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_one_and_two_workers_give_the_same_results(tmp_path):
    one = run_campaign(SPEC, tmp_path / "a", workers=1, trial_fn=fake_trial)
    two = run_campaign(SPEC, tmp_path / "b", workers=2, trial_fn=fake_trial)
    assert untimed(one.records) == untimed(two.records)
    assert (tmp_path / "a" / "summary.json").read_text() == (tmp_path / "b" / "summary.json").read_text()
    assert (tmp_path / "a" / "table.md").read_text() == (tmp_path / "b" / "table.md").read_text()


def test_another_campaigns_out_is_refused_and_this_one_needs_resume(tmp_path):
    run_campaign(SPEC, tmp_path, trial_fn=fake_trial)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(InvalidParameterError, match="other settings.*trials"):
        run_campaign(CampaignSpec(approaches=("proposed", "baseline"), trials=4), tmp_path,
                     trial_fn=fake_trial)
    with pytest.raises(InvalidParameterError, match="--resume"):
        run_campaign(SPEC, tmp_path, trial_fn=fake_trial)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    again = run_campaign(SPEC, tmp_path, resume=True, trial_fn=fake_trial)
    assert again.ran == 0 and again.resumed == 72


KILLABLE = """
import sys
from base_placement.campaign.runner import run_campaign
from base_placement.campaign.spec import CampaignSpec
from tests.campaign.fake_trial import fake_trial
if __name__ == "__main__":
    run_campaign(CampaignSpec(approaches=("proposed", "baseline"), trials=3), sys.argv[1],
                 workers=int(sys.argv[2]), resume=True, trial_fn=fake_trial)
"""


@pytest.mark.parametrize("workers", [1, 2])
def test_a_killed_run_resumes_without_losing_or_duplicating_trials(tmp_path, workers):
    script = tmp_path / "run.py"
    script.write_text(KILLABLE)
    out = tmp_path / "out"
    env = {**os.environ, "FAKE_TRIAL_DELAY": "0.05", "PYTHONPATH": os.pathsep.join(
        [str(ROOT / "src"), str(ROOT), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, str(script), str(out), str(workers)], env=env,
                            cwd=ROOT, start_new_session=True)
    results = out / "results.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not results.exists() or results.read_text().count("\n") < 10):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole group: workers too, mid-trial
    proc.wait()
    kept = read_records(results)
    assert 10 <= len(kept) < 72
    resumed = run_campaign(SPEC, out, resume=True, trial_fn=fake_trial)
    assert resumed.resumed == len(kept) and resumed.ran == 72 - len(kept)
    fresh = run_campaign(SPEC, tmp_path / "fresh", trial_fn=fake_trial)
    assert untimed(read_records(results)) == untimed(read_records(tmp_path / "fresh" / "results.jsonl"))
    assert (out / "summary.json").read_text() == (tmp_path / "fresh" / "summary.json").read_text()


def test_a_torn_last_line_is_cut_off(tmp_path):
    run_campaign(CampaignSpec(cells=((0, 0),), trials=2), tmp_path, trial_fn=fake_trial)
    path = tmp_path / "results.jsonl"
    text = path.read_text()
    path.write_text(text + '{"approach": "proposed", "unit": "0,')
    assert len(read_records(path)) == 4 and path.read_text() == text


def test_the_ray_engine_gives_the_local_engines_results(tmp_path):
    pytest.importorskip("ray")
    spec = CampaignSpec(cells=((0, 0), (2, 3)), trials=2)
    local = run_campaign(spec, tmp_path / "local", trial_fn=fake_trial)
    # a partial, as sim experiment --record-failures passes it (Ray wants plain functions)
    ray = run_campaign(spec, tmp_path / "ray", engine="ray", workers=2, trial_fn=functools.partial(fake_trial))
    assert untimed(ray.records) == untimed(local.records)
    assert (tmp_path / "ray" / "summary.json").read_text() == (tmp_path / "local" / "summary.json").read_text()
