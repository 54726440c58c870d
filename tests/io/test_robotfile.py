import math
from pathlib import Path

import pytest

from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.io.robotfile import load_profile
from base_placement.robots import load_reach_model, load_robot, robot_names

GOOD = """\
name: mybot
footprint: "[[0.2, 0.15], [0.2, -0.15], [-0.2, -0.15], [-0.2, 0.15]]"
footprint_padding: 0.01
drive: holonomic
body_height: 1.2
arm: {direction: 0.0, mount: [0.1, 0.05]}
reach_model: mybot.npz
head_camera_frame: head_camera_optical_frame
d_min: 0.5
d_max: 0.8
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    return path


def test_shipped_profiles_load_and_name_their_reach_models():
    assert robot_names() == ("hsr", "stretch3")
    hsr = load_robot("hsr")
    assert hsr.footprint.is_circle and hsr.footprint.radius == 0.22 and hsr.footprint.padding == 0.03
    assert hsr.arm.direction == 0.0 and hsr.arm.offset == pytest.approx(0.078)
    stretch = load_robot("stretch3")
    assert not stretch.footprint.is_circle and stretch.drive == "differential"
    assert stretch.arm.direction == pytest.approx(-math.pi / 2)
    assert stretch.footprint.circumscribed_radius(padded=False) == pytest.approx(math.hypot(0.276, 0.195))
    assert Path(hsr.reach_model).is_file()
    assert load_reach_model(hsr).robot == "hsr"


def test_nav2_footprint_string_and_relative_reach_model(tmp_path):
    p = load_profile(write(tmp_path, GOOD))
    assert p.footprint.polygon == ((0.2, 0.15), (0.2, -0.15), (-0.2, -0.15), (-0.2, 0.15))
    assert p.reach_model == str(tmp_path / "mybot.npz")
    assert p.source == str(tmp_path / "robot.yaml")
    with pytest.raises(FileFormatError, match="cannot read reachability model"):
        load_reach_model(p)


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace("drive: holonomic\n", ""), "missing field"),
    (lambda t: t + "wheels: 4\n", "unknown field"),
    (lambda t: t.replace('"[[0.2, 0.15], [0.2, -0.15], [-0.2, -0.15], [-0.2, 0.15]]"', '"[[0.2, 0.15], [0.2, -0.15]]"'),
     "three points"),
    (lambda t: t.replace('"[[0.2, 0.15], [0.2, -0.15], [-0.2, -0.15], [-0.2, 0.15]]"', '"a square"'), "footprint"),
    (lambda t: t.replace("footprint: ", "not_a_footprint: "), "unknown field"),
    (lambda t: t.replace("arm: {direction: 0.0, mount: [0.1, 0.05]}", "arm: forward"), "arm must be"),
    (lambda t: t.replace("mount: [0.1, 0.05]", "mount: [0.1]"), "arm mount"),
    (lambda t: t.replace("d_max: 0.8", "d_max: 0.3"), "d_min"),
    (lambda t: t.replace("drive: holonomic", "drive: legs"), "drive"),
    (lambda t: "- a list\n", "mapping"),
])
def test_bad_profiles_name_the_file_and_the_field(tmp_path, edit, words):
    path = write(tmp_path, edit(GOOD))
    with pytest.raises(FileFormatError, match=words) as info:
        load_profile(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


UPPER = """\
upper_body:
  - above: 0.3
    footprint: [[0.2, 0.15], [0.2, 0.0], [-0.2, 0.0], [-0.2, 0.15]]
  - above: 1.0
    footprint: "[[0.1, 0.1], [0.1, 0.0], [-0.1, 0.0]]"
"""


def test_upper_body_tiers_load_in_order_and_reach_the_planner(tmp_path):
    p = load_profile(write(tmp_path, GOOD + UPPER))
    assert p.upper_body == ((0.3, ((0.2, 0.15), (0.2, 0.0), (-0.2, 0.0), (-0.2, 0.15))),
                            (1.0, ((0.1, 0.1), (0.1, 0.0), (-0.1, 0.0))))
    assert p.planner_params().upper_body == p.upper_body
    assert p.as_dict()["upper_body"][1] == {"above": 1.0, "footprint": [[0.1, 0.1], [0.1, 0.0], [-0.1, 0.0]]}
    assert load_profile(write(tmp_path, GOOD)).planner_params().upper_body is None  # one tier


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace("above: 1.0", "above: 0.2"), "bottoms must increase"),
    (lambda t: t.replace("above: 0.3", "above: 0.02"), "floor_clearance"),
    (lambda t: t.replace("above: 1.0", "above: 1.2"), "below robot_height"),
    (lambda t: t.replace("footprint: [[0.2, 0.15], [0.2, 0.0], [-0.2, 0.0], [-0.2, 0.15]]", "footprint: []"),
     "tier 0: footprint is empty"),
    (lambda t: t.replace('"[[0.1, 0.1], [0.1, 0.0], [-0.1, 0.0]]"', '"[[0.1, 0.1], [0.1, 0.0]]"'), "three points"),
    (lambda t: t.replace('"[[0.1, 0.1], [0.1, 0.0], [-0.1, 0.0]]"', '"[[0.1, 0.1], [0.1, 0.1], [0.1, 0.1]]"'),
     "tier 1"),
    (lambda t: t.replace("  - above: 1.0\n", "  - top: 1.0\n"), "mapping of above"),
    (lambda t: t.replace("upper_body:\n", "upper_body: mast\n").split("  - above")[0], "list of tiers"),
    (lambda t: t.replace("above: 0.3", "above: high"), "tier 0 bottom"),
    (lambda t: t.replace('footprint: "[[0.2, 0.15], [0.2, -0.15], [-0.2, -0.15], [-0.2, 0.15]]"', "robot_radius: 0.2"),
     "needs a polygon footprint"),
])
def test_bad_upper_body_tiers_name_the_file_and_the_tier(tmp_path, edit, words):
    path = write(tmp_path, edit(GOOD + UPPER))
    with pytest.raises(FileFormatError, match=words) as info:
        load_profile(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_unknown_robot_names_the_shipped_ones():
    with pytest.raises(InvalidParameterError, match="hsr, stretch3"):
        load_robot("r2d2")
    with pytest.raises(FileFormatError, match="not found"):
        load_robot("missing.yaml")
