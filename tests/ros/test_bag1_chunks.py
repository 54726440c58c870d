"""Reading a ROS 1 bag's tf messages from its chunks in bulk: the same bytes, connections, times
and order as rosbags' message-by-message reading (uncompressed, bz2 and lz4 chunks, tf spread
over many chunks between big messages of another topic, tf2 and legacy tf connections on one
topic, equal recording times), the same tf buffer, and a named error for every malformation."""

import struct

from tests.ros import requires

requires("rosbags")

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from base_placement.benchmark.tf_bench import _transforms
from base_placement.ros import bag1_chunks, bag_tf
from base_placement.ros.bag import BagError, RosbagsFactory, read_bag_scene, write_bag
from base_placement.ros.bag1_chunks import BagChunkError, RawMessages, indexed_reader, read_raw_messages
from base_placement.ros.convert import cloud_to_msg, grid_to_msg

S = 1_000_000_000
LEGACY = "tf/msg/tfMessage"


def recording(path, compression="none", chunk_bytes=1500, seconds=4, seed=0):
    """A ROS 1 bag: tf2 odom -> base_link and arm joints at 50 Hz, legacy tf/tfMessage
    map -> odom at 10 Hz (some recorded at the same time as a tf2 message), /tf_static in both
    types, a map, and a 24 kB cloud every 0.25 s (chunks mostly of cloud, and chunks of tf)."""
    rng = np.random.default_rng(seed)
    f = RosbagsFactory(get_typestore(Stores.ROS1_NOETIC))
    start = 50 * S
    records = [("/tf_static", start, f.tf_message(_transforms(f, [("base_link", "laser")], start, rng))),
               ("/tf_static", start + 1, f.tf_message(_transforms(f, [("base_link", "camera")], start, rng),
                                                      LEGACY))]
    for k in range(seconds * 50):
        t = start + k * S // 50
        records.append(("/tf", t, f.tf_message(_transforms(f, [("odom", "base_link"), ("base_link", "arm")],
                                                           t - 2_000_000, rng))))
        if k % 5 == 0:  # the same recording time as the tf2 message above every other time
            recorded = t if k % 10 == 0 else t + 3_000_000
            records.append(("/tf", recorded, f.tf_message(_transforms(f, [("map", "odom")], t, rng), LEGACY)))
        if k % 12 == 0:
            records.append(("/points", t + 1, cloud_to_msg(rng.normal(size=(2000, 3)), f, frame="camera",
                                                           stamp_ns=t)))
    from base_placement.core.grid import OccupancyGrid

    grid = OccupancyGrid(np.zeros((20, 20), dtype=np.int8), 0.1, (-1.0, -1.0))
    records.append(("/map", start, grid_to_msg(grid, f, frame="map", stamp_ns=start)))
    return write_bag(path, records, storage="bag", factory=f, compression=compression,
                     chunk_bytes=chunk_bytes)


def tf_connections(reader):
    return [c for c in reader.connections if c.topic in bag_tf.TF_TOPICS]


def through_rosbags(reader, conns):
    index = {id(c): k for k, c in enumerate(conns)}
    return RawMessages.from_records([(index[id(c)], t, raw) for c, t, raw in reader.messages(connections=conns)])


def assert_same(got, want):
    assert len(got) == len(want) > 0
    assert np.array_equal(got.connection, want.connection) and np.array_equal(got.time_ns, want.time_ns)
    assert all(got.raw(i) == want.raw(i) for i in range(len(got)))


@pytest.mark.parametrize("compression", ["none", "bz2", "lz4"])
def test_chunks_give_what_rosbags_reads_message_by_message(compression, tmp_path):
    bag = recording(tmp_path / "r.bag", compression)
    with AnyReader([bag]) as reader:
        conns = tf_connections(reader)
        assert {c.msgtype for c in conns} == {"tf2_msgs/msg/TFMessage", LEGACY} and len(conns) == 4
        bag1, why = indexed_reader(conns)
        assert bag1 is reader.readers[0] and why == ""
        chunks = {e.chunk_pos for c in conns for e in bag1.indexes[c.id]}
        assert len(chunks) > 20  # tf spread over many chunks
        got = read_raw_messages(bag1, conns, "bag r")
        assert_same(got, through_rosbags(reader, conns))
        assert len(got.data) < sum(ch.datasize for ch in bag1.chunks.values()) or compression != "none"
        # connections asked for in another order: rosbags breaks ties of equal times by that order
        assert_same(read_raw_messages(bag1, conns[::-1], "bag r"), through_rosbags(reader, conns[::-1]))


