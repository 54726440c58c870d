"""The planner's cloud loses the curtain of mixed pixels below the target's table, not the rims
of what stands on it."""

from types import SimpleNamespace

import numpy as np

from base_placement.core.camera import CameraIntrinsics, depth_to_points
from base_placement.observation import Target
from base_placement.pipeline import CURTAIN_BELOW, without_curtain


def frame_with_an_edge():
    """A camera 1.5 m up looking horizontally (optical z along map x): a near surface 1.0 m away
    on the image's left half, the background at 3.0 m, and a column of mixed pixels (depths
    between the two) at the edge, from above the camera's height to below it."""
    h, w = 60, 80
    k = CameraIntrinsics(w, h, 60.0, 60.0, w / 2, h / 2)
    depth = np.full((h, w), 3.0)
    depth[:, :40] = 1.0                                  # near surface on the left half
    depth[:, 40] = np.linspace(1.2, 2.8, h)              # mixed pixels along the edge
    # optical (x right, y down, z forward) -> map (x forward, y left, z up), camera at z = 1.5
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    T[2, 3] = 1.5
    return SimpleNamespace(depth=depth, intrinsics=k, T_map_camera=T, rgb=np.zeros((h, w, 3), np.uint8))


def test_mixed_pixels_below_the_surface_go_and_those_above_stay():
    frame = frame_with_an_edge()
    cloud, _ = depth_to_points(frame.depth, frame.intrinsics, frame.T_map_camera)
    target = Target(np.array([1.0, 0.0, 1.55]), (0.05, 0.05, 0.1))  # on a surface at 1.5 m
    kept, removed = without_curtain(frame, cloud, target)
    mixed, _ = depth_to_points(np.where(np.arange(80)[None, :] == 40, frame.depth, 0.0), frame.intrinsics,
                               frame.T_map_camera)
    below = mixed[:, 2] < 1.5 - CURTAIN_BELOW
    assert removed == int(below.sum()) > 0 and len(kept) == len(cloud) - removed
    # every mixed point above the cut is still there, none below it
    kept_rows = {tuple(np.round(p, 9)) for p in kept}
    assert all(tuple(np.round(p, 9)) in kept_rows for p in mixed[~below])
    assert not any(tuple(np.round(p, 9)) in kept_rows for p in mixed[below])


def test_a_frame_without_mixed_pixels_is_unchanged():
    frame = frame_with_an_edge()
    frame.depth[:, 40] = 3.0
    cloud, _ = depth_to_points(frame.depth, frame.intrinsics, frame.T_map_camera)
    kept, removed = without_curtain(frame, cloud, Target(np.array([1.0, 0.0, 1.55]), (0.05, 0.05, 0.1)))
    assert removed == 0 and kept is cloud
