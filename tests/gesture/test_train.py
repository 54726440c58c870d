import numpy as np

from base_placement.gesture.dataset import generate
from base_placement.gesture.features import canonical
from base_placement.gesture.train import evaluate, fit, train_split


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
    result = train_split(q, data.labels, ("scan", "stop", "point"), seed=0)
    ev = result.evaluation
    assert ev.labels == ("scan", "stop", "point") and ev.predicted_labels[-1] == "none"
    assert ev.confusion.shape == (3, 4) and result.n_test == 3 * round(0.25 * 150)
    assert ev.accuracy > 0.85
