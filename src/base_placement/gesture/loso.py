"""Leave-one-source-out validation of the shipped recipe on the real recordings.

Rows of one recording session are near duplicates, so a random split would measure memory, not
generality. Here each source (one person or project) is held out in turn: the model is trained
by :func:`~base_placement.gesture.train.fit_recipe` on the synthetic hands plus the augmented rows
of every *other* source and predicts the held-out source's rows (not augmented). The held-out
probabilities of all folds give the per-source and per-class accuracy, the confusion matrix and
how often a ``none`` hand (another gesture) would have given a command, for any confidence
threshold (:meth:`LosoReport.at`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from base_placement.gesture.features import features
from base_placement.gesture.keypoint_csv import Recordings
from base_placement.gesture.mlp import DEFAULT_THRESHOLD, NONE, GestureClassifier
from base_placement.gesture.poses import LABELS
from base_placement.gesture.train import (
    REAL_COPIES,
    SEED,
    SYNTHETIC_PER_LABEL,
    Evaluation,
    fit_recipe,
    label_indices,
    real_features,
    synthetic_features,
)

COMMANDS = tuple(lab for lab in LABELS if lab != NONE)


@dataclass(frozen=True)
class SourceScore:
    """One held-out source: its row count and accuracy (all rows, command rows, none rows; NaN
    when it has none of those)."""

    source: str
    rows: int
    accuracy: float
    commands: float
    none: float


@dataclass(frozen=True, eq=False)
class LosoReport:
    """Held-out class probabilities (N, len(LABELS)) of every recorded row, with the rows'
    true label indices and sources; ``models`` the (source, model trained without it) pairs when
    asked for (``keep_models``)."""

    probabilities: np.ndarray
    labels: np.ndarray
    sources: np.ndarray
    models: tuple[tuple[str, GestureClassifier], ...] = ()

    def predictions(self, threshold: float = DEFAULT_THRESHOLD) -> np.ndarray:
        """Predicted label indices: the most probable class, ``none`` below ``threshold``."""
        best = self.probabilities.argmax(axis=1)
        sure = self.probabilities.max(axis=1) >= threshold
        return np.where(sure, best, LABELS.index(NONE))

    def at(self, threshold: float = DEFAULT_THRESHOLD) -> dict:
        """The figures at a threshold: command accuracy (scan/stop/point rows together), the share
        of none rows that are none, the share that gave a command, the lowest source."""
        g = self.predictions(threshold)
        none = LABELS.index(NONE)
        cmd = self.labels != none
        per = self.per_source(threshold)
        return {"threshold": threshold, "commands": float(np.mean(g[cmd] == self.labels[cmd])),
                "none": float(np.mean(g[~cmd] == none)),
                "none_gave_command": float(np.mean(g[~cmd] != none)),
                "accuracy": float(np.mean(g == self.labels)),
                "worst_source": min(per, key=lambda s: s.accuracy).source,
                "worst_source_accuracy": min(s.accuracy for s in per)}

    def per_source(self, threshold: float = DEFAULT_THRESHOLD) -> list[SourceScore]:
        g = self.predictions(threshold)
        none = LABELS.index(NONE)
        out = []
        for s in sorted(set(self.sources.tolist())):
            m = self.sources == s
            ok = g[m] == self.labels[m]
            cmd = self.labels[m] != none
            out.append(SourceScore(s, int(m.sum()), float(ok.mean()),
                                   float(ok[cmd].mean()) if cmd.any() else float("nan"),
                                   float(ok[~cmd].mean()) if (~cmd).any() else float("nan")))
        return out

    def evaluation(self, threshold: float = DEFAULT_THRESHOLD) -> Evaluation:
        """Per-class accuracy and the confusion matrix (rows true, columns predicted)."""
        conf = np.zeros((len(LABELS), len(LABELS)), dtype=int)
        np.add.at(conf, (self.labels, self.predictions(threshold)), 1)
        return Evaluation(LABELS, LABELS, conf)


def leave_one_source_out(rec: Recordings, *, seed: int = SEED, n_synthetic: int = SYNTHETIC_PER_LABEL,
                         copies: int = REAL_COPIES,
                         progress: Callable[[int, int, str], None] | None = None,
                         keep_models: bool = False) -> LosoReport:
    """Train one model per source on everything else (the shipped recipe) and collect the
    held-out probabilities. ``progress(done, total, source)`` is called after each fold."""
    syn = synthetic_features(n_synthetic, seed)
    xa, ya, sa = real_features(rec, copies, seed)
    x_rows = features(rec.landmarks)
    y = label_indices(rec.labels)
    sources = sorted(set(rec.sources.tolist()))
    probs = np.zeros((len(y), len(LABELS)))
    kept = []
    for i, s in enumerate(sources):
        keep = sa != s
        model = fit_recipe(syn, (xa[keep], ya[keep]), seed=seed)
        held = rec.sources == s
        probs[held] = model.probabilities_of_features(x_rows[held])
        if keep_models:
            kept.append((s, model))
        if progress is not None:
            progress(i + 1, len(sources), s)
    return LosoReport(probs, y, rec.sources.copy(), tuple(kept))
