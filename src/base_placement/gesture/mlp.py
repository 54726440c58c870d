"""The gesture classifier: a small multilayer perceptron over hand-shape features, NumPy only.

As in the paper (after Kazuhito00/hand-gesture-recognition-using-mediapipe): landmarks ->
normalised features -> fully connected ReLU layers -> softmax. Models are stored as plain ``.npz``
files (no pickle): ``W0, b0, W1, b1, ...`` (layer i maps ``x @ W_i + b_i``), the feature
standardisation ``mean`` and ``std``, ``labels``, ``feature_version`` and ``threshold``.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from base_placement.core.errors import FileFormatError, InvalidInputError, InvalidParameterError
from base_placement.gesture.features import FEATURE_VERSION, N_FEATURES, features

NONE = "none"
DEFAULT_THRESHOLD = 0.6
DEFAULT_MODEL = "gesture_mlp.npz"


@dataclass(frozen=True, eq=False)
class GestureClassifier:
    """A trained MLP. ``classify`` returns ``(label, confidence)``.

    A hand whose most probable class has probability below ``threshold`` is reported as
    ``"none"`` with confidence ``1 - p_best`` (the probability that it is not that gesture), so an
    uncertain hand never moves the robot.
    """

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    mean: np.ndarray
    std: np.ndarray
    labels: tuple[str, ...]
    threshold: float = DEFAULT_THRESHOLD

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold < 1.0:
            raise InvalidParameterError(f"threshold must be in [0, 1), got {self.threshold}")
        dims = [w.shape for w in self.weights]
        if (len(self.weights) != len(self.biases) or not dims or dims[0][0] != N_FEATURES
                or dims[-1][1] != len(self.labels)
                or any(a[1] != b[0] for a, b in zip(dims, dims[1:]))
                or any(b.shape != (w.shape[1],) for w, b in zip(self.weights, self.biases))
                or self.mean.shape != (N_FEATURES,) or self.std.shape != (N_FEATURES,)):
            raise InvalidInputError(f"inconsistent MLP layer shapes {dims} for {len(self.labels)} labels")

    # -- inference ------------------------------------------------------------------------------
    def probabilities(self, landmarks: np.ndarray) -> np.ndarray:
        """Class probabilities (N, len(labels)) of landmarks (N, 21, 2) or (21, 2)."""
        return self.probabilities_of_features(features(landmarks))

    def probabilities_of_features(self, feats: np.ndarray) -> np.ndarray:
        """Class probabilities (N, len(labels)) of a feature matrix (N, N_FEATURES)."""
        x = (np.asarray(feats, float) - self.mean) / self.std
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            x = np.maximum(x @ w + b, 0.0)
        z = x @ self.weights[-1] + self.biases[-1]
        z = np.exp(z - z.max(axis=1, keepdims=True))
        return z / z.sum(axis=1, keepdims=True)

    def classify_batch(self, landmarks: np.ndarray) -> tuple[list[str], np.ndarray]:
        """Labels and confidences of N hands (see the class docstring for the threshold)."""
        p = self.probabilities(landmarks)
        best = p.argmax(axis=1)
        pbest = p[np.arange(len(p)), best]
        sure = pbest >= self.threshold
        labels = [self.labels[k] if s else NONE for k, s in zip(best, sure)]
        return labels, np.where(sure, pbest, 1.0 - pbest)

    def classify(self, landmarks: np.ndarray) -> tuple[str, float]:
        """``(label, confidence)`` of one hand's (21, 2) landmarks (pixels, u right, v down)."""
        if np.shape(landmarks) != (21, 2):
            raise InvalidInputError(f"landmarks must have shape (21, 2), got {np.shape(landmarks)}")
        labels, conf = self.classify_batch(landmarks)
        return labels[0], float(conf[0])

    def with_threshold(self, threshold: float) -> GestureClassifier:
        return GestureClassifier(self.weights, self.biases, self.mean, self.std, self.labels, threshold)

    # -- files ----------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        arrays = {f"W{i}": w.astype(np.float32) for i, w in enumerate(self.weights)}
        arrays.update({f"b{i}": b.astype(np.float32) for i, b in enumerate(self.biases)})
        np.savez_compressed(path, mean=self.mean.astype(np.float32), std=self.std.astype(np.float32),
                            labels=np.array(self.labels, dtype=str), feature_version=FEATURE_VERSION,
                            threshold=self.threshold, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> GestureClassifier:
        """Load a model written by :meth:`save` (``base-placement gesture train``)."""
        path = Path(path)
        if not path.is_file():
            raise FileFormatError(f"gesture model {path}: no such file")
        try:
            with np.load(path, allow_pickle=False) as z:
                d = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError, TypeError, AttributeError, zipfile.BadZipFile) as exc:
            raise FileFormatError(f"gesture model {path}: not a readable .npz ({exc})") from exc
        try:
            version = int(d["feature_version"])
            if version != FEATURE_VERSION:
                raise FileFormatError(f"gesture model {path}: feature version {version}, this code "
                                      f"computes version {FEATURE_VERSION}; retrain it")
            n = sum(1 for k in d if k.startswith("W"))
            return cls(tuple(d[f"W{i}"].astype(np.float64) for i in range(n)),
                       tuple(d[f"b{i}"].astype(np.float64) for i in range(n)),
                       d["mean"].astype(np.float64), d["std"].astype(np.float64),
                       tuple(str(s) for s in d["labels"]), float(d["threshold"]))
        except KeyError as exc:
            raise FileFormatError(f"gesture model {path}: missing array {exc}") from exc
        except (TypeError, ValueError) as exc:  # arrays of the wrong kind or shape
            raise FileFormatError(f"gesture model {path}: malformed arrays ({exc})") from None
        except InvalidInputError as exc:
            raise FileFormatError(f"gesture model {path}: {exc}") from exc

    @classmethod
    def default(cls) -> GestureClassifier:
        """The shipped model, trained on synthetic hands and real recordings
        (``base-placement gesture train``); loaded once per process (the classifier is immutable)."""
        return _default_model()


@lru_cache(maxsize=1)
def _default_model() -> GestureClassifier:
    ref = resources.files("base_placement.gesture") / "models" / DEFAULT_MODEL
    with resources.as_file(ref) as p:
        return GestureClassifier.load(p)
