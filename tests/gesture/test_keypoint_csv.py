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


def _labelled(tmp_path, rows, header=None):
    head = header or "source,label," + ",".join(f"x{i},y{i}" for i in range(21))
    f = tmp_path / "rec.csv"
    f.write_text(head + "\n" + "\n".join(rows) + "\n")
    return f


def test_labelled_csv_keeps_order_labels_and_sources(tmp_path):
    from base_placement.gesture.keypoint_csv import is_labelled_csv, load_labelled_csv

    rng = np.random.default_rng(2)
    rows = [f"a/b@1,{lab}," + _row(0, rng).split(",", 1)[1] for lab in ("scan", "point", "none")]
    f = _labelled(tmp_path, rows)
    assert is_labelled_csv(f)
    rec = load_labelled_csv(f)
    assert len(rec) == 3 and list(rec.labels) == ["scan", "point", "none"] and set(rec.sources) == {"a/b@1"}
    assert rec.landmarks.shape == (3, 21, 2)
    assert len(rec.subset(rec.labels != "none")) == 2


def test_labelled_csv_errors_name_the_problem(tmp_path):
    from base_placement.gesture.keypoint_csv import load_labelled_csv

    rng = np.random.default_rng(3)
    good = "s,scan," + _row(0, rng).split(",", 1)[1]
    with pytest.raises(FileFormatError, match="lacks column"):
        load_labelled_csv(_labelled(tmp_path, [good], header="source,label,x0"))
    with pytest.raises(FileFormatError, match=r"rec.csv:3: expected 44 values"):
        load_labelled_csv(_labelled(tmp_path, [good, "s,scan,1,2"]))
    with pytest.raises(FileFormatError, match=r"rec.csv:2: empty label"):
        load_labelled_csv(_labelled(tmp_path, ["s,," + _row(0, rng).split(",", 1)[1]]))
    with pytest.raises(FileFormatError, match=r"rec.csv:2: the 42 coordinates"):
        load_labelled_csv(_labelled(tmp_path, ["s,scan" + ",x" * 42]))
    with pytest.raises(FileFormatError, match="no data rows"):
        load_labelled_csv(_labelled(tmp_path, []))
