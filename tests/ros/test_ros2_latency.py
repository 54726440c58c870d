"""The ROS 2 latency benchmark: its figures and targets, its argument checks, and one small run
end to end over a real DDS graph (figures printed, never asserted)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from base_placement.benchmark import ros2_latency as bench


def test_rows_hold_median_p95_ratio_the_planners_share_and_the_targets():
    row = bench.percentile_row(17_000, "still", [0.010] * 19 + [0.030], [0.008] * 20)
    assert row["median_ms"] == 10.0 and row["p95_ms"] == pytest.approx(11.0)
    assert row["p95_over_median"] == pytest.approx(1.1) and row["target_median_ms"] == 25.0
    assert row["plan_placements_median_ms"] == 8.0 and row["node_overhead_ms"] == 2.0 and row["met"]
    slow = bench.percentile_row(300_000, "streaming", [0.070] * 20, [0.040] * 20)
    assert slow["target_median_ms"] == 60.0 and not slow["met"]
    spread = bench.percentile_row(300_000, "still", [0.020] * 17 + [0.060] * 3, [0.01] * 20)
    assert spread["p95_over_median"] == pytest.approx(3.0) and not spread["met"]  # median 20 ms: the ratio fails
    assert bench.target_median_ms(307_200) == 60.0 and bench.target_median_ms(500_000) is None
    cpu = bench.percentile_row(17_000, "still", [0.010] * 20, [0.008] * 20, node_cpu_s=0.4, plan_cpu_s=0.3)
    assert cpu["node_cpu_ms"] == 20.0 and cpu["plan_placements_cpu_ms"] == 15.0
    assert bench.process_cpu_s(os.getpid()) > 0
    text = bench.format_rows([row, slow])
    assert "met" in text.splitlines()[1] and "NOT met" in text.splitlines()[2]


def test_the_nodes_p_values_are_read_as_ros_2_reads_them():
    assert bench.node_values(["-p", "strategy:=paper", "--params-file", "x.yaml", "-p", "d_max:=0.8",
                              "--param", "unknown_is_free:=true", "-r", "__ns:=/robot"]) == {
        "strategy": "paper", "d_max": 0.8, "unknown_is_free": True}


@pytest.mark.parametrize("args, needle", [
    (["--points", "0"], "--points must be 1..307200"),
    (["--requests", "0"], "--requests must be >= 1"),
    (["--request", "5"], "unknown argument(s) --request 5 (the node's ROS arguments go after --)"),
])
def test_bad_arguments_exit_2_with_one_line(args, needle, capsys):
    assert bench.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_a_small_run_end_to_end():
    from base_placement.ros.ros2.overlay import Ros2Unavailable, check_installed

    try:
        check_installed()
    except Ros2Unavailable as exc:
        if os.environ.get("CI"):
            pytest.fail(str(exc), pytrace=False)
        pytest.skip(str(exc))
    out = subprocess.run([sys.executable, "-m", "base_placement.benchmark.ros2_latency", "--points", "3000",
                          "--requests", "3", "--warmup", "0", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout)
    rows = result["rows"]
    assert [(r["points"], r["case"]) for r in rows] == [(3000, "still"), (3000, "streaming")]
    for r in rows:
        assert r["requests"] == 3 and 0 < r["median_ms"] <= r["p95_ms"]
        assert r["plan_placements_median_ms"] > 0 and isinstance(r["met"], bool)
        assert r["node_cpu_ms"] >= 0 and r["plan_placements_cpu_ms"] > 0
    assert result["met"] == all(r["met"] for r in rows)
