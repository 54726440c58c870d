"""``base-placement eval perception``: how well :func:`~base_placement.perception.detect_objects`
measures the simulator's objects, on the head camera's (noisy) frames.

For every grid cell, target kind and clutter count, a seeded scene is built (the target jittered
in its cell, the robot at a seeded start pose), the head is pointed at the table and one frame is
captured through the depth sensor model. Detection sees only the RGB-D frame and the camera; the
ground truth comes from the simulator: each movable object's geom pose and size, and its pixels
in the segmentation image (which detection never sees), counted where the sensor returned depth.

Matching is by pixels, not by distance: a detection belongs to the object that owns most of its
pixels (in the segmentation), a detection made mostly of other pixels (table, walls) is a
*phantom*, and a second detection of the same object a *split*. An object must be found when it
has at least ``MIN_VISIBLE_PX`` visible pixels, and, when another object hides part of it, it is
seen at least ``MIN_VISIBLE_WIDTH_PX`` pixels wide (its silhouette, in some image row): an object
hidden behind another but for a strip narrower than that, with a nearer surface on one side and a
farther one on the other, is within the flying-pixel window
(:data:`~base_placement.perception.phantoms.FLY_WINDOW`) of both in nearly every pixel, and the
sensor drops a pixel at each depth edge; what is left looks, in depth alone, like the curtains of
mixed pixels at silhouettes that the phantom rules must reject on real sensors. Such an object is
not required, but counted when found. Errors are measured on the objects seen whole (not
touching the image border, not hidden in part behind another object): horizontal distance of the
footprint centre, height of the top above the table, and width against the true extent across
the camera's line of sight (for a box ``w |cos a| + d |sin a|`` at relative yaw ``a``, for a
cylinder its diameter). Map frame, metres.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

MIN_VISIBLE_PX = 30
#: ... and, when partly hidden by another object, seen at least this wide (pixels, in an image row).
MIN_VISIBLE_WIDTH_PX = 5
#: A detection owns an object when more than this share of its pixels are the object's.
OWN_SHARE = 0.5
#: Requirements of issue 7 (metres).
LIMITS = {"horizontal": 0.02, "height": 0.015, "width": 0.015}
KINDS = ("box", "cylinder", "can")
#: The handled vessels' kinds (opt-in: ``vessels`` > 0), each its own row.
VESSEL_KINDS = ("mug", "jug")


@dataclass(frozen=True)
class TruthObject:
    """A movable object as the simulator knows it: ``role`` target | clutter | vessel, ``kind``
    (the target's kind, ``clutter``, or the vessel's ``mug`` | ``jug``), geom centre (3,), ``extent`` across the line of sight,
    ``height`` of its top above the table, visible pixels (with depth), whether it is seen whole,
    ``width_px`` its silhouette's greatest width in an image row (pixels), whether another
    object hides part of it (``occluded``), and a second reading of its centre, if it has one
    (a handled vessel's: the horizontal error is to the nearer reading)."""

    name: str
    role: str
    kind: str
    centre: np.ndarray
    extent: float
    height: float
    pixels: int
    whole: bool
    width_px: int = 0
    occluded: bool = False
    second_centre: np.ndarray | None = None

    @property
    def required(self) -> bool:
        """Whether detection must find it: enough pixels with depth, and unless another object
        hides all but a strip of it, seen wide enough (see the module docstring)."""
        return self.pixels >= MIN_VISIBLE_PX and (self.width_px >= MIN_VISIBLE_WIDTH_PX or not self.occluded)


@dataclass(frozen=True)
class Match:
    """A true object, whether it was found and, when seen whole, the errors (m): horizontal
    distance, and detected minus true height and width."""

    truth: TruthObject
    found: bool
    horizontal: float | None = None
    height: float | None = None
    width: float | None = None


@dataclass(frozen=True)
class FrameResult:
    """One evaluated frame: its scene, matches, phantom and split counts, detection seconds, the
    error if detection failed, and the objects not required for being seen too narrow (not found)."""

    cell: tuple[int, int]
    kind: str
    clutter: int
    seed: int
    matches: tuple[Match, ...]
    phantoms: int
    splits: int
    detect_s: float
    error: str | None = None
    narrow: tuple[str, ...] = ()


def _yaw(R: np.ndarray) -> float:
    return math.atan2(R[1, 0], R[0, 0])


def _geoms(model, name: str) -> list[int]:
    """Geom ids of the movable thing ``name``: its geom, and a vessel's handle geoms."""
    import mujoco

    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)]
    if name.startswith("vessel_"):
        ids += [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_handle_{k}")
                for k in ("top", "bottom", "grip")]
    return ids


