"""camera.json and depth/RGB files for perception."""

import json

import numpy as np
import pytest

from base_placement.core.camera import CameraIntrinsics, PinholeCamera, look_at
from base_placement.core.errors import FileFormatError
from base_placement.io.camerafile import (
    CAMERA_KEYS,
    check_frame,
    load_camera,
    load_depth,
    load_rgb,
    save_camera,
)
from base_placement.io.images import save_depth_mm, save_rgb


@pytest.fixture()
def camera():
    return PinholeCamera(CameraIntrinsics(64, 48, 50.0, 51.0, 31.5, 23.5),
                         look_at(np.array([0.0, -2.0, 1.1]), np.array([0.0, 0.0, 0.74])))


def test_round_trip(tmp_path, camera):
    back = load_camera(save_camera(camera, tmp_path / "camera.json"))
    assert back.intrinsics == camera.intrinsics
    assert np.allclose(back.T_map_camera, camera.T_map_camera)


def test_reads_what_sim_export_writes(tmp_path, camera):
    doc = {**camera.intrinsics.as_dict(), "frame": "optical (x right, y down, z forward)",
           "T_map_camera": camera.T_map_camera.tolist()}
    (tmp_path / "camera.json").write_text(json.dumps(doc))
    assert load_camera(tmp_path / "camera.json").intrinsics.fx == 50.0


@pytest.mark.parametrize("key", CAMERA_KEYS)
def test_missing_key_names_key_and_file(tmp_path, camera, key):
    doc = json.loads(save_camera(camera, tmp_path / "c.json").read_text())
    del doc[key]
    (tmp_path / "c.json").write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=rf"c\.json.*{key}"):
        load_camera(tmp_path / "c.json")


@pytest.mark.parametrize("key,value", [("fx", "a"), ("width", 0), ("fy", -1.0), ("T_map_camera", [[1, 0], [0, 1]]),
                                       ("T_map_camera", [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])])
def test_bad_values_name_the_key(tmp_path, camera, key, value):
    doc = json.loads(save_camera(camera, tmp_path / "c.json").read_text())
    doc[key] = value
    (tmp_path / "c.json").write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=key):
        load_camera(tmp_path / "c.json")


def test_not_json_and_missing_file(tmp_path):
    (tmp_path / "c.json").write_text("{nope")
    with pytest.raises(FileFormatError, match="not valid JSON"):
        load_camera(tmp_path / "c.json")
    with pytest.raises(FileFormatError, match="not found"):
        load_camera(tmp_path / "missing.json")


def test_depth_png_and_npy(tmp_path):
    depth = np.array([[0.0, 1.234], [np.nan, 2.5]], dtype=np.float32)
    png = load_depth(save_depth_mm(depth, tmp_path / "d.png"))
    assert png.dtype == np.float32 and png[0, 1] == pytest.approx(1.234) and png[1, 0] == 0.0
    np.save(tmp_path / "d.npy", depth)
    npy = load_depth(tmp_path / "d.npy")
    assert np.isnan(npy[1, 0]) and npy[1, 1] == 2.5
    np.save(tmp_path / "bad.npy", np.zeros((2, 2, 2)))
    with pytest.raises(FileFormatError, match="2D float"):
        load_depth(tmp_path / "bad.npy")
    with pytest.raises(FileFormatError, match=r"\.png.*\.npy"):
        load_depth(tmp_path / "d.tiff")


def test_rgb_and_size_check(tmp_path, camera):
    rgb = load_rgb(save_rgb(np.zeros((48, 64, 3), np.uint8), tmp_path / "rgb.png"))
    check_frame(rgb, np.zeros((48, 64)), camera)
    with pytest.raises(FileFormatError, match="64 x 48"):
        check_frame(None, np.zeros((48, 63)), camera)
    (tmp_path / "x.png").write_text("not an image")
    with pytest.raises(FileFormatError, match="cannot be read as an image"):
        load_rgb(tmp_path / "x.png")
