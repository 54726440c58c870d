"""`gesture train --csv` as a user would use it (not a test): each source of the real dev set,
taken as one user's own recordings, trained on the first 70 % of each of its classes and judged
on the last 30 % (recorded later), with the recipe of :func:`base_placement.gesture.train.train_user`.
Prints each source's held-out accuracy, the mean, the row-weighted mean and the worst. Run:
    PYTHONPATH=src python tests/gesture/measure_user_training.py [path/to/real_keypoints_dev.csv]
"""

from __future__ import annotations

import sys

import numpy as np

from base_placement.gesture.train import load_recordings, train_user


def main(path: str | None = None) -> None:
    rec = load_recordings(path)
    rows = []
    for source in sorted(set(rec.sources.tolist())):
        mine = rec.subset(rec.sources == source)
        names = tuple(dict.fromkeys(mine.labels.tolist()))
        if len(names) < 2:
            continue  # one class: nothing to tell apart
        y = np.array([names.index(s) for s in mine.labels])
        result = train_user(mine.landmarks, y, names)
        rows.append((source, len(y), result.evaluation.accuracy))
        print(f"{source:<70} {len(y):5d} rows  {'/'.join(names):<22} {100 * result.evaluation.accuracy:6.1f} %",
              flush=True)
    acc = np.array([r[2] for r in rows])
    n = np.array([r[1] for r in rows])
    worst = rows[int(np.argmin(acc))]
    print(f"{len(rows)} sources: mean {100 * acc.mean():.1f} %, row-weighted {100 * (acc * n).sum() / n.sum():.1f} %, "
          f"worst {100 * worst[2]:.1f} % ({worst[0]})")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
