"""Parts of one object that do not stand on the table by themselves (a jug's handle, seen a
finger's room off the body's wall with the bars between lost at the depth edges) are one object
with the part that holds them; two objects that each stand on the table stay two, however close."""

from __future__ import annotations

import numpy as np
import pytest

from base_placement.perception import detect_objects, merge
from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74


def _jug(yaw: float, bars: bool = True) -> list:
    """An 11.6 cm wide, 25.8 cm tall jug at the origin whose handle points at ``yaw``: a grip
    1.6 cm thick standing 2.9 cm off the wall from 5 to 23 cm up, joined to it by two bars
    (left out with ``bars=False``: what a sensor shows when it loses them at the depth edges, as
    the simulator's and real frames do)."""
    r, reach, bar = 0.058, 0.045, 0.016
    c, s = np.cos(yaw), np.sin(yaw)
    at = lambda d: (c * d, s * d)  # noqa: E731 - a point on the handle's axis
    inner, outer = r - 0.003, r + reach
    mid, half = 0.5 * (inner + outer - bar), 0.5 * (outer - bar - inner)
    parts = [Cyl((0.0, 0.0), r, TOP, TOP + 0.258), OBox((*at(outer - bar / 2), TOP + 0.14), (bar, 0.022, 0.18), yaw)]
    if bars:
        parts += [OBox((*at(mid), TOP + 0.23 - bar / 2), (2 * half, 0.022, bar), yaw),
                  OBox((*at(mid), TOP + 0.05 + bar / 2), (2 * half, 0.022, bar), yaw)]
    return parts


EYE = (0.3, -1.5, 1.45)


@pytest.mark.parametrize("bars", [True, False], ids=["bars", "grip-only"])
@pytest.mark.parametrize("yaw", [np.pi, 0.0, 2.6], ids=["left", "right", "left-behind"])
def test_a_jug_and_its_handle_are_one_object(yaw, bars):
    camera = camera_at(EYE, (0.0, 0.0, TOP + 0.1))
    depth = sensor(render(room() + _jug(yaw, bars), camera), np.random.default_rng(5))
    det = detect_objects(None, depth, camera)
    assert len(det.objects) == 1, [(o.width, o.height) for o in det.objects]
    o = det.objects[0]
    assert o.height == pytest.approx(0.258, abs=0.015)
    assert o.width >= 0.116 - 0.015


def test_without_the_held_rule_the_handle_is_an_object_of_its_own(monkeypatch):
    """The grip-only jug with the rule switched off: the grip is a detection of its own (so the
    test above tests the rule)."""
    monkeypatch.setattr(merge, "merge_held", lambda labels, *args, **kwargs: labels)
    camera = camera_at(EYE, (0.0, 0.0, TOP + 0.1))
    depth = sensor(render(room() + _jug(np.pi, bars=False), camera), np.random.default_rng(5))
    assert len(detect_objects(None, depth, camera).objects) == 2


@pytest.mark.parametrize("gap,eye", [(0.02, (0.0, -1.6, 1.3)), (0.03, (0.0, -1.6, 1.3)), (0.03, (1.2, -1.1, 1.3))],
                         ids=["2cm-across", "3cm-across", "3cm-oblique"])
def test_two_boxes_standing_close_stay_two(gap, eye):
    """A 12 cm tall box and a 5 cm low one 2-3 cm apart: each stands on the table, so the low
    one is never held by the tall one. (Seen obliquely, 2 cm apart, the low box's top edge and
    the tall box's face come within the image's join tolerance and are one part from the start.)"""
    tall = OBox((0.0, 0.0, TOP + 0.06), (0.06, 0.06, 0.12))
    low = OBox((0.03 + gap + 0.03, 0.0, TOP + 0.025), (0.06, 0.06, 0.05))
    camera = camera_at(eye, (0.0, 0.0, TOP))
    det = detect_objects(None, sensor(render(room() + [tall, low], camera), np.random.default_rng(3)), camera)
    assert len(det.objects) == 2
    assert sorted(round(o.height, 2) for o in det.objects) == pytest.approx([0.05, 0.12], abs=0.012)


def test_merge_held_joins_a_floating_part_to_the_larger_standing_one_within_reach():
    rng = np.random.default_rng(0)
    body = rng.uniform([0, 0, 0.75], [0.1, 0.1, 0.95], (400, 3))
    handle = rng.uniform([0.13, 0.04, 0.8], [0.145, 0.06, 0.93], (60, 3))   # 3 cm off the body
    far = rng.uniform([0.3, 0.0, 0.8], [0.32, 0.02, 0.9], (60, 3))          # 15 cm off anything
    labels = np.r_[np.zeros(400, int), np.ones(60, int), np.full(60, 2)]
    points = np.r_[body, handle, far]
    core = np.ones(len(points), dtype=bool)
    eye, focal = np.array([0.0, -1.5, 1.4]), 600.0
    foot = np.array([0.008, 0.05, 0.05])
    out = merge.merge_held(labels, points, core, foot, 0.02, eye, focal)
    assert out[400] == out[0] and out[-1] != out[0]
    # a part standing on the plane is never held; a part with its foot hidden (NaN) neither
    for standing in (np.array([0.008, 0.008, 0.05]), np.array([0.008, np.nan, 0.05])):
        out = merge.merge_held(labels, points, core, standing, 0.02, eye, focal)
        assert out[400] != out[0]
