"""Cloud points against boxes: the dense cloud's cubes."""

import numpy as np

from base_placement.core import box_counts


def test_voxel_centroids_by_linear_index_agree_with_unique_rows():
    rng = np.random.default_rng(4)
    for pts in (rng.uniform(-1.0, 1.0, (5000, 3)), rng.normal(0.0, 0.05, (3000, 3)), np.zeros((1, 3)),
                np.array([[0.0, 0.0, 0.0], [40.0, 40.0, 2.0]])):  # the last: too sparse for dense cubes
        cube = ((pts - pts.min(axis=0)) * (1.0 / 0.02)).astype(np.int64)
        keys, inverse, counts = np.unique(cube, axis=0, return_inverse=True, return_counts=True)
        want = np.stack([np.bincount(inverse.ravel(), weights=pts[:, c]) for c in range(3)], axis=1) / counts[:, None]
        got, got_counts = box_counts.voxel_centroids(pts, 0.02)
        assert got_counts.tolist() == counts.tolist()
        np.testing.assert_array_equal(got, want)
