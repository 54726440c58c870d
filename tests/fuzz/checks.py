"""Settings and checks shared by the fuzz tests.

The normal suite runs a few hundred examples in all, derandomized (the same examples every run);
``make fuzz`` sets ``BASE_PLACEMENT_FUZZ=N`` and runs N times as many per test, randomly. No example
database is kept, so runs leave nothing on disk.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

from base_placement.core.errors import BasePlacementError

SCALE = max(1, int(os.environ.get("BASE_PLACEMENT_FUZZ", "1") or 1))


def fuzz(examples: int):
    """Hypothesis settings for a fuzz test: ``examples`` in the normal suite, more under make fuzz."""
    return settings(max_examples=examples * SCALE, deadline=None, database=None,
                    derandomize=SCALE == 1, print_blob=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                           HealthCheck.data_too_large, HealthCheck.filter_too_much])


def refused_or_valid(fn, *args, **kwargs):
    """``fn(*args)``'s result, or None if it raised a BasePlacementError with a one-line message.

    Any other exception propagates and fails the test.
    """
    try:
        return fn(*args, **kwargs)
    except BasePlacementError as exc:
        message = str(exc)
        assert message.strip(), f"{type(exc).__name__} with an empty message"
        assert "\n" not in message, f"multi-line message: {message!r}"
        return None
