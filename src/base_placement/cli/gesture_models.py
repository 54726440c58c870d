"""``base-placement gesture train | eval | loso``: training the gesture classifier and measuring it.

    base-placement gesture train [--real DEV.csv] [--out MODEL.npz] [--seed S] [--json]
    base-placement gesture train --csv F [--labels a,b,c] [--out MODEL.npz] [--seed S] [--json]
    base-placement gesture eval --csv F [--labels a,b,c] [--model M] [--json]
    base-placement gesture loso [--real DEV.csv] [--threshold T] [--seed S] [--json]
    base-placement gesture adapt --csv F [--labels a,b,c] [--model M] [--out MODEL.npz] [--seed S] [--json]
    base-placement gesture adapt --video F --segments 0:scan,4.5:point,9:none [--mirrored] [--out ...]

A CSV is either the labelled layout (a header with ``label``, ``x0..y20`` and optionally
``source``) or the class-id layout (no header, class id first), which needs ``--labels``.
"""

from __future__ import annotations

import math
from pathlib import Path

import typer

from base_placement.cli.options import JSON_OPTION
from base_placement.cli.output import err, out, print_json, styled
from base_placement.core.errors import FileFormatError, InvalidParameterError

CSV_OPTION = typer.Option(None, "--csv", help="Recorded keypoints: labelled CSV (header with label, x0..y20) "
                                              "or class-id keypoint.csv (with --labels).")
LABELS_OPTION = typer.Option(None, "--labels", help="Comma-separated class names for a class-id CSV's ids, "
                                                    "e.g. scan,stop,point.")
REAL_OPTION = typer.Option(None, "--real", help="The real dev recordings (default: "
                                                "shared/data/gesture/real_keypoints_dev.csv beside the repository).")
SEED_OPTION = typer.Option(0, "--seed", help="Seed of the data, the augmentation and the training.")


def _names(labels: str) -> tuple[str, ...]:
    names = tuple(s.strip() for s in labels.split(","))
    if not all(names) or len(set(names)) != len(names):
        raise InvalidParameterError(f"--labels {labels!r}: give distinct, non-empty names")
    return names


def read_csv(csv: Path, labels: str | None, known: tuple[str, ...] | None = None):
    """``(landmarks, label indices, names)`` of a labelled or class-id CSV. With ``known`` (a
    model's labels) the names must be among them; a labelled CSV's names otherwise come in
    first-seen order."""
    import numpy as np

    from base_placement.gesture.keypoint_csv import is_labelled_csv, load_keypoint_csv, load_labelled_csv

    if is_labelled_csv(csv):
        rec = load_labelled_csv(csv)
        seen = list(dict.fromkeys(rec.labels.tolist()))
        names = known if known is not None else (_names(labels) if labels else tuple(seen))
        unknown = [s for s in seen if s not in names]
        if unknown:
            raise FileFormatError(f"--csv {csv}: label(s) {', '.join(unknown)} are not among "
                                  f"{', '.join(names)}")
        return rec.landmarks, np.array([names.index(s) for s in rec.labels]), tuple(names)
    if labels is None:
        raise InvalidParameterError(f"--csv {csv} has class ids, not names: give --labels a,b,c")
    names = _names(labels)
    pts, ids = load_keypoint_csv(csv, len(names))
    if known is not None:
        missing = [s for s in names if s not in known]
        if missing:
            raise InvalidParameterError(f"--labels: {', '.join(missing)} not among the model's "
                                        f"labels {', '.join(known)}")
        ids = np.array([known.index(names[i]) for i in ids])
        names = known
    return pts, ids, names


def _check_out(out_path: Path | None) -> None:
    if out_path is None:
        return
    if out_path.suffix != ".npz":
        raise InvalidParameterError(f"--out {out_path}: the model is an .npz file")
    if not out_path.parent.is_dir():
        raise FileFormatError(f"--out {out_path}: directory {out_path.parent} does not exist")


