"""Gesture classifier speed (not a test): per-hand time of one classify() call and of a batch,
relative to computing the features alone. Each figure is the best of 7 repeats (as timeit
reports: on a shared machine the slower repeats measure the other processes) with the median
beside it. Run:
    PYTHONPATH=src python tests/gesture/measure_inference.py
"""

from __future__ import annotations

import time

import numpy as np

from base_placement.gesture.dataset import generate
from base_placement.gesture.features import features
from base_placement.gesture.mlp import GestureClassifier


def _times(fn, repeat: int = 7) -> tuple[float, float]:
    """(best, median) seconds of ``repeat`` runs of ``fn``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.min(times)), float(np.median(times))


def main() -> None:
    model = GestureClassifier.default()
    hands = generate(250, seed=11).landmarks  # 1000 hands
    single, single_med = (t / 200 for t in _times(lambda: [model.classify(h) for h in hands[:200]]))
    batch, batch_med = (t / len(hands) for t in _times(lambda: model.classify_batch(hands)))
    feats, _ = (t / len(hands) for t in _times(lambda: features(hands)))
    params = sum(w.size + b.size for w, b in zip(model.weights, model.biases))
    print(f"model: {params} parameters, layers {[w.shape for w in model.weights]}")
    print(f"classify(), one hand per call: {single * 1e3:.3f} ms per hand (median {single_med * 1e3:.3f})")
    print(f"classify_batch(), 1000 hands:  {batch * 1e6:.1f} us per hand (median {batch_med * 1e6:.1f}; "
          f"{single / batch:.0f}x faster than one call per hand)")
    print(f"features alone (batched):       {feats * 1e6:.1f} us per hand "
          f"({100 * feats / batch:.0f} % of the batched time)")


if __name__ == "__main__":
    main()
