"""Time reading tf from a long bag: today's reader (:mod:`.tf_reference`) against the array buffer.

The bag is written with rosbags like a mobile manipulator's recording: a robot state publisher
at 50 Hz (eight joints in one ``tf2_msgs/TFMessage``), odometry at 50 Hz, localisation at 10 Hz,
``/tf_static`` once, a map, and a head-camera cloud late in the recording; header stamps trail
the recording times by a few milliseconds. Both readers then, in the same process and run for
run alternately: open the bag, read ``/tf`` and ``/tf_static``, and look up the cloud's
transform to the map. Their answers must be equal to the last bit, at the cloud's stamp and at
random, exact and edge stamps along several chains.

Run ``python -m base_placement.benchmark.tf_bench [--storage bag|db3|mcap] [--samples N]
[--one-per-message] [--compression none|bz2|lz4]``. Today's reader fetches the messages one by
one through rosbags, which is its floor. The array buffer reads a ROS 1 bag's tf chunks in bulk
(:mod:`base_placement.ros.bag1_chunks`), so there its floor is rosbags opening the bag (which
parses the whole index); from a ROS 2 bag it fetches the messages through rosbags too, so the
ratio is lower when every transform comes in a message of its own (``--one-per-message``, the
worst case for per-message costs). Both floors are timed and printed.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from base_placement.benchmark.timing import median_time, paired_medians

#: The speed-up the array buffer must reach on 100,000 samples.
GOAL_SPEEDUP = 20.0
S = 1_000_000_000
ARM = [("base_link", "torso"), ("torso", "head_pan"), ("head_pan", "head_tilt"),
       ("torso", "arm_lift"), ("arm_lift", "arm_flex"), ("arm_flex", "arm_roll"),
       ("arm_roll", "wrist_flex"), ("wrist_flex", "hand")]
STATIC = [("base_link", "base_laser"), ("base_link", "imu"), ("head_tilt", "head_camera"),
          ("head_camera", "head_camera_optical"), ("hand", "hand_camera"), ("hand", "grasp_point")]
CLOUD_FRAME = "head_camera_optical"
#: Frame pairs whose lookups are compared (target, source).
PAIRS = [("map", CLOUD_FRAME), ("odom", "grasp_point"), (CLOUD_FRAME, "base_laser"),
         ("hand_camera", "map")]


@dataclass(frozen=True)
class TfBenchResult:
    """Medians in seconds of reading tf and looking up the cloud's transform, and the checks."""

    storage: str
    samples: int
    messages: int
    one_per_message: bool
    compression: str
    reference_s: float
    buffer_s: float
    rosbags_open_s: float
    rosbags_read_s: float
    read_bag_scene_s: float
    speedup: float
    lookups_compared: int
    equal: bool

    @property
    def goal_met(self) -> bool:
        return self.equal and self.speedup >= GOAL_SPEEDUP

    def as_dict(self) -> dict:
        return {**asdict(self), "goal": {"speedup_min": GOAL_SPEEDUP, "met": self.goal_met}}


