import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.gesture.experts import product_of_experts
from base_placement.gesture.features import N_FEATURES
from base_placement.gesture.mlp import GestureClassifier

LABELS = ("scan", "point", "stop", "none")


def _random_mlp(rng, hidden, shift):
    sizes = (N_FEATURES, *hidden, len(LABELS))
    ws = tuple(rng.normal(0, 0.5, (a, b)) for a, b in zip(sizes[:-1], sizes[1:]))
    bs = tuple(rng.normal(0, 0.5, b) for b in sizes[1:])
    return GestureClassifier(ws, bs, rng.normal(shift, 1, N_FEATURES), rng.uniform(0.5, 2, N_FEATURES), LABELS)


@pytest.mark.parametrize("w", [0.0, 0.3, 1.0])
def test_the_merged_mlp_is_the_product_of_the_two(w):
    rng = np.random.default_rng(0)
    a, b = _random_mlp(rng, (6, 5), 1.0), _random_mlp(rng, (4, 3), -1.0)
    x = rng.normal(0, 2, (50, N_FEATURES))
    pa, pb = a.probabilities_of_features(x), b.probabilities_of_features(x)
    want = pa ** w * pb ** (1 - w)
    want /= want.sum(axis=1, keepdims=True)
    merged = product_of_experts(a, b, w)
    np.testing.assert_allclose(merged.probabilities_of_features(x), want, rtol=1e-9, atol=1e-12)
    assert [m.shape[1] for m in merged.weights] == [10, 8, 4] and merged.threshold == b.threshold


def test_experts_that_do_not_fit_together_are_refused():
    rng = np.random.default_rng(1)
    a, b = _random_mlp(rng, (6, 5), 0.0), _random_mlp(rng, (4,), 0.0)
    with pytest.raises(InvalidInputError):
        product_of_experts(a, b, 0.5)
    c = GestureClassifier(a.weights, a.biases, a.mean, a.std, ("a", "b", "c", "d"))
    with pytest.raises(InvalidInputError):
        product_of_experts(a, c, 0.5)
    with pytest.raises(InvalidParameterError):
        product_of_experts(a, a, 1.5)
