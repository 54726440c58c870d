import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from base_placement.cli.main import main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dining_room"
BASE = ["plan", "--map", str(EXAMPLE / "map.yaml"), "--cloud", str(EXAMPLE / "cloud.ply"),
        "--object", "0.2", "-0.2", "0.79", "--object-size", "0.05", "0.1"]


def run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_json_document_shape_and_ranking(capsys, tmp_path):
    code, out, err = run(BASE + ["--robot-pose", "1.5", "-2", "2", "--json", "--strategy", "paper",
                                 "--figure", str(tmp_path / "f.png")], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert set(doc) >= {"object", "params", "robot_pose", "candidates", "directions"}
    assert doc["robot_pose"] == {"x": 1.5, "y": -2.0, "yaw": 2.0}
    assert doc["object"]["width"] == 0.05
    costs = [c["cost"] for c in doc["candidates"]]
    assert costs == sorted(costs) and len(costs) >= 1
    for c in doc["candidates"]:
        assert set(c) == {"x", "y", "yaw", "distance", "direction", "cost"}
        assert c["yaw"] == pytest.approx(math.atan2(-0.2 - c["y"], 0.2 - c["x"]))
        expected = math.hypot(c["x"] - 1.5, c["y"] + 2) + math.hypot(c["x"] - 0.2, c["y"] + 0.2)
        assert c["cost"] == pytest.approx(expected)
    tries = [t for d in doc["directions"] for t in d["tries"]]
    assert all(set(t["reasons"]) <= {"map", "body", "arm"} for t in tries)
    assert all(t["accepted"] == (not t["reasons"]) for t in tries)
    assert (tmp_path / "f.png").stat().st_size > 10_000
    assert doc["figure"] == str(tmp_path / "f.png")


def test_without_robot_pose_costs_are_null(capsys):
    code, out, _ = run(BASE + ["--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["robot_pose"] is None
    assert all(c["cost"] is None for c in doc["candidates"])


def test_human_output_has_a_table(capsys):
    code, out, _ = run(BASE + ["--robot-pose", "1.5", "-2", "2"], capsys)
    assert code == 0 and "Stand-point candidates" in out and "rejections by check" in out


def test_config_file_and_flags(capsys, tmp_path):
    (tmp_path / "p.yaml").write_text("k_obs: 100000\nd_min: 0.45\n")
    code, out, _ = run(BASE + ["--config", str(tmp_path / "p.yaml"), "--d-max", "0.7", "--json"], capsys)
    doc = json.loads(out)
    assert code == 0
    assert doc["params"]["k_obs"] == 100000 and doc["params"]["d_min"] == 0.45
    assert doc["params"]["d_max"] == 0.7


def test_nan_rows_are_dropped_and_reported(capsys, tmp_path):
    from base_placement.io.cloudfile import load_cloud

    cloud = load_cloud(EXAMPLE / "cloud.ply")
    cloud[:5] = np.nan
    np.save(tmp_path / "c.npy", cloud)
    argv = BASE.copy()
    argv[argv.index("--cloud") + 1] = str(tmp_path / "c.npy")
    code, out, err = run(argv + ["--json"], capsys)
    assert code == 0 and json.loads(out)["cloud"]["dropped_non_finite"] == 5
    assert "dropped 5 non-finite" in err


@pytest.mark.parametrize("change, message", [
    ({"--object": ["9", "9", "0.8"]}, "outside the map"),
    ({"--map": ["missing.yaml"]}, "map file not found"),
    ({"--cloud": ["cloud.xyz"]}, "unknown extension"),
    ({"--cloud": ["missing.ply"]}, "cloud file not found"),
    ({"--object-size": ["0", "0.1"]}, "--object-size width must be positive"),
])
def test_bad_input_exits_2_with_one_line(capsys, change, message):
    argv = BASE.copy()
    for flag, values in change.items():
        i = argv.index(flag)
        argv[i + 1:i + 1 + len(values)] = values
    code, out, err = run(argv, capsys)
    assert code == 2
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("extra, message", [
    (["--d-min", "0.9", "--d-max", "0.8"], "d_min"),
    (["--robot-radius", "-1"], "robot_radius must be positive"),
    (["--robot-height", "0"], "robot_height must be positive"),
    (["--footprint-padding", "-0.1"], "footprint_padding must be >= 0"),
    (["--k-obs", "-3"], "k_obs"),
])
def test_impossible_parameters_exit_2(capsys, extra, message):
    code, _, err = run(BASE + extra, capsys)
    assert code == 2 and message in err


def test_malformed_inputs(capsys, tmp_path):
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\n")
    argv = BASE.copy()
    argv[argv.index("--map") + 1] = str(tmp_path / "m.yaml")
    code, _, err = run(argv, capsys)
    assert code == 2 and "missing key" in err
    np.save(tmp_path / "c.npy", np.zeros((10, 4)))
    argv = BASE.copy()
    argv[argv.index("--cloud") + 1] = str(tmp_path / "c.npy")
    code, _, err = run(argv, capsys)
    assert code == 2 and "N x 3" in err


def test_unwritable_figure_is_refused_before_planning(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, out, err = run(BASE + ["--json", "--figure", str(blocker / "f.png")], capsys)
    assert code == 2 and "--figure" in err and out == ""


def test_figure_failure_keeps_the_results(capsys, tmp_path, monkeypatch):
    import base_placement.viz.planning_figure as figure

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(figure, "plot_plan", disk_full)
    code, out, err = run(BASE + ["--json", "--figure", str(tmp_path / "f.png")], capsys)
    assert code == 2 and "could not write figure" in err
    assert json.loads(out)["candidates"]  # the plan was still printed


def test_console_script_exit_code_and_no_traceback():
    exe = Path(sys.executable).with_name("base-placement")
    proc = subprocess.run([str(exe), *BASE[:-7], "--object", "50", "0", "0.8", "--object-size", "0.05", "0.1"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "outside the map" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = subprocess.run([str(exe), "plan"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Missing option" in proc.stderr


def test_reach_strategy_json_has_margins_grasps_and_reach_reasons(capsys, tmp_path):
    code, out, err = run(BASE + ["--strategy", "reach", "--robot-pose", "1.5", "-2", "2", "--json",
                                 "--figure", str(tmp_path / "reach.png")], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["params"]["strategy"] == "reach"
    assert doc["candidates"], "the example scene has reachable stand points"
    for c in doc["candidates"]:
        assert c["margin"] > 0 and c["grasp"] in ("top", "side") and c["cost"] is not None
    tries = [t for d in doc["directions"] for t in d["tries"]]
    assert all(set(t["reasons"]) <= {"map", "body", "reach", "arm"} for t in tries)
    assert any("reach" in t["reasons"] for t in tries)
    assert (tmp_path / "reach.png").stat().st_size > 10_000
    code, _, err = run(BASE + ["--strategy", "nearest"], capsys)
    assert code == 2 and "strategy" in err


def test_robot_profile_and_its_footprint_in_the_json(capsys):
    code, out, err = run(BASE + ["--robot-pose", "1.5", "-2", "2", "--json", "--strategy", "paper",
                                 "--robot", "stretch3"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["robot"]["name"] == "stretch3"
    assert len(doc["robot"]["footprint"]["polygon"]) == 4 and doc["robot"]["footprint"]["padding"] == 0.03
    assert doc["params"]["arm_direction"] == pytest.approx(-math.pi / 2)
    assert doc["candidates"]
    for c in doc["candidates"]:  # the arm (base yaw - 90 deg) points at the object
        arm = c["yaw"] - math.pi / 2
        assert math.remainder(arm - math.atan2(-0.2 - c["y"], 0.2 - c["x"]), 2 * math.pi) == pytest.approx(0, abs=1e-9)
    code, out, _ = run(BASE + ["--json", "--strategy", "paper"], capsys)
    assert json.loads(out)["robot"]["footprint"] == {"radius": 0.22, "padding": 0.03, "inscribed_radius": 0.25,
                                                     "circumscribed_radius": 0.25}


@pytest.mark.parametrize("text, words", [
    ("name: x\n", "missing field"),
    ("name: x\nfootprint: [[0, 0], [1, 1]]\nfootprint_padding: 0.01\ndrive: holonomic\nbody_height: 1\n"
     "arm: {direction: 0, mount: [0, 0]}\nreach_model: r.npz\nhead_camera_frame: c\nd_min: 0.5\nd_max: 0.8\n",
     "three points"),
])
def test_bad_robot_profile_is_one_line_and_exit_2(tmp_path, capsys, text, words):
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    code, out, err = run(BASE + ["--robot", str(path)], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and words in err and str(path) in err


def test_unknown_robot_name_is_exit_2(capsys):
    code, _, err = run(BASE + ["--robot", "r2d2"], capsys)
    assert code == 2 and "hsr, stretch3" in err and err.count("\n") == 1


NAV2 = """\
bt_navigator:
  ros__parameters:
    use_sim_time: false
global_costmap:
  global_costmap:
    ros__parameters:
      update_frequency: 1.0
      footprint: "{footprint}"
      footprint_padding: 0.03
local_costmap:
  local_costmap:
    ros__parameters:
      robot_radius: 0.5
"""
STRETCH_FOOTPRINT = "[[0.07, 0.171], [0.07, -0.195], [-0.276, -0.195], [-0.276, 0.171]]"


def test_nav2_params_footprint_gives_the_profiles_stand_points(tmp_path, capsys):
    params = tmp_path / "nav2_params.yaml"
    params.write_text(NAV2.format(footprint=STRETCH_FOOTPRINT))
    # the HSR profile with Stretch's footprint from Nav2 vs the Stretch profile: same footprint
    code, out, err = run(BASE + ["--json", "--robot", "stretch3", "--nav2-params", str(params)], capsys)
    assert code == 0, err
    from_nav2 = json.loads(out)
    code, out, _ = run(BASE + ["--json", "--robot", "stretch3"], capsys)
    from_profile = json.loads(out)
    assert from_nav2["robot"]["footprint_source"] == f"--nav2-params {params}"
    assert from_nav2["robot"]["footprint"] == from_profile["robot"]["footprint"]
    assert from_nav2["candidates"] == from_profile["candidates"] and from_nav2["candidates"]
    # a round base from Nav2's robot_radius replaces the polygon
    params.write_text(NAV2.replace('footprint: "{footprint}"', "robot_radius: 0.3"))
    code, out, _ = run(BASE + ["--json", "--robot", "stretch3", "--nav2-params", str(params), "--strategy", "paper"],
                       capsys)
    assert json.loads(out)["robot"]["footprint"]["radius"] == 0.3


@pytest.mark.parametrize("footprint, words", [("[[0.1, 0.2], [0.3, 0.4]]", "three points"),
                                              ("[[0.1, 0.2, 0.3], [1, 2], [3, 4]]", "footprint")])
def test_a_footprint_nav2_would_reject_is_one_line_and_exit_2(tmp_path, capsys, footprint, words):
    params = tmp_path / "nav2_params.yaml"
    params.write_text(NAV2.format(footprint=footprint))
    code, out, err = run(BASE + ["--nav2-params", str(params)], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1 and words in err and str(params) in err


def test_a_turned_map_file_plans_the_turned_stand_points(tmp_path, capsys):
    """The example scene's map, cloud and object turned by 90 degrees about the map origin: the
    stand points come out turned (the paper strategy's directions, 90 degrees apart, map onto
    each other)."""
    import yaml

    from base_placement.io.cloudfile import load_cloud, save_cloud

    meta = yaml.safe_load((EXAMPLE / "map.yaml").read_text())
    ox, oy, _ = meta["origin"]
    meta["origin"] = [-oy, ox, math.pi / 2]
    meta["image"] = str(EXAMPLE / meta["image"])
    (tmp_path / "turned.yaml").write_text(yaml.safe_dump(meta))
    cloud = load_cloud(EXAMPLE / "cloud.ply")
    save_cloud(np.column_stack([-cloud[:, 1], cloud[:, 0], cloud[:, 2]]), tmp_path / "turned.npy")
    step = ["--strategy", "paper", "--angle-step", str(math.pi / 2), "--json"]
    code, out, err = run(BASE + step, capsys)
    assert code == 0, err
    flat = json.loads(out)["candidates"]
    code, out, err = run(["plan", "--map", str(tmp_path / "turned.yaml"), "--cloud", str(tmp_path / "turned.npy"),
                          "--object", "0.2", "0.2", "0.79", "--object-size", "0.05", "0.1"] + step, capsys)
    assert code == 0, err
    turned = json.loads(out)["candidates"]
    expected = sorted((round(-c["y"], 6), round(c["x"], 6)) for c in flat)
    assert flat and sorted((round(c["x"], 6), round(c["y"], 6)) for c in turned) == expected


def test_map_kind_is_checked(capsys):
    code, _, err = run(BASE + ["--map-kind", "lidar"], capsys)
    assert code == 2 and "map_kind must be one of occupancy, costmap" in err