def _transforms(f, pairs, stamp, rng):
    out = []
    for parent, child in pairs:
        q = rng.normal(size=4)
        t = rng.normal(scale=0.5, size=3)
        out.append(f.new(
            "geometry_msgs/TransformStamped", header=f.header(parent, stamp), child_frame_id=child,
            transform=f.new("geometry_msgs/Transform",
                            translation=f.new("geometry_msgs/Vector3", x=t[0], y=t[1], z=t[2]),
                            rotation=f.new("geometry_msgs/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]))))
    return out


def write_tf_bag(path: Path, storage: str, samples: int = 100_000, seed: int = 0,
                 split: bool = False, compression: str = "none") -> tuple[Path, int]:
    """Write the benchmark's recording (about ``samples`` tf samples; with ``split`` every
    transform in a message of its own, the worst case for per-message costs; a ROS 1 bag's
    chunks compressed with ``compression``); returns it and the number of tf messages."""
    from rosbags.typesys import Stores, get_typestore

    from base_placement.core.grid import OccupancyGrid
    from base_placement.ros.bag import RosbagsFactory, write_bag
    from base_placement.ros.convert import cloud_to_msg, grid_to_msg

    rng = np.random.default_rng(seed)
    f = RosbagsFactory(get_typestore(Stores.ROS1_NOETIC if storage == "bag" else Stores.ROS2_HUMBLE))
    per_second = 50 * len(ARM) + 50 + 10
    ticks = max(2, int(np.ceil(samples / per_second * 50)))  # 50 Hz ticks
    start = 100 * S
    records = [("/tf_static", start, f.tf_message(_transforms(f, STATIC, start, rng)))]
    for k in range(ticks):
        t = start + k * (S // 50)
        lag = lambda: int(rng.integers(1_000_000, 5_000_000))  # noqa: E731 - stamp before recording
        for group in ([[pair] for pair in ARM] if split else [ARM]):
            records.append(("/tf", t + lag(), f.tf_message(_transforms(f, group, t, rng))))
        records.append(("/tf", t + lag(), f.tf_message(_transforms(f, [("odom", "base_link")], t + 7, rng))))
        if k % 5 == 0:
            records.append(("/tf", t + lag(), f.tf_message(_transforms(f, [("map", "odom")], t + 3, rng))))
    grid = OccupancyGrid(np.zeros((50, 50), dtype=np.int8), 0.05, (-1.25, -1.25))
    records.append(("/map", start, grid_to_msg(grid, f, frame="map", stamp_ns=start)))
    cloud_stamp = start + int(0.8 * ticks) * (S // 50) + S // 100  # between two ticks
    records.append(("/points", cloud_stamp + 20_000_000,
                    cloud_to_msg(rng.normal(size=(1000, 3)), f, frame=CLOUD_FRAME,
                                 stamp_ns=cloud_stamp, float64=True)))
    write_bag(path, records, storage=storage, factory=f,
              **({"compression": compression} if storage == "bag" else {}))
    return path, len(records) - 2


def _open(path: Path, storage: str):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if storage == "bag" else Stores.ROS2_HUMBLE)
    return AnyReader([path], default_typestore=store)


def _stamps(path: Path, storage: str, count: int, seed: int) -> np.ndarray:
    """Stamps to compare lookups at: random within the recording, exact sample stamps, and
    just outside the first and last samples (within the tolerance)."""
    from base_placement.ros.bag_tf import read_tf

    with _open(path, storage) as reader:
        buffer, _ = read_tf(reader, str(path), 0.5)
    stamps = np.unique(np.concatenate([e.merged(None)[0] for e in buffer._edges.values()
                                       if not e.static]))
    rng = np.random.default_rng(seed)
    inside = rng.integers(stamps[0], stamps[-1], size=count // 2)
    exact = rng.choice(stamps, size=count - count // 2 - 2)
    return np.concatenate([inside, exact, [stamps[0] - 100_000_000, stamps[-1] + 100_000_000]])


def check_equal(path: Path, storage: str, count: int = 200, seed: int = 0) -> tuple[bool, int]:
    """Do the array buffer and the reference give the same matrices (bit for bit) along
    :data:`PAIRS` at ``count`` stamps, and ``read_bag_scene`` the same cloud? Returns the
    verdict and the number of lookups compared."""
    from base_placement.benchmark.tf_reference import reference_read_tf
    from base_placement.core.cloud import transform_points
    from base_placement.ros.bag import read_bag_scene
    from base_placement.ros.bag_tf import read_tf
    from base_placement.ros.convert import cloud_from_msg

    stamps = _stamps(path, storage, count, seed)
    with _open(path, storage) as reader:
        new, _ = read_tf(reader, str(path), 0.5)
        ref = reference_read_tf(reader, 0.5)
        cloud_conn = [c for c in reader.connections if c.topic == "/points"]
        _, _, raw = next(iter(reader.messages(connections=cloud_conn)))
        cloud_msg = reader.deserialize(raw, cloud_conn[0].msgtype)
    equal = True
    for target, source in PAIRS:
        got = new.lookup_many(target, source, stamps)
        want = np.stack([ref.lookup(target, source, int(s)) for s in stamps])
        one_by_one = np.stack([new.lookup(target, source, int(s)) for s in stamps[:20]])
        equal &= np.array_equal(got, want) and np.array_equal(one_by_one, want[:20])
    stamp = cloud_msg.header.stamp
    stamp_ns = stamp.sec * S + stamp.nanosec
    scene = read_bag_scene(path)
    expected = transform_points(cloud_from_msg(cloud_msg), ref.lookup("map", CLOUD_FRAME, stamp_ns))
    equal &= np.array_equal(scene.cloud, expected)
    return bool(equal), len(PAIRS) * len(stamps)


def _read_and_look_up(path: Path, storage: str, read: Callable, stamp_ns: int) -> np.ndarray:
    """Open the bag, fill a buffer with ``read(reader)``, look up the cloud's transform."""
    with _open(path, storage) as reader:
        return read(reader).lookup("map", CLOUD_FRAME, stamp_ns)


def run_tf_benchmark(storage: str = "bag", samples: int = 100_000, repeats: int = 3, seed: int = 0,
                     progress: Callable[[str], None] | None = None, lookups: int = 200,
                     split: bool = False, compression: str = "none") -> TfBenchResult:
    """Write the bag in a temporary directory, check equality, then time both readers."""
    from base_placement.benchmark.tf_reference import reference_read_tf
    from base_placement.ros.bag import read_bag_scene
    from base_placement.ros.bag_tf import read_tf

    say = progress or (lambda _msg: None)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / ("tf.bag" if storage == "bag" else f"tf_{storage}")
        say(f"writing a {storage} recording with about {samples:,} tf samples")
        path, messages = write_tf_bag(path, storage, samples, seed, split, compression)
        say("checking the answers against the reference")
        equal, compared = check_equal(path, storage, count=lookups, seed=seed)
        scene = read_bag_scene(path)
        with _open(path, storage) as reader:
            held = len(read_tf(reader, str(path), 0.5)[0])
        say("timing today's reader and the array buffer alternately")
        ref_s, new_s = paired_medians(
            lambda: _read_and_look_up(path, storage, reference_read_tf, scene.cloud_stamp_ns),
            lambda: _read_and_look_up(path, storage, lambda r: read_tf(r, str(path), 0.5)[0],
                                      scene.cloud_stamp_ns),
            repeats)
        say("timing rosbags alone and the whole read_bag_scene")
        open_s = median_time(lambda: _open_only(path, storage), repeats)
        read_s = median_time(lambda: _read_messages(path, storage), repeats)
        scene_s = median_time(lambda: read_bag_scene(path), repeats)
    return TfBenchResult(storage, held, messages, split, compression if storage == "bag" else "none",
                         ref_s, new_s, open_s, read_s, scene_s, ref_s / new_s, compared, equal)


def _open_only(path: Path, storage: str) -> int:
    """Open the bag and close it (rosbags reads its metadata; of a ROS 1 bag, the whole index):
    the floor of both readers, and the array buffer's for a ROS 1 bag."""
    with _open(path, storage) as reader:
        return len(reader.connections)


def _read_messages(path: Path, storage: str) -> int:
    """Open the bag and fetch the tf messages' raw bytes one by one through rosbags, nothing
    more (today's reader's floor; the array buffer's for a ROS 2 bag)."""
    with _open(path, storage) as reader:
        conns = [c for c in reader.connections if c.topic in ("/tf", "/tf_static")]
        return sum(1 for _ in reader.messages(connections=conns))


def main(argv: list[str] | None = None) -> int:
    """Print both figures and the ratio (or JSON); exit 1 if the answers differ."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--storage", choices=("bag", "db3", "mcap"), default="bag")
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lookups", type=int, default=200, help="stamps compared per frame pair")
    parser.add_argument("--one-per-message", action="store_true",
                        help="every transform in its own message (the robot state publisher's eight too)")
    parser.add_argument("--compression", choices=("none", "bz2", "lz4"), default="none",
                        help="compress a ROS 1 bag's chunks (both readers decompress the same chunks)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if not (100 <= args.samples <= 10_000_000 and 1 <= args.repeats <= 100
            and 10 <= args.lookups <= 100_000):
        parser.error("--samples must be 100..10,000,000, --repeats 1..100, --lookups 10..100,000")
    r = run_tf_benchmark(args.storage, args.samples, args.repeats, args.seed,
                         progress=lambda msg: print(f"... {msg}", flush=True) if not args.json else None,
                         lookups=args.lookups, split=args.one_per_message,
                         compression=args.compression)
    if args.json:
        print(json.dumps(r.as_dict(), indent=2))
    else:
        kind = "one transform each" if r.one_per_message else "as published"
        packing = (f", {r.compression} chunks" if r.compression != "none" else ", uncompressed") \
            if r.storage == "bag" else ""
        print(f"{r.storage}{packing}: {r.samples:,} tf samples in {r.messages:,} messages ({kind}); "
              f"open, read tf, look up the cloud's transform (median of {args.repeats}):")
        print(f"  today's reader (deserialise, one matrix per sample)  {r.reference_s:8.3f} s")
        print(f"  array buffer (bulk decode, lazy chain lookup)        {r.buffer_s:8.3f} s"
              f"   {r.speedup:.1f}x faster (goal >= {GOAL_SPEEDUP:g}x)")
        print(f"  rosbags opening the bag (parses its index)           {r.rosbags_open_s:8.3f} s")
        print(f"  rosbags open + fetch the tf messages one by one      {r.rosbags_read_s:8.3f} s")
        print(f"  read_bag_scene, whole (map, cloud, tf)               {r.read_bag_scene_s:8.3f} s")
        print(f"  answers equal to the last bit ({r.lookups_compared} lookups and the cloud): "
              f"{'yes' if r.equal else 'NO'}; goal met: {'yes' if r.goal_met else 'no'}")
    return 0 if r.equal else 1


if __name__ == "__main__":
    raise SystemExit(main())
