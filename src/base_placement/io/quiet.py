"""Keep third-party libraries' console output off stdout (``--json`` owns stdout)."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send everything written to file descriptor 1 (C and Python alike) to stderr meanwhile.

    Libraries such as Open3D print warnings from C++ straight to fd 1, past ``sys.stdout``; this
    points fd 1 at fd 2 for the duration and restores it after.
    """
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no fd 1 (e.g. a closed stdout): nothing to protect
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        with contextlib.suppress(OSError, ValueError):
            sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


@contextlib.contextmanager
def open3d_quiet() -> Iterator[None]:
    """Open3D at verbosity Error, with anything it still prints sent to stderr."""
    import open3d as o3d

    level = o3d.utility.get_verbosity_level()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    try:
        with stdout_to_stderr():
            yield
    finally:
        o3d.utility.set_verbosity_level(level)
