"""Column reductions and the relabelling helper used on perception's hot paths."""

from __future__ import annotations

import numpy as np

from base_placement.perception.columns import col_max, col_mean, col_min
from base_placement.perception.components import dense_labels


def test_column_reductions_match_numpys():
    rng = np.random.default_rng(1)
    for a in (rng.normal(size=(1, 3)), rng.normal(size=(5000, 2)), rng.integers(-9, 9, size=(300, 3))):
        assert np.array_equal(col_min(a), a.min(axis=0)) and col_min(a).dtype == a.dtype
        assert np.array_equal(col_max(a), a.max(axis=0))
        assert np.allclose(col_mean(a), a.mean(axis=0), rtol=0, atol=1e-12)
    strided = rng.normal(size=(1000, 3))[:, :2]  # a view, as perception passes points[:, :2]
    assert np.array_equal(col_min(strided), strided.min(axis=0))


def test_dense_labels_is_unique_inverse():
    rng = np.random.default_rng(2)
    for labels in (rng.integers(0, 50, size=1000), np.array([7, 7, 3, 9, 3]), np.array([0]), np.array([], int)):
        assert np.array_equal(dense_labels(labels), np.unique(labels, return_inverse=True)[1].reshape(-1))


def test_row_norms_are_numpys():
    from base_placement.perception.columns import row_norms

    a = np.random.default_rng(3).normal(size=(4000, 3))
    assert np.array_equal(row_norms(a), np.linalg.norm(a, axis=1))
    assert np.array_equal(row_norms(a[:, :2]), np.linalg.norm(a[:, :2], axis=1))
