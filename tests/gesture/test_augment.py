import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.gesture.augment import Augmentation, augment
from base_placement.gesture.dataset import generate
from base_placement.gesture.features import features


def test_copies_are_copy_major_and_deterministic():
    hands = generate(5, seed=1).landmarks
    a = augment(hands, 3, np.random.default_rng(0))
    b = augment(hands, 3, np.random.default_rng(0))
    assert a.shape == (3 * len(hands), 21, 2)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a[:, 0], 0.0, atol=0.2 * np.abs(a).max())


def test_without_jitter_and_foreshortening_the_features_do_not_change():
    """Rotation, scale and mirroring alone leave the invariant features as they were."""
    hands = generate(20, seed=2).landmarks
    p = Augmentation(foreshorten=1.0, jitter=(0.0, 0.0), mirror=0.5)
    a = augment(hands, 2, np.random.default_rng(3), p)
    np.testing.assert_allclose(features(a), np.tile(features(hands), (2, 1)), atol=1e-6)


def test_foreshortening_squashes_along_one_direction():
    hands = generate(50, seed=4).landmarks
    p = Augmentation(rotation_deg=0.0, scale=(1.0, 1.0), mirror=0.0, foreshorten=0.5, jitter=(0.0, 0.0))
    a = augment(hands, 1, np.random.default_rng(5), p)
    rel = hands - hands[:, :1]
    ratio = np.linalg.norm(a.reshape(50, -1), axis=1) / np.linalg.norm(rel.reshape(50, -1), axis=1)
    assert np.all(ratio <= 1.0 + 1e-9) and np.all(ratio >= 0.5 - 1e-9) and ratio.min() < 0.95


def test_bad_parameters():
    with pytest.raises(InvalidParameterError):
        Augmentation(foreshorten=0.0)
    with pytest.raises(InvalidParameterError):
        augment(np.zeros((21, 2)), 0, np.random.default_rng(0))
