import numpy as np
import pytest

from base_placement.core.cloud import (
    as_cloud,
    count_non_finite_rows,
    drop_non_finite,
    transform_points,
)
from base_placement.core.errors import InvalidInputError


def test_non_finite_rows_counted_and_dropped():
    pts = np.arange(15, dtype=float).reshape(5, 3)
    assert count_non_finite_rows(pts) == 0
    pts[1, 2], pts[3, 0], pts[3, 1] = np.nan, np.inf, -np.inf
    assert count_non_finite_rows(pts) == 2
    kept, dropped = drop_non_finite(pts)
    assert dropped == 2 and kept.tolist() == pts[[0, 2, 4]].tolist()


def test_huge_finite_values_are_not_mistaken_for_inf():
    pts = np.full((4, 3), 1e308)  # their sum overflows, the rows are still finite
    assert count_non_finite_rows(pts) == 0


def test_as_cloud_shape_and_dtype():
    assert as_cloud(np.zeros((3, 3), np.float32)).dtype == np.float64
    with pytest.raises(InvalidInputError, match="N x 3"):
        as_cloud(np.zeros(3))
    with pytest.raises(InvalidInputError, match="numbers"):
        as_cloud(np.array([["a", "b", "c"]]))


def test_transform_points():
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    T[:3, 3] = [1, 2, 3]
    assert transform_points(np.array([[1.0, 0.0, 0.0]]), T).tolist() == [[1.0, 3.0, 3.0]]
