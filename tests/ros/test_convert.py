"""ROS message conversions: grids, clouds of any layout, poses; malformed messages fail typed."""

import math
from types import SimpleNamespace as NS

from tests.ros import requires

requires("rosbags")

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_typestore

from base_placement.core.errors import BasePlacementError, MapError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.ros.bag import RosbagsFactory
from base_placement.ros.convert import (
    MessageError,
    cloud_from_msg,
    cloud_in_frame,
    cloud_to_msg,
    cloud_xyz_view,
    grid_from_msg,
    grid_to_msg,
    matrix_to_pose,
    matrix_to_pose2d,
    pose2d_to_matrix,
    pose2d_to_pose,
    pose_to_matrix,
    stamp_to_ns,
    yaw_to_quaternion,
)

FACTORIES = {"ros1": RosbagsFactory(get_typestore(Stores.ROS1_NOETIC)),
             "ros2": RosbagsFactory(get_typestore(Stores.ROS2_HUMBLE))}


def quat(yaw=0.0):
    x, y, z, w = yaw_to_quaternion(yaw)
    return NS(x=x, y=y, z=z, w=w)


def grid_msg(data, width, height, resolution=0.05, origin=(1.0, -2.0), yaw=0.0):
    pose = NS(position=NS(x=origin[0], y=origin[1], z=0.0), orientation=quat(yaw))
    info = NS(width=width, height=height, resolution=resolution, origin=pose)
    return NS(header=NS(frame_id="map", stamp=NS(secs=1, nsecs=2)), info=info, data=data)


@pytest.mark.parametrize("flavour", sorted(FACTORIES))
def test_grid_round_trip_keeps_cells_origin_and_resolution(flavour, rng):
    values = rng.choice([-1, 0, 100, 37], size=(7, 11)).astype(np.int8)
    grid = OccupancyGrid(values, 0.1, (-1.5, 2.25))
    msg = grid_to_msg(grid, FACTORIES[flavour], frame="map", stamp_ns=3_000_000_007)
    assert msg.info.width == 11 and msg.info.height == 7
    back = grid_from_msg(msg)
    assert back.data.tolist() == values.tolist()
    assert back.origin == (-1.5, 2.25) and back.resolution == pytest.approx(0.1)
    assert stamp_to_ns(msg.header.stamp) == 3_000_000_007


def test_grid_from_rospy_style_tuple_data_is_row_major_from_origin():
    # nav_msgs: data[row * width + col], row 0 at the origin (lowest y)
    msg = grid_msg(tuple([0, 0, 100, -1, 0, 0]), width=3, height=2)
    g = grid_from_msg(msg)
    assert g.data.tolist() == [[0, 0, 100], [-1, 0, 0]]
    assert g.blocked()[0, 2] and g.cell_to_world(np.array([0, 2])).tolist() == pytest.approx([1.125, -1.975])


@pytest.mark.parametrize("bad, error, words", [
    (dict(data=(0, 0, 0)), MessageError, "holds 3 values"),
    (dict(data=(0, 0, 0, 0, 0, 101)), MapError, "0..100"),
    (dict(resolution=float("nan")), MessageError, "resolution"),
    (dict(width=0, data=()), MapError, "empty"),
])
def test_malformed_grid_names_the_field(bad, error, words):
    kwargs = dict(data=(0,) * 6, width=3, height=2) | bad
    with pytest.raises(error, match=words):
        grid_from_msg(grid_msg(**kwargs))


def test_cloud_round_trip_float32_is_a_zero_copy_view(rng):
    pts = rng.uniform(-3, 3, size=(500, 3))
    pts[7] = np.nan
    msg = cloud_to_msg(pts, FACTORIES["ros1"], frame="camera", stamp_ns=5)
    assert msg.point_step == 16 and not msg.is_dense
    view = cloud_xyz_view(msg)
    assert view.shape == (500, 3) and view.dtype == np.float32
    assert np.shares_memory(view, msg.data)
    back = cloud_from_msg(msg)
    assert np.allclose(back[np.isfinite(back).all(1)], np.delete(pts, 7, axis=0), atol=1e-6)
    assert np.isnan(back[7]).all()


def test_cloud_float64_is_exact(rng):
    pts = rng.normal(size=(100, 3))
    assert np.array_equal(cloud_from_msg(cloud_to_msg(pts, FACTORIES["ros2"], float64=True)), pts)


