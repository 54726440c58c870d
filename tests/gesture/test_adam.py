import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.gesture.adam import Schedule, glorot, train_mlp


def _blobs(n, seed):
    rng = np.random.default_rng(seed)
    centres = np.array([[2.0, 0.0], [-2.0, 0.0], [0.0, 2.5]])
    y = rng.integers(0, 3, n)
    return centres[y] + rng.normal(0, 0.6, (n, 2)), y


def _predict(ws, bs, x):
    for w, b in zip(ws[:-1], bs[:-1]):
        x = np.maximum(x @ w + b, 0.0)
    return (x @ ws[-1] + bs[-1]).argmax(axis=1)


def test_learns_separable_classes_and_is_deterministic():
    x, y = _blobs(600, 1)
    a = train_mlp(x, y, 3, (16,), schedule=Schedule(epochs=20, batch_size=64), seed=3)
    b = train_mlp(x, y, 3, (16,), schedule=Schedule(epochs=20, batch_size=64), seed=3)
    xt, yt = _blobs(300, 2)
    assert np.mean(_predict(*a, xt) == yt) > 0.95
    for u, v in zip(a[0] + a[1], b[0] + b[1]):
        np.testing.assert_array_equal(u, v)


def test_training_from_given_weights_continues_from_them():
    x, y = _blobs(300, 4)
    start = glorot((2, 8, 3), np.random.default_rng(0))
    # a tiny step barely moves the weights from where they started
    ws, _ = train_mlp(x, y, 3, (8,), schedule=Schedule(epochs=1, learning_rate=1e-7), init=start)
    assert np.abs(ws[0] - start[0][0]).max() < 1e-5


def test_sample_weight_of_zero_ignores_rows():
    x, y = _blobs(400, 5)
    flipped = np.where(np.arange(len(y)) < 200, (y + 1) % 3, y)  # half the rows mislabelled
    w = np.where(np.arange(len(y)) < 200, 0.0, 2.0)
    ws, bs = train_mlp(x, flipped, 3, (16,), schedule=Schedule(epochs=30, batch_size=50), sample_weight=w)
    xt, yt = _blobs(300, 6)
    assert np.mean(_predict(ws, bs, xt) == yt) > 0.9


def test_bad_input_is_refused():
    x, y = _blobs(20, 7)
    with pytest.raises(InvalidInputError):
        train_mlp(x, y + 5, 3, (4,))
    with pytest.raises(InvalidInputError):
        train_mlp(x[:5], y, 3, (4,))
    with pytest.raises(InvalidInputError):
        train_mlp(x, y, 3, (4,), init=glorot((2, 5, 3), np.random.default_rng(0)))
    with pytest.raises(InvalidParameterError):
        Schedule(epochs=0)
