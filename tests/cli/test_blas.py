"""cli.blas: one OpenBLAS thread for detect, unless the user chose, and only before NumPy loads."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[2] / "src")
PROBE = ("import os, sys; from base_placement.cli.blas import single_blas_thread; "
         "asked = single_blas_thread(); import numpy; "
         "print(asked, os.environ.get('OPENBLAS_NUM_THREADS'))")


def _probe(extra_env: dict, pre: str = "") -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")}
    env.update(extra_env, PYTHONPATH=SRC)
    return subprocess.run([sys.executable, "-c", pre + PROBE], env=env, capture_output=True, text=True,
                          check=True, timeout=60).stdout.split()


def test_one_thread_by_default():
    assert _probe({}) == ["True", "1"]


def test_the_users_choice_stands():
    assert _probe({"OMP_NUM_THREADS": "2"}) == ["False", "None"]
    assert _probe({"OPENBLAS_NUM_THREADS": "3"}) == ["False", "3"]


def test_too_late_once_numpy_is_loaded():
    assert _probe({}, pre="import numpy; ") == ["False", "None"]
