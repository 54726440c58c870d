"""MediaPipe on real photographs (skipped when the fixtures are absent)."""

from pathlib import Path

import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError

FIXTURES = Path(__file__).resolve().parents[3] / "shared" / "fixtures" / "hands"
if not FIXTURES.is_dir():
    FIXTURES = Path("/work/shared/fixtures/hands")
PHOTOS = sorted(FIXTURES.glob("*.jpg")) if FIXTURES.is_dir() else []

pytest.importorskip("mediapipe")

from base_placement.gesture.landmarks import HandDetector, hand_task_bundle  # noqa: E402
from base_placement.gesture.mlp import GestureClassifier  # noqa: E402


def _load(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


def test_task_bundle_is_an_uncompressed_zip_of_the_two_models():
    import io
    import zipfile

    z = zipfile.ZipFile(io.BytesIO(hand_task_bundle()))
    assert sorted(z.namelist()) == ["hand_detector.tflite", "hand_landmarks_detector.tflite"]
    assert all(i.compress_type == zipfile.ZIP_STORED for i in z.infolist())


def test_no_hand_in_a_blank_image_and_bad_frames():
    with HandDetector() as det:
        assert det.detect(np.full((240, 320, 3), 127, np.uint8)) == []
        with pytest.raises(InvalidInputError):
            det.detect(np.zeros((240, 320), np.uint8))


@pytest.mark.skipif(not PHOTOS, reason="no hand photographs in /work/shared/fixtures/hands")
@pytest.mark.parametrize("photo", PHOTOS, ids=lambda p: p.name)
def test_thumbs_up_photographs_are_none(photo):
    rgb = _load(photo)
    model = GestureClassifier.default()
    for mirrored_frame in (rgb, rgb[:, ::-1].copy()):
        with HandDetector() as det:
            hands = det.detect(mirrored_frame)
        assert hands, photo
        for hand in hands:
            assert hand.points.shape == (21, 2) and hand.handedness in ("left", "right")
            assert 0 <= hand.points[:, 0].min() and hand.points[:, 0].max() <= rgb.shape[1]
            assert model.classify(hand.points)[0] == "none"


@pytest.mark.skipif(not PHOTOS, reason="no hand photographs in /work/shared/fixtures/hands")
def test_mirroring_swaps_handedness_and_video_mode():
    rgb = _load(PHOTOS[0])
    with HandDetector(mirrored=False) as a, HandDetector(mirrored=True) as b:
        ha, hb = a.detect(rgb)[0], b.detect(rgb)[0]
    assert ha.handedness != hb.handedness
    np.testing.assert_allclose(ha.points, hb.points)
    with HandDetector("video") as v:
        first = v.detect_video(rgb, 0)
        again = v.detect_video(rgb, 0)  # repeated time stamps are bumped, not refused
    assert len(first) == len(again) >= 1
