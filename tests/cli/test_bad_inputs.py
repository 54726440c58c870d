"""Regressions for issue 6: one test per class of bad input found by hand.

Each bad input must give exit code 2 and exactly one ``error:`` line on stderr that names the
flag or the key and the file; nothing may be written before the inputs are known to be valid.
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from base_placement.cli.main import main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dining_room"
OBJECT = ["--object", "0.2", "-0.2", "0.79", "--object-size", "0.05", "0.1"]
MAP_KEYS = {"image": "map.pgm", "resolution": 0.05, "origin": [-2.5, -2.5, 0.0],
            "occupied_thresh": 0.65, "free_thresh": 0.196, "negate": 0}


def plan(*extra, map_path=EXAMPLE / "map.yaml", cloud=EXAMPLE / "cloud.ply"):
    return ["plan", "--map", str(map_path), "--cloud", str(cloud), *OBJECT, *map(str, extra)]


def refused(argv, capsys, *needles) -> str:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2, captured.err
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def write_map(root: Path, image: bytes | None = None, **changes) -> Path:
    """A map YAML (key: value lines written as given) beside a copy of the example image."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "map.pgm").write_bytes(image if image is not None else (EXAMPLE / "map.pgm").read_bytes())
    meta = {**MAP_KEYS, **changes}
    (root / "map.yaml").write_text("".join(f"{k}: {v}\n" for k, v in meta.items()))
    return root / "map.yaml"


# -- tracebacks --------------------------------------------------------------------------------
def test_the_image_given_as_the_map_yaml(capsys):
    refused(plan(map_path=EXAMPLE / "map.pgm"), capsys, "map file", "map.pgm", "not UTF-8")


@pytest.mark.parametrize("key, value", [("resolution", 10**400), ("origin", f"[{10**400}, 0, 0]")])
def test_integers_too_large_for_a_float_in_a_map(tmp_path, capsys, key, value):
    path = write_map(tmp_path, **{key: value})
    refused(plan(map_path=path), capsys, str(path), key.split("[")[0], "float")


def test_integer_too_large_in_a_config(tmp_path, capsys):
    (tmp_path / "p.yaml").write_text(f"d_min: {10**400}\n")
    refused(plan("--config", tmp_path / "p.yaml"), capsys, "d_min", str(tmp_path / "p.yaml"))


@pytest.mark.parametrize("negate", ['"abc"', "[1]", "2"])
def test_negate_that_is_not_a_boolean(tmp_path, capsys, negate):
    path = write_map(tmp_path, negate=negate)
    refused(plan(map_path=path), capsys, "negate", str(path))


@pytest.mark.parametrize("image", [b"P5\n4 4\n0\n" + bytes(16), b"P2\n2 1\n10\n5 99\n",
                                   b"P5\n30000 30000\n255\n" + bytes(64), b"P5\n4 4\n255\n" + bytes(5)])
def test_pillow_failures_on_the_map_image(tmp_path, capsys, image):
    refused(plan(map_path=write_map(tmp_path, image=image)), capsys, "map image", str(tmp_path))


@pytest.mark.parametrize("argv", [["demo", "--seed", "-1"], ["sim", "export", "--out", "x", "--seed", "-5"],
                                  ["sim", "experiment", "--seed", "-1"], ["bench", "--seed", "-1"],
                                  ["demo", "--seed", "99999999999999999999999"]])
