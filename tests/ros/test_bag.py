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


def record(path, storage, exported, *, tf=True, tf_at=(4, 6), early_cloud=True):
    """A recording like a robot's: latched map at 1 s, the head camera's cloud (optical frame)
    at 5 s, base_link moving in odom (samples at ``tf_at`` seconds, symmetric about the true
    pose so interpolation at 5 s recovers it), static map->odom and base_link->camera."""
    f = RosbagsFactory(get_typestore(STORES[storage]))
    T_map_cam = exported.T_map_camera
    base = Pose2D(T_map_cam[0, 3] - 0.3, T_map_cam[1, 3] + 0.2, 0.4)  # any base pose will do
    T_map_odom = pose2d_to_matrix(Pose2D(0.5, -0.25, 0.1))
    T_odom_base = np.linalg.inv(T_map_odom) @ pose2d_to_matrix(base)
    T_base_cam = np.linalg.inv(pose2d_to_matrix(base)) @ T_map_cam
    cloud_cam = exported.cloud @ np.linalg.inv(T_map_cam)[:3, :3].T + np.linalg.inv(T_map_cam)[:3, 3]
    records = [("/map", 1 * S, grid_to_msg(exported.grid, f, frame="map", stamp_ns=1 * S)),
               ("/points", 5 * S, cloud_to_msg(cloud_cam, f, frame="head_rgbd_sensor_rgb_frame",
                                                stamp_ns=5 * S, float64=True))]
    if early_cloud:  # a few map-frame points at 2 s: --at 2 must pick this one
        records.append(("/points", 2 * S, cloud_to_msg(exported.cloud[::50], f, frame="map",
                                                        stamp_ns=2 * S, float64=True)))
    if tf:
        records.append(("/tf_static", 1 * S, f.tf_message([
            transform(f, "map", "odom", 1 * S, T_map_odom),
            transform(f, "base_link", "head_rgbd_sensor_rgb_frame", 1 * S, T_base_cam)])))
        for t, sign in zip(tf_at, (-1, 1)):
            shift = pose2d_to_matrix(Pose2D(0.02 * sign, -0.01 * sign, 0.05 * sign))
            T = T_odom_base @ shift if len(tf_at) == 2 else T_odom_base
            records.append(("/tf", int(t * S), f.tf_message([transform(f, "odom", "base_link", int(t * S), T)])))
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
        tf.add("odom", "base_link", t * S, T @ pose2d_to_matrix(Pose2D(0.02 * sign, -0.01 * sign, 0.05 * sign)))
    got = tf.lookup("odom", "base_link", 5 * S)
    # translation interpolates linearly, so the shifts cancel only up to second order in the yaw
    assert np.allclose(got[:3, :3], T[:3, :3]) and np.allclose(got[:3, 3], T[:3, 3], atol=1e-3)


@pytest.mark.parametrize("storage", ["bag", "db3", "mcap"])
def test_bag_plans_like_the_files(storage, exported, tmp_path, capsys):
    name = "scene.bag" if storage == "bag" else f"scene_{storage}"
    bag = record(tmp_path / name, storage, exported, tf_at=(5,))
    from_files = plan_json(["--map", str(exported.path / "map.yaml"),
                            "--cloud", str(exported.path / "cloud.ply"), *exported.plan_args()], capsys)
    from_bag = plan_json(["--bag", str(bag), *exported.plan_args()], capsys)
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
