"""One BLAS thread for commands whose matrix products are small (``detect``).

NumPy's OpenBLAS starts a thread per core for every product above a small size and lets them spin
between calls; detection's products (an (N, 3) cloud times a 3 x 3 rotation, a few thousand
points times 200 plane hypotheses) are too small to gain from it, so on a 2-core machine
``base-placement detect`` used about 0.84 s of CPU for 0.50 s of wall time, and 0.47 s with one
thread in the same 0.47 s (``tests/perception/measure_speed.py`` measures both). OpenBLAS reads its
thread count when NumPy is first imported, so this must run before that.
"""

from __future__ import annotations

import os
import sys

#: The variables OpenBLAS reads for its thread count, in its order of precedence.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def single_blas_thread() -> bool:
    """Ask OpenBLAS for one thread, unless the user chose a count (any of :data:`THREAD_VARIABLES`)
    or NumPy is already imported (then it is too late, and the caller's choice stands). Returns
    whether it asked."""
    if "numpy" in sys.modules or any(v in os.environ for v in THREAD_VARIABLES):
        return False
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    return True
