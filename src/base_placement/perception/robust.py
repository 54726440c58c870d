"""Order statistics of 1-D samples (median, linear quantile, robust spread), by sorting.

The values are bit for bit those of ``np.median`` and ``np.quantile`` (its default ``linear``
method) for finite samples; only the way there differs. NumPy 1.26 selects with ``np.partition``,
which here is 2-3 times slower than its vectorised ``np.sort`` at every sample size perception
meets (hundreds to a few hundred thousand values), and ``np.median``'s own overhead costs more
than the sort for the small samples (tens to thousands) measured per part. Perception calls these
a few hundred times per frame.
"""

from __future__ import annotations

import math

import numpy as np


def sorted_median(s: np.ndarray) -> float:
    """The median of the sorted 1-D sample ``s`` (N >= 1): the middle value, or the mean of the
    two middle ones (as ``np.median``: their sum halved)."""
    n = len(s)
    m = n // 2
    return float(s[m]) if n % 2 else float((s[m - 1] + s[m]) / 2)


def median(values: np.ndarray) -> float:
    """``np.median`` of the finite 1-D ``values`` (N >= 1)."""
    return sorted_median(np.sort(np.asarray(values, dtype=np.float64).reshape(-1)))


def sorted_quantile(s: np.ndarray, q: float) -> float:
    """``np.quantile(s, q)`` (the ``linear`` method, Hyndman and Fan's 7th) of the sorted 1-D
    sample ``s`` (N >= 1), ``q`` in [0, 1]: the values either side of index ``(N - 1) q``
    interpolated as NumPy's ``_lerp`` does (from the nearer side)."""
    n = len(s)
    virtual = (n - 1) * q
    if virtual >= n - 1:
        return float(s[-1])
    lo = math.floor(virtual)
    t = virtual - lo
    a, b = s[lo], s[lo + 1]
    diff = b - a
    return float(b - diff * (1 - t)) if t >= 0.5 else float(a + diff * t)


def mad_sigma(values: np.ndarray) -> float:
    """Robust spread: 1.4826 times the median absolute deviation from the median of the finite
    1-D ``values`` (N >= 1), the standard deviation for normally distributed values."""
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    return 1.4826 * median(np.abs(values - median(values)))
