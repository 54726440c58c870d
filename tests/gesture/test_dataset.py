import numpy as np

from base_placement.gesture import poses
from base_placement.gesture.dataset import generate, render_views
from base_placement.gesture.hand_model import HandShape, hand_points


def _index_share(uv):
    """2D knuckle-to-tip length of the index over the wrist-to-middle-knuckle length."""
    return np.linalg.norm(uv[:, 8] - uv[:, 5], axis=-1) / np.linalg.norm(uv[:, 9] - uv[:, 0], axis=-1)


def test_views_that_hide_the_index_are_drawn_again():
    rng = np.random.default_rng(3)
    # the index held out of the palm's plane: aimed at the camera while the palm is in view
    pts = hand_points(HandShape.sample(400, rng), poses.point_forward(400, rng))
    free = _index_share(render_views(pts, np.random.default_rng(4), max_pitch_deg=80.0))
    shown = _index_share(render_views(pts, np.random.default_rng(4), max_pitch_deg=80.0, index_visible=0.8))
    assert np.quantile(free, 0.01) < 0.3 and np.quantile(shown, 0.01) > 0.5


def test_pointing_comes_in_its_three_families_and_is_seeded():
    a, b = generate(200, seed=5), generate(200, seed=5)
    np.testing.assert_array_equal(a.landmarks, b.landmarks)
    fams = set(a.families[a.labels == a.names.index("point")])
    assert fams == {"point", "point_loose", "point_forward"}
