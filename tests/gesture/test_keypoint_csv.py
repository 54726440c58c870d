import numpy as np
import pytest

from base_placement.core.errors import FileFormatError
from base_placement.gesture.keypoint_csv import load_keypoint_csv


def _row(cid, rng):
    p = rng.normal(0, 1, (21, 2))
    p -= p[0]
    p /= np.abs(p).max()
    return ",".join([str(cid)] + [f"{x:.6f}" for x in p.ravel()])


def test_reads_rows(tmp_path):
    rng = np.random.default_rng(0)
    f = tmp_path / "keypoint.csv"
    f.write_text("\n".join(_row(i % 3, rng) for i in range(9)) + "\n\n")
    pts, ids = load_keypoint_csv(f, 3)
    assert pts.shape == (9, 21, 2) and list(ids) == [0, 1, 2] * 3


@pytest.mark.parametrize("bad, message", [
    ("1,2,3", ":2: expected 43 values"),
    ("x" + ",0" * 42, ":2: not a class id"),
    ("7" + ",0.5" * 42, ":2: class id 7"),
    ("0" + ",5" * 42, ":2: coordinates must be"),
    ("0" + ",nan" * 42, ":2: coordinates must be"),
])
def test_bad_rows_name_file_and_line(tmp_path, bad, message):
    f = tmp_path / "k.csv"
    f.write_text(_row(0, np.random.default_rng(1)) + "\n" + bad + "\n")
    with pytest.raises(FileFormatError, match=message) as exc:
        load_keypoint_csv(f, 3)
    assert "k.csv" in str(exc.value)


def test_missing_and_empty(tmp_path):
    with pytest.raises(FileFormatError, match="not found"):
        load_keypoint_csv(tmp_path / "none.csv", 3)
    (tmp_path / "e.csv").write_text("\n")
    with pytest.raises(FileFormatError, match="no data rows"):
        load_keypoint_csv(tmp_path / "e.csv", 3)
