import json

from base_placement.benchmark.run import run_benchmark
from base_placement.cli.main import main


def test_benchmark_asserts_equal_results_and_reports_ratios():
    r = run_benchmark(repeats=2, reference_repeats=1, first_call=False)
    assert r.equal and r.points == 640 * 480
    assert r.speedup_vs_reference == r.reference_s / r.planner_s
    assert r.ratio_vs_one_pass == r.planner_s / r.one_pass_s


def test_bench_json(capsys):
    assert main(["bench", "--repeats", "1", "--reference-repeats", "1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["equal"] is True and doc["points"] == 307200
    assert set(doc["goals"]) == {"speedup_vs_reference_min", "ratio_vs_one_pass_max", "reach_ratio_max",
                                 "reach_vs_one_pass_max", "first_call_extra_max_s", "reach", "met"}
    # the reach strategy is timed on the same frame and reported as a ratio to the paper's
    assert doc["reach_ratio"] == doc["reach_s"] / doc["planner_s"] and doc["reach_tries"] > doc["tries"]
    # ... and per scene size, warm and in a fresh process, as ratios to one pass over its cloud
    assert [s["name"] for s in doc["scenes"]] == ["small", "frame"]
    small, frame = doc["scenes"]
    assert small["points"] < frame["points"] == 307200
    for s in doc["scenes"]:
        assert s["reach_vs_one_pass"] == s["reach_s"] / s["one_pass_s"]
        assert s["reach_vs_paper"] == s["reach_s"] / s["paper_s"]
        for first in (s["paper_first"], s["reach_first"]):
            assert set(first) == {"import_s", "setup_s", "first_s", "warm_s"} and first["first_s"] > 0
        assert s["first_extra_s"] == s["reach_first"]["first_s"] - s["reach_first"]["warm_s"]
    assert set(doc["goals"]["reach"]) == {"reach_vs_paper", "reach_vs_one_pass", "first_call"}
    assert doc["goals"]["met"] == (doc["goals"]["met"] and all(doc["goals"]["reach"].values()))


def test_bench_table_prints_the_default_strategy_per_scene_and_its_goals(capsys):
    assert main(["bench", "--repeats", "1", "--reference-repeats", "1", "--no-first-call"]) == 0
    text = capsys.readouterr().out
    assert "per scene size" in text and "small" in text and "frame" in text
    assert "default strategy goal warm <= 1.5x the paper's" in text
    assert "first plan of a process" not in text  # not measured: not claimed


def test_bench_paper_strategy_only(capsys):
    assert main(["bench", "--repeats", "1", "--reference-repeats", "1", "--strategy", "paper", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["reach_s"] is None and doc["reach_ratio"] is None and doc["scenes"] == []
    assert main(["bench", "--strategy", "fast"]) == 2


def test_bench_profile_prints_the_plan_stages_per_scene(capsys):
    assert main(["bench", "--repeats", "1", "--reference-repeats", "1", "--no-first-call", "--profile"]) == 0
    text = capsys.readouterr().out
    assert text.count("the plan's stages") == 2 and "reach_checks" in text and "near_cloud" in text