def test_the_buffer_is_the_one_rosbags_reading_gives(tmp_path, monkeypatch):
    """read_tf from the chunks and through rosbags (the fallback, which warns): the same
    samples per edge, the same report, and read_bag_scene's cloud in the map frame."""
    bag = recording(tmp_path / "r.bag", "lz4")
    with AnyReader([bag]) as reader:
        fast, report = bag_tf.read_tf(reader, "bag r", 0.5)
        monkeypatch.setattr(bag_tf, "indexed_reader", lambda conns: (None, "a test says so"))
        with pytest.warns(UserWarning, match=r"bag r: reading tf message by message through rosbags "
                                             r"\(a test says so\)"):
            slow, slow_report = bag_tf.read_tf(reader, "bag r", 0.5)
    assert report == slow_report and {(c.msgtype, c.used) for c in report} == {
        ("tf2_msgs/msg/TFMessage", True), (LEGACY, True)}
    assert fast._edges.keys() == slow._edges.keys() == {"base_link", "arm", "odom", "laser", "camera"}
    for child, edge in fast._edges.items():
        other = slow._edges[child]
        assert (edge.parent, edge.static) == (other.parent, other.static)
        assert all(np.array_equal(a, b) for a, b in zip(edge.merged(None), other.merged(None)))
    stamps = np.linspace(50.1, 53.9, 57) * S
    assert np.array_equal(fast.lookup_many("map", "camera", stamps), slow.lookup_many("map", "camera", stamps))
    monkeypatch.undo()
    assert read_bag_scene(bag).transformed


def test_only_ros1_bags_of_one_reader_are_read_from_chunks(tmp_path):
    ros2 = RosbagsFactory(get_typestore(Stores.ROS2_HUMBLE))
    records = [("/tf", 5 * S, ros2.tf_message(_transforms(ros2, [("a", "b")], 5 * S, np.random.default_rng(0))))]
    mcap = write_bag(tmp_path / "r_mcap", records, storage="mcap", factory=ros2)
    with AnyReader([mcap]) as reader:
        assert indexed_reader(tf_connections(reader)) == (None, "")
    first, second = recording(tmp_path / "a.bag", seconds=1), recording(tmp_path / "b.bag", seconds=1, seed=1)
    with AnyReader([first, second]) as reader:
        assert indexed_reader(tf_connections(reader)) == (None, "the connections come from several bags")


def _record(fields, data):
    header = b"".join(struct.pack("<I", len(name) + 1 + len(value)) + name + b"=" + value
                      for name, value in fields)
    return struct.pack("<I", len(header)) + header + struct.pack("<I", len(data)) + data


