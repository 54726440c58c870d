"""Two gesture MLPs as one: their product of experts, written as a single wider MLP.

The product of experts ``p(c | x) ~ p_a(c | x) ** w * p_b(c | x) ** (1 - w)`` is the softmax of
``w z_a + (1 - w) z_b``, with ``z`` the two networks' output logits. Two ReLU MLPs of the same
depth over the same features therefore make one MLP: its hidden layers are the two side by side
(block-diagonal weights), its first layer takes in both feature standardisations (the merged
model keeps ``b``'s) and its output layer adds up the weighted logits. The result is an ordinary
:class:`~base_placement.gesture.mlp.GestureClassifier`: the same file format and inference, and
``gesture adapt`` refines it like any other model. Features: (N, N_FEATURES), unitless.
"""

from __future__ import annotations

import numpy as np

from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.gesture.mlp import GestureClassifier


def _block_diagonal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0] + b.shape[0], a.shape[1] + b.shape[1]))
    out[: a.shape[0], : a.shape[1]] = a
    out[a.shape[0]:, a.shape[1]:] = b
    return out


def product_of_experts(a: GestureClassifier, b: GestureClassifier, weight_a: float) -> GestureClassifier:
    """One MLP whose class probabilities are ``p_a ** weight_a * p_b ** (1 - weight_a)``,
    normalised; it keeps ``b``'s feature standardisation and threshold."""
    if not 0.0 <= weight_a <= 1.0:
        raise InvalidParameterError(f"the first expert's weight must be in [0, 1], got {weight_a}")
    if a.labels != b.labels:
        raise InvalidInputError(f"the experts' labels differ: {', '.join(a.labels)} and {', '.join(b.labels)}")
    if len(a.weights) != len(b.weights) or len(a.weights) < 2:
        raise InvalidInputError("the experts need the same number of layers (at least one hidden)")
    # a's standardised input from b's: (x - m_a) / s_a = (x_b s_b + m_b - m_a) / s_a
    scale = b.std / a.std
    w0a = scale[:, None] * a.weights[0]
    b0a = a.biases[0] + ((b.mean - a.mean) / a.std) @ a.weights[0]
    weights = [np.concatenate([w0a, b.weights[0]], axis=1)]
    biases = [np.concatenate([b0a, b.biases[0]])]
    for wa, wb, ba, bb in zip(a.weights[1:-1], b.weights[1:-1], a.biases[1:-1], b.biases[1:-1]):
        weights.append(_block_diagonal(wa, wb))
        biases.append(np.concatenate([ba, bb]))
    weights.append(np.concatenate([weight_a * a.weights[-1], (1.0 - weight_a) * b.weights[-1]], axis=0))
    biases.append(weight_a * a.biases[-1] + (1.0 - weight_a) * b.biases[-1])
    return GestureClassifier(tuple(weights), tuple(biases), b.mean.copy(), b.std.copy(), b.labels, b.threshold)
