import numpy as np

from base_placement.gesture.dataset import generate
from base_placement.gesture.features import canonical
from base_placement.gesture.train import evaluate, fit, train_user


def test_fit_small_set_and_confusion_matrix():
    data = generate(150, seed=3)
    model = fit(data.landmarks, data.labels, data.names, seed=1, hidden=(32,), max_iter=150)
    ev = evaluate(model, data.landmarks, data.labels)
    assert ev.confusion.shape == (4, 4) and ev.confusion.sum() == 600
    assert ev.accuracy > 0.8


def test_training_is_deterministic():
    data = generate(60, seed=4)
    a = fit(data.landmarks, data.labels, data.names, seed=2, hidden=(8,), max_iter=5)
    b = fit(data.landmarks, data.labels, data.names, seed=2, hidden=(8,), max_iter=5)
    for x, y in zip(a.weights, b.weights):
        np.testing.assert_array_equal(x, y)


def test_user_labels_without_none_and_csv_coordinates():
    """A model from three user labels on keypoint-CSV coordinates; 'none' comes from the threshold."""
    data = generate(150, seed=6, labels=("scan", "stop", "point"))
    q = canonical(data.landmarks)  # wrist-relative, max-normalised, like a keypoint CSV
    result = train_user(q, data.labels, ("scan", "stop", "point"), seed=0)
    ev = result.evaluation
    assert ev.labels == ("scan", "stop", "point") and ev.predicted_labels[-1] == "none"
    assert ev.confusion.shape == (3, 4) and result.n_test == 3 * round(0.3 * 150)
    assert ev.accuracy > 0.85


def test_time_ordered_split_holds_out_the_last_rows_of_each_class():
    from base_placement.gesture.train import time_ordered_split

    y = np.array([0] * 10 + [1] * 5 + [0] * 10 + [2])
    val = time_ordered_split(y, 0.3)
    assert list(np.flatnonzero(val & (y == 0))) == [19, 20, 21, 22, 23, 24]
    assert list(np.flatnonzero(val & (y == 1))) == [13, 14]
    assert not val[y == 2].any()  # a class of one row is all training


def test_user_training_balances_the_classes():
    from base_placement.gesture.train import train_user

    data = generate(120, seed=8, labels=("scan", "stop", "point"))
    keep = (data.labels != 2) | (np.arange(len(data.labels)) % 6 == 0)  # few pointing rows
    q = canonical(data.landmarks[keep])
    result = train_user(q, data.labels[keep], ("scan", "stop", "point"), seed=0)
    assert result.evaluation.per_class()["point"] > 0.7
    assert result.n_train + result.n_test == keep.sum()


def test_the_real_dev_recordings_load_when_present():
    import pytest

    from base_placement.gesture.train import default_recordings_path, load_recordings

    if not default_recordings_path().is_file():
        pytest.skip("no shared/data/gesture/real_keypoints_dev.csv beside the repository")
    rec = load_recordings()
    assert len(rec) == 9960 and len(set(rec.sources.tolist())) == 17
    assert set(rec.labels.tolist()) == {"scan", "stop", "point", "none"}
