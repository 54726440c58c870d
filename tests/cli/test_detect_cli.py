"""`base-placement detect` on files: JSON shape, human table, figure, errors with exit code 2."""

import json

import numpy as np
import pytest

from base_placement.cli.main import main
from base_placement.io.camerafile import save_camera
from base_placement.io.images import save_depth_mm, save_rgb
from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    d = tmp_path_factory.mktemp("frame")
    camera = camera_at((0.3, -2.0, 1.1), (0.0, 0.0, TOP))
    shapes = room() + [OBox((0.1, -0.2, TOP + 0.05), (0.05, 0.05, 0.10)), Cyl((-0.15, 0.1), 0.03, TOP, TOP + 0.12)]
    depth = sensor(render(shapes, camera), np.random.default_rng(0))
    save_depth_mm(depth, d / "depth.png")
    np.save(d / "depth.npy", np.where(depth > 0, depth, np.nan).astype(np.float32))
    save_rgb(np.full((480, 640, 3), 128, np.uint8), d / "rgb.png")
    save_camera(camera, d / "camera.json")
    return d


def args(d, depth="depth.png"):
    return ["detect", "--rgb", str(d / "rgb.png"), "--depth", str(d / depth), "--camera", str(d / "camera.json")]


@pytest.mark.parametrize("depth", ["depth.png", "depth.npy"])
def test_json(frame, capsys, depth):
    assert main(args(frame, depth) + ["--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= {"objects", "plane", "dropped_pixels"}
    assert len(doc["objects"]) == 2
    for o in doc["objects"]:
        assert set(o) == {"id", "position", "width", "depth", "height", "footprint", "bbox", "points"}
        assert len(o["position"]) == 3 and len(o["bbox"]) == 4 and o["points"] > 0
    assert doc["plane"]["height"] == pytest.approx(TOP, abs=0.005) and len(doc["plane"]["normal"]) == 3
    assert doc["dropped_pixels"] > 0
    box = min(doc["objects"], key=lambda o: np.hypot(o["position"][0] - 0.1, o["position"][1] + 0.2))
    assert np.hypot(box["position"][0] - 0.1, box["position"][1] + 0.2) < 0.02


def test_human_table_and_figure(frame, capsys, tmp_path):
    assert main(args(frame) + ["--figure", str(tmp_path / "det.png")]) == 0
    out = capsys.readouterr().out
    assert "supporting plane" in out and "objects on the plane" in out
    assert (tmp_path / "det.png").stat().st_size > 10_000


def test_size_mismatch_exit_2(frame, capsys, tmp_path):
    save_depth_mm(np.ones((100, 100)), tmp_path / "small.png")
    code = main(["detect", "--rgb", str(frame / "rgb.png"), "--depth", str(tmp_path / "small.png"),
                 "--camera", str(frame / "camera.json")])
    err = capsys.readouterr().err
    assert code == 2 and "100 x 100" in err and "Traceback" not in err


def test_camera_missing_key_exit_2(frame, capsys, tmp_path):
    doc = json.loads((frame / "camera.json").read_text())
    del doc["fy"]
    (tmp_path / "camera.json").write_text(json.dumps(doc))
    code = main(["detect", "--rgb", str(frame / "rgb.png"), "--depth", str(frame / "depth.png"),
                 "--camera", str(tmp_path / "camera.json"), "--json"])
    captured = capsys.readouterr()
    assert code == 2 and "fy" in captured.err and captured.out == ""


def test_all_invalid_depth_and_no_plane_exit_2(frame, capsys, tmp_path):
    save_depth_mm(np.zeros((480, 640)), tmp_path / "zero.png")
    code = main(["detect", "--rgb", str(frame / "rgb.png"), "--depth", str(tmp_path / "zero.png"),
                 "--camera", str(frame / "camera.json")])
    assert code == 2 and "no valid pixels" in capsys.readouterr().err
    save_depth_mm(np.full((480, 640), 2.0), tmp_path / "wall.png")   # a wall facing the camera
    code = main(["detect", "--rgb", str(frame / "rgb.png"), "--depth", str(tmp_path / "wall.png"),
                 "--camera", str(frame / "camera.json")])
    assert code == 2 and "no supporting plane" in capsys.readouterr().err
