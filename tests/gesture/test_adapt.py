import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError
from base_placement.gesture import poses
from base_placement.gesture.adapt import adapt, pick_rows, rehearsal_rows
from base_placement.gesture.dataset import generate, render_views
from base_placement.gesture.features import canonical
from base_placement.gesture.hand_model import HandShape, hand_points
from base_placement.gesture.poses import LABELS
from base_placement.gesture.train import evaluate, fit


def _forward_pointing(n, seed):
    """Pointing hands with the index bent forward at its knuckle, a shape the base never saw."""
    rng = np.random.default_rng(seed)
    pts = hand_points(HandShape.sample(n, rng), poses.point_forward(n, rng))
    return canonical(render_views(pts, rng, max_pitch_deg=30.0, index_visible=0.8))


@pytest.fixture(scope="module")
def base():
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(poses.FAMILIES, "point", [(poses.point, 1.0)])  # no forward pointing
        data = generate(300, seed=40)
        rehearsal = rehearsal_rows(LABELS, None, seed=1, n_synthetic=300)
    model = fit(data.landmarks, data.labels, LABELS, seed=0, hidden=(32, 16), max_iter=40)
    return model, rehearsal


def test_adapting_learns_a_users_pointing_and_keeps_the_rest(base):
    model, rehearsal = base
    mine = _forward_pointing(60, seed=41)
    point = LABELS.index("point")
    y = np.full(30, point)
    before = evaluate(model, mine[30:], y)
    adapted = adapt(model, mine[:30], y, rehearsal, seed=0)
    after = evaluate(adapted, mine[30:], y)
    assert after.accuracy > before.accuracy + 0.2 and after.accuracy > 0.85
    others = generate(150, seed=42)
    old, new = evaluate(model, others.landmarks, others.labels), evaluate(adapted, others.landmarks, others.labels)
    assert new.accuracy > old.accuracy - 0.03
    assert adapted.labels == model.labels and adapted.threshold == model.threshold
    np.testing.assert_array_equal(adapted.mean, model.mean)


def test_adapting_is_deterministic_and_refuses_foreign_labels(base):
    model, rehearsal = base
    mine = _forward_pointing(12, seed=43)
    y = np.full(12, LABELS.index("point"))
    a, b = adapt(model, mine, y, rehearsal, seed=5, epochs=1), adapt(model, mine, y, rehearsal, seed=5, epochs=1)
    for u, v in zip(a.weights, b.weights):
        np.testing.assert_array_equal(u, v)
    with pytest.raises(InvalidInputError):
        rehearsal_rows(("scan", "stop", "point"), None, n_synthetic=10)
    with pytest.raises(InvalidInputError):
        adapt(model, mine[:0], y[:0], rehearsal)


def test_pick_rows_spreads_over_each_class():
    y = np.array([0] * 100 + [1] * 10 + [2] * 40)
    m = pick_rows(y, 30)
    assert m[y == 0].sum() == 30 and m[y == 1].sum() == 10 and m[y == 2].sum() == 30
    first, last = np.flatnonzero(m & (y == 0))[[0, -1]]
    assert first == 0 and last == 99