def confusion_table(ev, title: str):
    """A Rich table: rows true, columns predicted, with each row's recall."""
    from rich.table import Table

    table = Table(title=title)
    table.add_column("true \\ predicted")
    for c in ev.predicted_labels:
        table.add_column(c, justify="right")
    table.add_column("recall", justify="right")
    for i, lab in enumerate(ev.labels):
        rec = ev.per_class()[lab]
        table.add_row(lab, *[str(v) for v in ev.confusion[i]], "-" if math.isnan(rec) else f"{100 * rec:.1f} %")
    return table


def train_command(
    csv: Path | None = CSV_OPTION,
    labels: str | None = LABELS_OPTION,
    real: Path | None = REAL_OPTION,
    out_path: Path | None = typer.Option(None, "--out", help="Where to write the model (.npz). Default: print only."),
    seed: int = SEED_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """Train the gesture MLP: the shipped model (generated hands + the real dev recordings,
    augmented), or on your own --csv (augmented, classes balanced, validated on the last 30 % of
    each class)."""
    from base_placement.gesture import train as tr

    if labels is not None and csv is None:
        raise InvalidParameterError("--labels goes with --csv")
    if real is not None and csv is not None:
        raise InvalidParameterError("--real is for the shipped model; --csv trains on your recordings alone")
    _check_out(out_path)
    if csv is None:
        rec = tr.load_recordings(real)
        with err.status(f"generating hands and training on them and {len(rec)} real rows"):
            result = tr.train_default(seed=seed, recordings=rec)
        source = f"synthetic hands + {real or tr.default_recordings_path()} ({len(rec)} rows, augmented)"
        held = "generated held-out hands"
    else:
        pts, ids, names = read_csv(csv, labels)
        with err.status(f"training on {csv}"):
            result = tr.train_user(pts, ids, names, seed=seed)
        source = str(csv)
        held = "the last 30 % of each class"
    same = _same_as_shipped(result.model) if csv is None else None  # before --out may replace it
    if out_path is not None:
        result.model.save(out_path)
    ev = result.evaluation
    doc = {"source": source, "seed": seed, "labels": list(ev.labels), "train": result.n_train,
           "held_out": result.n_test, "held_out_set": held, **ev.as_dict(),
           "also": {name: e.as_dict() for name, e in result.extra},
           "threshold": result.model.threshold,
           "seconds": round(result.seconds, 2), "model": str(out_path) if out_path else None,
           "same_as_shipped": same}
    if as_json:
        print_json(doc)
        return
    out.print(f"trained on {result.n_train} hands from {source} in {result.seconds:.1f} s")
    out.print(confusion_table(ev, f"{held} ({result.n_test}): rows true, columns predicted"))
    out.print(styled("held-out accuracy: ", (f"{100 * ev.accuracy:.2f} %", "bold")))
    for name, e in result.extra:
        out.print(f"on the {name}: {100 * e.accuracy:.2f} % (leave-one-source-out: `gesture loso`)")
    if out_path is not None:
        out.print(f"model: {out_path}")
    if same is not None:
        out.print("identical to the shipped model" if same else
                  styled(("differs from the shipped model", "yellow"), " (another seed, or the shipped one is stale)"))


def eval_command(
    csv: Path = typer.Option(..., "--csv", help="Recorded keypoints to judge (labelled, or class ids with --labels)."),
    labels: str | None = LABELS_OPTION,
    model: Path | None = typer.Option(None, "--model", help="Gesture model .npz (default: the shipped one)."),
    as_json: bool = JSON_OPTION,
) -> None:
    """Per-class accuracy and the confusion matrix of a model on recorded keypoints."""
    from base_placement.gesture.mlp import GestureClassifier
    from base_placement.gesture.train import evaluate

    clf = GestureClassifier.default() if model is None else GestureClassifier.load(model)
    pts, ids, _ = read_csv(csv, labels, known=clf.labels)
    ev = evaluate(clf, pts, ids)
    doc = {"csv": str(csv), "model": str(model) if model else "shipped", "threshold": clf.threshold, **ev.as_dict()}
    if as_json:
        print_json(doc)
        return
    out.print(confusion_table(ev, f"{csv.name}: {len(ids)} hands, rows true, columns predicted"))
    out.print(styled("accuracy: ", (f"{100 * ev.accuracy:.2f} %", "bold")))


def loso_command(
    real: Path | None = REAL_OPTION,
    threshold: float | None = typer.Option(None, "--threshold", min=0.0, max=0.999,
                                           help="Confidence threshold (default: the shipped model's)."),
    seed: int = SEED_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """Leave-one-source-out on the real recordings: per source, per class, the confusion matrix,
    how often a `none` hand gave a command, and a threshold sweep."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
    from rich.table import Table

    from base_placement.gesture import train as tr
    from base_placement.gesture.loso import leave_one_source_out
    from base_placement.gesture.mlp import DEFAULT_THRESHOLD

    rec = tr.load_recordings(real)
    th = DEFAULT_THRESHOLD if threshold is None else threshold
    n_src = len(set(rec.sources.tolist()))
    if n_src < 2:
        raise FileFormatError("leave-one-source-out needs rows from at least two sources")
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeRemainingColumn(), console=err, transient=True) as progress:
        task = progress.add_task("folds", total=n_src)
        report = leave_one_source_out(rec, seed=seed, progress=lambda i, n, s: progress.update(
            task, completed=i, description=f"held out {s}"))
    summary, ev = report.at(th), report.evaluation(th)
    sweep = [report.at(t) for t in (0.4, 0.5, 0.6, 0.7, 0.8, 0.9)]
    per = report.per_source(th)
    doc = {"rows": len(rec), "sources": n_src, "seed": seed, **summary, **ev.as_dict(),
           "per_source": [{"source": s.source, "rows": s.rows, "accuracy": round(s.accuracy, 4),
                           "commands": None if math.isnan(s.commands) else round(s.commands, 4),
                           "none": None if math.isnan(s.none) else round(s.none, 4)} for s in per],
           "sweep": sweep}
    if as_json:
        print_json(doc)
        return
    table = Table(title=f"leave-one-source-out, threshold {th:g}: each source predicted by a model trained without it")
    for c in ("source", "rows", "accuracy", "commands", "none"):
        table.add_column(c, justify="left" if c == "source" else "right")
    pct = (lambda v: "-" if math.isnan(v) else f"{100 * v:.1f} %")
    for s in per:
        table.add_row(s.source, str(s.rows), pct(s.accuracy), pct(s.commands), pct(s.none))
    out.print(table)
    out.print(confusion_table(ev, "all held-out rows: rows true, columns predicted"))
    sw = Table(title="threshold sweep")
    for c in ("threshold", "commands", "none is none", "none gave a command", "worst source"):
        sw.add_column(c, justify="right")
    for r in sweep:
        sw.add_row(f"{r['threshold']:g}", pct(r["commands"]), pct(r["none"]), pct(r["none_gave_command"]),
                   f"{pct(r['worst_source_accuracy'])} {r['worst_source'].split('@')[0]}")
    out.print(sw)
    out.print(styled("scan/stop/point rows: ", (pct(summary["commands"]), "bold"),
                     ", none rows none: ", (pct(summary["none"]), "bold"),
                     f", commands from none hands: {pct(summary['none_gave_command'])}",
                     f", worst source {pct(summary['worst_source_accuracy'])}"))


def _same_as_shipped(model) -> bool:
    """Whether ``model`` has the shipped model's weights (to float32 storage precision)."""
    import numpy as np

    from base_placement.gesture.mlp import GestureClassifier

    try:
        shipped = GestureClassifier.default()
    except FileFormatError:  # the shipped model is of another feature version: it differs
        return False
    return len(shipped.weights) == len(model.weights) and all(
        a.shape == b.shape and np.allclose(a, b.astype(np.float32), atol=1e-6)
        for a, b in zip(shipped.weights + shipped.biases, model.weights + model.biases))


def _adapt_rows(csv: Path | None, video: Path | None, segments: str | None, labels: str | None,
                mirrored: bool, known: tuple[str, ...]):
    """``(landmarks, label indices into known, description)`` of the user's rows."""
    if (csv is None) == (video is None):
        raise InvalidParameterError("give exactly one of --csv F or --video F")
    if video is not None:
        if labels is not None:
            raise InvalidParameterError("--labels goes with --csv; --video takes --segments")
        if segments is None:
            raise InvalidParameterError("--video needs --segments T0:label,T1:label,... (start times in s)")
        from base_placement.gesture.video_rows import parse_segments, video_rows

        segs = parse_segments(segments, known)
        with err.status(f"finding hands in {video}"):
            pts, names = video_rows(video, segs, mirrored=mirrored)
        import numpy as np

        return pts, np.array([known.index(n) for n in names]), f"{video} ({len(names)} frames with a hand)"
    if segments is not None:
        raise InvalidParameterError("--segments goes with --video")
    pts, ids, _ = read_csv(csv, labels, known=known)
    return pts, ids, str(csv)


def adapt_command(
    csv: Path | None = CSV_OPTION,
    labels: str | None = LABELS_OPTION,
    video: Path | None = typer.Option(None, "--video", help="A video of your hand; labels per segment with --segments."),
    segments: str | None = typer.Option(None, "--segments", help="With --video: start time (s) and label of each "
                                                                 "segment, e.g. 0:scan,4.5:point,9:stop,12:none."),
    mirrored: bool = typer.Option(False, "--mirrored", help="The video is mirrored (a selfie camera)."),
    model: Path | None = typer.Option(None, "--model", help="The model to refine (default: the shipped one)."),
    out_path: Path | None = typer.Option(None, "--out", help="Where to write the refined model (.npz). Default: print only."),
    seed: int = SEED_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """Refine a model (the shipped one by default) with a few dozen rows of your own hand shapes,
    rehearsing the data it was made from so other people's hands stay recognised. Judged before
    and after on the last 30 % of each of your classes (refined on the first 70 %) and on the
    real dev recordings; the model written to --out is refined on all your rows."""
    import numpy as np

    from base_placement.gesture import adapt as ad
    from base_placement.gesture import train as tr
    from base_placement.gesture.mlp import GestureClassifier

    _check_out(out_path)
    base = GestureClassifier.default() if model is None else GestureClassifier.load(model)
    pts, ids, source = _adapt_rows(csv, video, segments, labels, mirrored, base.labels)
    if len(ids) < 2:
        raise FileFormatError(f"{source}: adapting needs at least two rows")
    val = tr.time_ordered_split(ids)
    with err.status(f"refining the model with {len(ids)} rows of {source}"):
        rehearsal = ad.default_rehearsal(base.labels, seed=seed)
        trial = ad.adapt(base, pts[~val], ids[~val], rehearsal, seed=seed) if val.any() and (~val).any() else None
        final = ad.adapt(base, pts, ids, rehearsal, seed=seed)
    if out_path is not None:
        final.save(out_path)
    judged = {"yours (last 30 % of each class)": (pts[val], ids[val])} if trial is not None else {}
    if tr.default_recordings_path().is_file():
        rec = tr.load_recordings()
        judged["the real dev recordings (other people)"] = (rec.landmarks, tr.label_indices(rec.labels, base.labels))
    figures = {}
    for name, (p, y) in judged.items():
        after_model = trial if trial is not None else final
        figures[name] = (tr.evaluate(base, p, y), tr.evaluate(after_model, p, y))
    doc = {"source": source, "rows": int(len(ids)), "model": str(model) if model else "shipped",
           "rehearsal": rehearsal.description, "seed": seed, "out": str(out_path) if out_path else None,
           "labels": list(base.labels),
           "rows_per_label": {lab: int(np.sum(ids == i)) for i, lab in enumerate(base.labels)},
           "judged": {name: {"before": b.as_dict(), "after": a.as_dict()} for name, (b, a) in figures.items()}}
    if as_json:
        print_json(doc)
        return
    out.print(f"refined {doc['model']} with {len(ids)} rows of {source}, rehearsing {rehearsal.description}")
    for name, (b, a) in figures.items():
        out.print(confusion_table(a, f"after, on {name}: rows true, columns predicted"))
        out.print(styled(f"{name}: ", (f"{100 * b.accuracy:.2f} % -> {100 * a.accuracy:.2f} %", "bold")))
    if out_path is not None:
        out.print(f"model: {out_path} (use it with --model; `gesture eval --csv F --model {out_path}`)")
