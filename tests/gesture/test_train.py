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


def test_balanced_weights_give_every_present_class_the_same_total():
    from base_placement.gesture.train import balanced_weights

    y = np.array([0] * 6 + [1] * 2 + [3] * 4)
    w = balanced_weights(y)
    assert np.isclose(w.mean(), 1.0)
    totals = np.bincount(y, weights=w)
    np.testing.assert_allclose(totals[[0, 1, 3]], len(y) / 3)
    assert balanced_weights(np.zeros(0, int)).shape == (0,)


def test_the_recipe_is_two_experts_and_the_second_never_sees_real_none_rows():
    from base_placement.gesture.poses import LABELS
    from base_placement.gesture.train import fit_experts, fit_recipe, synthetic_features

    syn = synthetic_features(40, seed=2)
    real = synthetic_features(20, seed=3)
    _, single = fit_experts(syn, real, seed=1)
    merged = fit_recipe(syn, real, seed=1, expert_weight=0.4)
    assert [w.shape[1] for w in merged.weights] == [2 * w.shape[1] for w in single.weights[:-1]] + [len(LABELS)]
    # the first expert of the product is the second half of the hidden units: the all-rows MLP
    np.testing.assert_allclose(merged.weights[0][:, 128:], single.weights[0])
    # other real none rows change the all-rows expert, never the commands-only one (the second
    # hidden layer is block-diagonal: the commands-only expert's block, then the all-rows one's)
    x = real[0].copy()
    x[real[1] == LABELS.index("none")] += np.random.default_rng(0).normal(0, 1, x.shape[1])
    other = fit_recipe(syn, (x, real[1]), seed=1, expert_weight=0.4)
    np.testing.assert_allclose(other.weights[1][:128, :64], merged.weights[1][:128, :64])
    assert not np.allclose(other.weights[1][128:, 64:], merged.weights[1][128:, 64:])


def test_the_experts_are_trained_with_the_recipes_l2_penalty():
    from base_placement.gesture.train import L2, fit_experts, fit_features, synthetic_features
    from base_placement.gesture.poses import LABELS

    syn = synthetic_features(40, seed=2)
    real = synthetic_features(20, seed=3)
    default = fit_experts(syn, real, seed=1)
    explicit = fit_experts(syn, real, seed=1, alpha=L2)
    weak = fit_experts(syn, real, seed=1, alpha=1e-4)
    for a, b, c in zip(default, explicit, weak):
        np.testing.assert_array_equal(a.weights[0], b.weights[0])
        assert not np.allclose(a.weights[0], c.weights[0])
    # a larger penalty keeps the weights smaller
    x, y = syn
    norms = [sum(float(np.sum(w ** 2)) for w in fit_features(x, y, LABELS, seed=1, alpha=a).weights)
             for a in (1e-4, 3.0)]
    assert norms[1] < norms[0]


def test_the_recipe_with_expert_weight_zero_is_the_all_rows_mlp_alone():
    from base_placement.gesture.train import HIDDEN, fit_experts, fit_recipe, synthetic_features

    syn = synthetic_features(40, seed=2)
    real = synthetic_features(20, seed=3)
    _, everything = fit_experts(syn, real, seed=1)
    alone = fit_recipe(syn, real, seed=1, expert_weight=0.0)
    assert [w.shape[1] for w in alone.weights[:-1]] == list(HIDDEN)
    for a, b in zip(alone.weights + alone.biases, everything.weights + everything.biases):
        np.testing.assert_array_equal(a, b)
