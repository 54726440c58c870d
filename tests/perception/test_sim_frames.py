"""Detection on the simulator's noisy head-camera frames (a few cells and kinds; the full grid is
`base-placement eval perception`) and from the overview camera, another viewpoint."""

import numpy as np
import pytest

from base_placement.sim.perception_eval import LIMITS, evaluate_scene, match_frame, truth_objects


@pytest.mark.parametrize("cell,kind,clutter,seed", [((0, 0), "box", 0, 0), ((2, 3), "cylinder", 4, 1),
                                                    ((1, 1), "can", 4, 2)])
def test_head_camera_accuracy(cell, kind, clutter, seed):
    result = evaluate_scene(cell, kind, clutter, seed)
    assert result.error is None
    assert result.phantoms == 0 and result.splits == 0
    assert all(m.found for m in result.matches)
    target = next(m for m in result.matches if m.truth.role == "target")
    assert target.horizontal is not None
    for m in result.matches:
        for err, limit in LIMITS.items():
            value = getattr(m, err)
            assert value is None or abs(value) <= limit, (m.truth.name, err, value)


def test_overview_camera_viewpoint():
    """The fixed overview camera: 4.3 m from the table, looking down about 30 degrees."""
    from base_placement.core.camera import PinholeCamera
    from base_placement.depth_noise import DepthNoise
    from base_placement.perception import detect_objects
    from base_placement.sim import camera as sim_camera
    from base_placement.sim.scene import default_scene
    from base_placement.sim.world import build_world

    scene = default_scene(cell=(1, 2), object_kind="cylinder", clutter=3, seed=4)
    world = build_world(scene, seed=4)
    frame = sim_camera.capture(world, sim_camera.OVERVIEW_CAMERA, width=640, height=480,
                               noise=DepthNoise(), rng=np.random.default_rng(0))
    det = detect_objects(frame.rgb, frame.depth, PinholeCamera(frame.intrinsics, frame.T_map_camera))
    assert det.plane.height == pytest.approx(scene.table.height, abs=0.01)
    matches, phantoms, splits = match_frame(det, truth_objects(world, frame, "cylinder"),
                                            frame.segmentation, world)
    assert phantoms == 0 and splits == 0 and all(m.found for m in matches)
    for m in matches:  # 4.3 m away the sensor's depth noise is ~3 cm: a looser horizontal bound
        if m.horizontal is not None:
            assert m.horizontal <= 0.03 and abs(m.height) <= LIMITS["height"]