def _lateral_extent(m, d, gids: list[int], lateral: np.ndarray) -> float:
    """Extent (m) across the line of sight (unit ``lateral`` (2,)) of the union of the geoms
    ``gids`` (boxes and upright cylinders)."""
    import mujoco

    def half(gid: int) -> float:
        size = m.geom_size[gid]
        if m.geom_type[gid] == mujoco.mjtGeom.mjGEOM_BOX:
            R = d.geom_xmat[gid].reshape(3, 3)
            return size[0] * abs(R[:2, 0] @ lateral) + size[1] * abs(R[:2, 1] @ lateral)
        return size[0]

    if len(gids) == 1:
        return float(2.0 * half(gids[0]))
    centres = [float(d.geom_xpos[g][:2] @ lateral) for g in gids]
    return float(max(c + half(g) for c, g in zip(centres, gids)) - min(c - half(g) for c, g in zip(centres, gids)))


def truth_objects(world, frame, target_kind: str) -> list[TruthObject]:
    """The target, clutter items and handled vessels of ``world`` as :class:`TruthObject`s for
    ``frame`` (a vessel's extent is its body's and handle's together, its height the body's top,
    its centre the body's axis, and a second reading the middle of the footprint's box along the
    handle (the axis moved half the handle's reach towards it): with the handle hidden behind the
    body, or a circle fitted to the body, the axis is what is seen)."""
    import mujoco
    from scipy import ndimage

    m, d = world.model, world.data
    table_z = world.scene.table.height
    eye = frame.T_map_camera[:3, 3]
    vessels = getattr(world.scene, "vessels", ())
    names = ([world.scene.target.body_name] + [f"clutter_{i}" for i in range(len(world.scene.clutter))]
             + [f"vessel_{i}" for i in range(len(vessels))])
    ids = {n: _geoms(m, n) for n in names}
    movable = np.isin(frame.segmentation, [g for gs in ids.values() for g in gs])
    depth = frame.depth_clean if getattr(frame, "depth_clean", None) is not None else frame.depth
    out = []
    for name, gids in ids.items():
        gid = gids[0]
        centre = d.geom_xpos[gid].copy()
        size = m.geom_size[gid]
        los = centre[:2] - eye[:2]
        los /= max(np.linalg.norm(los), 1e-9)
        lateral = np.array([-los[1], los[0]])
        extent = _lateral_extent(m, d, gids, lateral)
        second = None
        if len(gids) > 1:  # a vessel: gids[-1] is the handle's grip, its outer face the footprint's end
            out_dir = d.geom_xpos[gids[-1]][:2] - centre[:2]
            reach = float(np.linalg.norm(out_dir)) + m.geom_size[gids[-1]][0] - size[0]
            second = centre.copy()
            second[:2] += 0.5 * reach * out_dir / max(float(np.linalg.norm(out_dir)), 1e-9)
        half_h = size[2] if m.geom_type[gid] == mujoco.mjtGeom.mjGEOM_BOX else size[1]
        mask = np.isin(frame.segmentation, gids)
        pixels = int(np.count_nonzero(mask & (frame.depth > 0)))  # seen, and the sensor returned depth
        width_px = int(np.count_nonzero(mask, axis=1).max())  # the silhouette's widest image row
        cut = bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())
        occluded = False  # another object in front of part of it
        if mask.any():
            ring = ndimage.binary_dilation(mask, iterations=3) & ~mask & movable
            occluded = bool(ring.any() and np.median(depth[ring]) < np.median(depth[mask]))
        whole = pixels >= MIN_VISIBLE_PX and not cut and not occluded
        if name == world.scene.target.body_name:
            role, kind = "target", target_kind
        elif name.startswith("vessel_"):
            role, kind = "vessel", vessels[int(name.split("_")[1])].kind
        else:
            role, kind = "clutter", "clutter"
        out.append(TruthObject(name, role, kind, centre, float(extent),
                               float(centre[2] + half_h - table_z), pixels, whole, width_px, occluded,
                               second))
    return out


