import json

import pytest

from base_placement.cli.main import main
from base_placement.core.errors import InvalidParameterError
from base_placement.sim.experiment import (
    CELLS,
    PAPER_SUCCESSES,
    run_experiment,
    trial_seed,
)


def test_paper_table_totals():
    assert sum(v[0] for v in PAPER_SUCCESSES.values()) == 49  # 81.7 % of 60
    assert sum(v[1] for v in PAPER_SUCCESSES.values()) == 24  # 40 % of 60


def test_trial_seeds_are_unique_across_cells_and_trials():
    seeds = {trial_seed(0, i, c) for i in range(5) for c in CELLS}
    assert len(seeds) == 60 and min(seeds) == 0 and max(seeds) == 59


def test_paired_trials_and_counts():
    seen = []
    result = run_experiment(cells=[(1, 0)], trials=2, first_seed=7, on_trial=seen.append)
    assert [(t.approach, t.seed) for t in result.trials] == [
        ("proposed", 8), ("baseline", 8), ("proposed", 20), ("baseline", 20)]
    assert seen == list(result.trials)
    ok, n = result.successes("proposed", (1, 0))
    assert n == 2 and ok == sum(t.success for t in result.trials if t.approach == "proposed")
    doc = result.as_dict()
    assert doc["summary"]["baseline"]["trials"] == 2
    assert doc["paper"]["proposed"]["1,0"] == 4


def test_far_row_separates_the_approaches():
    """The paper's headline: from the fixed goal the far row is out of reach; planned stand
    points reach it."""
    result = run_experiment(cells=[(0, 3)], trials=1, localization_noise=(0.0, 0.0), object_jitter=0.0)
    by = {t.approach: t for t in result.trials}
    assert by["proposed"].success
    assert not by["baseline"].success and by["baseline"].failure_reason == "unreachable"


def test_bad_arguments():
    with pytest.raises(InvalidParameterError, match="trials"):
        run_experiment(trials=0)
    with pytest.raises(InvalidParameterError, match="approach"):
        run_experiment(approaches=["magic"], trials=1)


def test_cli_writes_heatmap_and_json(capsys, tmp_path):
    code = main(["sim", "experiment", "--trials", "1", "--cell", "0", "0", "--approach", "baseline",
                 "--out", str(tmp_path), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and list(doc["summary"]) == ["baseline"]
    assert (tmp_path / "heatmap.png").is_file() and (tmp_path / "trials.json").is_file()
