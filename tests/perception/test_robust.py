"""The order statistics of perception.robust are NumPy's, bit for bit, on finite samples."""

from __future__ import annotations

import numpy as np
import pytest

from base_placement.perception.robust import mad_sigma, median, quantile, sorted_median, sorted_quantile


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 10, 199, 200, 2500, 10001])
def test_median_and_quantile_are_numpys(n):
    rng = np.random.default_rng(n)
    for values in (rng.normal(size=n), rng.integers(0, 5, size=n).astype(float), np.full(n, 0.7)):
        assert median(values) == np.median(values)
        s = np.sort(values)
        assert sorted_median(s) == np.median(values)
        for q in (0.0, 0.02, 0.1, 0.5, 0.75, 0.98, 0.995, 1.0, rng.random()):
            assert sorted_quantile(s, q) == np.quantile(values, q), (n, q)
            assert quantile(values, q) == np.quantile(values, q), (n, q)


def test_mad_sigma():
    rng = np.random.default_rng(0)
    values = rng.normal(0.0, 0.003, size=20001)
    assert mad_sigma(values) == 1.4826 * float(np.median(np.abs(values - np.median(values))))
    assert mad_sigma(values) == pytest.approx(0.003, rel=0.03)  # the sigma of normal values
    assert mad_sigma(np.array([1.0, 1.0, 1.0, 50.0])) == 0.0  # one outlier moves nothing