def match_frame(detections, truths: Sequence[TruthObject], segmentation: np.ndarray, world
                ) -> tuple[list[Match], int, int]:
    """Match detections to true objects by pixel ownership; returns (matches, phantoms, splits)."""
    gids = [_geoms(world.model, t.name) for t in truths]
    owner: dict[int, list] = {}
    phantoms = 0
    for o in detections.objects:
        seg = segmentation[o.mask]
        counts = [int(np.count_nonzero(np.isin(seg, g))) for g in gids]
        best = int(np.argmax(counts)) if counts else -1
        if best < 0 or counts[best] <= OWN_SHARE * len(seg):
            phantoms += 1
        else:
            owner.setdefault(best, []).append(o)
    splits = sum(len(v) - 1 for v in owner.values())
    matches = []
    for i, t in enumerate(truths):
        if not t.required and i not in owner:
            continue  # hidden, or seen as a strip too narrow to tell from mixed pixels: not required
        if i not in owner:
            matches.append(Match(t, False))
            continue
        o = max(owner[i], key=lambda det: len(det.points))
        if not t.whole:
            matches.append(Match(t, True))
            continue
        readings = [t.centre] + ([t.second_centre] if t.second_centre is not None else [])
        matches.append(Match(t, True, min(float(np.hypot(*(o.position[:2] - c[:2]))) for c in readings),
                             o.height - t.height, o.width - t.extent))
    return matches, phantoms, splits


def evaluate_scene(cell: tuple[int, int], kind: str, clutter: int, seed: int, *,
                   depth_noise: str = "structured-light", jitter: float = 0.03, vessels: int = 0) -> FrameResult:
    """Build one seeded scene (with ``vessels`` handled mugs and jugs added, :func:`~base_placement.sim.scene.with_vessels`),
    capture a frame from the start pose and evaluate detection on it."""
    import time

    from base_placement.core.camera import PinholeCamera
    from base_placement.core.errors import PerceptionError
    from base_placement.depth_noise import DepthNoise
    from base_placement.perception import detect_objects
    from base_placement.sim import camera as sim_camera
    from base_placement.sim.scene import default_scene, start_pose, with_vessels
    from base_placement.sim.world import build_world

    scene = with_vessels(default_scene(cell=cell, object_kind=kind, clutter=clutter, seed=seed, jitter=jitter),
                         vessels, seed)
    world = build_world(scene, robot_start=start_pose(seed, scene), seed=seed)
    cx, cy = scene.table.centre
    sim_camera.look_at(world, np.array([cx, cy, scene.table.height]))
    frame = sim_camera.capture(world, noise=DepthNoise.profile(depth_noise),
                               rng=np.random.default_rng([seed, 7]))
    truths = truth_objects(world, frame, kind)
    t0 = time.perf_counter()
    try:
        det = detect_objects(frame.rgb, frame.depth, PinholeCamera(frame.intrinsics, frame.T_map_camera))
    except PerceptionError as exc:
        return FrameResult(tuple(cell), kind, clutter, seed,
                           tuple(Match(t, False) for t in truths if t.required),
                           0, 0, time.perf_counter() - t0, str(exc), _narrow(truths, ()))
    detect_s = time.perf_counter() - t0
    matches, phantoms, splits = match_frame(det, truths, frame.segmentation, world)
    return FrameResult(tuple(cell), kind, clutter, seed, tuple(matches), phantoms, splits, detect_s,
                       narrow=_narrow(truths, matches))


