"""The cloud-delivery measurement runs end to end over a real DDS graph and counts what it sends."""

import json
import os
import random
import subprocess
import sys

import pytest

from base_placement.ros.ros2.overlay import Ros2Unavailable, check_installed

try:
    check_installed()
except Ros2Unavailable as exc:
    if os.environ.get("CI"):
        pytest.fail(str(exc), pytrace=False)
    pytest.skip(str(exc), allow_module_level=True)


def test_small_clouds_all_arrive_in_both_reliabilities():
    from tests.ros.test_ros2_node import own_domain

    with own_domain() as domain:
        out = subprocess.run([sys.executable, "-m", "base_placement.benchmark.cloud_delivery", "--seconds", "1",
                              "--points", "500", "--domain", str(domain), "--json"],
                             capture_output=True, text=True, timeout=180, check=True)
    rows = json.loads(out.stdout)["rows"]
    assert [r["reliability"] for r in rows] == ["best_effort", "reliable"]
    for r in rows:  # 12 kB a cloud, one datagram: nothing to lose on loopback but, best effort,
        # the first while the subscriber's side of discovery completes
        assert r["points"] == 500 and 4 <= r["sent"] <= 6, r
        assert r["received"] == r["sent"] if r["reliability"] == "reliable" else r["received"] >= r["sent"] - 1, r
