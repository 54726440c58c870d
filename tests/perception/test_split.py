"""Objects that touch are split where their part has two distinct tops (``perception/split.py``);
one object with a handle, a neck or a thing standing in it stays one."""

from __future__ import annotations

import numpy as np
import pytest

from base_placement.perception import detect_objects, split
from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74
EYE = (0.2, -1.1, 1.4)


def _detect(shapes, seed: int = 4, eye=EYE):
    camera = camera_at(eye, (0.0, 0.0, TOP + 0.05))
    return detect_objects(None, sensor(render(room() + shapes, camera), np.random.default_rng(seed)), camera)


def _canister_and_bag(yaw: float) -> list:
    """A 22 cm tall canister (11 cm wide) with a 5 cm low bag (16 x 10 cm) lying against its
    foot, on the side ``yaw`` points to."""
    r, c, s = 0.055, np.cos(yaw), np.sin(yaw)
    return [Cyl((0.0, 0.0), r, TOP, TOP + 0.22), OBox((c * (r + 0.05), s * (r + 0.05), TOP + 0.025), (0.10, 0.16, 0.05), yaw)]


def _cup_and_brick() -> list:
    """A 6.5 cm tall cup (9 cm wide) pressed against a 3.5 cm low brick (6 x 12 cm)."""
    return [Cyl((0.0, 0.0), 0.045, TOP, TOP + 0.065), OBox((0.075, 0.0, TOP + 0.0175), (0.06, 0.12, 0.035))]


@pytest.mark.parametrize("yaw", [0.0, np.pi, 2.6], ids=["bag-right", "bag-left", "bag-left-behind"])
def test_a_canister_and_a_bag_against_its_foot_are_two_objects(yaw):
    det = _detect(_canister_and_bag(yaw))
    assert len(det.objects) == 2, [(round(o.width, 3), round(o.height, 3)) for o in det.objects]
    tall = max(det.objects, key=lambda o: o.height)
    assert tall.height == pytest.approx(0.22, abs=0.015)
    assert np.hypot(*tall.position[:2]) <= 0.02
    assert min(o.height for o in det.objects) == pytest.approx(0.05, abs=0.012)


def test_a_cup_against_a_low_brick_is_two_objects():
    det = _detect(_cup_and_brick())
    assert len(det.objects) == 2
    cup = max(det.objects, key=lambda o: o.height)
    assert cup.height == pytest.approx(0.065, abs=0.012)
    assert np.hypot(*cup.position[:2]) <= 0.02


def test_without_the_split_touching_objects_are_one(monkeypatch):
    """The same scenes with the split switched off: one detection each (so the tests above
    test the split)."""
    monkeypatch.setattr(split, "split_touching", lambda labels, *args, **kwargs: labels)
    assert len(_detect(_canister_and_bag(0.0)).objects) == 1
    assert len(_detect(_cup_and_brick()).objects) == 1


def _ring_with_post(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Points (map) and heights of a mug-like ring (walls 5-6 cm from its axis, 8 cm high, a
    floor 5 mm up inside) with a 15 cm post standing on its floor: two tops, a valley between."""
    def disc(n, r0, r1, z0, z1):
        r, a = np.sqrt(rng.uniform(r0 ** 2, r1 ** 2, n)), rng.uniform(0, 2 * np.pi, n)
        return np.c_[r * np.cos(a), r * np.sin(a), rng.uniform(z0, z1, n)]
    pts = np.r_[disc(6000, 0.05, 0.06, 0.0, 0.08), disc(3000, 0.015, 0.05, 0.004, 0.006), disc(1500, 0.0, 0.015, 0.005, 0.15)]
    return pts + np.array([0.0, 0.0, TOP]), pts[:, 2] + 0.001


def test_a_thing_standing_in_a_ring_is_one_object_with_it(monkeypatch):
    """Two tops (the ring's and the post's, with the floor between), both pieces on the plane:
    the post stands inside the ring's outline, so they stay one (a marker in a mug, fruit in a
    bowl); without that rule they would be apart."""
    points, h = _ring_with_post(np.random.default_rng(2))
    use = np.ones(len(h), dtype=bool)
    eye, focal = np.array([0.0, -1.0, 1.6]), 600.0
    assert split.split_part(points, h, use, 0.02, 30, eye, focal) is None
    monkeypatch.setattr(split, "INSIDE_SHARE", 2.0)  # no share of cells can reach it
    pieces = split.split_part(points, h, use, 0.02, 30, eye, focal)
    assert pieces is not None and int(pieces.max()) >= 1


def test_a_bottle_with_a_neck_is_one_object():
    """A neck rising from the shoulder is one top with it (no pass between them)."""
    det = _detect([Cyl((0.0, 0.0), 0.045, TOP, TOP + 0.16), Cyl((0.0, 0.0), 0.014, TOP + 0.16, TOP + 0.24)])
    assert len(det.objects) == 1
    assert det.objects[0].height == pytest.approx(0.24, abs=0.015)


def test_two_tops_of_which_one_is_held_stay_one_piece():
    """A tall body with a low piece against its side that does not stand on the plane (a handle
    above the table): one object. The same with that piece standing on the plane: two."""
    rng = np.random.default_rng(1)
    eye, focal = np.array([0.0, -1.0, 1.6]), 600.0
    body = np.c_[rng.uniform([0.0, 0.0], [0.10, 0.10], (3000, 2)), rng.uniform(0.0, 0.20, 3000)]
    grip = np.c_[rng.uniform([0.10, 0.03], [0.13, 0.07], (600, 2)), rng.uniform(0.06, 0.10, 600)]
    for low, pieces in ((0.06, 1), (0.003, 2)):
        grip[:, 2] = np.where(grip[:, 2] == grip[:, 2].min(), low, grip[:, 2])
        grip[:60, 2] = low
        points = np.r_[body, grip]
        points_map = points + np.array([0.0, 0.0, TOP])
        h = points[:, 2] + 0.001
        use = np.ones(len(points), dtype=bool)
        out = split.split_part(points_map, h, use, 0.02, 30, eye, focal)
        assert (1 if out is None else int(out.max()) + 1) == pieces
