"""Training the gesture MLP (NumPy Adam, :mod:`base_placement.gesture.adam`) and measuring it on held-out data.

The shipped model is :func:`train_default`: synthetic hands (:mod:`base_placement.gesture.dataset`)
plus the real recordings of ``shared/data/gesture/real_keypoints_dev.csv``
(:func:`default_recordings_path`), each real row augmented (:mod:`base_placement.gesture.augment`)
into :data:`REAL_COPIES` copies, as the product of two experts trained with an L2 weight penalty (:func:`fit_recipe`); seeded, so ``base-placement gesture train`` reproduces it. The same recipe (:func:`fit_recipe`) is what :mod:`base_placement.gesture.loso` validates source by
source. :func:`train_user` trains on a user's own recordings (augmented, classes balanced) with a
time-ordered validation split. Training and inference need NumPy alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from base_placement.core.errors import FileFormatError, InvalidInputError, InvalidParameterError
from base_placement.gesture.adam import Schedule, train_mlp
from base_placement.gesture.augment import augment
from base_placement.gesture.dataset import generate
from base_placement.gesture.experts import product_of_experts
from base_placement.gesture.features import features
from base_placement.gesture.keypoint_csv import Recordings, load_labelled_csv
from base_placement.gesture.mlp import DEFAULT_THRESHOLD, NONE, GestureClassifier
from base_placement.gesture.poses import LABELS

HIDDEN = (128, 64)           # each of the two experts' hidden layers (the shipped MLP: both side by side)
EXPERT_WEIGHT = 0.05         # the weight of the commands-only expert (chosen by leave-one-source-out)
L2 = 0.3                     # the experts' L2 weight penalty (Schedule.alpha; chosen by leave-one-source-out)
SYNTHETIC_PER_LABEL = 10000  # generated training hands per label
REAL_COPIES = 3              # augmented copies of every real row
EPOCHS = 30
TEST_PER_LABEL = 1500        # generated held-out hands per label
SEED = 0
USER_COPIES = 8              # augmented copies of a user's rows (before class balancing)
USER_EPOCHS = 60
VALIDATION_FRACTION = 0.3    # the last part of each class in a user's recordings
DEV_CSV = Path("data") / "gesture" / "real_keypoints_dev.csv"


def default_recordings_path() -> Path:
    """Where the real dev recordings live: ``shared/`` beside the repository (the checkout's
    parent directory), ``data/gesture/real_keypoints_dev.csv``."""
    return Path(__file__).resolve().parents[4] / "shared" / DEV_CSV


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

    def as_dict(self) -> dict:
        return {"accuracy": round(self.accuracy, 4), "rows": int(self.confusion.sum()),
                "per_class": {k: round(v, 4) for k, v in self.per_class().items()},
                "confusion": {"rows": list(self.labels), "columns": list(self.predicted_labels),
                              "counts": self.confusion.tolist()}}


@dataclass(frozen=True)
class TrainResult:
    """A trained model and its held-out evaluation; ``extra`` holds further named evaluations
    (e.g. the real recordings the model was trained on)."""

    model: GestureClassifier
    evaluation: Evaluation
    n_train: int
    n_test: int
    seconds: float
    extra: tuple[tuple[str, Evaluation], ...] = ()


def fit(landmarks: np.ndarray, labels: np.ndarray, names: tuple[str, ...], *, seed: int = SEED,
        hidden: tuple[int, ...] = HIDDEN, threshold: float = DEFAULT_THRESHOLD,
        max_iter: int = EPOCHS) -> GestureClassifier:
    """Train an MLP on landmarks (N, 21, 2) with integer ``labels`` indexing ``names``."""
    y = np.asarray(labels)
    if len(np.unique(y)) < 2:
        raise InvalidInputError("training needs examples of at least two classes")
    return fit_features(features(landmarks), y, names, seed=seed, hidden=hidden, threshold=threshold,
                        max_iter=max_iter)


def fit_features(x: np.ndarray, y: np.ndarray, names: tuple[str, ...], *, seed: int = SEED,
                 hidden: tuple[int, ...] = HIDDEN, threshold: float = DEFAULT_THRESHOLD,
                 max_iter: int = EPOCHS, sample_weight: np.ndarray | None = None,
                 init: GestureClassifier | None = None, learning_rate: float = 1e-3,
                 alpha: float = Schedule.alpha) -> GestureClassifier:
    """Train on a feature matrix (N, N_FEATURES) (see :func:`fit`) by Adam
    (:func:`~base_placement.gesture.adam.train_mlp`, ``max_iter`` epochs, L2 weight penalty
    ``alpha``). With ``init`` the training starts from that model's weights and keeps its feature
    standardisation (refining it); ``sample_weight`` (N,) weighs rows."""
    y = np.asarray(y, dtype=int)
    if init is None:
        mean, std = x.mean(axis=0), x.std(axis=0) + 1e-6
        start = None
    else:
        if init.labels != tuple(names):
            raise InvalidInputError(f"the model's labels {', '.join(init.labels)} are not {', '.join(names)}")
        mean, std = init.mean, init.std
        start = (init.weights, init.biases)
        hidden = tuple(w.shape[1] for w in init.weights[:-1])
    present = np.unique(y)
    weights, biases = train_mlp((x - mean) / std, y, len(names), hidden, seed=seed, init=start,
                                sample_weight=sample_weight,
                                schedule=Schedule(epochs=max_iter, batch_size=min(256, len(y)),
                                                  learning_rate=learning_rate, alpha=alpha))
    weights, biases = [w.astype(np.float64) for w in weights], [b.astype(np.float64) for b in biases]
    if init is None and len(present) != len(names):  # classes absent from the data never win
        biases[-1][np.setdiff1d(np.arange(len(names)), present)] = -1e3
    return GestureClassifier(tuple(weights), tuple(biases), mean, std, tuple(names), threshold)


def evaluate(model: GestureClassifier, landmarks: np.ndarray, labels: np.ndarray) -> Evaluation:
    """Confusion matrix of ``model`` on labelled landmarks (after the confidence threshold)."""
    predicted = list(model.labels) + ([] if NONE in model.labels else [NONE])
    got, _ = model.classify_batch(landmarks)
    j = np.array([predicted.index(g) for g in got], dtype=int)
    conf = np.zeros((len(model.labels), len(predicted)), dtype=int)
    np.add.at(conf, (np.asarray(labels, dtype=int), j), 1)
    return Evaluation(model.labels, tuple(predicted), conf)


def label_indices(names: np.ndarray, labels: tuple[str, ...] = LABELS) -> np.ndarray:
    """Class names (N,) -> indices into ``labels``; an unknown name raises InvalidInputError."""
    unknown = sorted(set(names.tolist()) - set(labels))
    if unknown:
        raise InvalidInputError(f"label(s) {', '.join(unknown)} are not among {', '.join(labels)}")
    return np.array([labels.index(n) for n in names], dtype=int)


def load_recordings(path: str | Path | None = None) -> Recordings:
    """The real dev recordings (default :func:`default_recordings_path`); a clear error when absent."""
    p = default_recordings_path() if path is None else Path(path)
    if path is None and not p.is_file():
        raise FileFormatError(f"the real recordings {p} are not there; give --real PATH "
                              f"(shared/{DEV_CSV} beside the repository)")
    rec = load_labelled_csv(p)
    label_indices(rec.labels)
    return rec


def synthetic_features(n_per_label: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Features and label indices of ``n_per_label`` generated hands per label of :data:`LABELS`."""
    data = generate(n_per_label, seed=seed, labels=LABELS)
    return features(data.landmarks), data.labels


