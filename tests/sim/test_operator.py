"""The virtual operator selects the intended object among three by gesture, with noise on."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from base_placement.gesture.mlp import GestureClassifier
from base_placement.gesture.pointing import pointing_ray, select_target
from base_placement.sim import camera as cam
from base_placement.sim.operator import (
    CameraView,
    NoPointingViewError,
    object_boxes,
    operator_frames,
    place_operator,
    select_by_gesture,
)
from base_placement.sim.scene import GraspObject, cell_position, default_scene
from base_placement.sim.world import build_world


@pytest.fixture(scope="module")
def table_scene():
    scene = default_scene(cell=(1, 1), seed=0)
    scene = replace(scene, objects=(GraspObject.of_kind("cylinder", cell_position(0, 2), name="cyl"),
                                    GraspObject.of_kind("can", cell_position(2, 1), name="can")))
    world = build_world(scene, seed=0)
    cam.look_at(world, [0.0, 0.0, 0.74])
    frame = cam.capture(world)
    ids = [mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, o.body_name) for o in scene.all_objects]
    boxes = object_boxes(frame.segmentation, ids)
    assert np.all(np.isfinite(boxes))
    positions = [world.object_position(o.name) for o in scene.all_objects]
    return scene, CameraView(frame.intrinsics, frame.T_map_camera), boxes, positions


@pytest.mark.parametrize("target", [0, 1, 2])
def test_operator_selects_the_intended_object_among_three(table_scene, target):
    scene, view, boxes, positions = table_scene
    classifier = GestureClassifier.default()
    for trial in range(2):
        rng = np.random.default_rng([7, target, trial])
        sel = select_by_gesture(view, positions[target], boxes, target, scene.table,
                                detect=lambda: [tuple(b) for b in boxes], rng=rng, classifier=classifier)
        r = sel.result
        assert r.status == "selected", (r.reason, sel.labels)
        assert r.index == target
        assert [e.state for e in r.events][:2] == ["wait_scan", "wait_point"]
        assert "scan" in sel.labels and "point" in sel.labels


def test_exact_image_ray_goes_through_the_target_first(table_scene):
    scene, view, boxes, positions = table_scene
    for target in range(3):
        rng = np.random.default_rng(target)
        op = place_operator(view, positions[target], boxes, target, scene.table, rng)
        assert op.margin_deg >= 3.0
        frames = operator_frames(op, view, positions[target], rng, noise=False)
        point = [f for f in frames if f.phase == "point"]
        assert point and all(f.landmarks is not None for f in point)
        for f in point:
            assert select_target(pointing_ray(f.landmarks), boxes, view.size) == target
        # the operator stands beside the table, not on it
        local = scene.table.to_local(op.stand)
        assert abs(local[0]) > scene.table.width / 2 + 0.25 or abs(local[1]) > scene.table.length / 2 + 0.25


def test_impossible_geometry_is_reported(table_scene):
    scene, view, boxes, positions = table_scene
    # a box covering the whole image in front of every other one: no ray reaches the target first
    blocker = np.vstack([boxes, [0, 0, view.size[0], view.size[1]]])
    with pytest.raises(NoPointingViewError):
        place_operator(view, positions[0], blocker, 0, scene.table, np.random.default_rng(0))


def test_operator_selects_in_a_captured_scene_and_flags_wrong_objects(table_scene):
    from base_placement.sim.operator import box_iou, operator_selects

    scene = table_scene[0]
    world = build_world(scene, seed=0)
    cam.look_at(world, [0.0, 0.0, 0.74])
    frame = cam.capture(world)
    truth = table_scene[2]

    class Det:
        def __init__(self, bbox):
            self.bbox = tuple(bbox)

    dets = [Det(b + np.array([-1, -1, 1, 1])) for b in truth[::-1]]  # detector order differs
    got = operator_selects(world, scene, frame, dets, np.random.default_rng(3))
    assert got.failure is None and got.intended
    assert box_iou(got.detection.bbox, truth[0]) > 0.8
    # if the detector missed the target, whatever is selected is the wrong object (or nothing)
    missed = operator_selects(world, scene, frame, dets[:2], np.random.default_rng(3))
    assert not missed.intended and missed.failure == "object_not_detected"
    assert box_iou((0, 0, 10, 10), (5, 0, 15, 10)) == pytest.approx(1 / 3)


def test_stand_spots_ring_a_rotated_table():
    from base_placement.sim.operator import _stand_candidates
    from base_placement.sim.scene import Table

    table = Table(centre=(1.0, -0.5), yaw=0.7)
    spots = _stand_candidates(table, np.random.default_rng(0), n=200)
    local = table.to_local(spots)
    outside = np.maximum(np.abs(local[:, 0]) - table.width / 2, np.abs(local[:, 1]) - table.length / 2)
    assert np.all((outside >= 0.299) & (outside <= 0.451))


def test_operator_points_in_3d_with_a_body_in_the_frame(table_scene):
    from base_placement.sim.operator import operator_selects
    from base_placement.sim.operator_body import body_geom_ids

    scene = table_scene[0]
    world = build_world(scene, seed=0)
    cam.look_at(world, [0.0, 0.0, 0.74])
    frame = cam.capture(world)
    truth = table_scene[2]

    class Det:
        def __init__(self, bbox, geom):
            self.bbox = tuple(bbox)
            v, u = np.nonzero(frame.segmentation == geom)
            z = frame.depth[v, u].astype(float)
            K, T = frame.intrinsics, frame.T_map_camera
            c = np.stack([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z], axis=1)
            self.points = c @ T[:3, :3].T + T[:3, 3]

    ids = [mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, o.body_name) for o in scene.all_objects]
    dets = [Det(b, g) for b, g in zip(truth[::-1], ids[::-1])]
    got = operator_selects(world, scene, frame, dets, np.random.default_rng(5))
    assert got.failure is None and got.intended
    r = got.selection.result
    assert r.pointing == "3d" and r.ray3d is not None and "3d ray" in r.reason
    shot = got.selection.pointing_frame
    assert np.isin(shot.segmentation, body_geom_ids(world.model)).sum() > 100  # the person is in view
    assert not np.isin(cam.capture(world).segmentation, body_geom_ids(world.model)).any()  # and gone after
    # the same scene aimed in the image alone still works
    img = operator_selects(world, scene, frame, dets, np.random.default_rng(5), pointing="image")
    assert img.intended and img.selection.result.pointing == "image"
