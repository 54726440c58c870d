"""`plan --bag`: ROS 1 .bag and ROS 2 .db3 / .mcap recordings of a `sim export` scene give the
same plan as the exported files; broken bags give one line and exit code 2."""

import json
import math

from tests.ros import requires

requires("rosbags")

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from base_placement.cli.main import main
from base_placement.core.pose import Pose2D
from base_placement.ros.bag import BagError, RosbagsFactory, read_bag_scene, write_bag
from base_placement.ros.convert import (
    MessageError,
    cloud_to_msg,
    grid_to_msg,
    matrix_to_transform,
    pose2d_to_matrix,
)
from base_placement.ros.tf import TransformLookupError

S = 1_000_000_000
STORES = {"bag": Stores.ROS1_NOETIC, "db3": Stores.ROS2_HUMBLE, "mcap": Stores.ROS2_HUMBLE}


def transform(f, parent, child, stamp, T):
    return f.new("geometry_msgs/TransformStamped", header=f.header(parent, stamp),
                 child_frame_id=child, transform=matrix_to_transform(T, f))


def record(path, storage, exported, *, tf=True, tf_at=(4, 6), early_cloud=True,
           tf_type="tf2_msgs/msg/TFMessage", legacy_map_odom=False, extra=()):
    """A recording like a robot's: latched map at 1 s, the head camera's cloud (optical frame)
    at 5 s, base_link moving in odom (samples at ``tf_at`` seconds, symmetric about the true
    pose so interpolation at 5 s recovers it), static map->odom and base_link->camera.

    Every tf message is of ``tf_type``; with ``legacy_map_odom`` map->odom is instead broadcast
    on ``/tf`` at ``tf_at`` as ROS 1 ``tf/tfMessage`` beside the tf2 messages (two connections on
    one topic). ``extra`` records are added as they are."""
    f = RosbagsFactory(get_typestore(STORES[storage]))
    T_map_cam = exported.T_map_camera
    base = Pose2D(T_map_cam[0, 3] - 0.3, T_map_cam[1, 3] + 0.2, 0.4)  # any base pose will do
    T_map_odom = pose2d_to_matrix(Pose2D(0.5, -0.25, 0.1))
    T_odom_base = np.linalg.inv(T_map_odom) @ pose2d_to_matrix(base)
    T_base_cam = np.linalg.inv(pose2d_to_matrix(base)) @ T_map_cam
    cloud_cam = exported.cloud @ np.linalg.inv(T_map_cam)[:3, :3].T + np.linalg.inv(T_map_cam)[:3, 3]
    records = [("/map", 1 * S, grid_to_msg(exported.grid, f, frame="map", stamp_ns=1 * S)),
               ("/points", 5 * S, cloud_to_msg(cloud_cam, f, frame="head_rgbd_sensor_rgb_frame",
                                                stamp_ns=5 * S, float64=True)), *extra]
    if early_cloud:  # a few map-frame points at 2 s: --at 2 must pick this one
        records.append(("/points", 2 * S, cloud_to_msg(exported.cloud[::50], f, frame="map",
                                                        stamp_ns=2 * S, float64=True)))
    if tf:
        static = [transform(f, "base_link", "head_rgbd_sensor_rgb_frame", 1 * S, T_base_cam)]
        if not legacy_map_odom:
            static.insert(0, transform(f, "map", "odom", 1 * S, T_map_odom))
        records.append(("/tf_static", 1 * S, f.tf_message(static, tf_type)))
        for t, sign in zip(tf_at, (-1, 1)):
            shift = pose2d_to_matrix(Pose2D(0.02 * sign, -0.01 * sign, 0.05 * sign))
            T = T_odom_base @ shift if len(tf_at) == 2 else T_odom_base
            records.append(("/tf", int(t * S), f.tf_message([transform(f, "odom", "base_link", int(t * S), T)],
                                                             tf_type)))
            if legacy_map_odom:
                records.append(("/tf", int(t * S), f.tf_message(
                    [transform(f, "map", "odom", int(t * S), T_map_odom)], "tf/msg/tfMessage")))
    return write_bag(path, records, storage=storage, factory=f)


