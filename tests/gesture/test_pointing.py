import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError
from base_placement.gesture.pointing import Ray2D, box_entry, pointing_ray, select_target


def _hand_pointing(tip_dir, knuckle=(300.0, 300.0), noise=0.0, rng=None):
    pts = np.full((21, 2), 300.0)
    d = np.asarray(tip_dir, float) / np.linalg.norm(tip_dir)
    for i, k in enumerate((5, 6, 7, 8)):
        pts[k] = np.asarray(knuckle) + 30.0 * i * d
    if noise:
        pts[5:9] += rng.normal(0, noise, (4, 2))
    return pts


def test_ray_from_index_finger_oriented_knuckle_to_tip():
    ray = pointing_ray(_hand_pointing((1.0, -1.0)))
    np.testing.assert_allclose(ray.direction, np.array([1, -1]) / np.sqrt(2), atol=1e-9)
    np.testing.assert_allclose(ray.origin, [300 + 90 / np.sqrt(2), 300 - 90 / np.sqrt(2)], atol=1e-9)
    ray = pointing_ray(_hand_pointing((-1.0, 0.2)))
    assert ray.direction[0] < 0 and np.isclose(np.linalg.norm(ray.direction), 1.0)


def test_ray_is_a_least_squares_fit():
    rng = np.random.default_rng(0)
    ray = pointing_ray(_hand_pointing((0.0, 1.0), noise=2.0, rng=rng))
    assert abs(ray.direction[0]) < 0.1 and ray.direction[1] > 0.99


def test_degenerate_finger_raises():
    with pytest.raises(InvalidInputError):
        pointing_ray(np.zeros((21, 2)))


def _ray(o, d):
    d = np.asarray(d, float)
    return Ray2D(np.asarray(o, float), d / np.linalg.norm(d))


def test_first_box_along_the_ray_wins():
    ray = _ray((0, 100), (1, 0))
    boxes = [(300, 80, 340, 120), (100, 90, 140, 110), (500, 0, 600, 50)]
    assert select_target(ray, boxes, (640, 480)) == 1
    np.testing.assert_allclose(box_entry(ray, boxes), [300, 100, np.inf])


def test_ray_missing_everything_and_boxes_behind_the_tip():
    ray = _ray((320, 240), (0, -1))
    assert select_target(ray, [(0, 0, 100, 100), (400, 300, 500, 400)], (640, 480)) is None
    assert select_target(ray, [(300, 300, 340, 400)], (640, 480)) is None  # behind the tip
    assert select_target(ray, [], (640, 480)) is None


def test_box_beyond_the_image_edge_is_not_selected():
    ray = _ray((600, 240), (1, 0))
    assert select_target(ray, [(700, 200, 750, 300)], (640, 480)) is None
    assert select_target(ray, [(630, 200, 750, 300)], (640, 480)) == 0


def test_axis_parallel_rays_and_tip_inside_a_box():
    ray = _ray((50, 50), (0, 1))
    assert select_target(ray, [(40, 200, 60, 220), (70, 100, 90, 120)], (640, 480)) == 0
    assert select_target(ray, [(60, 0, 80, 400)], (640, 480)) is None  # parallel, beside the ray
    assert select_target(ray, [(0, 0, 100, 100), (40, 200, 60, 220)], (640, 480)) == 0  # starts inside


def test_diagonal_ray_grazes_corner():
    ray = _ray((0, 0), (1, 1))
    assert select_target(ray, [(100, 100, 120, 120)], (640, 480)) == 0
    assert select_target(ray, [(101, 0, 200, 99)], (640, 480)) is None


def test_bad_boxes_raise():
    ray = _ray((0, 0), (1, 0))
    with pytest.raises(InvalidInputError):
        select_target(ray, [(10, 10, 5, 20)], (640, 480))
    with pytest.raises(InvalidInputError):
        select_target(ray, [(10, 10, 20, 20)], (0, 480))
