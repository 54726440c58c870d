"""The node process's BLAS on one thread.

A planning request's matrix products are small (an (N, 3) cloud times a 3 x 3 rotation, boxes
and corners): OpenBLAS's worker threads, one per core, make them no faster, but they busy-wait
between calls. In a node that answers requests back to back that spinning took about as much
CPU as the planning itself (measured per thread in ``/proc``, 17,000 points, 2 cores) and a core
from everything else on a small robot computer. The nodes call :func:`one_blas_thread` once at
start-up (threadpoolctl, every BLAS library the process has loaded).
"""

from __future__ import annotations

from typing import Any

from threadpoolctl import threadpool_limits


def one_blas_thread() -> Any:
    """Limit every loaded BLAS library to one thread for the rest of the process; returns
    threadpoolctl's limiter (``restore_original_limits()`` undoes it)."""
    return threadpool_limits(limits=1, user_api="blas")
