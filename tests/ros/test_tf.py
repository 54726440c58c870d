"""The bag tf buffer: chains, static edges, interpolation and its limits."""

import math

import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError
from base_placement.ros.convert import pose2d_to_matrix
from base_placement.core.pose import Pose2D
from base_placement.ros.tf import TransformBuffer, TransformLookupError

S = 1_000_000_000


def buffer():
    tf = TransformBuffer(tolerance_s=0.25)
    tf.add_matrix("map", "odom", 0, pose2d_to_matrix(Pose2D(1.0, 0.0, 0.0)), static=True)
    tf.add_matrix("odom", "base_link", 4 * S, pose2d_to_matrix(Pose2D(0.0, 0.0, 0.0)))
    tf.add_matrix("odom", "base_link", 6 * S, pose2d_to_matrix(Pose2D(2.0, 0.0, math.pi / 2)))
    T_base_cam = np.eye(4)
    T_base_cam[:3, 3] = (0.1, 0.0, 1.2)
    tf.add_matrix("/base_link", "/head_camera", 0, T_base_cam, static=True)
    return tf


def test_chain_interpolates_translation_and_rotation_between_samples():
    T = buffer().lookup("map", "head_camera", 5 * S)
    # base at odom (1, 0), yaw pi/4 halfway; camera 0.1 m ahead of it, 1.2 m up
    expected = pose2d_to_matrix(Pose2D(2.0, 0.0, math.pi / 4))
    expected[:3, 3] += (0.1 * math.cos(math.pi / 4), 0.1 * math.sin(math.pi / 4), 1.2)
    assert np.allclose(T, expected)


def test_inverse_and_sibling_lookups():
    tf = buffer()
    T = tf.lookup("head_camera", "map", 4 * S)
    assert np.allclose(T @ tf.lookup("map", "head_camera", 4 * S), np.eye(4))
    assert np.allclose(tf.lookup("odom", "odom", 0), np.eye(4))


def test_outside_the_samples_uses_the_nearest_within_tolerance_only():
    tf = buffer()
    assert np.allclose(tf.lookup("odom", "base_link", int(6.2 * S)),
                       tf.lookup("odom", "base_link", 6 * S))
    with pytest.raises(TransformLookupError, match="tolerance"):
        tf.lookup("odom", "base_link", 7 * S)


def test_unconnected_frames_name_the_known_ones():
    with pytest.raises(TransformLookupError, match="no transform from 'laser' to 'map'.*base_link"):
        buffer().lookup("map", "laser", 5 * S)


# -- the array buffer: many samples at once, the same bits as one by one and as before ------------

def random_messages(rng, count, frames=("map", "odom", "base", "torso", "head", "cam")):
    """TFMessage-like objects: a chain of five edges per message, random stamps and numbers
    (quaternions of any norm)."""
    from types import SimpleNamespace as NS

    def one(parent, child):
        sec, nsec = divmod(int(rng.integers(S, 100 * S)), S)
        t, q = rng.normal(size=3), rng.normal(size=4) * np.exp(rng.uniform(-3, 3))
        return NS(header=NS(frame_id=parent, stamp=NS(sec=sec, nanosec=nsec)), child_frame_id=child,
                  transform=NS(translation=NS(x=t[0], y=t[1], z=t[2]),
                               rotation=NS(x=q[0], y=q[1], z=q[2], w=q[3])))

    return [NS(transforms=[one(p, c) for p, c in zip(frames, frames[1:])]) for _ in range(count)]


def test_lookups_equal_todays_buffer_to_the_last_bit():
    from base_placement.benchmark.tf_reference import ReferenceTransformBuffer

    rng = np.random.default_rng(0)
    new, ref = TransformBuffer(), ReferenceTransformBuffer()
    for m in random_messages(rng, 300):
        new.add_message(m)
        ref.add_message(m)
    stamps = np.concatenate([rng.integers(S, 100 * S, 150), [int(new._edges["cam"].merged(None)[0][7])]])
    for target, source in (("map", "cam"), ("cam", "torso"), ("head", "odom")):
        want = np.stack([ref.lookup(target, source, int(s)) for s in stamps])
        assert np.array_equal(new.lookup_many(target, source, stamps), want)
        assert np.array_equal(new.lookup(target, source, int(stamps[3])), want[3])


