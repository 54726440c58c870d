"""Shared ROS test inputs: one `sim export` scene (map, cloud in map, head camera pose, truth)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from base_placement.cli.main import main
from base_placement.core.grid import OccupancyGrid
from base_placement.io.cloudfile import load_cloud
from base_placement.io.mapfile import load_map


@dataclass(frozen=True)
class Exported:
    """A `sim export` directory and what the planner reads from it."""

    path: Path
    grid: OccupancyGrid
    cloud: np.ndarray            # map frame
    T_map_camera: np.ndarray     # optical frame
    object_position: tuple[float, float, float]
    object_size: tuple[float, float]

    def plan_args(self) -> list[str]:
        x, y, z = self.object_position
        w, h = self.object_size
        return ["--object", str(x), str(y), str(z), "--object-size", str(w), str(h)]


@pytest.fixture(scope="session")
def exported(tmp_path_factory) -> Exported:
    out = tmp_path_factory.mktemp("ros_export")
    assert main(["sim", "export", "--out", str(out), "--cell", "1", "0", "--seed", "0"]) == 0
    cam = json.loads((out / "camera.json").read_text())
    truth = json.loads((out / "truth.json").read_text())["object"]
    return Exported(out, load_map(out / "map.yaml"), load_cloud(out / "cloud.ply"),
                    np.array(cam["T_map_camera"]), tuple(truth["position"]),
                    (truth["size"]["width"], truth["size"]["height"]))
