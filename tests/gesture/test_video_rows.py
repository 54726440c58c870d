import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.gesture.video_rows import label_at, parse_segments

KNOWN = ("scan", "point", "stop", "none")


def test_segments_parse_and_label_times():
    segs = parse_segments("0:scan, 4.5:point,9:none", KNOWN)
    assert segs == ((0.0, "scan"), (4.5, "point"), (9.0, "none"))
    assert [label_at(segs, t) for t in (0.0, 4.49, 4.5, 30.0)] == ["scan", "scan", "point", "none"]
    assert label_at(parse_segments("2:stop", KNOWN), 1.0) is None


@pytest.mark.parametrize("text", ["", "scan", "0:scan,0:point", "3:scan,1:point", "0:wave", "-1:scan",
                                  "nan:scan", "0:"])
def test_bad_segments_are_one_clear_error(text):
    with pytest.raises(InvalidParameterError):
        parse_segments(text, KNOWN)


PHOTO = "/work/shared/fixtures/hands/thumb_up.jpg"


def test_rows_of_a_video_are_labelled_by_segment(tmp_path):
    import os

    import numpy as np

    if not os.path.isfile(PHOTO):
        pytest.skip("no hand photographs in /work/shared/fixtures/hands")
    cv2 = pytest.importorskip("cv2")
    from PIL import Image

    from base_placement.gesture.video_rows import video_rows

    frame = np.ascontiguousarray(np.asarray(Image.open(PHOTO).convert("RGB"))[:, :, ::-1])
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (frame.shape[1], frame.shape[0]))
    for _ in range(10):
        writer.write(frame)
    writer.release()
    pts, names = video_rows(path, parse_segments("0.2:none,0.7:stop", KNOWN))
    assert pts.shape == (len(names), 21, 2) and names.count("none") == 5 and names.count("stop") == 3
    assert 0 < pts[..., 0].min() and pts[..., 0].max() < frame.shape[1]  # pixels of the frame
