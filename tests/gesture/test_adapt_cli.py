import json

from base_placement.cli.main import main


def run(argv, capsys):
    code = main(argv)
    c = capsys.readouterr()
    return code, c.out, c.err


def _labelled_csv(path, landmarks, names):
    from base_placement.gesture.features import canonical

    q = canonical(landmarks).reshape(len(names), 42)
    head = "source,label," + ",".join(f"x{i},y{i}" for i in range(21))
    path.write_text(head + "\n" + "\n".join(",".join(["me", n] + [f"{v:.5f}" for v in r])
                                            for n, r in zip(names, q)) + "\n")
    return path


def test_adapt_writes_a_model_that_eval_takes(capsys, tmp_path):
    from base_placement.gesture.dataset import generate
    from base_placement.gesture.mlp import GestureClassifier

    data = generate(25, seed=51)
    csv = _labelled_csv(tmp_path / "mine.csv", data.landmarks, [data.names[c] for c in data.labels])
    model = tmp_path / "mine.npz"
    code, out, err = run(["gesture", "adapt", "--csv", str(csv), "--out", str(model), "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["rows"] == 100 and doc["model"] == "shipped" and doc["out"] == str(model)
    mine = doc["judged"]["yours (last 30 % of each class)"]
    assert mine["before"]["rows"] == mine["after"]["rows"] == 4 * round(0.3 * 25)
    assert mine["after"]["accuracy"] > 0.8
    refined = GestureClassifier.load(model)
    assert refined.labels == GestureClassifier.default().labels
    code, out, err = run(["gesture", "eval", "--csv", str(csv), "--model", str(model), "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["rows"] == 100


def test_adapt_user_errors_are_one_line_exit_2(capsys, tmp_path):
    csv = tmp_path / "k.csv"
    csv.write_text("0" + ",0.1" * 42 + "\n")
    cases = [
        ["gesture", "adapt"],
        ["gesture", "adapt", "--csv", str(tmp_path / "missing.csv")],
        ["gesture", "adapt", "--csv", str(csv)],  # class ids without --labels
        ["gesture", "adapt", "--csv", str(csv), "--labels", "wave,scan"],
        ["gesture", "adapt", "--csv", str(csv), "--labels", "scan", "--out", str(tmp_path / "m.pkl")],
        ["gesture", "adapt", "--csv", str(csv), "--labels", "scan", "--segments", "0:scan"],
        ["gesture", "adapt", "--video", str(tmp_path / "v.mp4")],
        ["gesture", "adapt", "--video", str(tmp_path / "v.mp4"), "--segments", "0:wave"],
        ["gesture", "adapt", "--video", str(tmp_path / "v.mp4"), "--segments", "0:scan"],
        ["gesture", "adapt", "--csv", str(csv), "--labels", "scan", "--model", str(tmp_path / "no.npz")],
        ["demo", "--gesture-model", str(tmp_path / "no.npz"), "--out", str(tmp_path / "demo")],
    ]
    for argv in cases:
        code, out, err = run(argv, capsys)
        assert code == 2, (argv, err)
        assert "Traceback" not in err and err.strip().count("\n") == 0, (argv, err)