def test_negative_or_huge_seeds(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    refused(argv, capsys, "--seed")
    assert not any(tmp_path.iterdir())


def test_brackets_in_paths_are_printed_as_given(tmp_path, capsys):
    refused(plan(map_path="/data/[/x]map.yaml"), capsys, "/data/[/x]map.yaml")
    odd = tmp_path / "[bold]room[/bold]"
    path = write_map(odd, resolution='"fine"')
    refused(plan(map_path=path), capsys, str(path), "resolution")


# -- hangs: each run bounds its own time; the assertion is on the outcome, not the speed --------
@pytest.mark.parametrize("extra", [["--d-min", "1e300", "--d-max", "2e300"], ["--d-max", "1e6"],
                                   ["--distance-step", "1e-7"], ["--angle-step", "1e-6"],
                                   ["--d-min", "999.9999999999998", "--d-max", "1000", "--distance-step", "1e-15",
                                    "--angle-step", "1"]])
def test_work_bounds_refuse_instead_of_hanging(extra):
    proc = subprocess.run([sys.executable, "-m", "base_placement.cli.main", *plan(*extra)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("error: --"), proc.stderr


# -- bad input accepted ------------------------------------------------------------------------
def _ply(header_lines: list[str], body: bytes) -> bytes:
    return ("\n".join(["ply", *header_lines, "end_header"]) + "\n").encode() + body


@pytest.mark.parametrize("content, needle", [
    (_ply(["format ascii 1.0", "element vertex 100", "property float x", "property float y",
           "property float z"], b""), "truncated"),
    (_ply(["format binary_little_endian 1.0", "element vertex 4", "property float x",
           "property float y", "property float z"], struct.pack("<6f", *range(6))), "truncated"),
    (_ply(["format ascii 1.0", "element vertex 1", "property float x", "property float y",
           "property float z"], b"foo bar baz\n"), "cannot be read"),
    (_ply(["format ascii 1.0", "element vertex 1", "property float x", "property float y"],
          b"1 2\n"), "no z property"),
])
def test_corrupt_ply_files_are_refused(tmp_path, capsys, content, needle):
    (tmp_path / "c.ply").write_bytes(content)
    refused(plan("--json", cloud=tmp_path / "c.ply"), capsys, str(tmp_path / "c.ply"), needle)


def test_open3d_stays_off_stdout(tmp_path, capfd):
    """A PLY with a list property goes through Open3D: nothing of it may reach stdout."""
    face = ["element face 1", "property list uchar int vertex_indices"]
    vertex = ["element vertex 3", "property float x", "property float y", "property float z"]
    (tmp_path / "bad.ply").write_bytes(_ply(["format binary_little_endian 1.0", *face, *vertex],
                                            b"\x03"))
    assert main(plan("--json", cloud=tmp_path / "bad.ply")) == 2
    out, err = capfd.readouterr()
    assert out == "" and err.count("error:") == 1 and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("text, verdict", [('"maybe"', None), ('"false"', False), ("yes", True), ("1.5", None)])
def test_booleans_are_real_booleans(tmp_path, capsys, text, verdict):
    (tmp_path / "p.yaml").write_text(f"unknown_is_free: {text}\n")
    argv = plan("--config", tmp_path / "p.yaml", "--json")
    if verdict is None:
        refused(argv, capsys, "unknown_is_free", str(tmp_path / "p.yaml"))
    else:
        assert main(argv) == 0
        assert json.loads(capsys.readouterr().out)["params"]["unknown_is_free"] is verdict


def test_figure_that_is_a_directory(tmp_path, capsys):
    refused(plan("--figure", tmp_path), capsys, "--figure", "directory")
    refused(plan("--figure", tmp_path / "plan.txt"), capsys, "--figure", ".png")
    assert not any(tmp_path.iterdir()) and not tmp_path.with_suffix(".png").exists()


# -- misleading messages -----------------------------------------------------------------------
def test_null_and_yaml12_floats_in_configs(tmp_path, capsys):
    (tmp_path / "p.yaml").write_text("robot_radius: null\n")
    refused(plan("--config", tmp_path / "p.yaml"), capsys, "robot_radius", "null", str(tmp_path / "p.yaml"))
    (tmp_path / "q.yaml").write_text("robot_radius: 2.2e-1\nd_min: 5e-1\n")
    assert main(plan("--config", tmp_path / "q.yaml", "--json")) == 0
    assert json.loads(capsys.readouterr().out)["params"]["d_min"] == 0.5


@pytest.mark.parametrize("flag, values", [("--robot-pose", ["nan", "0", "0"]), ("--object", ["inf", "0", "0.8"]),
                                          ("--d-min", ["1e400"])])
def test_non_finite_flags_name_the_flag(capsys, flag, values):
    argv = plan()
    if flag in argv:
        i = argv.index(flag)
        argv[i + 1:i + 1 + len(values)] = values
    else:
        argv += [flag, *values]
    refused(argv, capsys, flag, "finite")


def test_map_image_that_is_a_directory(tmp_path, capsys):
    path = write_map(tmp_path, image=b"")
    (tmp_path / "map.pgm").unlink()
    (tmp_path / "map.pgm").mkdir()
    refused(plan(map_path=path), capsys, "is a directory", str(path))


@pytest.mark.parametrize("argv, needle", [(["plan"], "Missing option '--object'"), (["plan", "--frobnicate"], "--frobnicate"),
                                          (["demo", "--cell", "x", "1"], "--cell"), (["sim", "export"], "--out"),
                                          (["demo", "--chairs", "9"], "--chairs"), (["nosuch"], "nosuch")])
def test_usage_errors_are_one_line(capsys, argv, needle):
    refused(argv, capsys, needle)


@pytest.mark.parametrize("argv", [["sim", "experiment", "--cells", "9,9"], ["demo", "--cell", "0", "7"],
                                  ["demo", "--object", "spoon"], ["demo", "--localization-noise", "-1", "0"],
                                  ["sim", "experiment", "--approaches", "neither"],
                                  ["sim", "experiment", "--engine", "ray", "--address", "garbage"],
                                  ["sim", "experiment", "--engine", "ray", "--address", "host:99999"],
                                  ["sim", "experiment", "--address", "127.0.0.1:6379"],
                                  ["demo", "--record", "run.txt"], ["demo", "--live", "70000"],
                                  ["sim", "experiment", "--record-failures", "/proc/version/x"],
                                  ["sim", "experiment", "--record-trials", "-1"],
                                  ["sim", "export", "--out", "exported", "--cell", "3", "0"]])
def test_nothing_is_created_before_inputs_are_valid(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    refused(argv, capsys, "--")
    assert not any(tmp_path.iterdir())


def test_a_yaml_alias_bomb_is_refused_without_expanding_it(tmp_path):
    """Nine levels of nine aliases: 387 million items if anything walked or printed them."""
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 9)]
    lines += [f"origin: [{', '.join(['*a8'] * 9)}]", "image: map.pgm", "resolution: 0.05",
              "occupied_thresh: 0.65", "free_thresh: 0.196"]
    (tmp_path / "map.yaml").write_text("\n".join(lines) + "\n")
    keys = ["distance_step", "surface_clearance", "floor_clearance", "angle_step", "k_obs", "d_max",
            "d_min", "robot_height", "robot_radius"]  # robot_radius, the largest, is checked first
    config = [line.replace(f"a{i}: ", f"{keys[i]}: ", 1) for i, line in enumerate(lines[:9])]
    (tmp_path / "p.yaml").write_text("\n".join(config) + "\n")
    for argv in (plan(map_path=tmp_path / "map.yaml"), plan("--config", tmp_path / "p.yaml")):
        proc = subprocess.run([sys.executable, "-m", "base_placement.cli.main", *argv],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr


def test_a_ray_address_where_no_cluster_answers(tmp_path, monkeypatch, capsys):
    """Issue 18: a dead address is one line naming it, at once, and --out is not created."""
    pytest.importorskip("ray")
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.chdir(tmp_path)
    refused(["sim", "experiment", "--engine", "ray", "--address", f"127.0.0.1:{port}", "--trials", "1",
             "--cells", "0,0"], capsys, f"--address 127.0.0.1:{port}", "no Ray cluster")
    assert not any(tmp_path.iterdir())


def test_eval_frames_that_are_not_frames(tmp_path, capsys):
    refused(["eval", "perception", "--frames", tmp_path / "none"], capsys, "--frames", "no such folder")
    refused(["eval", "perception", "--frames", tmp_path], capsys, "--frames", "truth.json")
    frame = tmp_path / "f"
    frame.mkdir()
    (frame / "truth.json").write_text(json.dumps({"objects": [{"name": "cup", "x": 1, "y": 0}]}))
    refused(["eval", "perception", "--frames", frame], capsys, "truth.json", "'cup'")
