"""Keep third-party libraries' console output off stdout (``--json`` owns stdout)."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def captured_c_output() -> Iterator[list[str]]:
    """Capture everything written to file descriptors 1 and 2 (C and Python alike) meanwhile.

    Libraries such as Open3D print from C++ straight to fd 1, past ``sys.stdout``. The yielded
    list receives the captured text when the block ends, for the caller to report or drop; the
    caller's own error message says what went wrong, in one line.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    lines: list[str] = []
    try:
        saved = (os.dup(1), os.dup(2))
    except OSError:  # no fd 1/2 (closed streams): nothing to protect
        yield lines
        return
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield lines
        finally:
            with contextlib.suppress(OSError, ValueError):
                sys.stdout.flush()
                sys.stderr.flush()
            for fd, copy in zip((1, 2), saved):
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            lines.extend(sink.read().decode("utf-8", errors="replace").splitlines())


@contextlib.contextmanager
def open3d_quiet() -> Iterator[list[str]]:
    """Open3D at verbosity Error, with anything it still prints captured (see above)."""
    import open3d as o3d

    level = o3d.utility.get_verbosity_level()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    try:
        with captured_c_output() as lines:
            yield lines
    finally:
        o3d.utility.set_verbosity_level(level)
