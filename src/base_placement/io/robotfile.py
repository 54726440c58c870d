"""Robot profile files: one YAML mapping per robot, read into a
:class:`~base_placement.core.robot.RobotProfile` with one-line errors.

The base's outline uses Nav2's costmap keys, so lines can be copied from a robot's Nav2
parameters: ``robot_radius`` (a circle) or ``footprint`` (a polygon, as Nav2's string
``"[[x, y], ...]"`` or a YAML list of pairs), and ``footprint_padding``. A profile::

    name: stretch3
    description: Hello Robot Stretch 3 (box base, telescoping arm to the right)
    footprint: [[0.048, 0.171], [0.048, -0.170], [-0.276, -0.170], [-0.276, 0.171]]
    footprint_padding: 0.02
    drive: differential            # or holonomic
    body_height: 1.41              # m: points up to it inside the body block a stand point
    upper_body:                    # optional: the body above a low base, by height
      - above: 0.52                # m: from here up to the next tier (the last: body_height)
        footprint: [[0.07, 0.171], [0.07, -0.195], [-0.152, -0.195], [-0.152, -0.01],
                    [-0.268, -0.01], [-0.268, 0.171]]
    arm:
      direction: -1.5707963        # rad in base_link: the arm reaches along -y
      mount: [-0.021, -0.3]        # m in base_link: a point of the gripper's plane
    reach_model: reach.npz         # relative to this file, or absolute
    head_camera_frame: camera_color_optical_frame
    d_min: 0.45                    # the paper strategy's reach band (m)
    d_max: 0.90

Every key is required except ``description``, ``upper_body`` and the one of
``robot_radius``/``footprint`` not used (``footprint_padding`` defaults to Nav2's 0.01 m).
``upper_body`` lists tiers, each a mapping of ``above`` (m: its bottom; bottoms increase, below
``body_height``) and ``footprint`` (a polygon in ``base_link``, as the base's); without it the
base's footprint holds the body up to ``body_height`` (see
:attr:`~base_placement.core.params.PlannerParams.upper_body`).
"""

from __future__ import annotations

from pathlib import Path

from base_placement.core.errors import BasePlacementError, FileFormatError
from base_placement.core.footprint import Footprint
from base_placement.core.robot import ArmMount, RobotProfile
from base_placement.core.validate import describe
from base_placement.io import validate as files

REQUIRED = ("name", "drive", "body_height", "arm", "reach_model", "head_camera_frame", "d_min", "d_max")
OPTIONAL = ("description", "robot_radius", "footprint", "footprint_padding", "upper_body")
#: Nav2's default footprint_padding (m).
NAV2_PADDING = 0.01


def load_profile(path: str | Path) -> RobotProfile:
    """Read and check the robot profile at ``path``; any problem is one
    :class:`~base_placement.core.errors.FileFormatError` naming the file and the field."""
    path = Path(path)
    what = "robot profile"
    data = files.load_yaml_mapping(path, what)
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise FileFormatError(f"{what} {path}: missing field(s) {', '.join(missing)}")
    unknown = sorted(set(data) - set(REQUIRED) - set(OPTIONAL))
    if unknown:
        raise FileFormatError(f"{what} {path}: unknown field(s) {', '.join(unknown)} "
                              f"(known: {', '.join(REQUIRED + OPTIONAL)})")
    try:
        return _profile(data, path)
    except FileFormatError:
        raise
    except BasePlacementError as exc:
        raise FileFormatError(f"{what} {path}: {exc}") from None


def _profile(data: dict, path: Path) -> RobotProfile:
    if "robot_radius" not in data and "footprint" not in data:
        raise FileFormatError(f"robot profile {path}: give the base's footprint (a polygon) or robot_radius")
    footprint = Footprint.from_nav2(robot_radius=data.get("robot_radius"), footprint=data.get("footprint"),
                                    footprint_padding=data.get("footprint_padding", NAV2_PADDING))
    if footprint.is_circle and data.get("upper_body") is not None:
        raise FileFormatError(f"robot profile {path}: upper_body needs a polygon footprint (a round base has one tier)")
    arm = data["arm"]
    if not isinstance(arm, dict) or set(arm) != {"direction", "mount"}:
        raise FileFormatError(f"robot profile {path}: arm must be a mapping of direction (rad) and mount ([x, y], m)")
    model = str(data["reach_model"])
    model_path = Path(model) if Path(model).is_absolute() else path.parent / model
    return RobotProfile(
        name=data["name"], footprint=footprint, drive=data["drive"], body_height=data["body_height"],
        arm=ArmMount(arm["direction"], arm["mount"]), reach_model=str(model_path),
        head_camera_frame=data["head_camera_frame"], d_min=data["d_min"], d_max=data["d_max"],
        description=str(data.get("description", "")), source=str(path),
        upper_body=_upper_body(data.get("upper_body"), path))


def _upper_body(tiers: object, path: Path) -> tuple | None:
    """The profile's ``upper_body`` as ``((bottom, polygon), ...)`` (the values are checked by
    the planner's parameters)."""
    if tiers is None:
        return None
    where = f"robot profile {path}: upper_body"
    if not isinstance(tiers, list):
        raise FileFormatError(f"{where} must be a list of tiers (mappings of above and footprint)")
    out = []
    for i, tier in enumerate(tiers):
        if not isinstance(tier, dict) or set(tier) != {"above", "footprint"}:
            raise FileFormatError(f"{where} tier {i} must be a mapping of above (m) and footprint "
                                  f"([[x, y], ...]), got {describe(tier)}")
        if tier["footprint"] in (None, "", "[]", []):
            raise FileFormatError(f"{where} tier {i}: footprint is empty (give at least three [x, y] points)")
        try:
            polygon = Footprint.from_nav2(footprint=tier["footprint"], footprint_padding=0.0).polygon
        except BasePlacementError as exc:
            raise FileFormatError(f"{where} tier {i}: {exc}") from None
        out.append((tier["above"], polygon))
    return tuple(out)
