"""`gesture adapt` as a user would use it (not a test), for every source of the real dev set in
turn: the model trained without that source (the leave-one-source-out recipe) is refined with
30 rows per class of the source (spread over its recording; ``--first``: its first 30), rehearsing
the generated hands and the *other* sources; it is judged on the source's other rows and on the
other sources' rows, before and after. Prints one line per source and the totals. Run:
    PYTHONPATH=src python tests/gesture/measure_adapt.py [--folds DIR] [--first] [--per-class 30]
        [--share 0.5] [--epochs 10]
``--folds DIR`` keeps the 17 fold models there (trained once, about as long as `gesture loso`).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from base_placement.gesture.adapt import EPOCHS, USER_SHARE, adapt, pick_rows, rehearsal_rows
from base_placement.gesture.loso import leave_one_source_out
from base_placement.gesture.mlp import GestureClassifier
from base_placement.gesture.poses import LABELS
from base_placement.gesture.train import evaluate, label_indices, load_recordings


def fold_models(rec, folds: Path | None) -> dict[str, GestureClassifier]:
    sources = sorted(set(rec.sources.tolist()))
    files = {s: folds / (s.replace("/", "__").replace("@", "_") + ".npz") for s in sources} if folds else {}
    if folds and all(f.is_file() for f in files.values()):
        return {s: GestureClassifier.load(f) for s, f in files.items()}
    report = leave_one_source_out(rec, keep_models=True,
                                  progress=lambda i, n, s: print(f"fold {i}/{n} {s}", flush=True))
    at = report.at()
    print("leave-one-source-out (as `gesture loso`): commands {commands:.4f}, none {none:.4f}, worst source "
          "{worst_source_accuracy:.4f} ({worst_source})".format(**at), report.evaluation().per_class(), flush=True)
    models = dict(report.models)
    if folds:
        folds.mkdir(parents=True, exist_ok=True)
        for s, m in models.items():
            m.save(files[s])
    return models


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--real", default=None)
    ap.add_argument("--folds", type=Path, default=None)
    ap.add_argument("--per-class", type=int, default=30)
    ap.add_argument("--first", action="store_true", help="the first rows of each class, not spread")
    ap.add_argument("--share", type=float, default=USER_SHARE, help="the user's rows' share of the weight")
    ap.add_argument("--epochs", type=int, default=EPOCHS)
    args = ap.parse_args()
    rec = load_recordings(args.real)
    y_all = label_indices(rec.labels)
    models = fold_models(rec, args.folds)
    rows = []
    t0 = time.perf_counter()
    for s, base in models.items():
        mine = rec.sources == s
        y = y_all[mine]
        if args.first:
            train = np.zeros(len(y), bool)
            for c in np.unique(y):
                train[np.flatnonzero(y == c)[: args.per_class]] = True
        else:
            train = pick_rows(y, args.per_class)
        if not (~train).any():
            continue
        pts = rec.landmarks[mine]
        others = rec.subset(~mine)
        adapted = adapt(base, pts[train], y[train], rehearsal_rows(LABELS, others), user_share=args.share,
                        epochs=args.epochs)
        before, after = evaluate(base, pts[~train], y[~train]), evaluate(adapted, pts[~train], y[~train])
        y_o = y_all[~mine]
        ob, oa = evaluate(base, others.landmarks, y_o), evaluate(adapted, others.landmarks, y_o)
        drops = []
        for o in sorted(set(others.sources.tolist())):
            m = others.sources == o
            drops.append(evaluate(base, others.landmarks[m], y_o[m]).accuracy
                         - evaluate(adapted, others.landmarks[m], y_o[m]).accuracy)
        rows.append((s, int(train.sum()), int((~train).sum()), before.accuracy, after.accuracy,
                     ob.accuracy, oa.accuracy, max(drops)))
        print(f"{s.split('@')[0]:<55} adapt {train.sum():4d} test {(~train).sum():5d}  own {100 * before.accuracy:5.1f}"
              f" -> {100 * after.accuracy:5.1f} %  others {100 * ob.accuracy:5.2f} -> {100 * oa.accuracy:5.2f} %"
              f"  (largest drop of one other source {100 * max(drops):+.1f})", flush=True)
    a = np.array([r[1:] for r in rows], float)
    n = a[:, 1]
    print(f"{len(rows)} sources, {time.perf_counter() - t0:.0f} s: own rows {100 * (a[:, 2] * n).sum() / n.sum():.2f} -> "
          f"{100 * (a[:, 3] * n).sum() / n.sum():.2f} % (row-weighted), worst after {100 * a[:, 3].min():.1f} % "
          f"({rows[int(np.argmin(a[:, 3]))][0].split('@')[0]}); others: mean change "
          f"{100 * (a[:, 5] - a[:, 4]).mean():+.2f} points, worst {100 * (a[:, 5] - a[:, 4]).min():+.2f}")


if __name__ == "__main__":
    main()
