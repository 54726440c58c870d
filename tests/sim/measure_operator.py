"""How often the virtual operator's gesture selects the intended object (not a test).

For every cell of the paper's grid and several seeds: the target in the cell, seeded clutter on
the table (2-5 items, so 3-6 objects), the robot at its seeded start pose looking at the table,
one head-camera capture; the detections are the simulator's true boxes of every object in view
(so this measures the gesture chain alone: operator placement, landmarks with noise, classifier,
selection loop, pointing ray), or with ``--perception`` the objects that
:func:`~base_placement.perception.detect_objects` finds in the structured-light depth. Prints the
success rate and the failure reasons. Run:
    PYTHONPATH=src MUJOCO_GL=egl python tests/sim/measure_operator.py [seeds per cell] [--perception] [--image]

``--image`` aims with the image ray alone (the operator unseen), as before 3D pointing.
"""

from __future__ import annotations

import os
import sys
from collections import Counter

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from base_placement.gesture.mlp import GestureClassifier
from base_placement.sim import camera as cam
from base_placement.sim.operator import movable_geoms, object_boxes, operator_selects
from base_placement.sim.scene import default_scene, start_pose
from base_placement.sim.world import build_world


class _Box:
    def __init__(self, bbox, points):
        self.bbox = tuple(float(v) for v in bbox)
        self.points = points


def _points(frame, geom: int) -> np.ndarray:
    """The map points (N, 3) of a geom's pixels in a capture (the simulator's truth)."""
    v, u = np.nonzero((frame.segmentation == geom) & (frame.depth > 0))
    K, T = frame.intrinsics, frame.T_map_camera
    z = frame.depth[v, u].astype(float)
    cam_pts = np.stack([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z], axis=1)
    return cam_pts @ T[:3, :3].T + T[:3, 3]


def main(seeds: int = 3, perception: bool = False, pointing: str = "3d") -> None:
    from base_placement.core.camera import PinholeCamera
    from base_placement.depth_noise import DepthNoise
    from base_placement.perception import detect_objects

    classifier = GestureClassifier.default()
    reasons: Counter[str] = Counter()
    used: Counter[str] = Counter()
    objects = []
    n = 0
    for cx in range(3):
        for cy in range(4):
            for s in range(seeds):
                seed = 100 * s + 4 * cx + cy
                rng = np.random.default_rng(seed)
                scene = default_scene(cell=(cx, cy), clutter=int(rng.integers(2, 6)), seed=seed, jitter=0.03)
                world = build_world(scene, robot_start=start_pose(seed, scene), seed=seed)
                cam.look_at(world, [*scene.table.centre, scene.table.height])
                if perception:
                    frame = cam.capture(world, noise=DepthNoise.profile("structured-light"),
                                        rng=np.random.default_rng([seed, 2]))
                    dets = list(detect_objects(frame.rgb, frame.depth,
                                               PinholeCamera(frame.intrinsics, frame.T_map_camera)).objects)
                else:
                    frame = cam.capture(world)
                    geoms = movable_geoms(world, scene)
                    truth = object_boxes(frame.segmentation, geoms)
                    dets = [_Box(b, _points(frame, g)) for b, g in zip(truth, geoms) if np.all(np.isfinite(b))]
                objects.append(len(dets))
                got = operator_selects(world, scene, frame, dets, np.random.default_rng([seed, 1]),
                                       classifier=classifier, pointing=pointing)
                reasons["ok" if got.intended else got.failure] += 1
                if got.selection is not None and got.selection.result.pointing:
                    used[got.selection.result.pointing] += 1
                n += 1
    ok = reasons.pop("ok", 0)
    print(f"detections: {'perception (detect_objects)' if perception else 'true boxes'}")
    print(f"{ok}/{n} selections picked the intended object ({100 * ok / n:.1f} %), "
          f"{np.mean(objects):.1f} objects in view on average")
    print("failures:", dict(reasons) or "none")
    print("aimed by:", dict(used))


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(int(args[0]) if args else 3, perception="--perception" in sys.argv,
         pointing="image" if "--image" in sys.argv else "3d")
