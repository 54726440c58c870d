import time
from collections import Counter

import numpy as np
import pytest

from base_placement.core.errors import FileFormatError, InvalidInputError
from base_placement.gesture.dataset import generate
from base_placement.gesture.features import FEATURE_VERSION
from base_placement.gesture.mlp import GestureClassifier


@pytest.fixture(scope="module")
def model():
    return GestureClassifier.default()


@pytest.fixture(scope="module")
def held_out():
    # A seed the shipped model never saw (train_default uses 0 and 1_000_003).
    return generate(1000, seed=424242)


def test_default_model_is_small_and_labelled(model):
    assert model.labels == ("scan", "point", "stop", "none")
    # two 77-128-64-4 experts side by side (the second hidden layer block-diagonal)
    assert sum(w.size + b.size for w, b in zip(model.weights, model.biases)) < 60_000


def test_accuracy_per_class_on_held_out_synthetic(model, held_out):
    got, _ = model.classify_batch(held_out.landmarks)
    got = np.array(got)
    for k, name in enumerate(held_out.names):
        acc = np.mean(got[held_out.labels == k] == name)
        assert acc >= 0.93, (name, acc)


def test_other_shapes_are_none(model, held_out):
    got = np.array(model.classify_batch(held_out.landmarks)[0])
    for family in set(held_out.families[held_out.labels == 3]):
        sel = held_out.families == family
        rate = np.mean(got[sel] == "none")
        assert rate >= 0.8, (family, rate, Counter(got[sel]))


def test_classify_returns_label_and_confidence(model, held_out):
    label, conf = model.classify(held_out.landmarks[0])
    assert label in model.labels and 0.0 <= conf <= 1.0
    with pytest.raises(InvalidInputError):
        model.classify(held_out.landmarks[:2])


def test_threshold_makes_uncertain_hands_none(model, held_out):
    strict = model.with_threshold(0.999999)
    labels, _ = strict.classify_batch(held_out.landmarks)
    loose, _ = model.with_threshold(0.0).classify_batch(held_out.landmarks)
    assert labels.count("none") > loose.count("none")


def test_save_load_roundtrip(model, held_out, tmp_path):
    path = model.save(tmp_path / "m.npz")
    again = GestureClassifier.load(path)
    np.testing.assert_allclose(again.probabilities(held_out.landmarks[:50]),
                               model.probabilities(held_out.landmarks[:50]), atol=1e-5)
    with np.load(path, allow_pickle=False) as z:  # plain arrays, no pickle
        assert int(z["feature_version"]) == FEATURE_VERSION


def test_load_rejects_bad_files(tmp_path):
    with pytest.raises(FileFormatError, match="no such file"):
        GestureClassifier.load(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(FileFormatError, match="junk.npz"):
        GestureClassifier.load(tmp_path / "junk.npz")
    np.savez(tmp_path / "old.npz", feature_version=FEATURE_VERSION + 1)
    with pytest.raises(FileFormatError, match="feature version"):
        GestureClassifier.load(tmp_path / "old.npz")
