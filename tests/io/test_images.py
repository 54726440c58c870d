import numpy as np
import pytest
from PIL import Image

from base_placement.core.errors import FileFormatError
from base_placement.io.images import (
    load_depth_mm,
    save_depth_mm,
    save_depth_preview,
    save_rgb,
)


def test_depth_mm_round_trip(tmp_path):
    depth = np.array([[0.0, 1.2344, np.nan], [2.5, 65.0, 0.0004]], np.float32)
    save_depth_mm(depth, tmp_path / "d.png")
    with Image.open(tmp_path / "d.png") as img:
        raw = np.asarray(img)
    assert raw.dtype == np.uint16
    assert raw.tolist() == [[0, 1234, 0], [2500, 65000, 0]]
    back = load_depth_mm(tmp_path / "d.png")
    assert back.dtype == np.float32 and back[0, 1] == pytest.approx(1.234)


def test_depth_out_of_range_and_bad_files(tmp_path):
    with pytest.raises(FileFormatError, match="65.535"):
        save_depth_mm(np.array([[70.0]]), tmp_path / "d.png")
    save_rgb(np.zeros((4, 5, 3), np.uint8), tmp_path / "rgb.png")
    with pytest.raises(FileFormatError, match="16-bit"):
        load_depth_mm(tmp_path / "rgb.png")
    with pytest.raises(FileFormatError, match="not found"):
        load_depth_mm(tmp_path / "none.png")


def test_preview_marks_invalid_black(tmp_path):
    depth = np.linspace(0.5, 3.0, 20).reshape(4, 5)
    depth[0, 0] = 0.0
    path = save_depth_preview(depth, tmp_path / "p.png")
    with Image.open(path) as img:
        rgb = np.asarray(img)
    assert rgb.shape == (4, 5, 3) and rgb[0, 0].tolist() == [0, 0, 0] and rgb[2, 2].any()
