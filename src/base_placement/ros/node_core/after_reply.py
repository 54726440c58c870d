"""Work a request hands off to run after its reply: a thread of its own, fed in order.

A planning request's reply is what its caller waits for; what the node does besides (drawing
the plan's markers, writing a recording) need not delay it. :class:`AfterReply` runs
``work(items)`` in one daemon thread on every item handed in since it last ran, oldest first,
so a burst of requests is drawn once, from its newest plan, while each item is still seen.
An exception in ``work`` is passed to ``on_error`` and the thread goes on.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any


class AfterReply:
    """A worker thread that runs ``work`` on the items :meth:`submit` hands it, in batches."""

    def __init__(self, work: Callable[[list[Any]], None], *, name: str = "after-reply",
                 on_error: Callable[[BaseException], None] | None = None) -> None:
        self._work, self._on_error = work, on_error
        self._cond = threading.Condition()
        self._items: list[Any] = []
        self._running = False  # a batch is being worked on
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def submit(self, item: Any) -> None:
        """Hand ``item`` to the worker (ignored once closed)."""
        with self._cond:
            if self._closed:
                return
            self._items.append(item)
            self._cond.notify_all()

    def wait_idle(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s until every item handed in has been worked on."""
        with self._cond:
            return self._cond.wait_for(lambda: not self._items and not self._running, timeout)

    def close(self, timeout: float = 5.0) -> None:
        """Work on what is queued, then stop the thread (waiting up to ``timeout`` s)."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _loop(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._items or self._closed)
                if not self._items:
                    return  # closed, nothing left
                batch, self._items, self._running = self._items, [], True
            try:
                self._work(batch)
            except Exception as exc:  # noqa: BLE001 - the worker outlives one bad batch
                if self._on_error is not None:
                    self._on_error(exc)
            finally:
                with self._cond:
                    self._running = False
                    self._cond.notify_all()
