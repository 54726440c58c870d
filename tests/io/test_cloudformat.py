import numpy as np
import pytest

from base_placement.core.errors import FileFormatError
from base_placement.io.cloudfile import load_cloud


def _ply(fmt: str, props: str, body: bytes, count: int, before: str = "") -> bytes:
    head = f"ply\nformat {fmt} 1.0\n{before}element vertex {count}\n{props}end_header\n"
    return head.encode() + body


XYZ = "property float x\nproperty float y\nproperty float z\n"


@pytest.mark.parametrize("order, fmt", [("<", "binary_little_endian"), (">", "binary_big_endian")])
def test_binary_ply_with_extra_properties(tmp_path, order, fmt):
    rec = np.zeros(3, dtype=[("x", order + "f4"), ("y", order + "f4"), ("z", order + "f4"), ("red", "u1")])
    rec["x"], rec["y"], rec["z"], rec["red"] = [1, 2, 3], [4, 5, 6], [7, 8, 9], 255
    (tmp_path / "c.ply").write_bytes(_ply(fmt, XYZ + "property uchar red\n", rec.tobytes(), 3))
    assert np.array_equal(load_cloud(tmp_path / "c.ply"), [[1, 4, 7], [2, 5, 8], [3, 6, 9]])


def test_ascii_ply_after_another_element(tmp_path):
    before = "element camera 1\nproperty float f\n"
    (tmp_path / "c.ply").write_bytes(_ply("ascii", XYZ, b"0.5\n1 2 3\n4 5 6\n", 2, before))
    assert np.array_equal(load_cloud(tmp_path / "c.ply"), [[1, 2, 3], [4, 5, 6]])


def test_list_properties_go_through_open3d_but_are_size_checked(tmp_path):
    before = "element face 1\nproperty list uchar int vertex_indices\n"
    body = bytes([3]) + np.arange(3, dtype="<i4").tobytes()
    (tmp_path / "ok.ply").write_bytes(_ply("binary_little_endian", XYZ, np.ones(6, "<f4").tobytes(), 2, before)
                                      .replace(b"end_header\n", b"end_header\n" + body))
    assert np.array_equal(load_cloud(tmp_path / "ok.ply"), np.ones((2, 3)))
    (tmp_path / "short.ply").write_bytes(_ply("binary_little_endian", XYZ, b"\x03", 3, before))
    with pytest.raises(FileFormatError, match="truncated"):
        load_cloud(tmp_path / "short.ply")


@pytest.mark.parametrize("data, body, message", [
    ("binary", np.ones(5, "<f4").tobytes(), "truncated"),
    ("ascii", b"1 2 3\n", "declares 2 points but holds 1"),
    ("ascii", b"1 2 x\n4 5 6\n", "cannot be read"),
    ("weird", b"", "DATA must be"),
])
def test_pcd_data_must_match_the_header(tmp_path, data, body, message):
    head = ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
            f"POINTS 2\nDATA {data}\n").encode()
    (tmp_path / "c.pcd").write_bytes(head + body)
    with pytest.raises(FileFormatError, match=message):
        load_cloud(tmp_path / "c.pcd")


def test_pcd_ascii_and_binary_read(tmp_path):
    head = "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n"
    (tmp_path / "a.pcd").write_text(head + "DATA ascii\n1 2 3 0\nnan 5 6 7\n")
    cloud = load_cloud(tmp_path / "a.pcd")
    assert cloud.shape == (2, 3) and np.isnan(cloud[1, 0]) and cloud[1, 2] == 6
    rec = np.zeros(2, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
    rec["z"] = [1.5, 2.5]
    (tmp_path / "b.pcd").write_bytes((head + "DATA binary\n").encode() + rec.tobytes())
    assert np.array_equal(load_cloud(tmp_path / "b.pcd")[:, 2], [1.5, 2.5])
