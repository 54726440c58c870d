"""``eval perception --frames``: scoring detections against a truth.json, on a frame rendered here
and on the real frames in ``../shared/data/rgbd`` (skipped when they are absent)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from base_placement.cli.main import main
from base_placement.core.errors import FileFormatError, InvalidInputError
from base_placement.io.camerafile import save_camera
from base_placement.io.images import save_depth_mm, save_rgb
from base_placement.perception.frame_eval import find_frames, load_truth, run_frames_eval
from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74
REAL = Path(__file__).resolve().parents[3] / "shared" / "data" / "rgbd"
if not REAL.is_dir():
    REAL = Path("/work/shared/data/rgbd")

BOX = OBox((0.1, -0.2, TOP + 0.05), (0.05, 0.05, 0.10))
CAN = Cyl((-0.15, 0.1), 0.03, TOP, TOP + 0.12)


def _square(x, y, r):
    return [[x - r, y - r], [x + r, y - r], [x + r, y + r], [x - r, y + r]]


def _trusted(name, kind, x, y, height, width):
    return {"name": name, "kind": kind, "x": x, "y": y, "height": height, "width": width,
            "tolerance_xy": 0.02, "height_range": [height - 0.015, height + 0.015],
            "width_range": [width - 0.02, width + 0.02], "hull_xy": _square(x, y, 0.03), "bbox": None}


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    d = tmp_path_factory.mktemp("frames") / "synthetic-0"
    d.mkdir()
    camera = camera_at((0.3, -2.0, 1.1), (0.0, 0.0, TOP))
    depth = sensor(render(room() + [BOX, CAN], camera), np.random.default_rng(0))
    save_depth_mm(depth, d / "depth.png")
    save_rgb(np.full((480, 640, 3), 128, np.uint8), d / "rgb.png")
    save_camera(camera, d / "camera.json")
    return d


def _write_truth(d: Path, objects, untrusted=()):
    (d / "truth.json").write_text(json.dumps({"objects": list(objects), "untrusted": list(untrusted),
                                               "clusters": []}))


def test_found_objects_meet_the_limits(frame, capsys):
    _write_truth(frame, [_trusted("box", "box", 0.1, -0.2, 0.10, 0.05), _trusted("can", "can", -0.15, 0.1, 0.12, 0.06)])
    doc = run_frames_eval([frame.parent]).as_dict()
    assert doc["found"] == doc["objects"] == 2 and doc["phantoms"] == 0 and doc["meets_limits"]
    assert set(doc["kinds"]) == {"box", "can"}
    assert main(["eval", "perception", "--frames", str(frame)]) == 0
    assert "found 2 of 2" in capsys.readouterr().out


def test_a_detection_on_nothing_known_is_a_phantom_and_a_wrong_size_a_miss(frame, capsys):
    _write_truth(frame, [_trusted("box", "box", 0.1, -0.2, 0.05, 0.05)])  # true height 10 cm
    doc = run_frames_eval([frame]).as_dict()
    assert doc["found"] == 0 and doc["phantoms"] == 1 and not doc["meets_limits"]
    assert "height" in doc["failures"][0]["why"]
    assert main(["eval", "perception", "--frames", str(frame), "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["phantoms"] == 1
    # the can, named untrusted, is not a phantom
    _write_truth(frame, [_trusted("box", "box", 0.1, -0.2, 0.10, 0.05)],
                 [{"name": "can", "hull_xy": _square(-0.15, 0.1, 0.03), "bbox": None}])
    assert run_frames_eval([frame]).as_dict()["meets_limits"]


def test_bad_frames_are_named_errors(tmp_path, frame):
    with pytest.raises(InvalidInputError, match="no such folder"):
        find_frames([tmp_path / "none"])
    with pytest.raises(InvalidInputError, match="truth.json"):
        find_frames([tmp_path])
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "truth.json").write_text("{not json")
    with pytest.raises(FileFormatError, match="not JSON"):
        load_truth(bad / "truth.json")
    (bad / "truth.json").write_text(json.dumps({"objects": [{"name": "x", "x": 0}]}))
    with pytest.raises(FileFormatError, match="'x'.*has no 'y'"):
        load_truth(bad / "truth.json")
    assert main(["eval", "perception", "--frames", str(tmp_path / "none")]) == 2


@pytest.mark.skipif(not REAL.is_dir(), reason="no real RGB-D frames in ../shared/data/rgbd")
def test_real_frames():
    """The 12 real frames (RealSense, Kinect): at least 38 of the 39 trusted objects within their
    limits, none in parts. The miss is uoc-6's far pink cup, split from the things it touches
    but measured over the ramp of depth the sensor puts behind its translucent rim; the two
    detections on nothing the truth names, in tum-fr2-1, are real things behind the monitor (its
    top edge and a yellow object), not phantoms."""
    doc = run_frames_eval([REAL]).as_dict()
    assert doc["frames"] == 12 and doc["objects"] == 39
    assert doc["found"] >= 38, doc["failures"]
    assert doc["phantoms"] <= 2, doc["per_frame"]
    assert not any(f["others"].get("split") for f in doc["per_frame"]), doc["per_frame"]
    for kind, row in doc["kinds"].items():
        assert row["height"]["median"] <= 0.01 and row["horizontal"]["median"] <= 0.01, kind
