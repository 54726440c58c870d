"""Separate ROS 2 processes on one machine: a DDS domain of their own, and stopping them.

Runs that start nodes in processes of their own (the request-latency benchmark, the node tests)
each take a ROS domain id (1-100) that no other such run on this machine holds, through a lock
file per id (``/tmp/base-placement-ros-domain-<id>.lock``, tried in random order), so that
parallel runs never discover each other's nodes.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import signal
import subprocess
from collections.abc import Iterator


@contextlib.contextmanager
def own_domain() -> Iterator[int]:
    """A ROS domain id that no other run on this machine holds, kept until the block ends."""
    ids = list(range(1, 101))
    random.SystemRandom().shuffle(ids)
    for domain in ids:
        with open(f"/tmp/base-placement-ros-domain-{domain}.lock", "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                continue
            yield domain
            return
    raise RuntimeError("every ROS domain id 1-100 is held by another run")


def stop(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """Stop ``proc`` (started in a process group of its own): SIGINT to the group, SIGKILL if it
    has not ended within ``timeout`` seconds."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout)
