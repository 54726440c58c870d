"""Training a ReLU multilayer perceptron with softmax cross-entropy by Adam, in NumPy (float32).

The gesture MLP (:class:`~base_placement.gesture.mlp.GestureClassifier`) is small enough that a
plain mini-batch loop is quick on a CPU; writing it here (rather than calling scikit-learn's
``MLPClassifier``) lets a training start from given weights (:func:`train_mlp`'s ``init``: refining
the shipped model on a user's own rows) and weigh rows (``sample_weight``: a user's rows against
the rehearsed shipped data). Same scheme as scikit-learn's: Glorot-uniform initial weights, L2
penalty ``alpha`` on the weights (not the biases), Adam (beta 0.9, 0.999), shuffled mini-batches,
deterministic for a seed. Inputs are already standardised features; units are whatever they are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.errors import InvalidInputError, InvalidParameterError

Layers = tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]


@dataclass(frozen=True)
class Schedule:
    """``epochs`` passes over the rows in mini-batches of ``batch_size``, Adam step
    ``learning_rate``, L2 weight penalty ``alpha`` (per row, as scikit-learn's)."""

    epochs: int = 30
    batch_size: int = 256
    learning_rate: float = 1e-3
    alpha: float = 1e-4

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or not self.learning_rate > 0.0 or self.alpha < 0.0:
            raise InvalidParameterError(f"invalid training schedule {self}")


def glorot(sizes: tuple[int, ...], rng: np.random.Generator) -> Layers:
    """Initial weights for layer sizes (inputs, hidden..., outputs): uniform in +-sqrt(6 / (fan_in +
    fan_out)), biases likewise (scikit-learn's initialisation)."""
    ws, bs = [], []
    for a, b in zip(sizes[:-1], sizes[1:]):
        bound = np.sqrt(6.0 / (a + b))
        ws.append(rng.uniform(-bound, bound, (a, b)).astype(np.float32))
        bs.append(rng.uniform(-bound, bound, b).astype(np.float32))
    return tuple(ws), tuple(bs)


def _forward(x: np.ndarray, ws, bs) -> list[np.ndarray]:
    acts = [x]
    for w, b in zip(ws[:-1], bs[:-1]):
        acts.append(np.maximum(acts[-1] @ w + b, 0.0))
    z = acts[-1] @ ws[-1] + bs[-1]
    z = np.exp(z - z.max(axis=1, keepdims=True))
    acts.append(z / z.sum(axis=1, keepdims=True))
    return acts


def train_mlp(x: np.ndarray, y: np.ndarray, n_classes: int, hidden: tuple[int, ...], *,
              schedule: Schedule = Schedule(), seed: int = 0, init: Layers | None = None,
              sample_weight: np.ndarray | None = None) -> Layers:
    """Weights and biases of an MLP fitted to standardised features ``x`` (N, F) and class indices
    ``y`` (N,) in ``0..n_classes-1``: from ``init`` (same layer sizes) or Glorot-random, rows
    weighted by ``sample_weight`` (N,) (mean 1 keeps the step size; default all 1)."""
    x = np.ascontiguousarray(x, dtype=np.float32)
    y = np.asarray(y, dtype=int)
    if x.ndim != 2 or len(y) != len(x) or len(y) == 0:
        raise InvalidInputError(f"features {x.shape} and labels {y.shape} do not match")
    if y.min() < 0 or y.max() >= n_classes:
        raise InvalidInputError(f"labels must be in 0..{n_classes - 1}")
    rng = np.random.default_rng(seed)
    sizes = (x.shape[1], *hidden, n_classes)
    ws, bs = glorot(sizes, rng) if init is None else init
    ws = [np.array(w, dtype=np.float32) for w in ws]
    bs = [np.array(b, dtype=np.float32) for b in bs]
    if tuple(w.shape for w in ws) != tuple(zip(sizes[:-1], sizes[1:])):
        raise InvalidInputError(f"initial layers {[w.shape for w in ws]} are not of sizes {sizes}")
    sw = np.ones(len(y), np.float32) if sample_weight is None else np.asarray(sample_weight, np.float32)
    onehot = np.eye(n_classes, dtype=np.float32)
    params = ws + bs
    m1 = [np.zeros_like(p) for p in params]
    m2 = [np.zeros_like(p) for p in params]
    s = schedule
    step = 0
    for _ in range(s.epochs):
        order = rng.permutation(len(y))
        for start in range(0, len(y), s.batch_size):
            idx = order[start:start + s.batch_size]
            acts = _forward(x[idx], ws, bs)
            n = len(idx)
            delta = (acts[-1] - onehot[y[idx]]) * (sw[idx, None] / n)
            gw, gb = [None] * len(ws), [None] * len(ws)
            for i in range(len(ws) - 1, -1, -1):
                gw[i] = acts[i].T @ delta + (s.alpha / n) * ws[i]
                gb[i] = delta.sum(axis=0)
                if i:
                    delta = (delta @ ws[i].T) * (acts[i] > 0.0)
            step += 1
            lr = s.learning_rate * np.sqrt(1.0 - 0.999 ** step) / (1.0 - 0.9 ** step)
            for p, g, a, b in zip(params, gw + gb, m1, m2):
                a *= 0.9
                a += 0.1 * g
                b *= 0.999
                b += 0.001 * g * g
                p -= lr * a / (np.sqrt(b) + 1e-8)
    return tuple(ws), tuple(bs)