def message(conn, time_ns, data, order=("op", "conn", "time")):
    values = {"op": b"\x02", "conn": struct.pack("<I", conn),
              "time": struct.pack("<II", time_ns // S, time_ns % S)}
    return _record([(name.encode(), values[name]) for name in order], data)


def test_records_of_another_layout_or_behind_a_connection_record_are_walked():
    """The first record's header layout is read in bulk; a record with its fields in another
    order, and an index offset that points at a connection record before the message (rosbags
    skips it too), are walked one by one."""
    connection = _record([(b"op", b"\x07"), (b"conn", struct.pack("<I", 1)), (b"topic", b"/tf")],
                         b"type=x")
    parts = [message(1, 5 * S + 7, b"first"), connection, message(1, 6 * S, b"second!"),
             message(1, 7 * S, b"third", order=("time", "op", "conn")), message(1, 8 * S, b"4th")]
    chunk = b"".join(parts)
    at = np.cumsum([0] + [len(p) for p in parts])
    offsets = np.array([at[0], at[1], at[3], at[4]])
    starts, lengths, layout = bag1_chunks._split(chunk, offsets, np.ones(4, dtype=np.int64),
                                                 np.array([5 * S + 7, 6 * S, 7 * S, 8 * S]), None)
    assert [chunk[s:s + n] for s, n in zip(starts, lengths)] == [b"first", b"second!", b"third", b"4th"]
    assert layout.size == len(parts[0]) - 4 - 4 - len(b"first")
    one = np.ones(1, dtype=np.int64)
    for tiny in (b"", b"\x01", parts[0][:6]):
        with pytest.raises(bag1_chunks._RecordError, match="no record header|runs past"):
            bag1_chunks._split(tiny, np.zeros(1, dtype=np.int64), one, one, layout)


@pytest.mark.parametrize("damage, problem", [
    ("conn", "the record is on connection 9, the index says"),
    ("time", "the record is stamped"),
    ("length", "the message.s 1000000 bytes run past the chunk's end"),
    ("header", "a record header of .* bytes runs past the chunk's end"),
])
def test_a_record_that_does_not_fit_the_index_names_chunk_and_offset(damage, problem, tmp_path):
    bag = recording(tmp_path / "r.bag")
    with AnyReader([bag]) as reader:
        conns = tf_connections(reader)
        bag1 = reader.readers[0]
        entry = max((bag1.indexes[c.id] for c in conns), key=len)[3]
        chunk = bag1.chunks[entry.chunk_pos]
        data = bag1_chunks._chunk_data(bag1, entry.chunk_pos, "chunk")
        _, fields, end = bag1_chunks._walk(data, entry.offset)
    where = {"conn": (fields["conn"][0], struct.pack("<I", 9)),
             "time": (fields["time"][0], struct.pack("<I", 12345)),
             "length": (end, struct.pack("<I", 10**6)),
             "header": (entry.offset, struct.pack("<I", 10**6))}[damage]
    raw = bytearray(bag.read_bytes())
    at = chunk.datapos + where[0]
    raw[at:at + len(where[1])] = where[1]
    bag.write_bytes(bytes(raw))
    with AnyReader([bag]) as reader, pytest.raises(
            BagChunkError, match=rf"^bag r: chunk at byte {entry.chunk_pos}, record at offset "
                                 rf"{entry.offset} \(/tf\): {problem}"):
        bag_tf.read_tf(reader, "bag r", 0.5)


def test_truncated_undecompressable_and_unindexed_bags_say_so(tmp_path):
    bag = recording(tmp_path / "r.bag")
    with AnyReader([bag]) as reader:  # the file cut short while open: its index was read before
        with open(bag, "r+b") as f:
            f.truncate(bag.stat().st_size // 2)
        with pytest.raises(BagChunkError, match=r"^bag r: chunk at byte \d+ is truncated: \d+ of \d+ bytes"):
            bag_tf.read_tf(reader, "bag r", 0.5)
    with pytest.raises(BagError, match="cannot be read"):  # cut short before opening: no index
        read_bag_scene(bag)

    packed = recording(tmp_path / "z.bag", "bz2")
    with AnyReader([packed]) as reader:
        bag1 = reader.readers[0]
        chunk = bag1.chunks[bag1.indexes[tf_connections(reader)[0].id][-1].chunk_pos]
    raw = bytearray(packed.read_bytes())
    raw[chunk.datapos + chunk.datasize // 2:chunk.datapos + chunk.datasize // 2 + 16] = bytes(16)
    packed.write_bytes(bytes(raw))
    with AnyReader([packed]) as reader, pytest.raises(BagChunkError, match=r"cannot be decompressed"):
        bag_tf.read_tf(reader, "bag z", 0.5)

    from rosbags.rosbag1 import Writer

    unindexed = tmp_path / "u.bag"
    writer = Writer(unindexed)
    writer.open()
    writer.abort()  # a recording that never closed: rosbags refuses it, and so do we, in one line
    with pytest.raises(BagError, match="not indexed"):
        read_bag_scene(unindexed)
