"""Foxglove recordings read back with the ``mcap`` reader: channels, schemas, message counts and
contents (the tries are the plan's, the ranking is the candidates' order, the route ends at the
goal, the clock runs forward), for ``plan --record``, ``demo --record`` and a campaign's trials."""

from __future__ import annotations

import functools
import json
import math
import socket
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("foxglove")
pytest.importorskip("mcap_protobuf")

from mcap.reader import make_reader  # noqa: E402
from mcap_protobuf.decoder import DecoderFactory  # noqa: E402

from base_placement.cli.main import main  # noqa: E402
from base_placement.record import messages as msg  # noqa: E402
from base_placement.record.recorder import TOPICS, Recorder  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dining_room"
PLAN = ["plan", "--map", str(EXAMPLE / "map.yaml"), "--cloud", str(EXAMPLE / "cloud.ply"),
        "--object", "0.2", "-0.2", "0.79", "--object-size", "0.05", "0.1", "--robot-pose", "1.5", "-2.0", "2.0"]


def read(path: Path) -> dict[str, list[tuple[float, str, object]]]:
    """topic -> [(log time s, schema name, decoded message)], in log-time order."""
    topics = defaultdict(list)
    with open(path, "rb") as f:
        for schema, channel, message, decoded in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=True):
            topics[channel.topic].append((message.log_time / 1e9, schema.name, decoded))
    return dict(topics)


def schemas(rec) -> dict[str, str]:
    return {topic: {s for _, s, _ in items}.pop() for topic, items in rec.items()}