def plan_json(argv, capsys):
    code = main(["plan", *argv, "--robot-pose", "1.5", "-2", "2", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def test_symmetric_samples_interpolate_to_the_true_pose():
    """The recording's premise: midway between T shift(-) and T shift(+) is T (up to rounding)."""
    T = pose2d_to_matrix(Pose2D(0.3, 0.2, 0.4))
    from base_placement.ros.tf import TransformBuffer

    tf = TransformBuffer()
    for t, sign in ((4, -1), (6, 1)):
        tf.add_matrix("odom", "base_link", t * S, T @ pose2d_to_matrix(Pose2D(0.02 * sign, -0.01 * sign, 0.05 * sign)))
    got = tf.lookup("odom", "base_link", 5 * S)
    # translation interpolates linearly, so the shifts cancel only up to second order in the yaw
    assert np.allclose(got[:3, :3], T[:3, :3]) and np.allclose(got[:3, 3], T[:3, 3], atol=1e-3)


#: Plans from a bag and from files are compared with the paper's strategy: its costs are straight
#: lines, exact to the last bit; the reach strategy's are grid path lengths, which move by a cell
#: with the last bits of a pose.
PAPER = ["--strategy", "paper"]


@pytest.mark.parametrize("storage", ["bag", "db3", "mcap"])
def test_bag_plans_like_the_files(storage, exported, tmp_path, capsys):
    name = "scene.bag" if storage == "bag" else f"scene_{storage}"
    bag = record(tmp_path / name, storage, exported, tf_at=(5,))
    from_files = plan_json(["--map", str(exported.path / "map.yaml"),
                            "--cloud", str(exported.path / "cloud.ply"), *exported.plan_args(), *PAPER],
                           capsys)
    from_bag = plan_json(["--bag", str(bag), *exported.plan_args(), *PAPER], capsys)
    assert from_bag["bag"]["transformed"] and from_bag["bag"]["cloud_stamp"] == 5.0
    assert from_bag["cloud"] == from_files["cloud"]
    assert len(from_files["candidates"]) >= 2
    for a, b in zip(from_bag["candidates"], from_files["candidates"], strict=True):
        assert a == pytest.approx(b, abs=1e-9)
    tries = lambda doc: [(t["reasons"], t["body_points"], t["arm_points"])  # noqa: E731
                         for d in doc["directions"] for t in d["tries"]]
    assert tries(from_bag) == tries(from_files)


def test_bare_storage_files_and_interpolated_tf(exported, tmp_path):
    bag = record(tmp_path / "moving_mcap", "mcap", exported)
    scene = read_bag_scene(next(bag.glob("*.mcap")))  # the storage file alone, no metadata.yaml
    assert scene.cloud_frame == "head_rgbd_sensor_rgb_frame" and scene.map_frame == "map"
    assert np.allclose(scene.cloud, exported.cloud, atol=2e-3)  # interpolated base pose
    assert np.array_equal(scene.grid.data, exported.grid.data)


def test_at_picks_the_nearest_cloud_and_the_map_before_it(exported, tmp_path):
    bag = record(tmp_path / "s.bag", "bag", exported)
    early = read_bag_scene(bag, at_ns=int(2.4 * S))
    assert early.cloud_recorded_ns == 2 * S and not early.transformed
    assert len(early.cloud) == len(exported.cloud[::50]) and early.map_recorded_ns == 1 * S
    assert read_bag_scene(bag).cloud_recorded_ns == 5 * S


def test_plan_at_reports_which_cloud_it_used(exported, tmp_path, capsys):
    bag = record(tmp_path / "s.bag", "bag", exported)
    doc = plan_json(["--bag", str(bag), "--at", "2.4", *exported.plan_args()], capsys)
    assert doc["bag"]["cloud_recorded"] == 2.0 and doc["bag"]["cloud_frame"] == "map"
    assert doc["cloud"]["points"] == len(exported.cloud[::50]) and not doc["bag"]["transformed"]
    code = main(["plan", "--bag", str(bag), "--at", "nan", *exported.plan_args()])
    assert code == 2 and "--at" in capsys.readouterr().err


def test_missing_topic_wrong_type_no_tf_stale_tf(exported, tmp_path):
    bag = record(tmp_path / "s.bag", "bag", exported)
    with pytest.raises(BagError, match=r"no cloud topic '/camera/points' \(topics: .*/points"):
        read_bag_scene(bag, cloud_topic="/camera/points")
    with pytest.raises(BagError, match="carries sensor_msgs/msg/PointCloud2, expected nav_msgs"):
        read_bag_scene(bag, map_topic="/points")
    no_tf = record(tmp_path / "no_tf.bag", "bag", exported, tf=False, early_cloud=False)
    with pytest.raises(TransformLookupError, match="no transform from 'head_rgbd_sensor_rgb_frame' to 'map'"):
        read_bag_scene(no_tf)
    stale = record(tmp_path / "stale.bag", "bag", exported, tf_at=(30,), early_cloud=False)
    with pytest.raises(TransformLookupError, match="25.000 s away"):
        read_bag_scene(stale)


@pytest.mark.parametrize("storage", ["bag", "db3", "mcap"])
def test_truncated_and_corrupt_bags_exit_2_with_one_line(storage, exported, tmp_path, capsys):
    bag = record(tmp_path / ("s.bag" if storage == "bag" else f"s_{storage}"), storage, exported)
    data_file = bag if storage == "bag" else next(bag.glob(f"*.{storage}"))
    raw = data_file.read_bytes()
    rng = np.random.default_rng(0)
    cases = {"half": raw[: len(raw) // 2], "head": raw[:100], "empty": b"",
             "garbage": rng.integers(0, 256, 5000, dtype=np.uint8).tobytes()}
    flipped = bytearray(raw)
    flipped[len(raw) // 3: len(raw) // 3 + 64] = bytes(64)
    cases["zeroed"] = bytes(flipped)
    for label, content in cases.items():
        data_file.write_bytes(content)
        code = main(["plan", "--bag", str(data_file), *exported.plan_args()])
        err = capsys.readouterr().err
        assert code == 2 or (label == "zeroed" and code == 0), (label, code, err)
        if code == 2:
            assert err.startswith("error:") and len(err.strip().splitlines()) == 1, (label, err)
            assert "Traceback" not in err


def test_bag_and_file_flags_are_exclusive(exported, tmp_path, capsys):
    code = main(["plan", "--bag", str(tmp_path / "x.bag"), "--map", str(exported.path / "map.yaml"),
                 *exported.plan_args()])
    assert code == 2 and "--bag replaces --map" in capsys.readouterr().err
    code = main(["plan", "--cloud", str(exported.path / "cloud.ply"), *exported.plan_args()])
    assert code == 2 and "give --map and --cloud, or --bag" in capsys.readouterr().err
    code = main(["plan", "--bag", str(tmp_path / "none.bag"), *exported.plan_args()])
    assert code == 2 and "bag not found" in capsys.readouterr().err


# -- real robots' recordings: legacy tf, mixed connections, errors that fit a line --------------

def test_legacy_tf_messages_plan_like_tf2(exported, tmp_path, capsys):
    """A ROS 1 bag whose tf is all `tf/tfMessage` (older broadcasters) plans exactly like the
    same recording with `tf2_msgs/TFMessage`; today's reader did not see it at all."""
    from base_placement.benchmark.tf_reference import reference_read_tf
    from base_placement.ros.bag_tf import tf_connection_verdict

    legacy = record(tmp_path / "legacy.bag", "bag", exported, tf_type="tf/msg/tfMessage")
    tf2 = record(tmp_path / "tf2.bag", "bag", exported)
    a = plan_json(["--bag", str(legacy), *exported.plan_args()], capsys)
    b = plan_json(["--bag", str(tf2), *exported.plan_args()], capsys)
    assert a["candidates"] == b["candidates"] and a["directions"] == b["directions"]
    assert a["cloud"] == b["cloud"] and a["bag"]["transformed"]
    fed = {(c["topic"], c["msgtype"], c["messages"], c["transforms"]) for c in a["bag"]["tf_connections"]}
    assert fed == {("/tf", "tf/msg/tfMessage", 2, 2), ("/tf_static", "tf/msg/tfMessage", 1, 2)}
    from rosbags.highlevel import AnyReader

    with AnyReader([legacy]) as reader:
        assert all(tf_connection_verdict(c, False) == "" and c.digest == "94810edda583a504dfda3829e70d7eec"
                   for c in reader.connections if c.topic.startswith("/tf"))
        with pytest.raises(TransformLookupError):
            reference_read_tf(reader).lookup("map", "head_rgbd_sensor_rgb_frame", 5 * S)


def test_mixed_connections_on_one_topic(exported, tmp_path, capsys):
    """/tf carries tf2_msgs (odom -> base_link), tf/tfMessage (map -> odom) and a foreign type:
    the first two feed the buffer, the third is listed as ignored with the reason."""
    f = RosbagsFactory(get_typestore(STORES["bag"]))
    foreign = ("/tf", 3 * S, f.new("std_msgs/String", data="not a transform"))
    bag = record(tmp_path / "mixed.bag", "bag", exported, tf_at=(5,), legacy_map_odom=True,
                 extra=[foreign])
    from_files = plan_json(["--map", str(exported.path / "map.yaml"),
                            "--cloud", str(exported.path / "cloud.ply"), *exported.plan_args(), *PAPER],
                           capsys)
    doc = plan_json(["--bag", str(bag), *exported.plan_args(), *PAPER], capsys)
    for a, b in zip(doc["candidates"], from_files["candidates"], strict=True):
        assert a == pytest.approx(b, abs=1e-9)
    conns = {(c["topic"], c["msgtype"]): c for c in doc["bag"]["tf_connections"]}
    assert conns["/tf", "tf2_msgs/msg/TFMessage"]["used"] and conns["/tf", "tf/msg/tfMessage"]["used"]
    assert conns["/tf", "tf/msg/tfMessage"]["transforms"] == 1
    assert conns["/tf_static", "tf2_msgs/msg/TFMessage"]["transforms"] == 1
    ignored = conns["/tf", "std_msgs/msg/String"]
    assert not ignored["used"] and ignored["reason"] == "not tf2_msgs/msg/TFMessage or tf/msg/tfMessage"
    main(["plan", "--bag", str(bag), *exported.plan_args()])
    assert "/tf (tf/msg/tfMessage, 1 transform)" in capsys.readouterr().out


def test_errors_fit_a_line_and_mark_the_topics(exported, tmp_path):
    f = RosbagsFactory(get_typestore(STORES["bag"]))
    extra = [(f"/diagnostics_{i:02d}", 3 * S, f.new("std_msgs/String", data="x")) for i in range(20)]
    bag = record(tmp_path / "many.bag", "bag", exported, extra=extra)
    with pytest.raises(BagError) as info:
        read_bag_scene(bag, map_topic="/mapp")
    msg = str(info.value)
    assert "/points (sensor_msgs/msg/PointCloud2) [cloud]" in msg and "/tf (tf2_msgs/msg/TFMessage) [tf]" in msg
    assert "/diagnostics_00 (std_msgs/msg/String) [ignored]" in msg and "and 16 more" in msg
    assert msg.endswith("nearest by name: '/map'") and len(msg) < 700
    no_tf = record(tmp_path / "no_tf.bag", "bag", exported, tf=False, early_cloud=False, extra=extra[:1])
    with pytest.raises(TransformLookupError) as info:
        read_bag_scene(no_tf)
    assert str(info.value).endswith("no transforms were recorded; no tf connection was read")
    stale = record(tmp_path / "l.bag", "bag", exported, tf_type="tf/msg/tfMessage", tf_at=(30,),
                   early_cloud=False, extra=[("/tf", 3 * S, f.new("std_msgs/String", data="x"))])
    with pytest.raises(TransformLookupError) as info:
        read_bag_scene(stale)
    msg = str(info.value)
    assert "25.000 s away from the requested 5.000 s (tolerance 0.500 s); tf from " in msg
    assert "/tf (tf/msg/tfMessage, 1 messages)" in msg and "/tf_static (tf/msg/tfMessage, 1 messages)" in msg
    assert msg.endswith("; ignored /tf (std_msgs/msg/String, not tf2_msgs/msg/TFMessage or tf/msg/tfMessage)")


def test_a_malformed_tf_message_names_topic_and_time(exported, tmp_path):
    """A tf message whose bytes are not a TFMessage (a foreign writer's bug): one line naming
    the topic, the message's recording time and what is wrong."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag1 import Writer

    from base_placement.ros.bag_tf import tf_connection_verdict

    good = record(tmp_path / "good.bag", "bag", exported, tf_at=(5,), early_cloud=False)
    bad = tmp_path / "bad.bag"
    with AnyReader([good]) as reader, Writer(bad) as writer:
        conns = {}
        for conn, t, raw in reader.messages():
            if conn.id not in conns:
                conns[conn.id] = writer.add_connection(conn.topic, conn.msgtype, msgdef=conn.msgdef.data,
                                                       md5sum=conn.digest)
            writer.write(conns[conn.id], t, raw[:-9] if conn.topic == "/tf" else raw)
        assert all(tf_connection_verdict(c, False) == "" for c in reader.connections if c.topic == "/tf")
    with pytest.raises(MessageError, match=r"topic /tf \(tf2_msgs/msg/TFMessage\), message recorded at "
                                       r"5\.000 s: TFMessage is truncated at transforms\[0\]\.transform"):
        read_bag_scene(bad)


def test_plan_on_a_bag_records_on_the_bags_clock(exported, tmp_path, capsys):
    """``plan --bag --record`` (issue 18): the recording's messages carry the cloud's stamp."""
    pytest.importorskip("mcap_protobuf")
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    bag = record(tmp_path / "scene.bag", "bag", exported, tf_at=(5,))
    doc = plan_json(["--bag", str(bag), *exported.plan_args(), "--record", str(tmp_path / "plan.mcap")], capsys)
    with open(tmp_path / "plan.mcap", "rb") as f:
        got = {ch.topic: (m.log_time, d) for _, ch, m, d in
               make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()}
    assert {"/map", "/cloud", "/plan/tries", "/plan/ranking"} <= set(got)
    assert got["/cloud"][0] == got["/plan/tries"][0] == 5_000_000_000  # the cloud's stamp, 5 s
    cloud = got["/cloud"][1]
    assert len(cloud.data) // cloud.point_stride == doc["cloud"]["points"]


@pytest.mark.parametrize("storage", ["bag", "mcap"])
def test_a_recorded_turned_costmap_plans_with_map_kind_costmap(storage, exported, tmp_path, capsys):
    """Nav2's global costmap recorded beside the map, turned (its origin has a yaw): with
    --map-kind costmap every stand point's cell is known and cheaper than inscribed."""
    from scipy import ndimage

    from base_placement.core.grid import OccupancyGrid
    from base_placement.core.map_checks import costmap_free

    g = exported.grid
    lethal = g.blocked(False)
    dist = ndimage.distance_transform_edt(~lethal) * g.resolution
    cost = np.where(lethal, 100, np.where(dist <= 0.25, 99, np.clip(98 * np.exp(-4 * (dist - 0.25)), 0, 98)))
    # the same cells, turned by 90 degrees about the map's origin, and the cloud with them
    theta = math.pi / 2
    ox, oy = g.origin
    costmap = OccupancyGrid(cost.astype(np.int8), g.resolution, (-oy, ox), origin_yaw=theta)
    f = RosbagsFactory(get_typestore(STORES[storage]))
    turned_cloud = np.column_stack([-exported.cloud[:, 1], exported.cloud[:, 0], exported.cloud[:, 2]])
    bag = write_bag(tmp_path / ("costmap.bag" if storage == "bag" else f"costmap_{storage}"), [
        ("/global_costmap/costmap", 1 * S, grid_to_msg(costmap, f, frame="map", stamp_ns=1 * S)),
        ("/points", 5 * S, cloud_to_msg(turned_cloud, f, frame="map", stamp_ns=5 * S, float64=True))],
        storage=storage, factory=f)
    x, y, z = (float(v) for v in exported.plan_args()[1:4])
    args = ["--object", str(-y), str(x), str(z), *exported.plan_args()[4:]]
    code = main(["plan", "--bag", str(bag), "--map-topic", "/global_costmap/costmap", "--map-kind", "costmap",
                 *args, "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    doc = json.loads(out.out)
    assert doc["params"]["map_kind"] == "costmap" and doc["candidates"]
    xy = np.array([[c["x"], c["y"]] for c in doc["candidates"]])
    assert costmap_free(costmap, xy).all()
    tries = [t for d in doc["directions"] for t in d["tries"]]
    free = costmap_free(costmap, np.array([[t["x"], t["y"]] for t in tries]))
    assert all(("map" in t["reasons"]) == (not ok) for t, ok in zip(tries, free))


def test_an_organised_cloud_gives_the_planner_its_look(exported, tmp_path, capsys):
    # the head camera's cloud as a depth camera's driver records it: rows x columns of points in
    # its optical frame, NaN where there was no return; `plan --bag` then knows where the camera
    # saw past the points (the look at the cloud's transform), an unorganised cloud gives none
    from base_placement.io.camerafile import load_camera, load_depth

    camera, depth = load_camera(exported.path / "camera.json"), load_depth(exported.path / "depth.png")
    k = camera.intrinsics
    v, u = np.mgrid[0:k.height, 0:k.width]
    z = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan)
    points = np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=-1).reshape(-1, 3)
    f = RosbagsFactory(get_typestore(STORES["mcap"]))
    msg = cloud_to_msg(points, f, frame="map", stamp_ns=5 * S, float64=True)
    msg.height, msg.width, msg.row_step = k.height, k.width, msg.point_step * k.width
    T = camera.T_map_camera
    static = [transform(f, "map", "head_rgbd_sensor_rgb_frame", 1 * S, T)]
    msg.header.frame_id = "head_rgbd_sensor_rgb_frame"
    bag = write_bag(tmp_path / "organised_mcap", [
        ("/map", 1 * S, grid_to_msg(exported.grid, f, frame="map", stamp_ns=1 * S)),
        ("/points", 5 * S, msg), ("/tf_static", 1 * S, f.tf_message(static, "tf2_msgs/msg/TFMessage"))],
        storage="mcap", factory=f)
    scene = read_bag_scene(bag)
    assert len(scene.views) == 1 and scene.as_dict()["organised"]
    view = scene.views[0]
    assert np.allclose(view.T_map_camera, T) and view.depth.shape == (k.height, k.width)
    assert view.intrinsics.fx == pytest.approx(k.fx, rel=1e-6)
    unorganised = read_bag_scene(record(tmp_path / "plain_mcap", "mcap", exported, tf_at=(5,)))
    assert unorganised.views == () and not unorganised.as_dict()["organised"]
    doc = plan_json(["--bag", str(bag), *exported.plan_args()], capsys)  # and it plans
    assert doc["bag"]["organised"] and doc["candidates"]
