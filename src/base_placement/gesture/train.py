"""Training the gesture MLP (scikit-learn's MLPClassifier) and measuring it on held-out data.

The shipped model is :func:`train_default`: synthetic hands only (:mod:`base_placement.gesture.dataset`),
seeded, so ``base-placement gesture train`` reproduces it. The weights are copied out of
scikit-learn into a :class:`~base_placement.gesture.mlp.GestureClassifier`, which needs NumPy alone.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from base_placement.core.errors import InvalidInputError
from base_placement.gesture.dataset import generate
from base_placement.gesture.features import features
from base_placement.gesture.mlp import DEFAULT_THRESHOLD, GestureClassifier
from base_placement.gesture.poses import LABELS

HIDDEN = (64, 32)
TRAIN_PER_LABEL = 12000
TEST_PER_LABEL = 1500
SEED = 0


@dataclass(frozen=True)
class Evaluation:
    """Held-out results: ``confusion[i, j]`` counts true class i predicted as j (j = len(labels)
    is "none" by threshold when "none" is not itself a label)."""

    labels: tuple[str, ...]
    predicted_labels: tuple[str, ...]
    confusion: np.ndarray

    @property
    def accuracy(self) -> float:
        return float(np.trace(self.confusion[:, : len(self.labels)]) / max(1, self.confusion.sum()))

    def per_class(self) -> dict[str, float]:
        rows = self.confusion.sum(axis=1)
        return {lab: float(self.confusion[i, i] / rows[i]) if rows[i] else float("nan")
                for i, lab in enumerate(self.labels)}


@dataclass(frozen=True)
class TrainResult:
    model: GestureClassifier
    evaluation: Evaluation
    n_train: int
    n_test: int
    seconds: float


def fit(landmarks: np.ndarray, labels: np.ndarray, names: tuple[str, ...], *, seed: int = SEED,
        hidden: tuple[int, ...] = HIDDEN, threshold: float = DEFAULT_THRESHOLD,
        max_iter: int = 60) -> GestureClassifier:
    """Train an MLP on landmarks (N, 21, 2) with integer ``labels`` indexing ``names``."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPClassifier

    y = np.asarray(labels)
    if len(np.unique(y)) < 2:
        raise InvalidInputError("training needs examples of at least two classes")
    x = features(landmarks)
    mean, std = x.mean(axis=0), x.std(axis=0) + 1e-6
    clf = MLPClassifier(hidden_layer_sizes=hidden, alpha=1e-4, batch_size=min(256, len(y)), learning_rate_init=1e-3,
                        max_iter=max_iter, random_state=seed, n_iter_no_change=max_iter, tol=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        clf.fit((x - mean) / std, y)
    weights, biases = list(clf.coefs_), list(clf.intercepts_)
    present = [int(c) for c in clf.classes_]
    if len(present) == 2:  # sklearn's binary output is one logistic unit: expand to two logits
        weights[-1] = np.concatenate([np.zeros_like(weights[-1]), weights[-1]], axis=1)
        biases[-1] = np.concatenate([np.zeros_like(biases[-1]), biases[-1]])
    if len(present) != len(names):  # classes absent from the data get a logit that never wins
        w = np.zeros((weights[-1].shape[0], len(names)))
        b = np.full(len(names), -1e3)
        w[:, present], b[present] = weights[-1], biases[-1]
        weights[-1], biases[-1] = w, b
    return GestureClassifier(tuple(weights), tuple(biases), mean, std, tuple(names), threshold)


def evaluate(model: GestureClassifier, landmarks: np.ndarray, labels: np.ndarray) -> Evaluation:
    """Confusion matrix of ``model`` on labelled landmarks (after the confidence threshold)."""
    predicted = list(model.labels) + ([] if "none" in model.labels else ["none"])
    got, _ = model.classify_batch(landmarks)
    j = np.array([predicted.index(g) for g in got])
    conf = np.zeros((len(model.labels), len(predicted)), dtype=int)
    np.add.at(conf, (np.asarray(labels), j), 1)
    return Evaluation(model.labels, tuple(predicted), conf)


def train_default(seed: int = SEED, n_train: int = TRAIN_PER_LABEL, n_test: int = TEST_PER_LABEL) -> TrainResult:
    """Train the shipped model on generated hands and evaluate it on a held-out generated set."""
    t0 = time.perf_counter()
    train = generate(n_train, seed=seed, labels=LABELS)
    test = generate(n_test, seed=seed + 1_000_003, labels=LABELS)
    model = fit(train.landmarks, train.labels, LABELS, seed=seed)
    return TrainResult(model, evaluate(model, test.landmarks, test.labels), len(train.labels),
                       len(test.labels), time.perf_counter() - t0)


def train_split(landmarks: np.ndarray, labels: np.ndarray, names: tuple[str, ...], *, seed: int = SEED,
                test_fraction: float = 0.25) -> TrainResult:
    """Train on a user's data with a seeded, stratified hold-out of ``test_fraction`` per class."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    y = np.asarray(labels)
    test = np.zeros(len(y), bool)
    for c in np.unique(y):
        idx = rng.permutation(np.flatnonzero(y == c))
        test[idx[: int(round(test_fraction * len(idx)))] if len(idx) > 1 else []] = True
    model = fit(landmarks[~test], y[~test], names, seed=seed, max_iter=200)
    ev = evaluate(model, landmarks[test], y[test]) if test.any() else evaluate(model, landmarks, y)
    return TrainResult(model, ev, int((~test).sum()), int(test.sum()), time.perf_counter() - t0)
