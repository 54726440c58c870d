"""The simulated demo end to end, through the CLI's JSON, for a near cell with both approaches."""

import json

import pytest

from base_placement.cli.main import main


def run_demo(capsys, tmp_path, *args):
    code = main(["demo", "--json", "--out", str(tmp_path), *args])
    return code, json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("approach", ["proposed", "baseline"])
def test_demo_near_cell_succeeds_with_both_approaches(capsys, tmp_path, approach):
    code, doc = run_demo(capsys, tmp_path, "--cell", "1", "0", "--approach", approach, "--seed", "0")
    assert code == 0 and doc["success"] is True and doc["failure_reason"] is None
    assert doc["approach"] == approach and doc["cell"] == [1, 0]
    assert doc["object"]["source"] == "perception" and doc["perception"]["mode"] == "detect"
    assert doc["object"]["position_error_m"] < 0.02
    assert doc["attempts"] and doc["attempts"][-1]["navigated"] is True
    assert doc["pickup"]["lift_height_m"] >= 0.05
    assert set(doc["timings_s"]) >= {"scene", "map", "capture", "perception", "plan", "execute", "figures"}
    assert sorted(p.split("/")[-1] for p in doc["figures"]) == [
        "depth_row.png", "detections.png", "end_state.png", "gesture.png", "head_depth.png", "head_rgb.png",
        "plan.png"]
    sel = doc["selection"]  # the target was selected by the virtual operator's gesture
    assert sel["by"] == "gesture" and sel["intended"] is True and sel["failure"] is None
    assert [e["state"] for e in sel["events"]] == ["wait_scan", "wait_point", "selected"]
    assert doc["cloud"]["depth_noise"] == "structured-light"  # a realistic sensor by default
    if approach == "baseline":
        goal = doc["attempts"][0]["goal"]
        assert len(doc["attempts"]) == 1 and goal["y"] < -0.9  # the fixed goal by the short edge
    else:
        assert doc["candidates"] >= 1


def test_far_cell_baseline_fails_and_exits_1(capsys, tmp_path):
    code, doc = run_demo(capsys, tmp_path, "--cell", "1", "3", "--approach", "baseline")
    assert code == 1 and doc["success"] is False
    assert doc["failure_reason"] in {"unreachable", "collision", "dropped", "timeout"}


def test_demo_is_reproducible(capsys, tmp_path):
    _, a = run_demo(capsys, tmp_path, "--cell", "2", "1", "--seed", "4")
    _, b = run_demo(capsys, tmp_path, "--cell", "2", "1", "--seed", "4")
    assert a["attempts"] == b["attempts"] and a["pickup"] == b["pickup"]


@pytest.mark.parametrize("args, message", [
    (["--cell", "3", "0"], "cx"),
    (["--approach", "teleport"], "approach"),
    (["--depth-noise", "perfect"], "--depth-noise"),
    (["--perception", "oracle"], "--perception"),
])
def test_demo_bad_input_exits_2(capsys, args, message):
    code = main(["demo", *args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err


def test_unknown_depth_model_is_refused_before_anything_is_written(capsys, tmp_path):
    for argv in (["demo"], ["sim", "export"], ["sim", "experiment", "--trials", "1"]):
        out = tmp_path / argv[-1]
        code = main([*argv, "--depth-noise", "lidar", "--out", str(out)])
        err = capsys.readouterr().err
        assert code == 2 and "--depth-noise" in err and not out.exists()


def test_ground_truth_perception_is_still_available(capsys, tmp_path):
    code, doc = run_demo(capsys, tmp_path, "--cell", "1", "0", "--perception", "truth")
    assert code == 0 and doc["object"]["source"] == "simulator" and doc["perception"]["mode"] == "truth"
    assert doc["object"]["size"] == [0.05, 0.10] and doc["object"]["position_error_m"] == 0.0
    assert "detections.png" not in " ".join(doc["figures"])


def test_perfect_depth_is_still_available(capsys, tmp_path):
    code, doc = run_demo(capsys, tmp_path, "--cell", "1", "0", "--depth-noise", "none")
    assert code == 0 and doc["cloud"]["depth_noise"] == "none"
    assert "depth_row.png" not in " ".join(doc["figures"])


def test_unwritable_out_fails_before_any_work(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for argv in (["demo", "--out", str(blocker / "d")], ["sim", "export", "--out", str(blocker / "e")]):
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 2 and "--out" in err and "is not a directory" in err


def test_figure_failure_keeps_the_report(capsys, tmp_path, monkeypatch):
    import base_placement.viz.planning_figure as figure

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(figure, "plot_plan", broken)
    code = main(["demo", "--json", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert code == 2 and doc["success"] is True and doc["figures"] == []
    assert "No space left" in doc["figure_error"] and "could not write figures" in captured.err


def test_scene_options_reach_the_simulation(capsys, tmp_path):
    code, doc = run_demo(capsys, tmp_path, "--cell", "2", "0", "--object", "cylinder",
                         "--chairs", "2", "--clutter", "4", "--seed", "5")
    assert doc["object"]["kind"] == "cylinder" and doc["scene"] == {"chairs": 2, "clutter": 4}
    assert doc["object"]["size"][0] == pytest.approx(0.06, abs=0.03)  # a cylinder's diameter
    assert code in (0, 1) and (doc["success"] or doc["failure_reason"])


def test_gesture_selects_the_intended_object_among_three(capsys, tmp_path):
    """Two clutter items beside the target: the operator's pointing must pick the target."""
    code, doc = run_demo(capsys, tmp_path, "--cell", "1", "1", "--clutter", "2", "--seed", "3")
    sel = doc["selection"]
    assert doc["perception"]["detected_objects"] >= 3
    assert sel["by"] == "gesture" and sel["intended"] is True, sel
    assert doc["object"]["position_error_m"] < 0.03  # the selected detection is the target
    assert code in (0, 1) and doc["failure_reason"] != "wrong_object"


def test_cell_selection_is_still_available(capsys, tmp_path):
    code, doc = run_demo(capsys, tmp_path, "--cell", "1", "0", "--select", "cell")
    assert code == 0 and doc["selection"]["by"] == "cell"
    assert "gesture.png" not in [p.split("/")[-1] for p in doc["figures"]]


def test_a_gesture_that_picks_another_object_fails_as_wrong_object(monkeypatch, capsys, tmp_path):
    from base_placement.sim import operator

    real = operator.is_intended
    monkeypatch.setattr(operator, "is_intended", lambda *a, **k: not real(*a, **k))
    code, doc = run_demo(capsys, tmp_path, "--cell", "1", "0", "--clutter", "2")
    assert code == 1 and doc["failure_reason"] == "wrong_object"
    assert doc["attempts"] == []  # the robot did not move for a wrong selection
