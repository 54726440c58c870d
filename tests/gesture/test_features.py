import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError
from base_placement.gesture.dataset import generate
from base_placement.gesture.features import N_FEATURES, canonical, features


@pytest.fixture(scope="module")
def hands():
    return generate(40, seed=5).landmarks


def _rotate(p, angle, centre=(320.0, 240.0)):
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    return (p - centre) @ R.T + centre


def test_shape_and_finite(hands):
    f = features(hands)
    assert f.shape == (len(hands), N_FEATURES)
    assert np.all(np.isfinite(f))
    assert features(hands[0]).shape == (1, N_FEATURES)


@pytest.mark.parametrize("transform", [
    lambda p: p + np.array([137.0, -55.0]),                   # shift
    lambda p: 3.7 * p,                                         # scale
    lambda p: np.stack([640.0 - p[..., 0], p[..., 1]], -1),    # mirrored frame (selfie)
    lambda p: _rotate(p, 1.1),                                 # in-plane rotation
    lambda p: _rotate(0.25 * p[..., ::-1, :][..., ::-1, :] + 9.0, -2.5),  # all at once
])
def test_invariance(hands, transform):
    np.testing.assert_allclose(features(transform(hands)), features(hands), atol=1e-6)


def test_canonical_wrist_at_origin_unit_scale(hands):
    q = canonical(hands)
    np.testing.assert_allclose(q[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(q).reshape(len(q), -1).max(axis=1), 1.0, atol=1e-6)
    assert np.all(q[:, [5, 9, 13, 17], 1].mean(axis=1) < 0)  # palm axis points up (v down)
    # index knuckle right of the pinky's and thumb knuckle right of the middle finger's, together
    assert np.all(q[:, 5, 0] - q[:, 17, 0] + q[:, 2, 0] - q[:, 9, 0] >= 0)


def test_an_edge_on_palm_is_turned_by_its_thumb():
    """Seen edge-on, the knuckles fall in one line and the index-vs-pinky order is noise; the
    thumb's side still tells a mirrored hand from the hand itself."""
    p = np.zeros((21, 2))
    p[[5, 9, 13, 17]] = [[0.3, -9.0], [0.0, -9.2], [-0.2, -9.0], [-0.1, -8.6]]  # knuckles in a line
    p[1:5] = [[2.0, -2.0], [4.0, -4.0], [5.0, -6.0], [6.0, -7.5]]              # thumb to the right
    p[[6, 7, 8]], p[[18, 19, 20]] = p[[5]] + [[0, -3], [0, -5], [0, -7]], p[[17]] + [[0, -2], [0, -3], [0, -4]]
    p[[10, 11, 12]], p[[14, 15, 16]] = p[[9]] + [[0, -3], [0, -5], [0, -7]], p[[13]] + [[0, -2], [0, -3], [0, -4]]
    wobble = p.copy()
    wobble[5, 0], wobble[17, 0] = -0.1, 0.2  # the index knuckle now a hair left of the pinky's
    q, r = canonical(p)[0], canonical(wobble)[0]
    assert q[4, 0] > 0 and r[4, 0] > 0  # the thumb stays on the right


def test_bad_shapes_raise():
    with pytest.raises(InvalidInputError):
        features(np.zeros((20, 2)))
    bad = np.zeros((21, 2))
    bad[3, 0] = np.nan
    with pytest.raises(InvalidInputError):
        features(bad)
