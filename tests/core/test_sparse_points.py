"""The sparse-point filter: flying pixels scattered along rays go, noisy surfaces stay, and it keeps
every point that a radius search would keep."""

import numpy as np
import pytest

from base_placement.core.cloud import remove_sparse_points
from base_placement.core.errors import InvalidInputError


def noisy_plane(rng, n=20000, sigma=0.005):
    xy = rng.uniform(-0.5, 0.5, (n, 2))
    return np.column_stack([xy, rng.normal(0.74, sigma, n)])


def flying(rng, n=300):
    """Points strewn along rays from a camera at (0, -2, 1.1) past a table edge down to the floor."""
    eye = np.array([0.0, -2.0, 1.1])
    ends = np.column_stack([rng.uniform(-0.5, 0.5, n), np.full(n, 1.5), np.zeros(n)])
    t = rng.uniform(0.55, 0.95, n)[:, None]
    return eye + t * (ends - eye)


def test_flying_pixels_go_and_the_surface_stays():
    rng = np.random.default_rng(0)
    plane, fly = noisy_plane(rng), flying(rng)
    kept, removed = remove_sparse_points(np.vstack([plane, fly]))
    assert removed >= 0.9 * len(fly)
    assert len(kept) >= 0.99 * len(plane)


def test_crop_keeps_only_the_neighbourhood_and_drops_non_finite_rows():
    rng = np.random.default_rng(1)
    plane = noisy_plane(rng)
    cloud = np.vstack([plane, [[np.nan, 0, 0]], [[5.0, 5.0, 0.74]]])
    kept, removed = remove_sparse_points(cloud, centre=(0.0, 0.0), keep_within=0.3)
    assert np.all(np.hypot(kept[:, 0], kept[:, 1]) <= 0.3)
    assert removed < 0.01 * len(kept)


def test_empty_and_bad_parameters():
    kept, removed = remove_sparse_points(np.zeros((0, 3)))
    assert kept.shape == (0, 3) and removed == 0
    with pytest.raises(InvalidInputError, match="radius"):
        remove_sparse_points(np.zeros((3, 3)), radius=0.0)
    with pytest.raises(InvalidInputError, match="min_neighbours"):
        remove_sparse_points(np.zeros((3, 3)), min_neighbours=-1)


def test_keeps_every_point_a_radius_search_keeps():
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(3)
    cloud = np.vstack([noisy_plane(rng, 5000), flying(rng, 400), rng.uniform(-1, 1, (300, 3))])
    kept, _ = remove_sparse_points(cloud, radius=0.03, min_neighbours=4)
    others = cKDTree(cloud).query_ball_point(cloud, 0.03, return_length=True) - 1
    must = {tuple(p) for p in cloud[others >= 4]}
    assert must <= {tuple(p) for p in kept}
