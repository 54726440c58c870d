"""Fuzz the CLI entry point ``main(argv)``: exit 0 with a result, or exit 2 with one error line.

Commands that would start a simulation or the benchmark are stubbed: an input that gets that far
has passed every check (the stub's refusal counts as "valid"), so the fuzz loop never runs MuJoCo.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from base_placement.cli.main import main
from base_placement.core.errors import BasePlacementError
from tests.fuzz.checks import fuzz
from tests.fuzz.strategies import (
    config_bytes,
    odd_floats,
    yaml_scalars,
    yaml_values,
    flag_number,
    image_bytes,
    map_yaml,
    npy_bytes,
    pcd_bytes,
    ply_bytes,
)

STUB = "stub reached: all checks passed"
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dining_room"


class _Stub(BasePlacementError):
    pass


def _stub(*args, **kwargs):
    raise _Stub(STUB)


@pytest.fixture()
def no_simulation(monkeypatch):
    import base_placement.benchmark.run as bench
    import base_placement.campaign.runner as campaign
    import base_placement.sim.export as export
    import base_placement.sim.workflow as workflow

    monkeypatch.setattr(workflow, "run_demo", _stub)
    monkeypatch.setattr(export, "export_scene", _stub)
    monkeypatch.setattr(campaign, "run_campaign", _stub)
    monkeypatch.setattr(bench, "run_benchmark", _stub)
    import base_placement.gesture.landmarks as landmarks
    import base_placement.perception as perception
    import base_placement.sim.perception_eval as perception_eval

    monkeypatch.setattr(perception_eval, "run_perception_eval", _stub)
    monkeypatch.setattr(perception, "detect_objects", _stub)
    monkeypatch.setattr(landmarks, "HandDetector", _stub)
    import base_placement.robots.hsr.reach_model as reach_model

    monkeypatch.setattr(reach_model, "compute_map", _stub)
    import base_placement.gesture.loso as loso
    import base_placement.gesture.train as gesture_train

    monkeypatch.setattr(gesture_train, "train_default", _stub)
    monkeypatch.setattr(gesture_train, "train_user", _stub)
    monkeypatch.setattr(loso, "leave_one_source_out", _stub)


def check_run(argv: list[str], capsys, allowed=(0, 2), expect_json: bool = False) -> tuple[int, str, str]:
    """Run ``main(argv)``; exit 0 or a single ``error:`` line with exit 2, never a traceback."""
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    assert code in allowed, (code, err)
    if code == 2:
        errors = [line for line in err.splitlines() if line.startswith("error:")]
        assert len(errors) == 1 and err.strip().splitlines()[-1] == errors[0], err
    if code == 0 and expect_json:
        json.loads(out)  # exactly one JSON document on stdout
    return code, out, err


PLAN_FLAGS = {"--object": 3, "--object-size": 2, "--robot-pose": 3, "--robot-radius": 1,
              "--footprint-padding": 1,
              "--robot-height": 1, "--d-min": 1, "--d-max": 1, "--k-obs": 1, "--angle-step": 1,
              "--floor-clearance": 1, "--surface-clearance": 1, "--distance-step": 1,
              "--tf-tolerance": 1}


def _plan_argv(scene: Path) -> list[str]:
    return ["plan", "--map", str(scene / "map.yaml"), "--cloud", str(scene / "cloud.ply"),
            "--object", "0.0", "0.0", "0.79", "--object-size", "0.05", "0.1"]


@fuzz(60)
@given(changes=st.lists(st.tuples(st.sampled_from(sorted(PLAN_FLAGS)), st.lists(flag_number, min_size=3, max_size=3)),
                        min_size=1, max_size=3),
       as_json=st.booleans())
def test_plan_flag_values(tiny_scene, capsys, changes, as_json):
    argv = _plan_argv(tiny_scene)
    for flag, values in changes:
        argv += [flag, *values[: PLAN_FLAGS[flag]]]
    check_run(argv + (["--json"] if as_json else []), capsys, expect_json=as_json)


@fuzz(40)
@given(image=image_bytes(), data=st.data(),
       cloud=st.one_of(ply_bytes(), pcd_bytes(), npy_bytes()), config=st.one_of(st.none(), config_bytes()))
def test_plan_files(capsys, image, data, cloud, config):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "[data]"  # brackets in every path: plain-text printing
        root.mkdir()
        (root / "map.pgm").write_bytes(image)
        (root / "map.yaml").write_bytes(data.draw(map_yaml("map.pgm")))
        suffix = ".ply" if cloud.startswith(b"ply") else ".pcd" if b"FIELDS" in cloud[:200] else ".npy"
        (root / f"cloud{suffix}").write_bytes(cloud)
        argv = ["plan", "--map", str(root / "map.yaml"), "--cloud", str(root / f"cloud{suffix}"),
                "--object", "0.05", "0.05", "0.1", "--object-size", "0.05", "0.1", "--json"]
        if config is not None:
            (root / "p.yaml").write_bytes(config)
            argv += ["--config", str(root / "p.yaml")]
        code, _, err = check_run(argv, capsys, expect_json=True)
        if code == 2:
            assert "[data]" in err or "--" in err or "object" in err, err


SIM_COMMANDS = {
    "demo": ["--cell", "--approach", "--seed", "--localization-noise", "--jitter", "--object",
             "--chairs", "--clutter", "--depth-noise", "--base-slack", "--strategy", "--perception",
             "--open-loop", "--config", "--out", "--record", "--live"],
    "sim export": ["--cell", "--seed", "--depth-noise", "--out"],
    "sim experiment": ["--trials", "--approaches", "--cells", "--scenario", "--scenes", "--seed",
                       "--localization-noise", "--jitter", "--object", "--depth-noise", "--perception",
                       "--nav-failure-rate", "--base-slack", "--strategy", "--workers", "--engine",
                       "--open-loop", "--address", "--config", "--out", "--record-failures",
                       "--record-trials"],
    "bench": ["--repeats", "--reference-repeats", "--seed", "--strategy"],
    "eval perception": ["--clutter", "--seed", "--depth-noise", "--frames"],
    "gesture": ["--image", "--video", "--box", "--figure", "--model", "--stable", "--window", "--timeout"],
    "gesture train": ["--csv", "--labels", "--real", "--out", "--seed"],
    "gesture eval": ["--csv", "--labels", "--model"],
    "gesture loso": ["--real", "--threshold", "--seed"],
    "reach": ["--robot", "--out", "--figure"],
}
WORDS = st.one_of(flag_number, st.sampled_from(["box", "spoon", "both", "proposed", "baseline", "none",
                                                 "structured-light", "--json", "--help-me", "x",
                                                 "paper", "clutter", "random", "0,0", "1,2;9,9", "all",
                                                 "proposed,proposed-nomap", "local", "ray", "reach",
                                                 "detect", "truth", "garbage", "127.0.0.1:1",
                                                 "ray://head:10001", "host:0", "[::1]:6379", "auto"]))


@fuzz(60)
@given(command=st.sampled_from(sorted(SIM_COMMANDS)), data=st.data())
def test_simulation_commands_refuse_before_simulating(no_simulation, capsys, command, data):
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(tmp) / "new" / "out"
        argv = command.split()
        for flag in data.draw(st.lists(st.sampled_from(SIM_COMMANDS[command]), min_size=1, max_size=3)):
            if flag == "--out":
                argv += [flag, data.draw(st.sampled_from([str(out_dir), "/proc/version/x", tmp + "/[x]",
                                                          str(out_dir / "m.npz")]))]
            elif flag in ("--config", "--image", "--video", "--model", "--csv", "--frames", "--real"):
                argv += [flag, data.draw(st.sampled_from(["/etc/hostname", tmp, tmp + "/none.yaml",
                                                          str(EXAMPLE / "map.pgm"), str(EXAMPLE / "map.yaml")]))]
            elif flag == "--record-failures":
                argv += [flag, data.draw(st.sampled_from([str(out_dir / "fails"), "/proc/version/x", tmp]))]
            elif flag == "--record":
                argv += [flag, data.draw(st.sampled_from([str(out_dir / "r.mcap"), tmp + "/r.txt", tmp,
                                                          "/proc/version/r.mcap"]))]
            elif flag == "--figure":
                argv += [flag, data.draw(st.sampled_from([tmp, str(out_dir / "f.png"), tmp + "/f.txt"]))]
            else:
                argv += [flag, *data.draw(st.lists(WORDS, min_size=1, max_size=2))]
        if command == "sim export" and "--out" not in argv:
            argv += ["--out", str(out_dir)]
        code, _, err = check_run(argv, capsys)
        if code == 2 and STUB not in err:
            assert not (Path(tmp) / "new").exists(), f"{argv} created its output folder before refusing"


@fuzz(40)
@given(tokens=st.lists(st.one_of(st.sampled_from(["plan", "demo", "sim", "export", "experiment", "bench",
                                                   "--map", "--cloud", "--object", "--json", "--seed",
                                                   "--cell", "--figure", "--config", "--", "-x"]), WORDS),
                       min_size=1, max_size=6))
def test_arbitrary_argument_lists(no_simulation, capsys, tokens):
    if tokens[0] == "sim" and len(tokens) == 1:
        tokens = tokens + ["export"]  # a bare group prints its help
    check_run(tokens, capsys)


CAMERA = {"width": 64, "height": 48, "fx": 50.0, "fy": 50.0, "cx": 32.0, "cy": 24.0,
          "T_map_camera": [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 1.0], [0, 0, 0, 1]]}


@st.composite
def camera_json(draw) -> bytes:
    import json

    doc = dict(CAMERA)
    for key in draw(st.lists(st.sampled_from(sorted(CAMERA)), max_size=2, unique=True)):
        if draw(st.booleans()):
            doc.pop(key)
        else:
            doc[key] = draw(st.one_of(yaml_values, st.lists(st.lists(yaml_scalars, max_size=4), max_size=4)))
    try:
        return json.dumps(doc).encode()
    except (ValueError, TypeError, OverflowError):
        return b"{"


@st.composite
def depth_file(draw) -> tuple[str, bytes]:
    import io

    import numpy as np
    from PIL import Image

    kind = draw(st.sampled_from(["png", "npy", "random"]))
    shape = draw(st.sampled_from([(48, 64), (10, 10), (48, 64, 3)]))
    if kind == "png":
        buf = io.BytesIO()
        Image.fromarray(np.full(shape[:2], draw(st.integers(0, 65535)), np.uint16)).save(buf, format="PNG")
        return ".png", buf.getvalue()
    if kind == "npy":
        buf = io.BytesIO()
        with np.errstate(over="ignore"):
            np.save(buf, np.full(shape, draw(st.one_of(st.floats(-1, 5), odd_floats)), np.float32))
        return ".npy", buf.getvalue()
    return draw(st.sampled_from([".png", ".npy", ".exr"])), draw(st.binary(max_size=64))


@fuzz(40)
@given(camera=camera_json(), depth=depth_file(), rgb=image_bytes(),
       figure=st.sampled_from([None, "f.png", "f.txt", ".", "[x]/f.png"]))
def test_detect_inputs(no_simulation, capsys, camera, depth, rgb, figure):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "camera.json").write_bytes(camera)
        (root / f"depth{depth[0]}").write_bytes(depth[1])
        (root / "rgb.png").write_bytes(rgb)
        argv = ["detect", "--rgb", str(root / "rgb.png"), "--depth", str(root / f"depth{depth[0]}"),
                "--camera", str(root / "camera.json")]
        if figure is not None:
            argv += ["--figure", str(root / figure)]
        check_run(argv, capsys)
        assert sorted(p.name for p in root.iterdir()) == sorted(["camera.json", "rgb.png", f"depth{depth[0]}"])
