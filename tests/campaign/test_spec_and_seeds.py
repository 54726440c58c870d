"""Campaign specs: paired, order-free seeds; fingerprints; validation of every option."""

import pytest

from base_placement.campaign.approaches import APPROACHES, parse_approaches
from base_placement.campaign.paper import CELLS, PAPER_SUCCESSES
from base_placement.campaign.scenarios import parse_cells
from base_placement.campaign.seeds import trial_seed
from base_placement.campaign.spec import CampaignSpec
from base_placement.core.errors import InvalidParameterError


def test_paper_table_totals():
    assert sum(v[0] for v in PAPER_SUCCESSES.values()) == 49  # 81.7 % of 60
    assert sum(v[1] for v in PAPER_SUCCESSES.values()) == 24  # 40 % of 60


def test_seeds_are_paired_across_approaches_and_unique_across_trials():
    spec = CampaignSpec(approaches=("proposed", "baseline", "proposed-nomap"), trials=5)
    keys = spec.keys()
    assert len(keys) == 3 * 12 * 5
    by_trial = {}
    for k in keys:
        by_trial.setdefault((k.unit, k.trial), set()).add(k.seed)
    assert all(len(s) == 1 for s in by_trial.values())          # paired
    assert len({next(iter(s)) for s in by_trial.values()}) == 60  # distinct per cell and trial


def test_seeds_depend_on_identity_alone():
    """Not on which other cells, approaches or trials the campaign holds (or their order)."""
    a = CampaignSpec(cells=((0, 0), (2, 3)), trials=3)
    b = CampaignSpec(approaches=("baseline",), cells=((2, 3),), trials=2)
    seeds_a = {(k.unit, k.trial): k.seed for k in a.keys()}
    assert all(seeds_a[(k.unit, k.trial)] == k.seed for k in b.keys())
    assert trial_seed(0, "paper", "2,3", 1) != trial_seed(0, "clutter", "2,3", 1)
    assert trial_seed(0, "paper", "2,3", 1) != trial_seed(1, "paper", "2,3", 1)
    # pinned, so that a trial recorded today replays tomorrow (base-placement demo --seed S)
    assert trial_seed(0, "paper", "0,0", 0) == trial_seed(0, "paper", "0,0", 0) == 1797342295


def test_fingerprint_covers_results_not_execution():
    a = CampaignSpec(trials=2)
    assert a.fingerprint() == CampaignSpec(trials=2).fingerprint()
    assert a.fingerprint() != CampaignSpec(trials=3).fingerprint()
    assert a.fingerprint() != CampaignSpec(trials=2, nav_failure_rate=0.3).fingerprint()
    assert a.fingerprint() != CampaignSpec(trials=2, params={"distance_step": 0.05}).fingerprint()


def test_parsing_and_validation_name_the_flag():
    assert [a.name for a in parse_approaches("baseline, proposed-nofallback")] == [
        "baseline", "proposed-nofallback"]
    assert set(APPROACHES) >= {"proposed", "baseline", "proposed-nocloud", "proposed-nomap",
                               "proposed-nofallback", "proposed+retry", "proposed+fine"}
    for text, flag in (("teleport", "--approaches"), ("proposed,proposed", "--approaches"), ("", "--approaches")):
        with pytest.raises(InvalidParameterError, match=flag):
            parse_approaches(text)
    assert parse_cells("all") == CELLS
    assert parse_cells("2,3; 0,0") == ((0, 0), (2, 3))
    for text in ("3,0", "x", "1;2", "0,0;9,9"):
        with pytest.raises(InvalidParameterError, match="--cells"):
            parse_cells(text)
    with pytest.raises(InvalidParameterError, match="--scenario"):
        CampaignSpec(scenario="moon")
    with pytest.raises(InvalidParameterError, match="--scenes"):
        CampaignSpec(scenario="random", scenes=0)
    with pytest.raises(InvalidParameterError, match="--nav-failure-rate"):
        CampaignSpec(nav_failure_rate=1.5)
    with pytest.raises(InvalidParameterError, match="limit"):
        CampaignSpec(scenario="random", scenes=100_000, trials=5)