def _narrow(truths: Sequence[TruthObject], matches: Sequence[Match]) -> tuple[str, ...]:
    """The objects with enough pixels that were not required for being seen too narrow, and not found."""
    found = {m.truth.name for m in matches if m.found}
    return tuple(t.name for t in truths
                 if t.pixels >= MIN_VISIBLE_PX and not t.required and t.name not in found)


@dataclass(frozen=True)
class PerceptionEval:
    """All evaluated frames and the summary table (per kind: counts, median and max errors)."""

    frames: tuple[FrameResult, ...]
    depth_noise: str

    def rows(self) -> dict[str, dict]:
        """Per kind (the targets' kinds, then ``clutter``): objects, found, missed, errors."""
        rows = {}
        for kind in (*KINDS, "clutter", *VESSEL_KINDS):
            ms = [m for f in self.frames for m in f.matches if m.truth.kind == kind]
            if not ms:
                continue
            row = {"objects": len(ms), "found": sum(m.found for m in ms),
                   "missed": sum(not m.found for m in ms),
                   "measured": sum(m.horizontal is not None for m in ms)}
            for err in ("horizontal", "height", "width"):
                vals = np.array([getattr(m, err) for m in ms if getattr(m, err) is not None])
                row[err] = ({"median": float(np.median(np.abs(vals))), "max": float(np.abs(vals).max()),
                             "bias": float(np.median(vals))} if len(vals) else None)
            rows[kind] = row
        return rows

    def as_dict(self) -> dict:
        rows = self.rows()
        phantoms = sum(f.phantoms for f in self.frames)
        splits = sum(f.splits for f in self.frames)
        ok = (phantoms == 0 and splits == 0 and all(r["missed"] == 0 for r in rows.values())
              and all(r[e] is None or r[e]["max"] <= lim for r in rows.values() for e, lim in LIMITS.items()))
        return {"depth_noise": self.depth_noise, "frames": len(self.frames), "kinds": rows,
                "phantoms": phantoms, "splits": splits, "limits": LIMITS, "meets_limits": bool(ok),
                "not_required": [{"cell": list(f.cell), "kind": f.kind, "clutter": f.clutter, "seed": f.seed,
                                  "name": name} for f in self.frames for name in f.narrow],
                "detect_s": {"median": float(np.median([f.detect_s for f in self.frames])),
                             "max": float(max(f.detect_s for f in self.frames))},
                "failures": [{"cell": list(f.cell), "kind": f.kind, "clutter": f.clutter, "seed": f.seed,
                              "error": f.error, "phantoms": f.phantoms, "splits": f.splits,
                              "missed": [m.truth.name for m in f.matches if not m.found],
                              "over_limit": [m.truth.name for m in f.matches if any(
                                  getattr(m, e) is not None and abs(getattr(m, e)) > lim for e, lim in LIMITS.items())]}
                             for f in self.frames if f.error or f.phantoms or f.splits or any(
                                 not m.found or any(getattr(m, e) is not None and abs(getattr(m, e)) > lim
                                                    for e, lim in LIMITS.items()) for m in f.matches)]}


def run_perception_eval(*, cells: Sequence[tuple[int, int]] | None = None, kinds: Sequence[str] = KINDS,
                        clutter: Sequence[int] = (0, 4), first_seed: int = 0,
                        depth_noise: str = "structured-light", vessels: int = 0,
                        on_frame: Callable[[FrameResult], None] | None = None) -> PerceptionEval:
    """Evaluate every (cell, kind, clutter) combination once; scene ``i`` uses seed ``first_seed + i``
    (with ``vessels`` handled mugs and jugs added to every scene)."""
    from base_placement.depth_noise import DepthNoise
    from base_placement.sim.scene import CELLS

    DepthNoise.profile(depth_noise)
    frames = []
    combos = [(c, k, n) for c in (cells or CELLS) for k in kinds for n in clutter]
    for i, (cell, kind, n) in enumerate(combos):
        result = evaluate_scene(cell, kind, n, first_seed + i, depth_noise=depth_noise, vessels=vessels)
        frames.append(result)
        if on_frame:
            on_frame(result)
    return PerceptionEval(tuple(frames), depth_noise)
