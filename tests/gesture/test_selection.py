import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.gesture.selection import ClassifiedHand, GestureFrame, SelectionLoop


def _pointing_at(u, v, knuckle=(100.0, 400.0)):
    """Landmarks whose index finger points from ``knuckle`` towards (u, v)."""
    pts = np.full((21, 2), 50.0)
    d = np.array([u, v]) - knuckle
    d /= np.linalg.norm(d)
    for i, k in enumerate((5, 6, 7, 8)):
        pts[k] = np.asarray(knuckle) + 25.0 * i * d
    return pts


BOXES = [(300, 100, 360, 160), (500, 300, 560, 360)]
AT_1 = _pointing_at(530, 330)


def frames(labels, dt=0.1, landmarks=AT_1):
    return [GestureFrame(i * dt, (ClassifiedHand(lab, 0.9, landmarks),) if lab != "-" else ())
            for i, lab in enumerate(labels)]


def loop(**kw):
    calls = []

    def detect():
        calls.append(1)
        return BOXES

    return SelectionLoop(detect=detect, image_size=(640, 480), **kw), calls


def test_scan_then_point_selects_the_pointed_box():
    lp, calls = loop()
    result = lp.run(frames(["-"] * 3 + ["scan"] * 6 + ["none"] * 3 + ["point"] * 6))
    assert result.status == "selected" and result.index == 1 and result.detection == BOXES[1]
    assert len(calls) == 1
    assert [e.state for e in result.events] == ["wait_scan", "wait_point", "selected"]
    np.testing.assert_allclose(result.landmarks, AT_1)


def test_one_misclassified_frame_changes_nothing():
    # A single stray scan or point frame triggers nothing ...
    lp, calls = loop()
    result = lp.run(frames(["none", "scan", "none", "none", "point", "none", "stop", "none"] * 3))
    assert result.status == "ended" and not calls
    # ... and one bad frame inside a run of scans does not reset it.
    lp, calls = loop()
    for f in frames(["scan", "scan", "point", "scan", "scan", "scan"]):
        assert lp.step(f) is None
    assert len(calls) == 1 and lp.state == "wait_point"
    # A single stop frame during pointing does not cancel.
    lp, _ = loop()
    result = lp.run(frames(["scan"] * 6 + ["point", "point", "stop", "point", "point", "point"]))
    assert result.status == "selected"


def test_stop_cancels_in_any_state():
    for prefix in ([], ["scan"] * 6):
        lp, _ = loop()
        result = lp.run(frames(prefix + ["stop"] * 6 + ["point"] * 6))
        assert result.status == "cancelled" and result.detection is None
        assert "stop" in result.reason


def test_timeout_and_end_of_stream():
    lp, _ = loop(timeout_s=1.0)
    result = lp.run(frames(["scan"] * 6 + ["none"] * 40))
    assert result.status == "timeout" and "wait_point" in result.reason
    lp, _ = loop()
    assert lp.run(frames(["none"] * 5)).status == "ended"


def test_point_that_hits_nothing_keeps_waiting():
    lp, _ = loop()
    away = _pointing_at(0, 479, knuckle=(200.0, 300.0))
    fr = frames(["scan"] * 6 + ["point"] * 6)
    fr += [GestureFrame(2.0 + 0.1 * i, (ClassifiedHand("point", 0.9, AT_1),)) for i in range(6)]
    fr[6:12] = [GestureFrame(f.time_s, (ClassifiedHand("point", 0.9, away),)) for f in fr[6:12]]
    result = lp.run(fr)
    assert result.status == "selected" and result.index == 1
    assert any("hit no object" in e.message for e in result.events)


def test_no_detections_goes_back_to_waiting_for_scan():
    lp = SelectionLoop(detect=lambda: [], image_size=(640, 480))
    result = lp.run(frames(["scan"] * 6 + ["point"] * 6))
    assert result.status == "ended" and any("no objects" in e.message for e in result.events)


def test_stop_from_any_hand_wins_and_bad_parameters():
    f = GestureFrame(0.0, (ClassifiedHand("point", 0.99, AT_1), ClassifiedHand("stop", 0.6, AT_1)))
    assert f.label == "stop"
    with pytest.raises(InvalidParameterError):
        SelectionLoop(detect=list, image_size=(640, 480), window=3, min_count=4)


def test_hands_below_the_confidence_threshold_are_none():
    def unsure(labels, conf):
        return [GestureFrame(i * 0.1, (ClassifiedHand(lab, conf, AT_1),)) for i, lab in enumerate(labels)]

    lp, calls = loop(min_confidence=0.8)
    result = lp.run(unsure(["scan"] * 8, 0.7))
    assert result.status == "ended" and not calls
    lp, calls = loop(min_confidence=0.8)
    result = lp.run(unsure(["scan"] * 6, 0.9) + unsure(["point"] * 6, 0.7) + unsure(["stop"] * 6, 0.75))
    assert result.status == "ended" and result.index is None and len(calls) == 1
    with pytest.raises(InvalidParameterError):
        loop(min_confidence=1.0)


def test_a_3d_pointer_without_depth_falls_back_to_the_image_ray():
    from base_placement.core.camera import CameraIntrinsics
    from base_placement.gesture.pointing3d import Pointer3D

    pointer = Pointer3D(CameraIntrinsics(640, 480, 500.0, 500.0, 320.0, 240.0), np.eye(4))
    lp, _ = loop(pointer=pointer)
    result = lp.run(frames(["scan"] * 6 + ["point"] * 6))
    assert result.status == "selected" and result.index == 1 and result.pointing == "image"
    assert result.ray3d is None and "image ray" in result.reason
