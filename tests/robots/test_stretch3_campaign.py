"""Campaigns on the simulated Stretch 3: real trials through the whole pipeline, the same
records with one worker and with two."""

import pytest

pytest.importorskip("stretch_urdf")

from base_placement.campaign.runner import run_campaign  # noqa: E402
from base_placement.campaign.spec import CampaignSpec  # noqa: E402
from base_placement.campaign.trial import TIMING_FIELDS, run_trial  # noqa: E402


def untimed(records):
    return [{k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in records]


def test_stretch_trials_pick_and_do_not_depend_on_the_workers(tmp_path):
    spec = CampaignSpec(approaches=("proposed", "baseline"), cells=((1, 0), (2, 3)), trials=1, robot="stretch3",
                        depth_noise="active-stereo", demo={"select": "cell"})
    one = run_campaign(spec, tmp_path / "one", workers=1, trial_fn=run_trial)
    two = run_campaign(spec, tmp_path / "two", workers=2, trial_fn=run_trial)
    assert untimed(one.records) == untimed(two.records)
    proposed = [r for r in one.records if r["approach"] == "proposed"]
    assert all(r["success"] for r in proposed), [r["failure_reason"] for r in proposed]
    baseline = {r["unit"]: r for r in one.records if r["approach"] == "baseline"}
    # the fixed goal beside the short edge reaches the near middle cell, not the far corner
    assert baseline["1,0"]["stand_point"]["y"] < -1.0 and not baseline["2,3"]["success"]
