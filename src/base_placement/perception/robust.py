"""Order statistics of 1-D samples (median, linear quantile, robust spread), by selection.

The values are bit for bit those of ``np.median`` and ``np.quantile`` (its default ``linear``
method) for finite samples; only the way there differs: the one or two order statistics needed
are selected with ``np.partition`` (linear time: 4-5 times faster than a full ``np.sort`` from a
thousand values up, as fast below; perception meets hundreds to a few hundred thousand),
without ``np.median``'s own overhead, which costs more than the selection for the small samples
(tens to thousands) measured per part. Perception calls these a few hundred times per frame.
The ``sorted_*`` forms take a sample already sorted.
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
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    n = len(values)
    m = n // 2
    if n % 2:
        return float(np.partition(values, m)[m])
    part = np.partition(values, (m - 1, m))
    return float((part[m - 1] + part[m]) / 2)


def sorted_quantile(s: np.ndarray, q: float) -> float:
    """``np.quantile(s, q)`` (the ``linear`` method, Hyndman and Fan's 7th) of the sorted 1-D
    sample ``s`` (N >= 1), ``q`` in [0, 1]: the values either side of index ``(N - 1) q``
    interpolated as NumPy's ``_lerp`` does (from the nearer side)."""
    n = len(s)
    virtual = (n - 1) * q
    if virtual >= n - 1:
        return float(s[-1])
    lo = math.floor(virtual)
    return sorted_quantile_at(s[lo], s[lo + 1], virtual - lo)


def quantile(values: np.ndarray, q: float) -> float:
    """``np.quantile(values, q)`` (the ``linear`` method) of the finite 1-D ``values`` (N >= 1),
    ``q`` in [0, 1]: :func:`sorted_quantile` of the two order statistics it needs, selected."""
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    n = len(values)
    lo = math.floor((n - 1) * q)
    if lo >= n - 1:
        return float(values.max())
    part = np.partition(values, (lo, lo + 1))
    return sorted_quantile_at(part[lo], part[lo + 1], (n - 1) * q - lo)


def sorted_quantile_at(a: float, b: float, t: float) -> float:
    """The linear quantile between consecutive order statistics ``a`` <= ``b`` at fraction ``t``
    in [0, 1) of the way, interpolated as NumPy's ``_lerp`` does (from the nearer side)."""
    diff = b - a
    return float(b - diff * (1 - t)) if t >= 0.5 else float(a + diff * t)


def mad_sigma(values: np.ndarray) -> float:
    """Robust spread: 1.4826 times the median absolute deviation from the median of the finite
    1-D ``values`` (N >= 1), the standard deviation for normally distributed values."""
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    return 1.4826 * median(np.abs(values - median(values)))
