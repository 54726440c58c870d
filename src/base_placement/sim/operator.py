"""A virtual operator at the table who selects an object by gesture for the head camera.

The operator is the synthetic hand of :mod:`base_placement.gesture.hand_model` posed in 3D
(``map`` frame, metres): a person stands at a seeded spot beside the table, shows an open palm
(Scan) towards the robot's head camera, lowers it, then points the straight index finger at the
chosen object from the shoulder (Point). Each frame's 21 landmarks are projected through the
capture's intrinsics and ``T_map_camera`` (optical frame: x right, y down, z forward) into pixels
and get the training data's landmark noise (plus a little aiming and joint jitter), so the
classifier, the pointing ray and :func:`~base_placement.gesture.pointing.select_target` work on
what a camera would give them.

In a simulated scene (:func:`operator_selects`) the person has a body
(:mod:`base_placement.sim.operator_body`): while they point, their arm and hand are MuJoCo geoms
posed like the synthetic hand, the head camera renders them into its RGB-D frame (hiding what is
behind them), the landmarks are read back from the geoms' poses, and the hand also gets
MediaPipe-like *world* landmarks (metres about the hand, camera axes, with noise). The
selection loop then aims in 3D (:class:`~base_placement.gesture.pointing3d.Pointer3D`): the
depth at the hand places the finger, and the detection whose points its 3D ray passes closest to
by angle (with a margin over the second) is selected; with no depth at the hand it falls back to
the image ray.

Where the operator stands matters. :func:`place_operator` tries seeded spots around the table
(not between the camera and the table). Pointing in 3D (``objects`` given), a spot is kept when
the exact finger ray passes the target closer by ``min_margin_3d_deg`` (6) than any other
object's points, preferring spots whose image ray also enters the target's box first (so the
image fallback would work too). Pointing in the image, the image ray must hit the target first
even when turned by +-``min_margin_deg`` (4) and with the other boxes grown by a few pixels (a
detector's boxes are not the true ones). When no spot does, it raises
:class:`NoPointingViewError` instead of pretending.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import BasePlacementError, InvalidInputError
from base_placement.gesture import poses
from base_placement.gesture.dataset import add_angle_noise, add_pixel_noise
from base_placement.gesture.hand_model import HandPose, HandShape, hand_points
from base_placement.gesture.pointing import INDEX_FINGER, Ray2D, pointing_ray, select_target
from base_placement.gesture.pointing3d import Pointer3D, pointing_ray_3d, select_target_3d
from base_placement.gesture.selection import ClassifiedHand, GestureFrame, SelectionLoop, SelectionResult

SHOULDER_HEIGHT = (1.30, 1.45)  # m above the floor, seeded per operator
#: m from the shoulder to the middle of the index finger: the arm held out, then leaning in
#: over the table when the first does not give a clear line in the image
ARM_REACHES = (0.55, 0.65, 0.75)
MIN_HAND_GAP = 0.15             # m the finger stays away from the object it points at
#: m above (+) or below the shoulder the open palm is shown at, the first the camera sees
PALM_LIFTS = (0.05, -0.15, -0.35)
STAND_OFF = (0.30, 0.45)        # m from the table's edge
FPS = 10.0
#: MediaPipe-like world landmark errors: per-landmark noise (m) and a per-hand scale of the depth
#: offsets (MediaPipe's hand depth is estimated from one image)
WORLD_NOISE_M = 0.004
WORLD_DEPTH_SCALE = (0.85, 1.15)


class NoPointingViewError(BasePlacementError):
    """No standing spot gives an image ray that reaches the target's box before any other."""


