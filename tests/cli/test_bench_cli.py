import json

from base_placement.benchmark.run import run_benchmark
from base_placement.cli.main import main


def test_benchmark_asserts_equal_results_and_reports_ratios():
    r = run_benchmark(repeats=2, reference_repeats=1)
    assert r.equal and r.points == 640 * 480
    assert r.speedup_vs_reference == r.reference_s / r.planner_s
    assert r.ratio_vs_one_pass == r.planner_s / r.one_pass_s


def test_bench_json(capsys):
    assert main(["bench", "--repeats", "1", "--reference-repeats", "1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["equal"] is True and doc["points"] == 307200
    assert set(doc["goals"]) == {"speedup_vs_reference_min", "ratio_vs_one_pass_max", "reach_ratio_max", "met"}
    # the reach strategy is timed on the same frame and reported as a ratio to the paper's
    assert doc["reach_ratio"] == doc["reach_s"] / doc["planner_s"] and doc["reach_tries"] > doc["tries"]


def test_bench_paper_strategy_only(capsys):
    assert main(["bench", "--repeats", "1", "--reference-repeats", "1", "--strategy", "paper", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["reach_s"] is None and doc["reach_ratio"] is None
    assert main(["bench", "--strategy", "fast"]) == 2
