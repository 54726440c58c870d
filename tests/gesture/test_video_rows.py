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
