"""`sim export` writes what `plan` needs, and `plan` runs on it."""

import json

import numpy as np
import pytest

from base_placement.cli.main import main
from base_placement.io.images import load_depth_mm
from base_placement.sim.export import EXPORT_FILES


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    assert main(["sim", "export", "--out", str(out), "--cell", "2", "3", "--seed", "1"]) == 0
    return out


def test_files_and_camera(exported):
    for name in EXPORT_FILES:
        assert (exported / name).stat().st_size > 0, name
    cam = json.loads((exported / "camera.json").read_text())
    assert (cam["width"], cam["height"]) == (640, 480)
    T = np.array(cam["T_map_camera"])
    assert T.shape == (4, 4) and np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6)
    depth = load_depth_mm(exported / "depth.png")
    # the sensor model's frame: holes, a 4.5 m range, millimetre steps
    assert depth.shape == (480, 640) and 0.3 < (depth > 0).mean() < 0.6
    truth = json.loads((exported / "truth.json").read_text())
    assert truth["depth_noise"] == "structured-light"
    assert truth["cell"] == [2, 3]
    assert truth["object"]["position"][:2] == pytest.approx([0.2, -0.2], abs=0.01)


def test_depth_and_cloud_agree(exported):
    """Back-projecting depth.png with camera.json lands on the exported cloud (mm rounding)."""
    from base_placement import CameraIntrinsics, depth_to_points
    from base_placement.io.cloudfile import load_cloud

    cam = json.loads((exported / "camera.json").read_text())
    k = CameraIntrinsics(cam["width"], cam["height"], cam["fx"], cam["fy"], cam["cx"], cam["cy"])
    pts, _ = depth_to_points(load_depth_mm(exported / "depth.png"), k, np.array(cam["T_map_camera"]))
    cloud = load_cloud(exported / "cloud.ply")
    assert len(pts) == len(cloud)
    assert np.abs(pts - cloud).max() < 0.005


def test_plan_runs_on_the_export(exported, capsys):
    truth = json.loads((exported / "truth.json").read_text())
    p, s = truth["object"]["position"], truth["object"]["size"]
    code = main(["plan", "--map", str(exported / "map.yaml"), "--cloud", str(exported / "cloud.ply"),
                 "--object", *map(str, p), "--object-size", str(s["width"]), str(s["height"]), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["candidates"]
    # the table top is in the cloud: no candidate stands over it
    for c in doc["candidates"]:
        assert not (abs(c["x"]) < 0.4 + 0.2 and abs(c["y"]) < 0.9 + 0.2)
