import numpy as np

from base_placement.gesture.dataset import generate
from base_placement.gesture.features import canonical
from base_placement.gesture.keypoint_csv import Recordings
from base_placement.gesture.loso import leave_one_source_out
from base_placement.gesture.poses import LABELS


def _recordings(n, sources, seed):
    data = generate(n, seed=seed)
    names = np.array(LABELS)[data.labels]
    src = np.array([sources[i % len(sources)] for i in range(len(names))])
    return Recordings(canonical(data.landmarks), names, src)


def test_every_row_is_predicted_by_a_model_that_never_saw_its_source():
    rec = _recordings(30, ["a", "b", "c"], seed=31)
    seen = []
    report = leave_one_source_out(rec, n_synthetic=60, copies=1, progress=lambda i, n, s: seen.append((i, n, s)))
    assert seen == [(1, 3, "a"), (2, 3, "b"), (3, 3, "c")]
    assert report.probabilities.shape == (120, 4)
    np.testing.assert_allclose(report.probabilities.sum(axis=1), 1.0)
    per = report.per_source()
    assert [s.source for s in per] == ["a", "b", "c"] and sum(s.rows for s in per) == 120
    ev = report.evaluation()
    assert ev.confusion.sum() == 120 and ev.labels == LABELS
    s = report.at(0.6)
    assert 0.0 <= s["none_gave_command"] <= 1.0 and abs(s["none"] + s["none_gave_command"] - 1.0) < 1e-9
    assert s["commands"] > 0.6


def test_a_higher_threshold_never_gives_more_commands_from_none_hands():
    rec = _recordings(20, ["a", "b"], seed=32)
    report = leave_one_source_out(rec, n_synthetic=40, copies=1)
    rates = [report.at(t)["none_gave_command"] for t in (0.3, 0.6, 0.9)]
    assert rates == sorted(rates, reverse=True)
