"""detect_objects and localize_in_bbox on frames ray-cast independently of the simulator (other
viewpoints, a rotated table, a structured-light noise model with flying pixels)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError, PerceptionError
from base_placement.perception import detect_objects, localize_in_bbox
from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74


def _truth_errors(det, objects, camera):
    """Per true object: (horizontal error, height error, width error) of its nearest detection."""
    errors = []
    for g in objects:
        d = [np.hypot(*(o.position[:2] - np.array(g.centre[:2]))) for o in det.objects]
        o = det.objects[int(np.argmin(d))]
        los = np.array(g.centre[:2]) - camera.position[:2]
        los /= np.linalg.norm(los)
        height = g.size[2] if isinstance(g, OBox) else g.z1 - g.z0
        errors.append((min(d), abs(o.height - height), abs(o.width - g.extent_across(los)),
                       abs(o.position[2] - (TOP + height / 2))))
    return np.array(errors)


SCENE = [OBox((0.12, -0.15, TOP + 0.05), (0.05, 0.05, 0.10), 0.6),
         Cyl((-0.15, 0.0), 0.033, TOP, TOP + 0.122),
         OBox((0.15, 0.3, TOP + 0.04), (0.07, 0.07, 0.08), 0.2)]


@pytest.mark.parametrize("eye", [(0.3, -2.1, 1.1), (1.3, -0.6, 1.6), (-0.8, 0.9, 1.25), (0.1, -0.9, 1.5)],
                         ids=["front", "side-high", "far-side", "steep"])
def test_accuracy_from_other_viewpoints_with_noise(eye):
    camera = camera_at(eye, (0.0, 0.0, TOP))
    depth = sensor(render(room(table_yaw=0.5) + SCENE, camera), np.random.default_rng(1))
    det = detect_objects(None, depth, camera)
    assert len(det.objects) == len(SCENE)
    assert det.plane.height == pytest.approx(TOP, abs=0.005)
    err = _truth_errors(det, SCENE, camera)
    assert err[:, 0].max() <= 0.02     # horizontal position
    assert err[:, 1].max() <= 0.015    # height
    assert err[:, 2].max() <= 0.015    # width across the line of sight
    assert err[:, 3].max() <= 0.015    # mid-height


@pytest.mark.parametrize("eye", [(0.0, -2.0, 1.1), (1.5, -1.2, 1.3)], ids=["across", "oblique"])
def test_objects_3_cm_apart_are_two(eye):
    a = OBox((0.0, 0.0, TOP + 0.05), (0.05, 0.05, 0.10))
    b = Cyl((0.025 + 0.03 + 0.03, 0.0), 0.03, TOP, TOP + 0.12)  # 3 cm gap along x
    camera = camera_at(eye, (0.0, 0.0, TOP))
    depth = sensor(render(room() + [a, b], camera), np.random.default_rng(2))
    det = detect_objects(None, depth, camera)
    assert len(det.objects) == 2
    assert _truth_errors(det, [a, b], camera)[:, 0].max() <= 0.02


def test_no_plane_is_a_typed_error():
    camera = camera_at((0.0, -2.0, 1.2), (0.0, 0.0, 0.0))   # only floor and a wall in view
    depth = render([OBox((0.0, 0.0, -0.05), (10.0, 10.0, 0.1)), OBox((0.0, 3.0, 1.25), (10.0, 0.1, 2.5))], camera)
    with pytest.raises(PerceptionError, match="no supporting plane"):
        detect_objects(None, depth, camera)


def test_size_mismatch_is_a_typed_error():
    camera = camera_at((0.0, -2.0, 1.2), (0.0, 0.0, TOP), width=160, height=120)
    with pytest.raises(InvalidInputError, match="160 x 120"):
        detect_objects(None, np.ones((120, 161), np.float32), camera)
    with pytest.raises(InvalidInputError, match="rgb"):
        detect_objects(np.zeros((10, 10, 3), np.uint8), np.ones((120, 160), np.float32), camera)


def test_a_frame_that_does_not_fit_the_camera_is_a_perception_error():
    """What the pipeline's ``localise`` catches (``PerceptionError``) covers every bad frame:
    a depth or rgb image of another size, a depth of complex or non-numeric values."""
    camera = camera_at((0.0, -2.0, 1.2), (0.0, 0.0, TOP), width=160, height=120)
    bad = [(None, np.ones((120, 161), np.float32), "160 x 120"), (np.zeros((10, 10, 3), np.uint8), np.ones((120, 160)), "rgb"),
           (np.zeros(3), np.ones((120, 160)), "rgb"), (None, np.ones((120, 160), complex), "complex"),
           (None, np.ones((120, 160), bool), "bool")]
    for rgb, depth, match in bad:
        with pytest.raises(PerceptionError, match=match) as caught:
            detect_objects(rgb, depth, camera)
        assert isinstance(caught.value, InvalidInputError)


def test_depths_beyond_any_sensor_are_invalid():
    """Depths of kilometres (a float's maximum, a unit mistake) are invalid pixels, not points
    that would stretch the plane search over the sky: a frame of only those has no valid pixel."""
    camera = camera_at((0.0, -2.0, 1.2), (0.0, 0.0, TOP), width=160, height=120)
    with pytest.raises(PerceptionError, match="no valid pixels"):
        detect_objects(None, np.full((120, 160), np.finfo(np.float64).max), camera)
    depth = sensor(render(room(), camera), np.random.default_rng(0)).astype(np.float64)
    depth[:10] = 1e7
    det = detect_objects(None, depth, camera)
    assert det.dropped_pixels >= 10 * 160


@pytest.mark.parametrize("fill", [0.0, np.nan, np.inf])
def test_empty_or_all_invalid_depth_is_a_typed_error(fill):
    camera = camera_at((0.0, -2.0, 1.2), (0.0, 0.0, TOP), width=160, height=120)
    with pytest.raises(PerceptionError, match="no valid pixels"):
        detect_objects(None, np.full((120, 160), fill, np.float32), camera)


def test_invalid_pixels_are_dropped_and_counted():
    camera = camera_at((0.3, -2.1, 1.1), (0.0, 0.0, TOP))
    depth = render(room() + SCENE, camera).astype(np.float32)
    clean = detect_objects(None, depth, camera)
    holes = depth.copy()
    rng = np.random.default_rng(3)
    picks = rng.choice(holes.size, 3000, replace=False)
    holes.flat[picks[:1000]] = np.nan
    holes.flat[picks[1000:2000]] = np.inf
    holes.flat[picks[2000:]] = 0.0
    det = detect_objects(None, holes, camera)
    assert det.dropped_pixels == clean.dropped_pixels + np.count_nonzero(depth.flat[picks] > 0)
    assert len(det.objects) == len(clean.objects) == 3
    for a, b in zip(det.objects, clean.objects):
        assert np.allclose(a.position, b.position, atol=0.005)


def test_object_fields_are_consistent():
    camera = camera_at((0.3, -2.1, 1.1), (0.0, 0.0, TOP))
    det = detect_objects(None, render(room() + SCENE, camera), camera)
    us = [o.bbox[0] for o in det.objects]
    assert us == sorted(us) and [o.id for o in det.objects] == list(range(len(det.objects)))
    for o in det.objects:
        assert o.mask.shape == camera.shape and o.mask.sum() == len(o.points)
        rows, cols = np.nonzero(o.mask)
        assert o.bbox == (cols.min(), rows.min(), cols.max(), rows.max())
        assert np.all(det.plane.heights(o.points) > 0)
    doc = det.as_dict()
    assert set(doc) == {"objects", "plane", "dropped_pixels", "rejected"}
    assert set(doc["objects"][0]) == {"id", "position", "width", "depth", "height", "footprint", "bbox", "points"}
    assert set(doc["objects"][0]["footprint"]) == {"kind", "centre", "length", "width", "yaw", "seen", "residual"}


def test_localize_in_bbox_matches_detection():
    camera = camera_at((1.3, -0.6, 1.6), (0.0, 0.0, TOP))
    depth = sensor(render(room(table_yaw=0.5) + SCENE, camera), np.random.default_rng(4))
    det = detect_objects(None, depth, camera)
    for o in det.objects:
        u0, v0, u1, v1 = o.bbox
        got = localize_in_bbox((u0 - 8, v0 - 8, u1 + 8, v1 + 8), None, depth, camera)
        assert np.hypot(*(got.position[:2] - o.position[:2])) < 0.01
        assert got.height == pytest.approx(o.height, abs=0.01)
    empty = (5, 5, 40, 40)  # sky / wall corner: nothing stands on the plane there
    with pytest.raises(PerceptionError, match="nothing stands"):
        localize_in_bbox(empty, None, depth, camera)
    with pytest.raises(InvalidInputError, match="bbox"):
        localize_in_bbox((700, 500, 800, 600), None, depth, camera)


def test_far_noisy_background_does_not_hide_the_table():
    camera = camera_at((0.2, -3.2, 1.2), (0.0, 0.0, TOP))   # wall 6 m away: ~7 cm noise
    depth = sensor(render(room() + SCENE, camera), np.random.default_rng(5))
    det = detect_objects(None, depth, camera)
    assert det.plane.height == pytest.approx(TOP, abs=0.005)
    assert len(det.objects) == 3


def test_empty_table_has_no_objects():
    camera = camera_at((0.3, -2.1, 1.1), (0.0, 0.0, TOP))
    depth = sensor(render(room(table_yaw=0.3), camera), np.random.default_rng(6))
    det = detect_objects(None, depth, camera)
    assert det.objects == ()
    assert math.isclose(det.plane.height, TOP, abs_tol=0.005)


def test_detection_is_reproducible():
    """The same frame gives the same objects, to the bit (experiments replay trials)."""
    camera = camera_at((1.3, -0.6, 1.6), (0.0, 0.0, TOP))
    depth = sensor(render(room(table_yaw=0.5) + SCENE, camera), np.random.default_rng(7))
    a, b = detect_objects(None, depth, camera), detect_objects(None, depth, camera)
    assert [o.position.tobytes() for o in a.objects] == [o.position.tobytes() for o in b.objects]
    assert a.plane.offset == b.plane.offset
