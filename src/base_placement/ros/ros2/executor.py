"""The node's executor: rclpy's multi-threaded one, with its input callbacks run in the spinning thread.

rclpy's :class:`~rclpy.executors.MultiThreadedExecutor` hands every ready callback to its
thread pool and, until a pool thread has started it, yields it again at every turn of its wait
loop and hands it to the pool again. A worker needs the GIL to start a callback; while a plan
holds it (the service callback, in another pool thread) the spinning thread turns and hands the
same callback over again, hundreds of times per cloud, and took more CPU than the plan itself
with a cloud streamed at 5 Hz.

:class:`NodeExecutor` runs the callbacks of an :class:`InlineCallbackGroup` (the node's inputs:
the cloud, tf, their timers, each a few microseconds to a few milliseconds of work) at once in
the spinning thread, as rclpy's single-threaded executor does, so they never wait for a worker,
and hands any other callback (the service, the actions) to the pool once.
"""

from __future__ import annotations

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import (ConditionReachedException, ExternalShutdownException, MultiThreadedExecutor,
                             ShutdownException, TimeoutException)


class InlineCallbackGroup(MutuallyExclusiveCallbackGroup):
    """Callbacks that :class:`NodeExecutor` runs in its spinning thread (short ones only: while
    one runs, no other callback is dispatched)."""


class NodeExecutor(MultiThreadedExecutor):
    """A :class:`~rclpy.executors.MultiThreadedExecutor` that runs :class:`InlineCallbackGroup`
    callbacks in the spinning thread and hands every other callback to its pool once."""

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False) -> None:
        try:
            handler, entity, _node = self.wait_for_ready_callbacks(timeout_sec, None, wait_condition)
        except (ExternalShutdownException, ShutdownException, TimeoutException, ConditionReachedException):
            return
        if isinstance(getattr(entity, "callback_group", None), InlineCallbackGroup):
            handler()
            if handler.exception() is not None:
                raise handler.exception()
            return
        futures = self._futures
        if not any(f is handler for f in futures):  # handed over before, not started yet
            self._executor.submit(handler)
            futures.append(handler)
        for future in futures[:]:
            if future.done():
                futures.remove(future)
                future.result()  # raise any exceptions
