"""merge.merge_touching: parts whose core points come within reach of each other in 3D are one."""

from __future__ import annotations

import numpy as np

from base_placement.perception.merge import merge_touching

EYE = np.array([0.0, 0.0, 1.5])
FOCAL = 525.0


def _blob(centre, n=50, spread=0.01, seed=0):
    return np.asarray(centre) + np.random.default_rng(seed).uniform(-spread, spread, size=(n, 3))


def _merge(parts, gap=0.01):
    points = np.concatenate(parts)
    labels = np.repeat(np.arange(len(parts)), [len(p) for p in parts])
    return merge_touching(labels, points, np.ones(len(points), bool), gap, EYE, FOCAL)


def test_touching_parts_merge_and_distant_ones_do_not():
    a = _blob((1.0, 0.0, 0.8))
    b = _blob((1.025, 0.0, 0.8), seed=1)  # within 1 cm of a: its edge 5 mm from a's
    c = _blob((1.2, 0.0, 0.8), seed=2)    # 18 cm away
    out = _merge([a, b, c])
    assert out[0] == out[60] and out[0] != out[120]


def test_reach_grows_with_range():
    # 3 pixels at 4 m are 2.3 cm: two pieces 1.5 cm apart there are one object, not at 1 m
    far = [_blob((4.0, 0.0, 0.8), spread=0.005), _blob((4.0, 0.025, 0.8), spread=0.005, seed=1)]
    near = [_blob((1.0, 0.0, 0.8), spread=0.005), _blob((1.0, 0.025, 0.8), spread=0.005, seed=1)]
    assert len(set(_merge(far))) == 1
    assert len(set(_merge(near))) == 2


def test_many_crowded_pieces_all_merge():
    # eight small pieces of one object in a few cubic centimetres (a cap, a handle, bits of rim)
    pieces = [_blob((1.0 + 0.012 * i, 0.004 * (i % 2), 0.8), n=8, spread=0.003, seed=i) for i in range(8)]
    assert len(set(_merge(pieces))) == 1
