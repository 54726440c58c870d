"""The cloud subscription's reliability (no rclpy needed)."""

import pytest

from base_placement.ros.ros2.qos import cloud_reliability


def test_auto_takes_reliable_only_when_every_publisher_offers_it():
    assert cloud_reliability("auto", ["reliable"]) == "reliable"
    assert cloud_reliability("auto", ["reliable", "reliable"]) == "reliable"
    # a reliable subscription would not match the best-effort publisher: it would get nothing
    assert cloud_reliability("auto", ["reliable", "best_effort"]) == "best_effort"
    assert cloud_reliability("auto", []) == "best_effort"  # no publisher yet: match any that comes


def test_a_fixed_setting_is_kept_whatever_is_offered():
    assert cloud_reliability("best_effort", ["reliable"]) == "best_effort"
    assert cloud_reliability("reliable", ["best_effort"]) == "reliable"


def test_an_unknown_setting_is_refused():
    with pytest.raises(ValueError, match="one of auto, best_effort, reliable"):
        cloud_reliability("fast", [])