def real_features(rec: Recordings, copies: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features, label indices and sources of ``copies`` augmented copies of every recorded row."""
    rng = np.random.default_rng(seed + 7919)
    x = features(augment(rec.landmarks, copies, rng))
    return x, np.tile(label_indices(rec.labels), copies), np.tile(rec.sources, copies)


def balanced_weights(y: np.ndarray) -> np.ndarray:
    """Row weights (N,) under which every class present in ``y`` weighs the same in total; mean 1."""
    y = np.asarray(y, dtype=int)
    if len(y) == 0:
        return np.zeros(0)
    counts = np.bincount(y)
    return len(y) / (np.count_nonzero(counts) * counts[y])


def fit_experts(synthetic: tuple[np.ndarray, np.ndarray], real: tuple[np.ndarray, np.ndarray], *,
                seed: int = SEED, alpha: float = L2) -> tuple[GestureClassifier, GestureClassifier]:
    """The two MLPs of :func:`fit_recipe` (:data:`HIDDEN`, :data:`EPOCHS`, L2 penalty ``alpha``):
    ``(gestures, everything)``, the first on the generated hands and the real *command* rows alone
    (their classes weighed alike, :func:`balanced_weights`), the second on the generated hands and
    every real row."""
    x = np.concatenate([synthetic[0], real[0]])
    y = np.concatenate([synthetic[1], real[1]])
    everything = fit_features(x, y, LABELS, seed=seed, alpha=alpha)
    commands = np.asarray(real[1]) != LABELS.index(NONE)
    yc = np.asarray(real[1])[commands]
    x = np.concatenate([synthetic[0], real[0][commands]])
    y = np.concatenate([synthetic[1], yc])
    w = np.concatenate([np.ones(len(synthetic[1])), balanced_weights(yc)])
    gestures = fit_features(x, y, LABELS, seed=seed, sample_weight=w * (len(w) / w.sum()),
                            alpha=alpha)
    return gestures, everything


def fit_recipe(synthetic: tuple[np.ndarray, np.ndarray], real: tuple[np.ndarray, np.ndarray], *,
               seed: int = SEED, expert_weight: float = EXPERT_WEIGHT, alpha: float = L2) -> GestureClassifier:
    """The shipped model's recipe on precomputed features: synthetic (x, y) plus augmented real
    (x, y), trained with the L2 weight penalty ``alpha``: the two MLPs of :func:`fit_experts`
    merged into one MLP as their product of experts
    (:func:`~base_placement.gesture.experts.product_of_experts`, the commands-only MLP with
    ``expert_weight``): the commands-only MLP learns the gestures from the generated hands in
    every view and from the recordings, without the real ``none`` rows, and its vote keeps a
    gesture a gesture when the other MLP reads a recorded-looking hand unlike the recorded
    gestures as ``none``. The penalty works the same way within each MLP: it keeps the
    boundaries smooth enough for the generated hands of a view to count where few recordings
    show it. With ``expert_weight`` 0 the all-rows MLP alone (the other one is not trained)."""
    if expert_weight == 0.0:
        x = np.concatenate([synthetic[0], real[0]])
        y = np.concatenate([synthetic[1], real[1]])
        return fit_features(x, y, LABELS, seed=seed, alpha=alpha)
    gestures, everything = fit_experts(synthetic, real, seed=seed, alpha=alpha)
    return product_of_experts(gestures, everything, expert_weight)


def train_default(seed: int = SEED, recordings: Recordings | None = None,
                  n_synthetic: int = SYNTHETIC_PER_LABEL, n_test: int = TEST_PER_LABEL) -> TrainResult:
    """Train the shipped model on generated hands and the real recordings (default
    :func:`load_recordings`); evaluate it on held-out generated hands (and, for reference, on the
    real rows it was trained on: leave-one-source-out is :mod:`base_placement.gesture.loso`)."""
    t0 = time.perf_counter()
    rec = load_recordings() if recordings is None else recordings
    syn = synthetic_features(n_synthetic, seed)
    xr, yr, _ = real_features(rec, REAL_COPIES, seed)
    model = fit_recipe(syn, (xr, yr), seed=seed)
    test = generate(n_test, seed=seed + 1_000_003, labels=LABELS)
    ev = evaluate(model, test.landmarks, test.labels)
    on_real = evaluate(model, rec.landmarks, label_indices(rec.labels))
    return TrainResult(model, ev, len(syn[1]) + len(yr), len(test.labels), time.perf_counter() - t0,
                       (("real recordings (trained on)", on_real),))


def time_ordered_split(labels: np.ndarray, fraction: float = VALIDATION_FRACTION) -> np.ndarray:
    """Validation mask (N,): the last ``fraction`` of each class's rows in file order (recorded
    later), never fewer than one row of a class with at least two."""
    if not 0.0 < fraction < 1.0:
        raise InvalidParameterError(f"the validation fraction must be in (0, 1), got {fraction}")
    y = np.asarray(labels)
    val = np.zeros(len(y), bool)
    for c in np.unique(y):
        idx = np.flatnonzero(y == c)
        k = max(1, int(round(fraction * len(idx)))) if len(idx) > 1 else 0
        val[idx[len(idx) - k:]] = True
    return val


def _balanced_augmented(landmarks: np.ndarray, y: np.ndarray, copies: int,
                        rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Every class brought to ``copies`` x the largest class's count by augmented resampling."""
    target = copies * int(np.bincount(y).max())
    xs, ys = [], []
    for c in np.unique(y):
        rows = landmarks[y == c]
        reps = -(-target // len(rows))
        aug = augment(rows, reps, rng)[:target]
        xs.append(features(aug))
        ys.append(np.full(len(aug), c))
    return np.concatenate(xs), np.concatenate(ys)


def fit_user(landmarks: np.ndarray, labels: np.ndarray, names: tuple[str, ...], *, seed: int = SEED,
             copies: int = USER_COPIES, threshold: float = DEFAULT_THRESHOLD) -> GestureClassifier:
    """A model of a user's recordings: augmented (:func:`~base_placement.gesture.augment.augment`),
    classes balanced, the shipped features and layer sizes."""
    y = np.asarray(labels, dtype=int)
    if len(np.unique(y)) < 2:
        raise InvalidInputError("training needs examples of at least two classes")
    x, yy = _balanced_augmented(np.asarray(landmarks, float), y, copies, np.random.default_rng(seed))
    return fit_features(x, yy, names, seed=seed, threshold=threshold, max_iter=USER_EPOCHS)


def train_user(landmarks: np.ndarray, labels: np.ndarray, names: tuple[str, ...], *, seed: int = SEED,
               fraction: float = VALIDATION_FRACTION) -> TrainResult:
    """Train on a user's recordings, validated on the last ``fraction`` of each class (rows in
    recording order); the returned model is then refit on every row with the same recipe."""
    t0 = time.perf_counter()
    y = np.asarray(labels, dtype=int)
    val = time_ordered_split(y, fraction)
    if len(np.unique(y[~val])) < 2:
        raise InvalidInputError("training needs examples of at least two classes")
    model = fit_user(landmarks[~val], y[~val], names, seed=seed)
    ev = evaluate(model, landmarks[val], y[val]) if val.any() else evaluate(model, landmarks, y)
    final = fit_user(landmarks, y, names, seed=seed)
    return TrainResult(final, ev, int((~val).sum()), int(val.sum()), time.perf_counter() - t0)