@pytest.mark.parametrize("float64", [False, True])
def test_cloud_in_frame_gives_the_transformed_points_to_the_bit(rng, float64):
    from base_placement.core.cloud import transform_points

    pts = rng.uniform(-4, 4, size=(2000, 3))
    pts[11] = np.nan
    msg = cloud_to_msg(pts, FACTORIES["ros2"], frame="camera", float64=float64)
    T = pose_to_matrix(NS(position=NS(x=0.4, y=-1.2, z=1.1), orientation=NS(x=0.1, y=-0.3, z=0.2, w=0.93)))
    got = cloud_in_frame(msg, T)
    want = transform_points(cloud_from_msg(msg), T)
    assert got.dtype == np.float64 and got.shape == (2000, 3)
    assert np.array_equal(got, want, equal_nan=True)
    assert not np.allclose(got[:10], cloud_from_msg(msg)[:10])  # (it did move them)


@st.composite
def layouts(draw):
    """A valid PointCloud2 layout: per-field type, shuffled offsets, padding, endianness, rows."""
    kinds = [draw(st.sampled_from([7, 8])) for _ in range(3)]
    extra = draw(st.lists(st.sampled_from([("rgb", 7, 4), ("intensity", 8, 8), ("ring", 4, 2)]),
                          max_size=2, unique=True))
    items = [(n, k, 4 if k == 7 else 8) for n, k in zip("xyz", kinds)] + extra
    order = draw(st.permutations(items))
    offsets, off = {}, 0
    for name, kind, size in order:
        off += draw(st.integers(0, 3))  # gaps between fields
        offsets[name] = (off, kind, size)
        off += size
    point_step = off + draw(st.integers(0, 9))
    height, width = draw(st.integers(0, 4)), draw(st.integers(0, 6))
    row_step = width * point_step + draw(st.integers(0, 11))
    big = draw(st.booleans())
    return offsets, point_step, height, width, row_step, big


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(layout=layouts(), seed=st.integers(0, 2**31), with_nan=st.booleans())
def test_any_valid_layout_reads_back_the_points(layout, seed, with_nan):
    offsets, point_step, height, width, row_step, big = layout
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-100, 100, size=(height * width, 3))
    if with_nan and len(pts):
        pts[rng.integers(len(pts))] = np.nan
    order = ">" if big else "<"
    buf = bytearray(rng.integers(0, 256, size=height * row_step, dtype=np.uint8).tobytes())
    fields = []
    for name, (off, kind, size) in offsets.items():
        code = order + ("f4" if kind == 7 else "f8" if kind == 8 else "u2")
        fields.append(NS(name=name, offset=off, datatype=kind, count=1))
        if name in "xyz" and len(pts):
            col = pts[:, "xyz".index(name)].astype(code).reshape(height, width)
            arr = np.ndarray((height, width), dtype=code, buffer=buf, offset=off,
                             strides=(row_step, point_step))
            arr[...] = col
    msg = NS(header=NS(frame_id="cam", stamp=NS(sec=0, nanosec=0)), height=height, width=width,
             fields=fields, is_bigendian=big, point_step=point_step, row_step=row_step,
             data=bytes(buf), is_dense=not with_nan)
    got = cloud_from_msg(msg)
    expect = np.stack([pts[:, i].astype(np.float32 if offsets[n][1] == 7 else np.float64)
                       for i, n in enumerate("xyz")], axis=1)
    assert got.shape == (height * width, 3) and got.dtype == np.float64
    assert np.array_equal(got, expect.astype(np.float64), equal_nan=True)


junk = st.one_of(st.none(), st.booleans(), st.integers(-2**40, 2**40), st.floats(),
                 st.text(max_size=3), st.binary(max_size=8))


@st.composite
def junk_clouds(draw):
    def maybe(strategy):
        return draw(st.one_of(strategy, junk))
    fields = draw(st.one_of(junk, st.lists(st.builds(
        NS, name=st.one_of(st.sampled_from(["x", "y", "z", "rgb"]), junk),
        offset=st.one_of(st.integers(-4, 40), junk), datatype=st.one_of(st.integers(0, 9), junk),
        count=st.one_of(st.integers(-1, 3), junk)), max_size=5)))
    return NS(header=NS(frame_id=maybe(st.just("cam")), stamp=NS(sec=maybe(st.integers(0, 9)), nanosec=0)),
              height=maybe(st.integers(0, 5)), width=maybe(st.integers(0, 9)), fields=fields,
              is_bigendian=maybe(st.booleans()), point_step=maybe(st.integers(0, 40)),
              row_step=maybe(st.integers(0, 200)), data=maybe(st.binary(max_size=400)),
              is_dense=True)