def test_many_samples_at_once_equal_one_by_one_and_replacement_keeps_the_last_run():
    from base_placement.ros.tf import TransformSamples

    rng = np.random.default_rng(1)
    n = 40
    frames = ("map", "odom", "other")
    parent = np.where(np.arange(n) < 25, 1, 2)  # odom, then 'other' from sample 25 on
    samples = TransformSamples(frames, parent, np.zeros(n, dtype=int), rng.integers(0, 10 * S, n),
                               rng.normal(size=(n, 3)), rng.normal(size=(n, 4)), np.zeros(n, bool))
    bulk, single = TransformBuffer(), TransformBuffer()
    bulk.add_samples(samples)
    for k in range(n):
        single.add(frames[parent[k]], "map", samples.stamp_ns[k], samples.translation[k],
                   samples.rotation[k])
    assert len(bulk) == len(single) == 15 and bulk.frames == {"map", "other"}
    stamps = np.sort(samples.stamp_ns[25:])
    assert np.array_equal(bulk.lookup_many("other", "map", stamps), single.lookup_many("other", "map", stamps))


def test_live_use_appends_samples_and_keeps_a_bounded_cache():
    tf = TransformBuffer(tolerance_s=0.1, max_age_s=2.0)
    for k in range(100):  # 10 Hz for 10 s, one sample at a time as a subscriber gets them
        tf.add("odom", "base_link", k * S // 10, (k * 0.1, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    T = tf.lookup("odom", "base_link", int(9.25 * S))
    assert T[0, 3] == pytest.approx(9.25) and len(tf) <= 21
    with pytest.raises(TransformLookupError, match="known from 7.9"):
        tf.lookup("odom", "base_link", 5 * S)
    assert tf.lookup("odom", "base_link", 11 * S, tolerance_s=2.0)[0, 3] == pytest.approx(9.9)


def test_bad_samples_are_refused_with_the_edge_named():
    tf = TransformBuffer()
    with pytest.raises(InvalidInputError, match="odom -> base at 1.000 s has a zero quaternion"):
        tf.add("odom", "base", [S], [[0, 0, 0]], [[0, 0, 0, 0]])
    with pytest.raises(InvalidInputError, match="is not finite"):
        tf.add("odom", "base", [S, 2 * S], [[0, 0, 0], [math.nan, 0, 0]], [[0, 0, 0, 1]] * 2)
    with pytest.raises(InvalidInputError, match="do not match"):
        tf.add("odom", "base", [S, 2 * S], [[0, 0, 0]], [[0, 0, 0, 1]])
    assert tf.frames == set()


def test_unknown_frames_give_a_short_line_with_the_nearest_names():
    tf = TransformBuffer()
    names = ["map", "odom", "base_link"] + [f"head_link_{i:02d}" for i in range(81)]
    for parent, child in zip(names, names[1:]):
        tf.add(parent, child, 0, (0, 0, 0), (0, 0, 0, 1), static=True)
    with pytest.raises(TransformLookupError) as info:
        tf.lookup("map", "base_lnk", 0)
    msg = str(info.value)
    assert "'base_lnk' is not in the tf tree (nearest: 'base_link'" in msg
    assert "84 frames known" in msg and "and 79 more" in msg and len(msg) < 300
    tf.add("world", "ground", 0, (0, 0, 0), (0, 0, 0, 1), static=True)
    with pytest.raises(TransformLookupError, match="separate trees \\(rooted at 'world' and 'map'\\)"):
        tf.lookup("map", "ground", 0)
    with pytest.raises(TransformLookupError, match="no transforms were recorded"):
        TransformBuffer().lookup("map", "ground", 0)


def test_a_live_buffer_stays_bounded_without_lookups():
    tf = TransformBuffer(max_age_s=1.0)
    for k in range(200):  # 20 s of a 10 Hz transform, nobody looking it up
        tf.add("odom", "base_link", k * S // 10, (k * 0.01, 0, 0), (0, 0, 0, 1))
        if k % 10 == 0:
            tf.compact()
    tf.compact()
    assert len(tf) == 11  # the newest second (1.0 s back from the newest sample, both ends kept)
    assert tf.lookup("odom", "base_link", 19 * S)[0, 3] == pytest.approx(1.9)


def test_adding_on_one_thread_while_looking_up_on_another():
    import threading

    tf = TransformBuffer(tolerance_s=10.0, max_age_s=1.0)
    tf.add("odom", "base_link", 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    errors = []

    def subscriber():
        try:
            for k in range(1, 3000):
                tf.add("odom", "base_link", k * 1_000_000, (k * 1e-3, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        except Exception as exc:  # pragma: no cover - what the test looks for
            errors.append(exc)

    thread = threading.Thread(target=subscriber)
    thread.start()
    xs = []
    while thread.is_alive():
        xs.append(tf.lookup("odom", "base_link", 3 * S)[0, 3])
    thread.join()
    assert not errors and np.all(np.diff(xs) >= 0) and tf.lookup("odom", "base_link", 3 * S)[0, 3] == pytest.approx(2.999)