def test_plan_record_holds_the_plan(tmp_path, capsys):
    path = tmp_path / "sub" / "plan.mcap"
    assert main([*PLAN, "--json", "--record", str(path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["recording"] == str(path)
    rec = read(path)
    assert schemas(rec) == {"/map": "foxglove.Grid", "/tf": "foxglove.FrameTransforms",
                            "/cloud": "foxglove.PointCloud", "/plan/tries": "foxglove.SceneUpdate",
                            "/plan/regions": "foxglove.SceneUpdate", "/plan/ranking": "foxglove.SceneUpdate",
                            "/log": "foxglove.Log"}
    assert all(len(v) == 1 for v in rec.values())
    entities = {e.id: e for e in rec["/plan/tries"][0][2].entities}
    tries = [t for d in doc["directions"] for t in d["tries"]]
    ok = sorted((round(c.pose.position.x, 6), round(c.pose.position.y, 6)) for c in entities["accepted"].cubes)
    bad = sorted((round(c.pose.position.x, 6), round(c.pose.position.y, 6)) for c in entities["rejected"].cubes)
    # green: the plan's candidates (the reach strategy keeps the accepted tries with most margin)
    assert ok == sorted((round(c["x"], 6), round(c["y"], 6)) for c in doc["candidates"])
    assert bad == sorted((round(t["x"], 6), round(t["y"], 6)) for t in tries if not t["accepted"])
    assert sorted(t.text for t in entities["rejected"].texts) == sorted(
        ", ".join(t["reasons"]) for t in tries if not t["accepted"])
    ranking = rec["/plan/ranking"][0][2].entities[0]
    assert [(round(a.pose.position.x, 6), round(a.pose.position.y, 6)) for a in ranking.arrows] == [
        (round(c["x"], 6), round(c["y"], 6)) for c in doc["candidates"]]
    assert [t.text.split()[0] for t in ranking.texts] == [f"#{i}" for i in range(1, len(doc["candidates"]) + 1)]
    grid = rec["/map"][0][2]
    assert grid.column_count * grid.row_stride > 0 and len(grid.data) % grid.row_stride == 0
    cloud = rec["/cloud"][0][2]
    assert len(cloud.data) // cloud.point_stride == doc["cloud"]["points"]
    assert {f.name for f in cloud.fields} == {"x", "y", "z", "red", "green", "blue", "alpha"}
    tf = rec["/tf"][0][2].transforms[0]
    assert (tf.parent_frame_id, tf.child_frame_id) == ("map", "base_link")
    assert (tf.translation.x, tf.translation.y) == pytest.approx((1.5, -2.0))


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """One simulated demo with --record (and --json), read back."""
    import contextlib
    import io

    tmp = tmp_path_factory.mktemp("demo")
    path = tmp / "demo.mcap"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["demo", "--cell", "1", "1", "--out", str(tmp / "figures"), "--record", str(path), "--json"])
    return code, json.loads(buf.getvalue()), read(path)


def test_demo_record_has_every_channel(demo):
    code, doc, rec = demo
    assert set(rec) == set(TOPICS.values())
    assert schemas(rec)["/camera/rgb"] == "foxglove.RawImage"
    assert schemas(rec)["/camera/calibration"] == "foxglove.CameraCalibration"
    assert schemas(rec)["/camera/annotations"] == "foxglove.ImageAnnotations"
    assert schemas(rec)["/navigation/base_pose"] == "foxglove.PoseInFrame"
    rgb = rec["/camera/rgb"][0][2]
    depth = rec["/camera/depth"][0][2]
    assert (rgb.encoding, depth.encoding) == ("rgb8", "32FC1")
    assert len(rgb.data) == rgb.width * rgb.height * 3 and len(depth.data) == depth.width * depth.height * 4
    calibration = rec["/camera/calibration"][0][2]
    assert (calibration.width, calibration.height) == (rgb.width, rgb.height) and calibration.K[8] == 1.0
    frames = {(t.parent_frame_id, t.child_frame_id) for _, _, m in rec["/tf"] for t in m.transforms}
    assert frames == {("map", "base_link"), ("map", msg.CAMERA)}
    detections = rec["/detections"][0][2].entities
    assert len(detections) == doc["perception"]["detected_objects"]
    assert any("target" in e.texts[0].text for e in detections)


def test_demo_record_follows_the_run(demo):
    code, doc, rec = demo
    attempts = doc["attempts"]
    routes = rec["/navigation/route"]
    assert len(routes) == len(attempts)
    for (t, _, update), attempt in zip(routes, attempts):
        goal = update.entities[0].arrows[0].pose.position
        assert (goal.x, goal.y) == pytest.approx((attempt["goal"]["x"], attempt["goal"]["y"]))
        if attempt["navigated"]:  # the route ends at the goal
            end = update.entities[0].lines[0].points[-1]
            assert math.hypot(end.x - goal.x, end.y - goal.y) < 1e-6
    poses = [m.pose.position for _, _, m in rec["/navigation/base_pose"]]
    last_goal = attempts[-1]["goal"]
    if attempts[-1]["navigated"]:  # the base ended within the controller's tolerance (+ the noise)
        assert math.hypot(poses[-1].x - last_goal["x"], poses[-1].y - last_goal["y"]) < 0.1
    times = [t for t, _, _ in rec["/navigation/base_pose"]]
    assert times == sorted(times) and len(times) > 5
    t_camera, t_plan = rec["/camera/rgb"][0][0], rec["/plan/tries"][0][0]
    t_outcome = rec["/outcome"][0][0]
    assert t_camera <= t_plan <= routes[0][0] <= times[-1] <= t_outcome
    assert len(rec["/grasp"]) == sum(a["pickup"] is not None for a in attempts)
    outcome = rec["/outcome"][0][2].entities[0].texts[0].text
    assert outcome == ("picked" if doc["success"] else f"failed: {doc['failure_reason']}")
    looks = rec["/look"]  # one per look, after the drive to its stand point, before the grasp there
    assert len(looks) == doc["reobservation"]["looks"] >= 1
    assert routes[0][0] <= looks[0][0] and (not rec["/grasp"] or looks[0][0] <= rec["/grasp"][0][0])
    assert looks[-1][2].entities[0].texts[0].text.startswith(f"look {len(looks)}: ")
    assert len(rec["/camera/rgb"]) == 1 + len(looks)  # the first capture, then each look's frame
    hands = rec["/camera/annotations"][0][2]
    assert {t.text for t in hands.texts} >= {"scan", "point"}  # the operator's palm and pointing hand


def test_campaign_keeps_the_failed_and_the_first_trials(tmp_path):
    from base_placement.campaign.recording import TrialRecording, trial_id
    from base_placement.campaign.runner import run_campaign
    from base_placement.campaign.spec import CampaignSpec
    from base_placement.campaign.trial import run_trial

    spec = CampaignSpec(approaches=("proposed", "baseline"), cells=((0, 0),), trials=1)
    first = spec.keys()[0]
    recording = TrialRecording(tmp_path / "rec", failures=True, first=frozenset({trial_id(first)}))
    result = run_campaign(spec, None, trial_fn=functools.partial(run_trial, recording=recording))
    kept = {p.name for p in (tmp_path / "rec").iterdir()}
    expected = {recording.path(k).name for k, r in zip(spec.keys(), result.records)
                if not r["success"] or k == first}
    assert kept == expected and all(name.startswith("seed") for name in kept)
    for name in kept:
        assert "/outcome" in read(tmp_path / "rec" / name)


def test_live_server_serves_and_stops():
    with Recorder(live_port=0) as rec:
        port = int(rec.url.rsplit(":", 1)[1])
        with socket.create_connection(("127.0.0.1", port), timeout=5):
            pass
    assert rec.url is None
    import time

    deadline = time.monotonic() + 5  # the server's threads wind down after stop()
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
        except OSError:
            return
        time.sleep(0.1)
    pytest.fail(f"port {port} still served after close()")


def test_a_taken_port_is_a_named_error_and_writes_nothing(tmp_path):
    from base_placement.core.errors import InvalidParameterError

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(InvalidParameterError, match=f"port {port}"):
            Recorder(tmp_path / "run.mcap", live_port=port)
    assert not (tmp_path / "run.mcap").exists()


def test_height_colours_run_from_blue_to_red():
    rgba = msg.height_colours(np.array([0.0, 0.5, 1.0]))
    assert rgba[0, 2] > 0 and rgba[0, 0] == 0 and rgba[-1, 0] > 0 and rgba[-1, 2] == 0
    assert rgba[1, 1] == 255  # green in the middle
    assert (rgba[:, 3] == 255).all()


@pytest.mark.parametrize("angles", [(0.3, -1.2, 2.0), (math.pi, 0.0, 0.0), (0.0, math.pi, 0.1), (1.0, 2.0, -3.0)])
def test_matrix_quaternion_round_trips(angles):
    from scipy.spatial.transform import Rotation

    R = Rotation.from_euler("xyz", angles).as_matrix()
    back = Rotation.from_quat(msg.quaternion_xyzw(R)).as_matrix()
    assert np.allclose(back, R, atol=1e-9)


def test_the_layout_shows_every_topic():
    layout = json.loads((Path(__file__).resolve().parents[2] / "docs" / "foxglove_layout.json").read_text())
    panels = layout["configById"]
    shown = set(panels["3D!scene"]["topics"]) | {panels["RosOut!log"]["topicToRender"]}
    for panel in ("Image!rgb", "Image!depth"):
        mode = panels[panel]["imageMode"]
        shown |= {mode["imageTopic"], mode["calibrationTopic"], *mode.get("annotations", {})}
    assert set(TOPICS.values()) - {"/tf"} <= shown  # /tf is read by the 3D panel itself

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)


def test_the_demo_is_written_as_it_happens():
    """``--live`` shows the run while it runs: the map first, then the capture, the detections
    and the plan before the robot moves, each drive after its attempt, the outcome when the run
    ends (a recorder that keeps the parts)."""
    from base_placement.sim.workflow import DemoConfig, run_demo

    class Parts:
        def __init__(self):
            self.tapes, self.attempts_seen = [], []

        def write(self, tape):
            self.tapes.append(tape)

    parts = Parts()
    report = run_demo(DemoConfig(cell=(1, 0)), recorder=parts,
                      on_attempt=lambda a: parts.attempts_seen.append(len(parts.tapes)))
    first, planned, *middle, last = parts.tapes
    assert first.grid is not None and first.plan is None and first.drives == ()
    assert planned.plan is report.plan and planned.camera is not None and planned.detections
    assert planned.success is None and planned.drives == ()  # before the robot moved
    assert [c.x for c in planned.plan.candidates] == [c.x for c in report.plan.candidates]
    assert all(t.plan is None and t.success is None for t in middle)
    assert last.plan is None and last.success == report.success
    assert last.failure_reason == report.outcome.failure_reason
    drives = [d for t in parts.tapes for d in t.drives]
    assert len(drives) == len(report.outcome.attempts)
    assert [t.first_drive for t in parts.tapes if t.drives] == list(range(len(drives)))
    # the caller's own callback still runs, each time before that attempt's part is written
    # the caller's callback runs before that attempt's own part is written
    parts_before = [i for i, t in enumerate(parts.tapes) if t.drives or t.grasps]
    assert len(parts.attempts_seen) == len(report.outcome.attempts)
    assert all(seen <= i for seen, i in zip(parts.attempts_seen, parts_before[1:] + [len(parts.tapes)]))
    # each look is its own part, with its frame, written after the drive to its stand point
    looks = [(i, t) for i, t in enumerate(parts.tapes) if t.looks]
    assert len(looks) == len(report.looks) >= 1
    for (i, t), record in zip(looks, report.looks):
        assert t.camera is not None and t.looks[0].verdict == record.verdict
        assert t.looks[0].expected == pytest.approx(record.expected)
        assert any(d for p in parts.tapes[:i] for d in p.drives)  # the drive came first
        assert t.camera.t >= max(d.t for p in parts.tapes[:i] for d in p.drives)
