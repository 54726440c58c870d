"""Handled mugs and jugs in the simulator (opt-in: no scenario has them unless asked), and
detection on frames with them: a vessel and its handle are one detection of the right size."""

from __future__ import annotations

import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.sim.perception_eval import LIMITS, evaluate_scene
from base_placement.sim.scene import CELLS, default_scene, random_scene, scene_mjcf, with_vessels


def test_scenes_have_no_vessels_unless_asked():
    for scene in (default_scene(cell=(1, 2), clutter=4, seed=3, jitter=0.03), random_scene(5)):
        assert scene.vessels == () and "vessel_" not in scene_mjcf(scene).worldbody
        assert with_vessels(scene, 0, 3) is scene


def test_vessels_are_added_beside_the_same_scene():
    scene = default_scene(cell=(0, 1), clutter=3, seed=7, jitter=0.03)
    more = with_vessels(scene, 2, 7)
    assert [v.kind for v in more.vessels] == ["mug", "jug"]
    assert more.target == scene.target and more.clutter == scene.clutter and more.chairs == scene.chairs
    assert with_vessels(scene, 2, 7) == more  # seeded
    body = scene_mjcf(more).worldbody
    for i in range(2):
        for geom in ("", "_handle_top", "_handle_bottom", "_handle_grip"):
            assert f'name="vessel_{i}{geom}"' in body
    with pytest.raises(InvalidParameterError, match="vessel count"):
        with_vessels(scene, 5, 7)


@pytest.mark.parametrize("index", [8, 6], ids=["jug-cell-2-2", "mug-cell-0-2"])
def test_a_handled_vessel_in_a_simulator_frame_is_one_detection(index):
    """Frames in which the handle came out as a detection of its own (a jug's grip 1.6 cm wide
    and 22 cm tall, a mug's 2.5 cm wide piece) before parts held up by another were joined."""
    result = evaluate_scene(CELLS[index], "box", 2, 100 + index, vessels=2)
    assert result.error is None and result.splits == 0 and result.phantoms == 0
    vessels = [m for m in result.matches if m.truth.role == "vessel"]
    assert vessels and all(m.found for m in vessels)
    for m in vessels:
        for err in ("horizontal", "height", "width"):
            value = getattr(m, err)
            assert value is None or abs(value) <= LIMITS[err], (m.truth.name, err, value)
