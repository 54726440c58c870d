import json
from pathlib import Path

import numpy as np
import pytest

from base_placement.cli.main import main

PHOTOS = Path("/work/shared/fixtures/hands")
THUMB = PHOTOS / "thumb_up.jpg"
needs_photo = pytest.mark.skipif(not THUMB.is_file(), reason="no hand photographs in /work/shared/fixtures/hands")


def run(argv, capsys):
    code = main(argv)
    c = capsys.readouterr()
    return code, c.out, c.err


@needs_photo
def test_image_json_is_one_object_with_the_documented_fields(capsys, tmp_path):
    fig = tmp_path / "g.png"
    code, out, err = run(["gesture", "--image", str(THUMB), "--json", "--figure", str(fig),
                          "--box", "400,100,500,200"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert len(doc["hands"]) >= 1
    for h in doc["hands"]:
        assert np.array(h["landmarks"]).shape == (21, 2)
        assert h["handedness"] in ("left", "right") and h["label"] == "none"
        assert 0 <= h["confidence"] <= 1
        assert np.isclose(np.linalg.norm(h["ray"]["direction"]), 1.0)
        assert h["target"] is None  # only a pointing hand selects
    assert fig.is_file() and fig.stat().st_size > 10_000


@needs_photo
def test_image_table_for_people(capsys):
    code, out, _ = run(["gesture", "--image", str(THUMB)], capsys)
    assert code == 0 and "none" in out and "thumb_up.jpg" in out


def test_user_errors_are_one_line_exit_2(capsys, tmp_path):
    (tmp_path / "bad.png").write_text("not an image")
    cases = [
        ["gesture"],
        ["gesture", "--image", str(tmp_path / "missing.png")],
        ["gesture", "--image", str(tmp_path / "bad.png")],
        ["gesture", "--image", str(tmp_path / "bad.png"), "--box", "1,2,3"],
        ["gesture", "--video", str(tmp_path / "missing.mp4")],
        ["gesture", "--image", str(tmp_path / "bad.png"), "--model", str(tmp_path / "nope.npz")],
        ["gesture", "train", "--csv", str(tmp_path / "missing.csv"), "--labels", "a,b"],
        ["gesture", "train", "--csv", str(tmp_path / "missing.csv")],
        ["gesture", "train", "--out", str(tmp_path / "m.pkl")],
        ["gesture", "train", "--real", str(tmp_path / "missing.csv")],
        ["gesture", "train", "--labels", "a,b"],
        ["gesture", "eval"],
        ["gesture", "eval", "--csv", str(tmp_path / "missing.csv")],
        ["gesture", "eval", "--csv", str(tmp_path / "bad.png")],
        ["gesture", "loso", "--real", str(tmp_path / "missing.csv")],
        ["gesture", "loso", "--threshold", "2"],
    ]
    for argv in cases:
        code, out, err = run(argv, capsys)
        assert code == 2, (argv, err)
        assert "Traceback" not in err and err.strip().count("\n") == 0, (argv, err)


def test_train_from_keypoint_csv(capsys, tmp_path):
    from base_placement.gesture.dataset import generate
    from base_placement.gesture.features import canonical

    data = generate(80, seed=9, labels=("scan", "stop", "point"))
    q = canonical(data.landmarks).reshape(len(data.labels), 42)
    rows = [",".join([str(c)] + [f"{v:.5f}" for v in r]) for c, r in zip(data.labels, q)]
    csv = tmp_path / "keypoint.csv"
    csv.write_text("\n".join(rows) + "\n")
    out_model = tmp_path / "m.npz"
    code, out, err = run(["gesture", "train", "--csv", str(csv), "--labels", "scan,stop,point",
                          "--out", str(out_model), "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["labels"] == ["scan", "stop", "point"] and doc["held_out"] == 3 * 24  # last 30 % of each class
    assert np.array(doc["confusion"]["counts"]).shape == (3, 4)
    from base_placement.gesture.mlp import GestureClassifier

    assert GestureClassifier.load(out_model).labels == ("scan", "stop", "point")
    # a bad row names the file and the line
    csv.write_text(rows[0] + "\n" + "9" + ",0.1" * 42 + "\n")
    code, _, err = run(["gesture", "train", "--csv", str(csv), "--labels", "scan,stop,point"], capsys)
    assert code == 2 and "keypoint.csv:2" in err


@needs_photo
def test_video_runs_the_selection_loop(capsys, tmp_path):
    cv2 = pytest.importorskip("cv2")
    from PIL import Image

    frame = np.asarray(Image.open(THUMB).convert("RGB"))[:, :, ::-1]
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (frame.shape[1], frame.shape[0]))
    for _ in range(8):
        writer.write(np.ascontiguousarray(frame))
    writer.release()
    code, out, err = run(["gesture", "--video", str(path), "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["status"] == "ended" and doc["events"][0]["state"] == "wait_scan"


def _labelled_csv(path, data, names, sources=None):
    from base_placement.gesture.features import canonical

    q = canonical(data.landmarks).reshape(len(data.labels), 42)
    head = "source,label," + ",".join(f"x{i},y{i}" for i in range(21))
    src = sources if sources is not None else ["me"] * len(q)
    rows = [",".join([s, names[c]] + [f"{v:.5f}" for v in r]) for s, c, r in zip(src, data.labels, q)]
    path.write_text(head + "\n" + "\n".join(rows) + "\n")
    return path


def test_eval_a_labelled_csv_with_the_shipped_model(capsys, tmp_path):
    from base_placement.gesture.dataset import generate

    data = generate(40, seed=21)
    csv = _labelled_csv(tmp_path / "rec.csv", data, data.names)
    code, out, err = run(["gesture", "eval", "--csv", str(csv), "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["rows"] == 160 and np.array(doc["confusion"]["counts"]).sum() == 160
    assert doc["accuracy"] > 0.85 and set(doc["per_class"]) == {"scan", "point", "stop", "none"}
    code, out, _ = run(["gesture", "eval", "--csv", str(csv)], capsys)
    assert code == 0 and "recall" in out and "accuracy" in out
    # a label the model does not know is a one-line error
    bad = _labelled_csv(tmp_path / "bad.csv", data, ("wave", "point", "stop", "none"))
    code, _, err = run(["gesture", "eval", "--csv", str(bad)], capsys)
    assert code == 2 and "wave" in err


def test_train_on_a_labelled_csv_then_eval_it(capsys, tmp_path):
    from base_placement.gesture.dataset import generate

    data = generate(60, seed=22, labels=("scan", "stop", "point"))
    csv = _labelled_csv(tmp_path / "mine.csv", data, data.names)
    model = tmp_path / "mine.npz"
    code, out, err = run(["gesture", "train", "--csv", str(csv), "--out", str(model), "--json"], capsys)
    assert code == 0, err
    assert sorted(json.loads(out)["labels"]) == ["point", "scan", "stop"]  # in first-seen order
    code, out, err = run(["gesture", "eval", "--csv", str(csv), "--model", str(model), "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["accuracy"] > 0.8
