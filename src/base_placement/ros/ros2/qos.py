"""Which QoS reliability the ROS 2 node subscribes to the cloud with (pure Python, no rclpy).

A best-effort subscription matches every publisher, but it takes a large sample only if every
fragment of it arrives: over Fast DDS's default transports on loopback, 0 of 50 clouds of 3.2 MB
(the simulator's, at 5 Hz) reached a best-effort subscriber, 50 of 50 a reliable one; at 0.48 MB
both got all 50 (``python -m base_placement.benchmark.cloud_delivery``; with two cores busy
elsewhere, reliable still got 40-42 of 49). A reliable subscription does not match a best-effort
publisher at all. ``auto`` therefore takes what the publishers offer, as rosbag2 does: reliable when there
are publishers and every one of them offers reliable, best effort otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable

#: The ``cloud_reliability`` parameter's values.
CHOICES = ("auto", "best_effort", "reliable")


def cloud_reliability(setting: str, offered: Iterable[str]) -> str:
    """``"reliable"`` or ``"best_effort"`` for the ``cloud_reliability`` ``setting`` (one of
    :data:`CHOICES`), given the reliability each current publisher of the cloud topic offers."""
    if setting not in CHOICES:
        raise ValueError(f"cloud_reliability must be one of {', '.join(CHOICES)}, got {setting!r}")
    if setting != "auto":
        return setting
    offered = list(offered)
    return "reliable" if offered and all(o == "reliable" for o in offered) else "best_effort"
