"""Campaign trials through the real simulated pipeline: every approach and scenario runs, the
paper's headline holds, faults reach the robot, and workers do not change results."""

from __future__ import annotations

import json

import numpy as np
import pytest

from base_placement.campaign.runner import run_campaign
from base_placement.campaign.scenarios import build_scene
from base_placement.campaign.spec import CampaignSpec
from base_placement.campaign.trial import TIMING_FIELDS
from base_placement.cli.main import main


def untimed(records):
    return [{k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in records]


def test_far_row_separates_the_approaches_and_workers_do_not_change_results(tmp_path):
    """The paper's headline: from the fixed goal the far row is out of reach; planned stand
    points reach it. And 2 worker processes give what 1 gives."""
    spec = CampaignSpec(cells=((0, 3),), trials=1, localization_noise=(0.0, 0.0), object_jitter=0.0)
    one = run_campaign(spec, tmp_path / "one", workers=1)
    two = run_campaign(spec, tmp_path / "two", workers=2)
    assert untimed(one.records) == untimed(two.records)
    by = {r["approach"]: r for r in one.records}
    assert by["proposed"]["success"] and by["proposed"]["stand_point"] is not None
    assert not by["baseline"]["success"] and by["baseline"]["failure_reason"] == "unreachable"
    # closed loop by default: the robot looked again from the stand point, and said what it saw
    look = by["proposed"]["reobservation"]
    assert look["closed_loop"] and look["reobserved"] and look["verdict"] == "ok"
    assert look["correction_m"] < 0.01 and len(look["remeasured"]) == 3  # no localisation error here
    assert "reobserve" in by["proposed"]["timings_s"]
    # the oracle, asked about the baseline's failure: the planner's stand point shows one existed
    assert by["baseline"]["oracle"]["feasible"] and by["baseline"]["oracle"]["navigable"]
    assert by["proposed"]["oracle"] is None and "oracle" in by["baseline"]["timings_s"]
    # (no localisation error in this spec: every navigable pose is robust)
    assert by["baseline"]["oracle"]["robust"]
    counts = {"asked": 1, "feasible": 1, "avoidable": 1, "robust": 1, "no_route": 0, "goal_refused": 0}
    assert one.summary["baseline"]["oracle"] == {**counts, "by_reason": {"unreachable": counts}}
    assert by["baseline"]["oracle"]["unnavigable"] is None


def test_open_loop_reproduces_the_papers_pipeline():
    spec = CampaignSpec(approaches=("proposed",), cells=((1, 0),), trials=1, demo={"open_loop": True})
    record = run_campaign(spec, None).records[0]
    assert record["reobservation"]["closed_loop"] is False and not record["reobservation"]["reobserved"]
    assert "reobserve" not in record["timings_s"]


def test_every_approach_runs_on_the_clutter_scenario():
    spec = CampaignSpec(approaches=("proposed", "baseline", "proposed-nocloud", "proposed-nomap",
                                    "proposed-nofallback", "proposed+retry", "proposed+fine",
                                    "proposed+reach"),
                        scenario="clutter", cells=((2, 1),), trials=1)
    result = run_campaign(spec, None)
    assert [r["approach"] for r in result.records] == list(spec.approaches)
    assert len({r["seed"] for r in result.records}) == 1            # paired
    assert all(r["scene"]["clutter"] >= 2 and r["scene"]["chairs"] >= 1 for r in result.records)
    cands = {r["approach"]: r["candidates"] for r in result.records}
    # fewer checks accept at least as many stand points; the baseline plans none it uses
    assert cands["proposed-nocloud"] >= cands["proposed"] and cands["proposed-nomap"] >= cands["proposed"]


def test_random_scenes_differ_and_run():
    spec = CampaignSpec(scenario="random", scenes=2, trials=1)
    result = run_campaign(spec, None)
    tables = {json.dumps(r["scene"]["table"]) for r in result.records}
    assert len(result.records) == 4 and len(tables) == 2
    assert all(r["failure_reason"] != "setup_error" for r in result.records)


def test_navigation_faults_reach_the_robot_and_fallback_matters():
    spec = CampaignSpec(approaches=("proposed", "proposed-nofallback"), cells=((0, 0),), trials=1,
                        nav_failure_rate=1.0)
    by = {r["approach"]: r for r in run_campaign(spec, None).records}
    assert by["proposed"]["failure_reason"] == "navigation_failed"
    assert by["proposed"]["attempts"] == by["proposed"]["candidates"] > 1
    assert by["proposed-nofallback"]["attempts"] == 1


def test_clutter_is_around_the_target_on_the_table():
    for seed in range(20):
        scene = build_scene("clutter", "1,2", seed)
        target = np.asarray(scene.target.position[:2])
        assert 2 <= len(scene.clutter) <= 4 and 1 <= len(scene.chairs) <= 4
        for c in scene.clutter:
            assert 0.12 <= np.linalg.norm(np.asarray(c.position[:2]) - target) <= 0.35


def test_cli_writes_the_campaign_files_and_refuses_bad_options(capsys, tmp_path):
    out = tmp_path / "exp"
    code = main(["sim", "experiment", "--cells", "0,0", "--trials", "1", "--approaches", "baseline",
                 "--workers", "1", "--out", str(out), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and list(doc["summary"]) == ["baseline"] and doc["trials_run"] == 1
    assert {p.name for p in out.iterdir()} >= {"manifest.json", "results.jsonl", "summary.json",
                                               "table.md", "heatmap.png"}
    for argv, flag in ((["--approaches", "teleport"], "--approaches"), (["--cells", "7,7"], "--cells"),
                       (["--scenario", "moon"], "--scenario"), (["--engine", "slurm"], "--engine"),
                       (["--nav-failure-rate", "2"], "--nav-failure-rate")):
        bad = tmp_path / flag.strip("-")
        code = main(["sim", "experiment", *argv, "--out", str(bad)])
        err = capsys.readouterr().err
        assert code == 2 and flag in err and "Traceback" not in err and not bad.exists(), (argv, err)
    code = main(["sim", "experiment", "--cells", "0,0", "--trials", "2", "--approaches", "baseline",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "other settings" in err