@settings(max_examples=400, deadline=None)
@given(msg=junk_clouds())
def test_malformed_clouds_raise_a_typed_error(msg):
    try:
        pts = cloud_from_msg(msg)
    except BasePlacementError:
        return
    assert pts.ndim == 2 and pts.shape[1] == 3


@settings(max_examples=300, deadline=None)
@given(width=st.one_of(st.integers(-2, 5), junk), height=st.one_of(st.integers(-2, 5), junk),
       resolution=st.one_of(st.floats(-1, 1), junk),
       data=st.one_of(junk, st.lists(st.integers(-200, 200), max_size=30)),
       qw=st.one_of(st.floats(-2, 2), junk), ox=st.one_of(st.floats(), junk))
def test_malformed_grids_raise_a_typed_error(width, height, resolution, data, qw, ox):
    pose = NS(position=NS(x=ox, y=0.0, z=0.0), orientation=NS(x=0.0, y=0.0, z=0.0, w=qw))
    msg = NS(header=NS(frame_id="map"), data=data,
             info=NS(width=width, height=height, resolution=resolution, origin=pose))
    try:
        g = grid_from_msg(msg)
    except BasePlacementError:
        return
    assert g.data.shape == (height, width)


def test_poses_and_planar_poses_round_trip():
    f = FACTORIES["ros1"]
    p = Pose2D(1.0, -2.0, 2.5)
    T = pose_to_matrix(pose2d_to_pose(p, f, z=0.3))
    assert np.allclose(T, pose2d_to_matrix(p, 0.3))
    back = matrix_to_pose2d(pose_to_matrix(matrix_to_pose(T, f)))
    assert (back.x, back.y) == pytest.approx((1.0, -2.0)) and back.yaw == pytest.approx(2.5)
    # unnormalised quaternions are normalised; a zero one is refused
    q = NS(x=0.0, y=0.0, z=2 * math.sin(0.5), w=2 * math.cos(0.5))
    assert matrix_to_pose2d(pose_to_matrix(NS(position=NS(x=0, y=0, z=0), orientation=q))).yaw == pytest.approx(1.0)
    huge = NS(x=0.0, y=0.0, z=0.0, w=1.3407807929942597e+154)  # its squared norm overflows
    assert np.allclose(pose_to_matrix(NS(position=NS(x=0, y=0, z=0), orientation=huge)), np.eye(4))
    with pytest.raises(MessageError, match="zero quaternion"):
        pose_to_matrix(NS(position=NS(x=0, y=0, z=0), orientation=NS(x=0, y=0, z=0, w=0)))


def test_stamps_of_both_flavours():
    assert stamp_to_ns(NS(secs=2, nsecs=5)) == 2_000_000_005
    assert stamp_to_ns(FACTORIES["ros2"].time(7_000_000_001)) == 7_000_000_001
    with pytest.raises(MessageError):
        stamp_to_ns(NS(seconds=1.5))


def test_a_turned_map_keeps_its_origin_yaw_both_ways():
    """map_server and Nav2 turn the grid by info.origin's yaw: cell (0, 0)'s centre lies half a
    cell along the turned x and y axes from the origin."""
    from base_placement.ros.convert import grid_to_msg

    g = grid_from_msg(grid_msg(tuple([0, 0, 100, -1, 0, 0]), width=3, height=2, yaw=math.pi / 2))
    assert g.origin_yaw == pytest.approx(math.pi / 2)
    # the column axis points along map +y, the row axis along map -x
    assert g.cell_to_world(np.array([0, 2])).tolist() == pytest.approx([1.0 - 0.025, -2.0 + 0.125])
    assert g.world_to_cell(np.array([0.975, -1.875])).tolist() == [0, 2]

    class Factory:
        def new(self, _type, **fields):
            return NS(**fields)

        def time(self, ns):
            return NS(sec=0, nanosec=0)

        def header(self, frame, ns):
            return NS(frame_id=frame, stamp=NS(sec=0, nanosec=0))

        def int8s(self, data):
            return tuple(int(v) for v in data)

    back = grid_from_msg(grid_to_msg(g, Factory()))
    assert back.origin_yaw == pytest.approx(g.origin_yaw) and np.array_equal(back.data, g.data)


def test_a_grid_out_of_the_floor_plane_is_refused():
    tilted = grid_msg((0,) * 6, width=3, height=2)
    tilted.info.origin.orientation = NS(x=math.sin(0.2), y=0.0, z=0.0, w=math.cos(0.2))
    with pytest.raises(MapError, match="rolls or pitches"):
        grid_from_msg(tilted)