@dataclass(frozen=True)
class CameraView:
    """What the operator is seen through: intrinsics and ``T_map_camera`` (optical -> map)."""

    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray

    def project(self, points_map: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Map points (..., 3) -> pixels (..., 2) and optical-frame depth (...,)."""
        T = np.asarray(self.T_map_camera, float)
        q = (points_map - T[:3, 3]) @ T[:3, :3]  # rigid inverse: R^T (p - t)
        z = q[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([self.intrinsics.fx * q[..., 0] / z + self.intrinsics.cx,
                           self.intrinsics.fy * q[..., 1] / z + self.intrinsics.cy], axis=-1)
        return uv, z

    @property
    def position(self) -> np.ndarray:
        return np.asarray(self.T_map_camera, float)[:3, 3]

    @property
    def size(self) -> tuple[int, int]:
        return (self.intrinsics.width, self.intrinsics.height)


@dataclass(frozen=True, eq=False)
class Operator:
    """A placed operator: where they stand (x, y), their shoulder (3,), whether they use the left
    hand, their hand's anatomy, the angular margin (degrees) of their pointing in the image and
    how far (m) from the shoulder they hold the index finger while pointing; ``margin_3d_deg`` the
    angle (degrees) by which their exact 3D finger ray passes the target closer than any other
    object (None when placed for image pointing); ``palm_lift`` (m) where they hold the open
    palm relative to the shoulder's height (lower when the head camera would not see it higher)."""

    stand: np.ndarray
    shoulder: np.ndarray
    left_handed: bool
    shape: HandShape
    margin_deg: float
    reach: float = ARM_REACHES[0]
    margin_3d_deg: float | None = None
    palm_lift: float = PALM_LIFTS[0]


def _frame_from(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal frame (3, 3) with columns a, (b orthogonalised against a), a x b'."""
    a = a / np.linalg.norm(a)
    b = b - np.dot(a, b) * a
    b = b / np.linalg.norm(b)
    return np.stack([a, b, np.cross(a, b)], axis=1)


def _one(pose: HandPose, i: int = 0) -> HandPose:
    return HandPose(*(getattr(pose, f)[i:i + 1] for f in
                      ("spread", "flex", "thumb_yaw", "thumb_lift", "thumb_flex")))


def _local_points(shape: HandShape, pose: HandPose, left: bool) -> np.ndarray:
    pts = hand_points(shape, pose)[0]
    if left:
        pts = pts * np.array([-1.0, 1.0, 1.0])
    return pts


def point_pose(rng: np.random.Generator) -> HandPose:
    """A pointing hand with a straight index finger (MCP, PIP, DIP within +-4 degrees)."""
    p = poses.point(1, rng)
    flex = p.flex.copy()
    flex[0, 0] = np.radians(rng.uniform(-4, 4, 3))
    return HandPose(p.spread, flex, p.thumb_yaw, p.thumb_lift, p.thumb_flex)


def pointing_hand(shape: HandShape, pose: HandPose, left: bool, finger_centre: np.ndarray,
                  direction: np.ndarray, palm_roll: float) -> np.ndarray:
    """Map-frame landmarks (21, 3) of a hand whose index finger (PCA line of 5-8) passes through
    ``finger_centre`` along ``direction``; the palm faces down, turned by ``palm_roll`` (rad)
    about the finger."""
    local = _local_points(shape, pose, left)
    finger = local[list(INDEX_FINGER)]
    c = finger.mean(axis=0)
    d = np.linalg.svd(finger - c)[2][0]
    d = d if np.dot(finger[-1] - finger[0], d) > 0 else -d
    u = direction / np.linalg.norm(direction)
    down = np.array([0.0, 0.0, -1.0])
    side = np.cross(u, down)
    if np.linalg.norm(side) < 1e-6:
        side = np.array([1.0, 0.0, 0.0])
    normal = math.cos(palm_roll) * _frame_from(u, down)[:, 1] + math.sin(palm_roll) * side / np.linalg.norm(side)
    R = _frame_from(u, normal) @ _frame_from(d, np.array([0.0, 0.0, 1.0])).T
    return (local - c) @ R.T + finger_centre


def open_palm(shape: HandShape, pose: HandPose, left: bool, palm_centre: np.ndarray,
              towards: np.ndarray, tilt: float, turn: float) -> np.ndarray:
    """Map-frame landmarks (21, 3) of a hand held up (fingers along +z, tipped by ``tilt`` rad),
    its palm facing ``towards`` (turned by ``turn`` rad about the vertical), centred at ``palm_centre``."""
    local = _local_points(shape, pose, left)
    centre = local[[0, 5, 9, 13, 17]].mean(axis=0)
    look = towards - palm_centre
    look[2] = 0.0
    look = look / (np.linalg.norm(look) + 1e-12)
    c, s = math.cos(turn), math.sin(turn)
    look = np.array([c * look[0] - s * look[1], s * look[0] + c * look[1], 0.0])
    up = np.array([0.0, 0.0, 1.0]) * math.cos(tilt) - look * math.sin(tilt)
    # hand frame (x, y, z) -> map: y up, z (palm normal) towards the camera
    R = np.stack([np.cross(up, look), up, look], axis=1)
    return (local - centre) @ R.T + palm_centre


def _stand_candidates(table, rng: np.random.Generator, n: int = 96) -> np.ndarray:
    """Seeded standing spots (n, 2) in ``map`` on a ring around ``table`` (a
    :class:`~base_placement.sim.scene.Table`, possibly rotated), STAND_OFF from its edges."""
    w, h = table.width, table.length
    off = rng.uniform(*STAND_OFF, n)
    s = rng.uniform(0.0, 2 * (w + h), n)  # arc length along the perimeter, table frame
    x = np.select([s < w, s < w + h, s < 2 * w + h], [s - w / 2, np.full(n, w / 2) + off,
                                                     w / 2 - (s - w - h)], -w / 2 - off)
    y = np.select([s < w, s < w + h, s < 2 * w + h], [-h / 2 - off, s - w - h / 2,
                                                     np.full(n, h / 2) + off], h / 2 - (s - 2 * w - h))
    return table.to_map(np.stack([x, y], axis=-1))


def _margin(view: CameraView, tip_uv: np.ndarray, direction_uv: np.ndarray, boxes: np.ndarray,
            target_index: int, max_deg: float = 10.0) -> float:
    """The largest angle (degrees, in 1-degree steps) by which the image ray may turn either way
    and still enter the target's box first (0 when even the exact ray does not)."""
    ok = 0.0
    for deg in np.arange(0.0, max_deg + 0.5, 1.0):
        for sign in (1.0, -1.0):
            a = math.radians(sign * deg)
            c, s = math.cos(a), math.sin(a)
            d = np.array([c * direction_uv[0] - s * direction_uv[1], s * direction_uv[0] + c * direction_uv[1]])
            if select_target(Ray2D(tip_uv, d), boxes, view.size) != target_index:
                return ok
        ok = float(deg)
    return ok


def _in_view(view: CameraView, pts: np.ndarray, border: float = 4.0) -> bool:
    uv, z = view.project(pts)
    w, h = view.size
    return bool(np.all(z > 0.2) and np.all((uv >= border) & (uv <= np.array([w, h]) - border)))


def place_operator(view: CameraView, target: np.ndarray, boxes, target_index: int,
                   table, rng: np.random.Generator, *, objects: Sequence[np.ndarray] | None = None,
                   min_margin_deg: float = 4.0, clearance_px: float = 6.0,
                   min_margin_3d_deg: float = 6.0) -> Operator:
    """A seeded operator beside the table who can point at ``target`` (3,).

    Image pointing (``objects`` None): the image ray enters ``boxes[target_index]`` before any
    other box grown by ``clearance_px``, with ``min_margin_deg`` to spare. 3D pointing
    (``objects``: map points (N_k, 3) of the same objects as ``boxes``): the exact 3D finger ray
    passes the target closer than any other object by ``min_margin_3d_deg``; spots that also
    satisfy the image rule are preferred. Raises :class:`NoPointingViewError` when no spot
    around the table allows it."""
    boxes = np.asarray(boxes, float).reshape(-1, 4)
    if not 0 <= target_index < len(boxes):
        raise InvalidInputError(f"target_index {target_index} is not one of the {len(boxes)} boxes")
    if objects is not None and len(objects) != len(boxes):
        raise InvalidInputError(f"{len(objects)} object point sets for {len(boxes)} boxes")
    # A detector's boxes are not the true ones (a box grows over a neighbour's edge, noise widens
    # it): judge the line against the other boxes grown by clearance_px.
    others = np.arange(len(boxes)) != target_index
    boxes = boxes.copy()
    boxes[others] += np.array([-1.0, -1.0, 1.0, 1.0]) * clearance_px
    target = np.asarray(target, float)
    left = bool(rng.random() < 0.15)
    shape = HandShape.sample(1, rng)
    height = rng.uniform(*SHOULDER_HEIGHT)
    pose = point_pose(rng)
    scan_pose = _one(poses.scan(1, rng))
    centre = np.asarray(table.centre, float)
    cam_dir = view.position[:2] - centre
    cam_dir = cam_dir / (np.linalg.norm(cam_dir) + 1e-12)
    best: list[tuple[bool, float, Operator]] = []
    for stand in _stand_candidates(table, rng):
        away = stand - centre
        if np.dot(away / np.linalg.norm(away), cam_dir) > 0.5:  # would stand between robot and table
            continue
        shoulder = np.array([stand[0], stand[1], height])
        u = target - shoulder
        dist = float(np.linalg.norm(u))
        u /= dist
        lift = next((h for h in PALM_LIFTS if _in_view(view, open_palm(
            shape, scan_pose, left, shoulder + np.array([0, 0, h]) + 0.4 * _horizontal(target - shoulder),
            view.position, 0.0, 0.0))), None)
        if lift is None:
            continue
        t_uv, _ = view.project(target)
        # the most natural reach that gives a clear line (near the object, the hand stays short of it)
        for reach in sorted({min(r, dist - MIN_HAND_GAP) for r in ARM_REACHES}):
            if reach < 0.3:
                continue
            hand = pointing_hand(shape, pose, left, shoulder + reach * u, u, 0.0)
            if not _in_view(view, hand):
                continue
            uv, _ = view.project(hand)
            ray = pointing_ray(uv)
            # the exact image ray goes through the target's projection; use it as the reference
            d = t_uv - ray.origin
            if np.dot(d, ray.direction) <= 0 or np.linalg.norm(d) < 1.0:
                continue
            m = _margin(view, ray.origin, d / np.linalg.norm(d), boxes, target_index)
            m3 = None
            if objects is not None:
                aim = select_target_3d(pointing_ray_3d(hand), objects, plane_z=table.height,
                                       margin_deg=min_margin_3d_deg)
                if aim.index != target_index:
                    continue
                m3 = aim.margin_deg
            elif m < min_margin_deg:
                continue
            size_px = float(np.linalg.norm(uv[8] - uv[5]))  # the index finger's length in the image
            best.append((m >= min_margin_deg, size_px, Operator(stand, shoulder, left, shape, m, reach, m3, lift)))
            break
    if not best:
        raise NoPointingViewError(
            "no spot around the table lets the operator's finger line reach the target "
            + ("clear of the other objects" if objects is not None else
               "box before the other objects' boxes in the head camera's image"))
    # spots where the image ray works too come first; among them the seed chooses one where the
    # hand looks largest (nearest the camera): a hand of a few pixels is where noise hurts most
    if any(b[0] for b in best):
        best = [b for b in best if b[0]]
    sizes = np.array([b[1] for b in best])
    top = [b[2] for b in best if b[1] >= np.quantile(sizes, 0.5)]
    return top[int(rng.integers(len(top)))]


def _horizontal(v: np.ndarray) -> np.ndarray:
    h = np.array([v[0], v[1], 0.0])
    return h / (np.linalg.norm(h) + 1e-12)


@dataclass(frozen=True, eq=False)
class OperatorFrame:
    """One frame of the operator: ``time_s``, what they are doing (``phase``: idle, scan,
    lowering, point), the hand's landmarks in pixels (None when no hand is up), the true 3D
    landmarks ``points`` (21, 3) map frame, and MediaPipe-like ``world`` landmarks (21, 3):
    metres about the hand's centre along the camera's optical axes, with noise."""

    time_s: float
    phase: str
    landmarks: np.ndarray | None
    points: np.ndarray | None = None
    world: np.ndarray | None = None


def operator_frames(op: Operator, view: CameraView, target: np.ndarray, rng: np.random.Generator, *,
                    idle_s: float = 0.5, scan_s: float = 1.2, lower_s: float = 0.4, point_s: float = 3.0,
                    aim_sigma_deg: float = 1.0, noise: bool = True,
                    embody: Callable[[np.ndarray], np.ndarray] | None = None) -> list[OperatorFrame]:
    """The operator's gesture sequence at :data:`FPS`: no hand, Scan, a half-open hand, Point.
    With ``noise`` each frame gets joint-angle jitter (3 degrees), aiming jitter and the training
    data's landmark noise. ``embody`` maps each frame's map-frame landmarks (21, 3) through the
    operator's body (posed, then read back) before they are projected."""
    target = np.asarray(target, float)
    frames: list[OperatorFrame] = []
    t = 0.0
    phases = (("idle", idle_s), ("scan", scan_s), ("lowering", lower_s), ("point", point_s))
    base = {"scan": _one(poses.scan(1, rng)), "lowering": _one(poses.half_open(1, rng)),
            "point": point_pose(rng)}
    horiz = _horizontal(target - op.shoulder)
    tilt, turn = rng.uniform(-0.25, 0.25), rng.uniform(-0.35, 0.35)
    roll = rng.uniform(-1.0, 1.0)
    for phase, duration in phases:
        for _ in range(int(round(duration * FPS))):
            if phase == "idle":
                frames.append(OperatorFrame(t, phase, None))
                t += 1.0 / FPS
                continue
            pose = base[phase]
            if noise:
                pose = add_angle_noise(pose, rng, sigma_deg=3.0)
            if phase == "point":
                pose = HandPose(pose.spread, np.concatenate([base["point"].flex[:, :1], pose.flex[:, 1:]], 1),
                                pose.thumb_yaw, pose.thumb_lift, pose.thumb_flex)
                u = target - op.shoulder
                u /= np.linalg.norm(u)
                if noise:
                    u = _jitter_direction(u, math.radians(aim_sigma_deg), rng)
                pts = pointing_hand(op.shape, pose, op.left_handed, op.shoulder + op.reach * u, u, roll)
            else:
                centre = op.shoulder + np.array([0.0, 0.0, op.palm_lift - (0.0 if phase == "scan" else 0.2)]) + 0.4 * horiz
                pts = open_palm(op.shape, pose, op.left_handed, centre, view.position, tilt, turn)
            if embody is not None:
                pts = embody(pts)
            uv, _ = view.project(pts)
            if noise:
                uv = add_pixel_noise(uv[None], rng)[0]
            frames.append(OperatorFrame(t, phase, uv, pts, world_landmarks(view, pts, rng if noise else None)))
            t += 1.0 / FPS
    return frames


def world_landmarks(view: CameraView, points_map: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
    """MediaPipe-like world landmarks (21, 3) of a hand at ``points_map``: the optical-frame
    points about their centre; with ``rng``, their depth offsets scaled by a per-hand factor in
    :data:`WORLD_DEPTH_SCALE` and Gaussian noise of :data:`WORLD_NOISE_M` on every coordinate."""
    T = np.asarray(view.T_map_camera, float)
    q = (np.asarray(points_map, float) - T[:3, 3]) @ T[:3, :3]
    w = q - q.mean(axis=0)
    if rng is not None:
        w[:, 2] *= rng.uniform(*WORLD_DEPTH_SCALE)
        w = w + rng.normal(0.0, WORLD_NOISE_M, w.shape)
    return w


def _jitter_direction(u: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    a = _frame_from(u, np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0]))
    e = rng.normal(0.0, sigma, 2)
    v = u + e[0] * a[:, 1] + e[1] * a[:, 2]
    return v / np.linalg.norm(v)


def classify_frames(frames: Sequence[OperatorFrame], classifier,
                    depth: Callable[[OperatorFrame], np.ndarray | None] = lambda f: None) -> list[GestureFrame]:
    """The operator's frames as the selection loop sees them (label, confidence, landmarks and
    world landmarks per hand; ``depth(frame)`` the frame's depth image, if any)."""
    seen = [f for f in frames if f.landmarks is not None]
    labels, conf = classifier.classify_batch(np.stack([f.landmarks for f in seen])) if seen else ([], [])
    result = dict(zip(map(id, seen), zip(labels, conf)))
    out = []
    for f in frames:
        if f.landmarks is None:
            out.append(GestureFrame(f.time_s, ()))
        else:
            label, c = result[id(f)]
            out.append(GestureFrame(f.time_s, (ClassifiedHand(label, float(c), f.landmarks, f.world),), depth(f)))
    return out


@dataclass(frozen=True, eq=False)
class GestureSelection:
    """The loop's result plus the operator and their frames (for figures and reports), and the
    head camera's frame of the pointing operator (``pointing_frame``, a
    :class:`~base_placement.sim.camera.Capture` with their body in it, or None)."""

    result: SelectionResult
    operator: Operator | None
    frames: tuple[OperatorFrame, ...]
    labels: tuple[str, ...]
    pointing_frame: object | None = None


def select_by_gesture(view: CameraView, target: np.ndarray, truth_boxes, target_index: int,
                      table, detect: Callable[[], Sequence],
                      rng: np.random.Generator, *, classifier=None, noise: bool = True,
                      objects: Sequence[np.ndarray] | None = None, pointer: Pointer3D | None = None,
                      render: Callable[[Operator, OperatorFrame], object] | None = None,
                      embody: Callable[[Operator, np.ndarray], np.ndarray] | None = None) -> GestureSelection:
    """Place an operator who points at ``target``, play their gestures through the classifier and
    the selection loop, and return what the loop selected among ``detect()``'s detections.

    ``truth_boxes``/``target_index`` (and ``objects``, the true objects' map points, for 3D
    pointing) only choose where the operator stands; the selection itself sees nothing but
    ``detect()``'s detections. With a ``pointer`` the loop aims in 3D; ``render(operator,
    frame)`` returns the head camera's capture of the operator posed as in the first pointing
    frame (its depth is then every pointing frame's depth: the arm is held still while pointing);
    ``embody(operator, points)`` maps each frame's 3D landmarks to where a body carries them.
    """
    from base_placement.gesture.mlp import GestureClassifier

    classifier = classifier or GestureClassifier.default()
    op = place_operator(view, target, truth_boxes, target_index, table, rng, objects=objects)
    frames = operator_frames(op, view, target, rng, noise=noise,
                             embody=None if embody is None else (lambda pts: embody(op, pts)))
    shot = None
    if render is not None:
        shot = render(op, next(f for f in frames if f.phase == "point"))
    gframes = classify_frames(frames, classifier,
                              depth=lambda f: shot.depth if shot is not None and f.phase == "point" else None)
    loop = SelectionLoop(detect=detect, image_size=view.size, timeout_s=10.0, pointer=pointer)
    result = loop.run(gframes)
    return GestureSelection(result, op, tuple(frames), tuple(f.label for f in gframes), shot)


def object_boxes(segmentation: np.ndarray, geom_ids: Sequence[int]) -> np.ndarray:
    """Tight pixel boxes (K, 4) (u0, v0, u1, v1) of geoms in a segmentation image, inclusive pixel
    indices as perception's ``DetectedObject.bbox`` (NaN rows for geoms not in view)."""
    seg = np.asarray(segmentation)
    out = np.full((len(geom_ids), 4), np.nan)
    for k, g in enumerate(geom_ids):  # one vectorised mask per object
        v, u = np.nonzero(seg == g)
        if u.size:
            out[k] = (u.min(), v.min(), u.max(), v.max())
    return out


def box_iou(a, b) -> float:
    """Intersection over union of two boxes (u0, v0, u1, v1)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return float(inter / union) if union > 0 else 0.0


@dataclass(frozen=True, eq=False)
class SceneGesture:
    """The operator's selection in a simulated scene: the loop's outcome, whether the selected
    detection is the intended object (:func:`is_intended`), and the true boxes (K, 4) of the movable things on the table (the target's first)."""

    selection: GestureSelection | None
    truth_boxes: np.ndarray
    intended: bool
    failure: str | None

    @property
    def detection(self):
        return None if self.selection is None else self.selection.result.detection


def movable_geoms(world, scene) -> list[int]:
    """MuJoCo geom ids of the target, the other objects and the clutter (target first)."""
    import mujoco

    names = [o.body_name for o in scene.all_objects] + [f"clutter_{i}" for i in range(len(scene.clutter))]
    return [int(mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, n)) for n in names]


def _geom_points(capture, geom_ids: Sequence[int], T_map_camera: np.ndarray,
                 above: float = -np.inf) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per geom, its pixels (N, 2) (u, v) and their map points (N, 3) in ``capture`` (the exact
    depth when the capture has it), keeping only points higher than ``above`` (m, map z)."""
    depth = capture.depth_clean if getattr(capture, "depth_clean", None) is not None else capture.depth
    K, T = capture.intrinsics, np.asarray(T_map_camera, float)
    out = []
    for g in geom_ids:  # one vectorised mask per geom
        v, u = np.nonzero((capture.segmentation == g) & (depth > 0))
        z = depth[v, u].astype(float)
        cam = np.stack([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z], axis=1)
        pts = cam @ T[:3, :3].T + T[:3, 3]
        keep = pts[:, 2] > above
        out.append((np.stack([u, v], axis=1)[keep].astype(float), pts[keep]))
    return out


def _boxes_above(capture, geom_ids: Sequence[int], height: float,
                 T_map_camera: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Boxes (K, 4) and map points of the geoms' pixels whose 3D point lies above ``height``
    (m, map z): the part of a chair back that rises over the table top, which is what a
    detector could report."""
    rows, points = [], []
    for uv, pts in _geom_points(capture, geom_ids, T_map_camera, above=height):
        if len(uv):
            rows.append((*uv.min(axis=0), *uv.max(axis=0)))
            points.append(pts)
    return np.array(rows, float).reshape(-1, 4), points


def chair_back_geoms(world, scene) -> list[int]:
    """Geom ids of the chairs' backs: they rise above the table top, so a detector may report
    them, and the operator's line must clear them too."""
    import mujoco

    ids = [int(mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, f"chair_{i}_back"))
           for i in range(len(scene.chairs))]
    return [i for i in ids if i >= 0]


def operator_selects(world, scene, capture, detections: Sequence, rng: np.random.Generator, *,
                     classifier=None, noise: bool = True, T_map_camera: np.ndarray | None = None,
                     pointing: str = "3d") -> SceneGesture:
    """The virtual operator points the robot at ``scene.target`` in ``capture`` (a head camera
    frame with its segmentation), choosing among ``detections`` (anything with a ``bbox``; with
    map ``points`` too for 3D pointing).

    The operator's hand is projected with ``T_map_camera`` (default the capture's): pass the
    camera's *true* pose when the capture carries the robot's believed one, since the person
    stands in the real world and the image is taken from where the camera really is.

    ``pointing="3d"`` (when the world has the operator's body and the detections have points):
    the body is posed in every frame and the landmarks are read back from it, the head camera
    renders the pointing operator (with the capture's depth model), and the loop aims the
    depth-lifted finger in 3D in the capture's (believed) map frame. ``"image"``: the image ray
    alone, the body unseen.

    Failure reasons: ``target_not_visible`` (the target has no pixels), ``no_pointing_view``
    (no spot around the table lets the finger line reach the target first),
    ``object_not_detected`` (no detection is the target: perception missed it, so whatever the
    loop did could not be right), ``no_selection`` (the loop was cancelled, timed out or ran out
    of frames), ``wrong_object`` (it selected a detection that is not the target).
    """
    from base_placement.sim import operator_body as body

    if pointing not in ("3d", "image"):
        raise InvalidInputError(f"pointing must be 3d or image, got {pointing!r}")
    geoms = movable_geoms(world, scene)
    truth = object_boxes(capture.segmentation, geoms)
    visible = np.all(np.isfinite(truth), axis=1)
    if not visible[0]:
        return SceneGesture(None, truth, False, "target_not_visible")
    T_true = capture.T_map_camera if T_map_camera is None else T_map_camera
    backs, back_points = _boxes_above(capture, chair_back_geoms(world, scene), scene.table.height + 0.01, T_true)
    view = CameraView(capture.intrinsics, T_true)
    target = world.object_position(scene.target.name)
    # the operator (a person) sees the true scene: they stand where their pointing is unambiguous
    keep = np.flatnonzero(visible)
    three_d = (pointing == "3d" and body.has_body(world.model)
               and all(hasattr(d, "points") for d in detections))
    kw = {}
    if three_d:
        points = _geom_points(capture, [geoms[k] for k in keep], T_true)
        kw = {"objects": [p for _, p in points] + back_points,
              "pointer": Pointer3D(capture.intrinsics, capture.T_map_camera, scene_depth=capture.depth),
              "render": lambda op, f: _render_pointing(world, capture, op, f, target, rng),
              "embody": lambda op, pts: _embodied(world, op, pts, target)}
    try:
        sel = select_by_gesture(view, target, np.vstack([truth[keep], backs]), 0, scene.table,
                                detect=lambda: list(detections), rng=rng, classifier=classifier, noise=noise, **kw)
    except NoPointingViewError:
        return SceneGesture(None, truth, False, "no_pointing_view")
    if not any(is_intended(d, capture.segmentation, geoms[0], truth[0]) for d in detections):
        # perception missed the target: no selection could be right (as with --select cell)
        return SceneGesture(sel, truth, False, "object_not_detected")
    if not sel.result.selected:
        return SceneGesture(sel, truth, False, "no_selection")
    ok = is_intended(sel.result.detection, capture.segmentation, geoms[0], truth[0])
    return SceneGesture(sel, truth, ok, None if ok else "wrong_object")


def _body_pose(op: Operator, points: np.ndarray, target: np.ndarray):
    from base_placement.sim import operator_body as body

    return body.BodyPose(points, op.shoulder, body.body_base(op.shoulder, target - op.shoulder, op.left_handed))


def _embodied(world, op: Operator, points: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The hand's landmarks as the operator's body geoms carry them: pose the body, read back."""
    from base_placement.sim import operator_body as body

    with body.posed(world, _body_pose(op, points, target)):
        return body.body_landmarks(world)


def _render_pointing(world, capture, op: Operator, frame: OperatorFrame, target: np.ndarray,
                     rng: np.random.Generator):
    """The head camera's frame (a Capture) with the operator's body posed as in ``frame``, through
    the capture's depth model."""
    from base_placement.sim import camera as cam
    from base_placement.sim import operator_body as body

    with body.posed(world, _body_pose(op, frame.points, target)):
        return cam.capture(world, capture.camera, width=capture.intrinsics.width,
                           height=capture.intrinsics.height, raycast=capture.raycast,
                           noise=capture.noise, rng=rng if capture.noise is not None else None)


def is_intended(detection, segmentation: np.ndarray, target_geom: int, target_box) -> bool:
    """Whether a detection is the target: most of its mask's pixels are the target's in the
    simulator's segmentation (as perception's evaluation matches), or, for a detection with no
    mask, its box overlaps the target's true box with IoU >= 0.3."""
    mask = getattr(detection, "mask", None)
    if mask is not None and np.shape(mask) == np.shape(segmentation) and np.any(mask):
        return bool(np.mean(np.asarray(segmentation)[np.asarray(mask, bool)] == target_geom) > 0.5)
    box = detection.bbox if hasattr(detection, "bbox") else detection
    return box_iou(box, target_box) >= 0.3


class OperatorSelector:
    """The pipeline's target-selection step by gesture (a
    :data:`~base_placement.pipeline.Selector`): the virtual operator points at the scene's target
    and the selection loop picks among perception's detections in the frame.

    Returns the selected detection when it is the intended object, else None; :attr:`last` keeps
    the whole :class:`SceneGesture` (its ``failure`` says why: ``wrong_object``,
    ``no_selection``, ``no_pointing_view``, ``target_not_visible``, ``object_not_detected``)
    for the report and figure.
    """

    def __init__(self, world, scene, rng: np.random.Generator, *, classifier=None, noise: bool = True,
                 pointing: str = "3d") -> None:
        self.world, self.scene, self.rng = world, scene, rng
        self.classifier, self.noise, self.pointing = classifier, noise, pointing
        self.last: SceneGesture | None = None

    def __call__(self, detections, frame):
        from base_placement.sim.camera import camera_pose

        objects = list(getattr(detections, "objects", detections))
        self.last = operator_selects(self.world, self.scene, frame, objects, self.rng,
                                     classifier=self.classifier, noise=self.noise,
                                     T_map_camera=camera_pose(self.world), pointing=self.pointing)
        return self.last.detection if self.last.intended else None
