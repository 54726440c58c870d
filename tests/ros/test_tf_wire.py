"""Bulk decoding of serialised TFMessages: the same transforms as rosbags' deserialiser, for
ROS 1 and CDR (both byte orders), many layouts, and a named error for each malformation."""

from tests.ros import requires

requires("rosbags")

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from base_placement.ros import tf_wire
from base_placement.ros.bag import TF_TYPE, RosbagsFactory
from base_placement.ros.tf import samples_from_message

S = 1_000_000_000


def messages(f, rng, count, names=("a", "bb", "c_c_c", "/dddd", "eeeee_e")):
    """``count`` TFMessages of 0-3 transforms between frames of several name lengths (so the
    CDR alignment of the numbers varies), random stamps and numbers."""
    out = []
    for _ in range(count):
        ts = []
        for _ in range(int(rng.integers(0, 4))):
            p, c = rng.choice(names, 2, replace=False)
            t, q = rng.normal(size=3), rng.normal(size=4)
            ts.append(f.new("geometry_msgs/TransformStamped",
                            header=f.header(str(p), int(rng.integers(0, 2**31 - 1)) * S + int(rng.integers(0, S))),
                            child_frame_id=str(c), transform=f.new(
                                "geometry_msgs/Transform",
                                translation=f.new("geometry_msgs/Vector3", x=t[0], y=t[1], z=t[2]),
                                rotation=f.new("geometry_msgs/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]))))
        out.append(f.tf_message(ts))
    return out


def expected(msgs, static):
    rows = []
    for m, st in zip(msgs, static):
        s = samples_from_message(m, static=st)
        rows += [(s.frames[p], s.frames[c], int(t), *tr, *q, bool(st))
                 for p, c, t, tr, q in zip(s.parent, s.child, s.stamp_ns, s.translation, s.rotation)]
    return rows


def rows_of(samples):
    return [(samples.frames[p], samples.frames[c], int(t), *tr, *q, bool(st))
            for p, c, t, tr, q, st in zip(samples.parent, samples.child, samples.stamp_ns,
                                          samples.translation, samples.rotation, samples.static)]


@pytest.mark.parametrize("flavour", ["ros1", "cdr_le", "cdr_be"])
def test_decode_gives_what_rosbags_deserialises(flavour):
    store = get_typestore(Stores.ROS1_NOETIC if flavour == "ros1" else Stores.ROS2_HUMBLE)
    f = RosbagsFactory(store)
    rng = np.random.default_rng(0)
    msgs = messages(f, rng, 400)
    if flavour == "ros1":
        raws = [bytes(store.serialize_ros1(m, TF_TYPE)) for m in msgs]
    else:
        raws = [bytes(store.serialize_cdr(m, TF_TYPE, little_endian=flavour == "cdr_le")) for m in msgs]
    static = rng.random(len(msgs)) < 0.3
    samples, counts = tf_wire.decode(raws, static, cdr=flavour != "ros1")
    assert rows_of(samples) == expected(msgs, static)
    assert counts.tolist() == [len(m.transforms) for m in msgs]
    assert all("/" not in name for name in samples.frames)  # '/dddd' is 'dddd'


def test_more_layouts_of_one_length_than_are_grouped(monkeypatch):
    """Messages of one length but different frames: each read with its own layout."""
    monkeypatch.setattr(tf_wire, "MAX_LAYOUTS", 2)
    store = get_typestore(Stores.ROS1_NOETIC)
    f = RosbagsFactory(store)
    names = [f"frame_{i:02d}" for i in range(10)]  # all the same length
    msgs = messages(f, np.random.default_rng(1), 100, names=names)
    raws = [bytes(store.serialize_ros1(m, TF_TYPE)) for m in msgs]
    samples, _ = tf_wire.decode(raws, [False] * len(raws), cdr=False)
    assert rows_of(samples) == expected(msgs, [False] * len(msgs))
    assert tf_wire.decode([], [], cdr=True)[0].stamp_ns.size == 0


def test_malformed_messages_name_the_problem_and_the_message():
    store = get_typestore(Stores.ROS1_NOETIC)
    f = RosbagsFactory(store)
    msgs = messages(f, np.random.default_rng(2), 20)
    good = [bytes(store.serialize_ros1(m, TF_TYPE)) for m in msgs if m.transforms]
    bad_cases = {
        "truncated": good[1][:-3],
        "after its": good[1] + b"\0",
        "claims": b"\xff\xff\xff\x00" + good[1][4:],
        "UTF-8": good[1][:20] + b"\xff" + good[1][21:],  # the first frame_id's first byte
    }
    for what, raw in bad_cases.items():
        with pytest.raises(tf_wire.TfDecodeError, match=what) as info:
            tf_wire.decode([good[0], raw], [False, False], cdr=False)
        assert info.value.index == 1
    with pytest.raises(tf_wire.TfDecodeError, match="encapsulation"):
        tf_wire.decode([b"\x00\x07\x00\x00" + bytes(8)], [False], cdr=True)


@pytest.mark.parametrize("flavour", ["ros1", "cdr_le"])
def test_packed_messages_anywhere_in_a_buffer_decode_alike(flavour):
    """decode_packed reads messages at any offsets of one buffer (out of order, with bytes of
    other messages between them, several with evenly spaced offsets) as decode reads them."""
    store = get_typestore(Stores.ROS1_NOETIC if flavour == "ros1" else Stores.ROS2_HUMBLE)
    f = RosbagsFactory(store)
    rng = np.random.default_rng(4)
    msgs = messages(f, rng, 300, names=("a", "bb"))
    ser = store.serialize_ros1 if flavour == "ros1" else store.serialize_cdr
    raws = [bytes(ser(m, TF_TYPE)) for m in msgs]
    static = rng.random(len(raws)) < 0.2
    placed = rng.permutation(len(raws))  # message placed[k] is the k-th in the buffer
    gaps = rng.integers(0, 3, len(raws)) * 7  # many zero gaps: runs evenly spaced
    chunks, offsets, at = [], np.zeros(len(raws), dtype=np.int64), 0
    for k, i in enumerate(placed):
        chunks.append(bytes(int(gaps[k])) + raws[i])
        offsets[i] = at + gaps[k]
        at += gaps[k] + len(raws[i])
    data = np.frombuffer(b"".join(chunks), dtype=np.uint8)
    lengths = np.array([len(r) for r in raws])
    got, counts = tf_wire.decode_packed(data, offsets, lengths, static, cdr=flavour != "ros1")
    want, want_counts = tf_wire.decode(raws, static, cdr=flavour != "ros1")
    assert rows_of(got) == rows_of(want) == expected(msgs, static)
    assert counts.tolist() == want_counts.tolist()
