"""How much of a box a depth image sees: the silhouette's pixels against a reference ray cast, a
box in front hiding it, a box behind not, unknown pixels, and boxes out of view."""

import math

import numpy as np
import pytest

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidInputError
from base_placement.core.occlusion import box_occlusion
from tests.perception.scenes import OBox, camera_at, render, room

TOP = 0.74
BOX = OBox((0.1, -0.2, TOP + 0.05), (0.06, 0.04, 0.10), yaw=0.4)
CAM = camera_at((0.3, -2.0, 1.1), np.array(BOX.centre), 320, 240)


def _occlusion(shapes, box=BOX, cam=CAM):
    depth = render(room() + shapes, cam)
    return box_occlusion(depth, cam.intrinsics, cam.T_map_camera, box.centre, box.size, box.yaw), depth


def test_the_silhouette_is_the_pixels_whose_rays_meet_the_box():
    occ, _ = _occlusion([BOX])
    alone = render([BOX], CAM)  # the box alone: its pixels are those with a depth
    assert occ.silhouette == int((alone > 0).sum()) and occ.hidden == 0 and occ.unknown == 0
    assert occ.hidden_share == 0.0


def test_a_box_in_front_hides_it_and_one_behind_does_not():
    front = OBox((0.1, -0.45, TOP + 0.2), (0.3, 0.05, 0.4))
    behind = OBox((0.1, 0.1, TOP + 0.2), (0.3, 0.05, 0.4))
    hidden, _ = _occlusion([BOX, front])
    assert hidden.hidden_share == pytest.approx(1.0)
    seen, _ = _occlusion([BOX, behind])
    assert seen.hidden == 0
    # a low one in front hides the lower part only: the pixels where it is nearer than the box
    low = OBox((0.1, -0.45, TOP + 0.03), (0.3, 0.05, 0.06))
    part, _ = _occlusion([BOX, low])
    d_box, d_low = render([BOX], CAM), render([low], CAM)
    reference = (d_box > 0) & (d_low > 0) & (d_low < d_box - 0.03)
    assert part.hidden == int(reference.sum()) and 0.1 < part.hidden_share < 0.8


def test_pixels_without_depth_are_unknown_not_hidden():
    depth = render(room() + [BOX], CAM)
    depth[::2] = 0.0
    depth[1::4] = np.nan
    occ = box_occlusion(depth, CAM.intrinsics, CAM.T_map_camera, BOX.centre, BOX.size, BOX.yaw)
    assert occ.unknown > 0 and occ.hidden == 0 and occ.hidden_share == 0.0


def test_a_box_out_of_view_or_behind_the_camera_has_no_silhouette():
    behind = OBox((0.3, -3.0, 1.0), (0.1, 0.1, 0.1))
    occ, _ = _occlusion([], box=behind)
    assert occ.silhouette == 0 and occ.hidden_share == 0.0
    aside = OBox((5.0, -2.0, 1.0), (0.1, 0.1, 0.1))
    assert _occlusion([], box=aside)[0].silhouette == 0


def test_bad_inputs_are_refused():
    depth = np.zeros((10, 10))
    with pytest.raises(InvalidInputError, match="depth image"):
        box_occlusion(depth, CAM.intrinsics, CAM.T_map_camera, BOX.centre, BOX.size)
    depth = np.zeros((240, 320))
    for size in ((0.0, 0.1, 0.1), (math.nan, 0.1, 0.1)):
        with pytest.raises(InvalidInputError, match="positive size"):
            box_occlusion(depth, CAM.intrinsics, CAM.T_map_camera, BOX.centre, size)
