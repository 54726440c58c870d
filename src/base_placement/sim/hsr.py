"""The HSR-like mobile manipulator: dimensions, joint limits and MJCF fragments.

How to compose (for ``world.py``)
---------------------------------
``robot_mjcf(spec)`` returns :class:`RobotMJCF`, XML *fragments* (strings) that go inside the
matching top-level elements of the world's MJCF::

    <mujoco model="...">
      {COMPILER_OPTIONS}          <!-- angle="radian" is REQUIRED: joint ranges are radians -->
      {PHYSICS_OPTIONS}           <!-- timestep 0.002, implicitfast, elliptic cone, impratio 10 -->
      <asset>     {r.assets}     ...world assets... </asset>
      <default>   {r.defaults}   ...world defaults... </default>
      <worldbody> ...world geoms/lights...  {r.worldbody} </worldbody>
      <actuator>  {r.actuators}  </actuator>
      <equality>  {r.equality}   </equality>
      <contact>   {r.contact}    </contact>
      <sensor>    {r.sensors}    </sensor>
    </mujoco>

:func:`compose_mjcf` does exactly that (the world builder may use it). After
``MjModel``/``MjData`` exist, call :func:`reset_robot` (``data``, ``Pose2D``) to put the base at a
start pose, the arm in the stowed pose and every position actuator's ``ctrl`` on its joint (the
start pose *is* the initial qpos of ``base_x``, ``base_y``, ``base_yaw``).
:func:`robot_index` gives the qpos/qvel/actuator indices; :func:`robot_geom_mask` tells robot
geoms from world geoms. :func:`standalone_robot_xml` is the robot on a bare floor and
:func:`bench_world_xml` the robot plus a stand-in table and box (robot tests only; the real room
is ``world.py``'s). :func:`base_placement.sim.pickup.pickup` needs a world with ``.model`` and
``.data`` (and uses ``.spec`` if it is an :class:`HSRSpec`).

Facts the world must respect
----------------------------
- Robot geoms have ``contype=2 conaffinity=1`` (class ``hsr``): they collide with every world geom
  that keeps MuJoCo's default ``contype=1 conaffinity=1``, and never with each other (so no
  self-collision and no contact excludes are needed). World geoms must keep bit 0 of
  ``contype`` and ``conaffinity`` set. Robot geoms are in geom group 1 (visible by default).
- Every robot body is named ``hsr_*`` and descends from body ``hsr_base``.
- The base sits 5 mm above the floor and is held by its joints (no wheels, no floor contact).
- Objects to be grasped should use ``condim="4"`` too (the pads already do; MuJoCo takes the max).

Frames and units
----------------
SI units, REP 103. The base frame is ``hsr_base``: origin on the floor under the base centre,
x forward, y left, z up. ``base_x``/``base_y`` are slide joints along the **world** x/y axes
(they come before ``base_yaw`` in the same body, so their axes are never rotated) and
``base_yaw`` turns about world z through the base centre; hence the velocity actuators
``base_x_vel``/``base_y_vel`` command **world-frame** m/s (not body-frame), ``base_yaw_vel``
rad/s. A body-frame twist (vx, vy) must be rotated by yaw before it is sent.

The arm works in the vertical plane ``y = +arm_offset_y`` (0.078 m, to the LEFT of the base
centre, as on the real HSR). To put the arm plane through an object at horizontal distance D,
face ``bearing - asin(arm_offset_y / D)``.

Camera: MuJoCo cameras look along their local -z with +y up and +x right. The camera
``head_rgbd`` is mounted so that at pan = tilt = 0 it looks along base +x with image-up = z.
The optical frame (x right, y down, z forward) is ``R_world_optical = R_world_cam @
MUJOCO_CAMERA_TO_OPTICAL`` (a rotation by pi about the camera x axis); the positions coincide.

Real-robot numbers (Toyota HSR, HSR-B): base diameter 430 mm, height 1005-1350 mm, arm lift
stroke 690 mm, 5-DoF arm (arm_lift, arm_flex, arm_roll, wrist_flex, wrist_roll), arm_flex axis
0.141 m ahead of and 0.078 m left of the base centre, 0.34 m above the floor at zero lift, 0.345 m
from arm_flex to wrist_flex, parallel gripper, Xtion RGB-D head camera on pan/tilt, total mass
about 37 kg, max speed 0.8 km/h (0.22 m/s). Joint limits below are hsrb_description's.
Simplification: the real torso rises by half the arm lift; here the torso/head are fixed so the
camera pose does not depend on the arm (the head camera sits at 1.05 m at zero tilt).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numpy as np

from base_placement.core.errors import InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.sim.robot_models import RobotMJCF

#: Go into the world's ``<option>``: stable grasps need an elliptic cone and impratio 10;
#: 2 ms implicitfast keeps the stiff position/velocity actuators stable.
PHYSICS_OPTIONS = '<option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>'
#: Go into the world's ``<compiler>``: every angle in the fragments is in radians.
COMPILER_OPTIONS = '<compiler angle="radian" autolimits="true"/>'
#: The same option values as data, for checks.
PHYSICS_VALUES: Mapping[str, object] = {
    "timestep": 0.002,
    "integrator": "implicitfast",
    "cone": "elliptic",
    "impratio": 10.0,
}

#: ``R_cam_optical``: columns are the optical x, y, z axes in MuJoCo camera axes (x right,
#: y up, looking along -z). Optical = camera rotated by pi about x.
MUJOCO_CAMERA_TO_OPTICAL = np.diag([1.0, -1.0, -1.0])

BASE_BODY = "hsr_base"
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
BASE_ACTUATORS = ("base_x_vel", "base_y_vel", "base_yaw_vel")
HEAD_JOINTS = ("head_pan_joint", "head_tilt_joint")
HEAD_ACTUATORS = ("head_pan", "head_tilt")
ARM_JOINTS = ("arm_lift_joint", "arm_flex_joint", "arm_roll_joint", "wrist_flex_joint", "wrist_roll_joint")
ARM_ACTUATORS = ("arm_lift", "arm_flex", "arm_roll", "wrist_flex", "wrist_roll")
FINGER_JOINTS = ("hand_l_finger_joint", "hand_r_finger_joint")
GRIPPER_ACTUATOR = "gripper"
GRASP_SITE = "grasp_site"
CAMERA = "head_rgbd"
LEFT_PAD_GEOM = "hsr_hand_l_pad"
RIGHT_PAD_GEOM = "hsr_hand_r_pad"

#: Stowed ("go") pose of the real HSR: arm down and vertical, hand rolled inward over the base,
#: out of the head camera's view and inside (or within a few cm of) the base footprint.
STOW_POSE: Mapping[str, float] = {
    "arm_lift_joint": 0.0,
    "arm_flex_joint": 0.0,
    "arm_roll_joint": -math.pi / 2,
    "wrist_flex_joint": -math.pi / 2,
    "wrist_roll_joint": 0.0,
    "head_pan_joint": 0.0,
    "head_tilt_joint": -0.4,
}


@dataclass(frozen=True)
class HSRSpec:
    """Every dimension (m), mass (kg), limit (rad or m) and gain of the HSR-like robot.

    Heights are above the floor; x/y offsets are in the base frame (x forward, y left).
    """

    # --- base (HSR: 430 mm diameter, ~37 kg in total) -------------------------------------
    base_radius: float = 0.22
    base_height: float = 0.24  # height of the base cylinder itself
    base_clearance: float = 0.005  # gap between floor and base bottom (no floor contact)
    base_mass: float = 30.0
    base_max_speed: float = 1.0  # ctrl range of base_x_vel / base_y_vel, m/s (HSR: 0.22)
    base_max_yaw_rate: float = 2.0  # ctrl range of base_yaw_vel, rad/s
    base_kv: float = 4000.0  # velocity actuator gain, N per (m/s)
    base_yaw_kv: float = 400.0  # Nm per (rad/s)
    base_force_limit: float = 400.0  # N
    base_torque_limit: float = 200.0  # Nm
    # --- torso and head (HSR: 1.005 m tall at zero lift; Xtion in the head) ------------------
    torso_radius: float = 0.075
    torso_x: float = -0.05
    torso_top: float = 0.94
    torso_mass: float = 5.0
    head_pan_height: float = 0.95  # head_pan_joint axis origin (on the torso axis x = 0)
    head_tilt_offset: float = 0.03  # tilt axis above the pan origin
    camera_offset: tuple[float, float] = (0.07, 0.07)  # (forward, up) of the camera in the tilt frame
    head_half_size: tuple[float, float, float] = (0.07, 0.09, 0.06)
    head_mass: float = 1.5
    head_pan_range: tuple[float, float] = (-3.84, 1.75)  # hsrb head_pan_joint
    head_tilt_range: tuple[float, float] = (-1.57, 0.52)  # hsrb head_tilt_joint (negative = down)
    camera_width: int = 640
    camera_height: int = 480
    camera_fovy_deg: float = 45.0
    # --- arm (HSR: lift 0-0.69 m, flex axis (0.141, 0.078, 0.34), flex->wrist 0.345 m) --------
    arm_flex_x: float = 0.141
    arm_offset_y: float = 0.078  # the arm plane, left of the base centre
    arm_lift_base_height: float = 0.34  # arm_flex axis height at zero lift
    arm_lift_range: tuple[float, float] = (0.0, 0.69)
    arm_flex_range: tuple[float, float] = (-2.62, 0.0)  # 0 = arm up, -pi/2 = arm forward
    arm_roll_range: tuple[float, float] = (-2.09, 3.84)
    wrist_flex_range: tuple[float, float] = (-1.92, 1.22)  # 0 = hand along the arm
    wrist_roll_range: tuple[float, float] = (-1.92, 3.67)
    arm_length: float = 0.345  # arm_flex axis to wrist_flex axis
    arm_roll_offset: float = 0.12  # arm_roll joint, along the arm from the flex axis
    hand_length: float = 0.245  # wrist_flex axis to grasp_site (shoulder-to-grasp 0.59 m)
    arm_radius: float = 0.035
    carriage_half_size: tuple[float, float, float] = (0.04, 0.045, 0.06)
    arm_lift_mass: float = 1.5
    arm_flex_mass: float = 0.6
    arm_roll_mass: float = 0.9
    wrist_mass: float = 0.4
    hand_mass: float = 0.35
    # --- gripper (HSR: parallel gripper, ~135 mm max opening) --------------------------------
    palm_half_size: tuple[float, float, float] = (0.03, 0.065, 0.025)
    finger_length: float = 0.115  # palm face to fingertip
    finger_half_width: float = 0.012  # across the finger (hand x)
    finger_thickness: float = 0.008
    pad_half_length: float = 0.025  # along the finger; the pad reaches the fingertip
    pad_thickness: float = 0.004
    pad_gap_closed: float = 0.002  # each pad's inner face from the centre when closed
    finger_stroke: float = 0.06  # per finger: max opening = 2 * (0.06 + 0.002) = 0.124 m
    finger_mass: float = 0.05
    grip_force_n: float = 15.0  # squeeze per pad
    pad_friction: tuple[float, float, float] = (1.5, 0.02, 0.001)
    # --- position actuator gains (kp, kv): critically damped-ish for the inertias above ----
    gains: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: {
            "arm_lift": (8000.0, 450.0),
            "arm_flex": (400.0, 25.0),
            "arm_roll": (60.0, 4.0),
            "wrist_flex": (60.0, 4.0),
            "wrist_roll": (20.0, 1.5),
            "head_pan": (30.0, 3.0),
            "head_tilt": (30.0, 3.0),
            "gripper": (1500.0, 20.0),
        }
    )

    def __post_init__(self) -> None:
        for name in ("base_radius", "base_height", "arm_length", "hand_length", "finger_length", "grip_force_n"):
            if not getattr(self, name) > 0:
                raise InvalidParameterError(f"HSRSpec.{name} must be > 0, got {getattr(self, name)!r}")
        if self.arm_roll_offset >= self.arm_length:
            raise InvalidParameterError("HSRSpec.arm_roll_offset must be shorter than arm_length")
        if self.palm_face_offset <= 0.06:
            raise InvalidParameterError("HSRSpec.hand_length is too short for the finger length")

    @property
    def shoulder_to_grasp(self) -> float:
        """arm_flex axis to grasp_site with the arm and hand straight (m); HSR ~0.59."""
        return self.arm_length + self.hand_length

    @property
    def palm_face_offset(self) -> float:
        """Distance from the wrist_flex axis to the palm face (m)."""
        return self.hand_length - (self.finger_length - self.pad_half_length)

    @property
    def grasp_offset_from_palm(self) -> float:
        """Distance from the palm face to grasp_site (m), the pads' centre."""
        return self.finger_length - self.pad_half_length

    @property
    def camera_height_at_zero_tilt(self) -> float:
        """Height of ``head_rgbd`` above the floor with the head level (m)."""
        return self.head_pan_height + self.head_tilt_offset + self.camera_offset[1]

    @property
    def max_opening(self) -> float:
        """Distance between the pads' inner faces when fully open (m)."""
        return 2.0 * (self.pad_gap_closed + self.finger_stroke)


def _f(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _assets() -> str:
    return """
    <material name="hsr_white" rgba="0.92 0.92 0.92 1"/>
    <material name="hsr_gray" rgba="0.35 0.35 0.38 1"/>
    <material name="hsr_black" rgba="0.08 0.08 0.08 1"/>
    <material name="hsr_blue" rgba="0.15 0.35 0.7 1"/>
    """


def _defaults(spec: HSRSpec) -> str:
    return f"""
    <default class="hsr">
      <geom contype="2" conaffinity="1" group="1" condim="3" material="hsr_white"/>
      <joint damping="0" armature="0"/>
      <site group="4" rgba="1 0 0 0.5"/>
      <default class="hsr_pad">
        <geom condim="4" friction="{_f(*spec.pad_friction)}" material="hsr_black" solref="0.01 1"/>
      </default>
    </default>
    """


def _hand(spec: HSRSpec) -> str:
    px, py, pz = spec.palm_half_size
    fw, ft, fl = spec.finger_half_width, spec.finger_thickness, spec.finger_length
    pl, pt, g = spec.pad_half_length, spec.pad_thickness, spec.pad_gap_closed
    pad_z = spec.grasp_offset_from_palm
    fingers = []
    for side, sign in (("l", 1.0), ("r", -1.0)):
        axis = _f(0, sign, 0)
        fingers.append(
            f"""
            <body name="hsr_hand_{side}_finger" pos="{_f(0, sign * g, 0)}" gravcomp="1">
              <joint name="hand_{side}_finger_joint" type="slide" axis="{axis}"
                     range="{_f(0, spec.finger_stroke)}" damping="2" armature="0.02"/>
              <geom name="hsr_hand_{side}_finger" type="box" mass="{spec.finger_mass:.6g}"
                    pos="{_f(0, sign * (pt + ft / 2), fl / 2)}" size="{_f(fw, ft / 2, fl / 2)}" material="hsr_gray"/>
              <geom name="hsr_hand_{side}_pad" class="hsr_pad" type="box" mass="0.005"
                    pos="{_f(0, sign * pt / 2, pad_z)}" size="{_f(fw, pt / 2, pl)}"/>
              <site name="hsr_hand_{side}_pad_site" type="box" pos="{_f(0, sign * pt / 2, pad_z)}"
                    size="{_f(fw + 0.001, pt / 2 + 0.002, pl + 0.001)}"/>
            </body>"""
        )
    return f"""
          <body name="hsr_hand_palm_link" pos="{_f(0, 0, spec.palm_face_offset)}" gravcomp="1">
            <geom name="hsr_hand_palm" type="box" mass="{spec.hand_mass:.6g}" pos="{_f(0, 0, -pz)}"
                  size="{_f(px, py, pz)}" material="hsr_gray"/>
            <site name="{GRASP_SITE}" pos="{_f(0, 0, pad_z)}" size="0.006" type="sphere"/>
            {"".join(fingers)}
          </body>"""


def _arm(spec: HSRSpec) -> str:
    cx, cy, cz = spec.carriage_half_size
    r = spec.arm_radius
    roll_len = spec.arm_length - spec.arm_roll_offset
    wrist_len = spec.palm_face_offset - spec.palm_half_size[2] * 2
    return f"""
      <body name="hsr_arm_lift_link" pos="{_f(spec.arm_flex_x, spec.arm_offset_y, spec.arm_lift_base_height)}" gravcomp="1">
        <joint name="arm_lift_joint" type="slide" axis="0 0 1" range="{_f(*spec.arm_lift_range)}" armature="1" damping="20"/>
        <geom name="hsr_arm_lift_carriage" type="box" size="{_f(cx, cy, cz)}" mass="{spec.arm_lift_mass:.6g}"/>
        <body name="hsr_arm_flex_link" gravcomp="1">
          <joint name="arm_flex_joint" type="hinge" axis="0 -1 0" range="{_f(*spec.arm_flex_range)}" armature="0.1" damping="1"/>
          <geom name="hsr_arm_flex_link" type="capsule" size="{r:.6g}" fromto="{_f(0, 0, 0, 0, 0, spec.arm_roll_offset)}"
                mass="{spec.arm_flex_mass:.6g}"/>
          <body name="hsr_arm_roll_link" pos="{_f(0, 0, spec.arm_roll_offset)}" gravcomp="1">
            <joint name="arm_roll_joint" type="hinge" axis="0 0 1" range="{_f(*spec.arm_roll_range)}" armature="0.05" damping="0.5"/>
            <geom name="hsr_arm_roll_link" type="capsule" size="{r * 0.92:.6g}" fromto="{_f(0, 0, 0, 0, 0, roll_len)}"
                  mass="{spec.arm_roll_mass:.6g}"/>
            <body name="hsr_wrist_flex_link" pos="{_f(0, 0, roll_len)}" gravcomp="1">
              <joint name="wrist_flex_joint" type="hinge" axis="0 -1 0" range="{_f(*spec.wrist_flex_range)}" armature="0.05" damping="0.5"/>
              <geom name="hsr_wrist_flex_link" type="cylinder" size="{_f(r, r * 0.9)}" quat="0.707107 0.707107 0 0"
                    mass="{spec.wrist_mass / 2:.6g}" material="hsr_gray"/>
              <body name="hsr_wrist_roll_link" gravcomp="1">
                <joint name="wrist_roll_joint" type="hinge" axis="0 0 1" range="{_f(*spec.wrist_roll_range)}" armature="0.02" damping="0.2"/>
                <geom name="hsr_wrist_roll_link" type="cylinder" size="{_f(r * 0.9, wrist_len / 2)}"
                      pos="{_f(0, 0, wrist_len / 2)}" mass="{spec.wrist_mass / 2:.6g}"/>
                {_hand(spec)}
              </body>
            </body>
          </body>
        </body>
      </body>"""


def _head(spec: HSRSpec) -> str:
    hx, hy, hz = spec.head_half_size
    cam_x, cam_z = spec.camera_offset
    return f"""
      <body name="hsr_head_pan_link" pos="{_f(0, 0, spec.head_pan_height)}" gravcomp="1">
        <joint name="head_pan_joint" type="hinge" axis="0 0 1" range="{_f(*spec.head_pan_range)}" armature="0.05" damping="0.5"/>
        <geom name="hsr_head_neck" type="cylinder" size="0.03 0.015" pos="0 0 0.015" mass="0.3" material="hsr_gray"/>
        <body name="hsr_head_tilt_link" pos="{_f(0, 0, spec.head_tilt_offset)}" gravcomp="1">
          <joint name="head_tilt_joint" type="hinge" axis="0 -1 0" range="{_f(*spec.head_tilt_range)}" armature="0.05" damping="0.5"/>
          <geom name="hsr_head" type="box" size="{_f(hx, hy, hz)}" pos="{_f(cam_x - hx - 0.002, 0, hz)}"
                mass="{spec.head_mass:.6g}"/>
          <camera name="{CAMERA}" pos="{_f(cam_x, 0, cam_z)}" xyaxes="0 -1 0 0 0 1" fovy="{spec.camera_fovy_deg:.6g}"
                  resolution="{spec.camera_width} {spec.camera_height}"/>
        </body>
      </body>"""


def _worldbody(spec: HSRSpec) -> str:
    h, c = spec.base_height, spec.base_clearance
    torso_bottom = c + h
    torso_half = (spec.torso_top - torso_bottom) / 2
    return f"""
    <body name="{BASE_BODY}" pos="0 0 0" childclass="hsr">
      <joint name="base_x" type="slide" axis="1 0 0" pos="0 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0" pos="0 0 0"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1" pos="0 0 0"/>
      <geom name="hsr_base_body" type="cylinder" size="{_f(spec.base_radius, h / 2)}" pos="{_f(0, 0, c + h / 2)}"
            mass="{spec.base_mass:.6g}"/>
      <geom name="hsr_base_bumper" type="box" size="0.02 0.06 0.02" pos="{_f(spec.base_radius - 0.03, 0, c + h + 0.02)}"
            mass="0.1" material="hsr_blue"/>
      <geom name="hsr_torso" type="cylinder" size="{_f(spec.torso_radius, torso_half)}"
            pos="{_f(spec.torso_x, 0, torso_bottom + torso_half)}" mass="{spec.torso_mass:.6g}"/>
      <site name="hsr_base_site" pos="0 0 0" size="0.01"/>
      {_head(spec)}
      {_arm(spec)}
    </body>
    """


def _actuators(spec: HSRSpec) -> str:
    g = spec.gains
    lines = [
        f'<velocity name="base_x_vel" joint="base_x" kv="{spec.base_kv:.6g}" ctrlrange="{_f(-spec.base_max_speed, spec.base_max_speed)}" forcerange="{_f(-spec.base_force_limit, spec.base_force_limit)}"/>',
        f'<velocity name="base_y_vel" joint="base_y" kv="{spec.base_kv:.6g}" ctrlrange="{_f(-spec.base_max_speed, spec.base_max_speed)}" forcerange="{_f(-spec.base_force_limit, spec.base_force_limit)}"/>',
        f'<velocity name="base_yaw_vel" joint="base_yaw" kv="{spec.base_yaw_kv:.6g}" ctrlrange="{_f(-spec.base_max_yaw_rate, spec.base_max_yaw_rate)}" forcerange="{_f(-spec.base_torque_limit, spec.base_torque_limit)}"/>',
    ]
    ranges = {
        "head_pan": spec.head_pan_range,
        "head_tilt": spec.head_tilt_range,
        "arm_lift": spec.arm_lift_range,
        "arm_flex": spec.arm_flex_range,
        "arm_roll": spec.arm_roll_range,
        "wrist_flex": spec.wrist_flex_range,
        "wrist_roll": spec.wrist_roll_range,
    }
    joints = dict(zip(HEAD_ACTUATORS + ARM_ACTUATORS, HEAD_JOINTS + ARM_JOINTS))
    for name, joint in joints.items():
        kp, kv = g[name]
        lines.append(f'<position name="{name}" joint="{joint}" kp="{kp:.6g}" kv="{kv:.6g}" ctrlrange="{_f(*ranges[name])}"/>')
    kp, kv = g["gripper"]
    # The right finger follows the left through the equality below, so the actuator's force is
    # shared by the two pads: its limit is twice the per-pad grip force.
    grip = 2.0 * spec.grip_force_n
    lines.append(
        f'<position name="{GRIPPER_ACTUATOR}" joint="hand_l_finger_joint" kp="{kp:.6g}" kv="{kv:.6g}" '
        f'ctrlrange="{_f(0, spec.finger_stroke)}" forcerange="{_f(-grip, grip)}"/>'
    )
    return "\n    ".join(lines)


def robot_mjcf(spec: HSRSpec | None = None) -> RobotMJCF:
    """The robot as MJCF fragments (see the module docstring for where each goes)."""
    spec = spec or HSRSpec()
    return RobotMJCF(
        assets=_assets(),
        defaults=_defaults(spec),
        worldbody=_worldbody(spec),
        actuators=_actuators(spec),
        equality='<joint name="hsr_finger_coupling" joint1="hand_r_finger_joint" joint2="hand_l_finger_joint" polycoef="0 1 0 0 0" solref="0.005 1"/>',
        contact="",
        sensors=f"""
    <touch name="hsr_hand_l_pad_touch" site="hsr_hand_l_pad_site"/>
    <touch name="hsr_hand_r_pad_touch" site="hsr_hand_r_pad_site"/>
    <framepos name="hsr_grasp_pos" objtype="site" objname="{GRASP_SITE}"/>
    """,
    )


def compose_mjcf(
    robot: RobotMJCF,
    *,
    model_name: str = "hsr_world",
    assets: str = "",
    defaults: str = "",
    worldbody: str = "",
    actuators: str = "",
    equality: str = "",
    contact: str = "",
    sensors: str = "",
    extra: str = "",
) -> str:
    """A complete MJCF document: the robot fragments plus the caller's world fragments.

    ``extra`` is inserted after the options (e.g. a ``<visual>`` block).
    """
    return f"""<mujoco model="{model_name}">
  {COMPILER_OPTIONS}
  {PHYSICS_OPTIONS}
  {extra}
  <asset>{robot.assets}{assets}</asset>
  <default>{robot.defaults}{defaults}</default>
  <worldbody>{worldbody}{robot.worldbody}</worldbody>
  <actuator>{robot.actuators}{actuators}</actuator>
  <equality>{robot.equality}{equality}</equality>
  <contact>{robot.contact}{contact}</contact>
  <sensor>{robot.sensors}{sensors}</sensor>
</mujoco>"""


def standalone_robot_xml(spec: HSRSpec | None = None, *, worldbody: str = "", assets: str = "") -> str:
    """The robot alone on a floor (plus an optional ``worldbody`` fragment), for tests."""
    floor = """
    <light name="hsr_test_light" pos="0 0 3" dir="0 0 -1" castshadow="false"/>
    <geom name="floor" type="plane" size="5 5 0.1" rgba="0.8 0.8 0.8 1"/>
    """
    return compose_mjcf(robot_mjcf(spec), model_name="hsr_standalone", worldbody=floor + worldbody, assets=assets)


@dataclass(frozen=True)
class RobotIndex:
    """Indices of the robot's joints, actuators, site, camera and geoms in one ``MjModel``."""

    base_qpos: np.ndarray  # (3,) qpos addresses of base_x, base_y, base_yaw
    base_dof: np.ndarray  # (3,) dof addresses
    base_ctrl: np.ndarray  # (3,) actuator ids of base_x_vel, base_y_vel, base_yaw_vel
    arm_qpos: np.ndarray  # (5,) ARM_JOINTS
    arm_dof: np.ndarray
    arm_ctrl: np.ndarray  # (5,) ARM_ACTUATORS
    head_qpos: np.ndarray  # (2,) pan, tilt
    head_ctrl: np.ndarray
    finger_qpos: np.ndarray  # (2,) left, right
    finger_dof: np.ndarray
    gripper_ctrl: int
    grasp_site: int
    camera: int
    base_body: int
    pad_geoms: np.ndarray  # (2,) left, right
    robot_geoms: np.ndarray  # (ngeom,) bool


def _ids(model: mujoco.MjModel, objtype: mujoco.mjtObj, names: tuple[str, ...]) -> np.ndarray:
    ids = np.array([mujoco.mj_name2id(model, objtype, n) for n in names], dtype=int)
    if (ids < 0).any():
        missing = [n for n, i in zip(names, ids) if i < 0]
        raise InvalidParameterError(f"model has no robot element(s) {missing}; was it built with robot_mjcf()?")
    return ids


def robot_geom_mask(model: mujoco.MjModel) -> np.ndarray:
    """Boolean (ngeom,) mask: True for geoms on ``hsr_base`` or any of its descendants."""
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, BASE_BODY)
    if base < 0:
        raise InvalidParameterError(f"model has no body {BASE_BODY!r}")
    return model.body_rootid[model.geom_bodyid] == model.body_rootid[base]


def robot_index(model: mujoco.MjModel) -> RobotIndex:
    """Look up every robot index once (raises ``InvalidParameterError`` if the robot is missing)."""
    jnt, act = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR
    base_j = _ids(model, jnt, BASE_JOINTS)
    arm_j = _ids(model, jnt, ARM_JOINTS)
    head_j = _ids(model, jnt, HEAD_JOINTS)
    fin_j = _ids(model, jnt, FINGER_JOINTS)
    return RobotIndex(
        base_qpos=model.jnt_qposadr[base_j].copy(),
        base_dof=model.jnt_dofadr[base_j].copy(),
        base_ctrl=_ids(model, act, BASE_ACTUATORS),
        arm_qpos=model.jnt_qposadr[arm_j].copy(),
        arm_dof=model.jnt_dofadr[arm_j].copy(),
        arm_ctrl=_ids(model, act, ARM_ACTUATORS),
        head_qpos=model.jnt_qposadr[head_j].copy(),
        head_ctrl=_ids(model, act, HEAD_ACTUATORS),
        finger_qpos=model.jnt_qposadr[fin_j].copy(),
        finger_dof=model.jnt_dofadr[fin_j].copy(),
        gripper_ctrl=int(_ids(model, act, (GRIPPER_ACTUATOR,))[0]),
        grasp_site=int(_ids(model, mujoco.mjtObj.mjOBJ_SITE, (GRASP_SITE,))[0]),
        camera=int(_ids(model, mujoco.mjtObj.mjOBJ_CAMERA, (CAMERA,))[0]),
        base_body=int(_ids(model, mujoco.mjtObj.mjOBJ_BODY, (BASE_BODY,))[0]),
        pad_geoms=_ids(model, mujoco.mjtObj.mjOBJ_GEOM, (LEFT_PAD_GEOM, RIGHT_PAD_GEOM)),
        robot_geoms=robot_geom_mask(model),
    )


def base_pose(model: mujoco.MjModel, data: mujoco.MjData) -> Pose2D:
    """The base pose (map frame) read from the qpos of ``base_x``, ``base_y``, ``base_yaw``."""
    x, y, yaw = data.qpos[robot_index(model).base_qpos]
    return Pose2D(float(x), float(y), float(math.atan2(math.sin(yaw), math.cos(yaw))))


def set_base_pose(model: mujoco.MjModel, data: mujoco.MjData, pose: Pose2D) -> None:
    """Teleport the base to ``pose`` (map frame), zero its velocity and command; no mj_forward."""
    idx = robot_index(model)
    data.qpos[idx.base_qpos] = (pose.x, pose.y, pose.yaw)
    data.qvel[idx.base_dof] = 0.0
    data.ctrl[idx.base_ctrl] = 0.0


def reset_robot(model: mujoco.MjModel, data: mujoco.MjData, pose: Pose2D | None = None) -> None:
    """Base at ``pose`` (default: where it is), arm stowed, gripper closed, every ctrl on its joint.

    Position actuators hold the joint at ``ctrl``; MuJoCo's default ctrl of 0 would raise the arm
    straight up in front of the camera, so the world builder must call this once after building.
    Calls ``mj_forward``.
    """
    idx = robot_index(model)
    if pose is not None:
        set_base_pose(model, data, pose)
    names = ARM_JOINTS + HEAD_JOINTS
    addrs = np.concatenate([idx.arm_qpos, idx.head_qpos])
    data.qpos[addrs] = [STOW_POSE[n] for n in names]
    data.qpos[idx.finger_qpos] = 0.0
    data.qvel[np.concatenate([idx.arm_dof, idx.finger_dof])] = 0.0
    data.ctrl[np.concatenate([idx.arm_ctrl, idx.head_ctrl])] = [STOW_POSE[n] for n in names]
    data.ctrl[idx.gripper_ctrl] = 0.0
    data.ctrl[idx.base_ctrl] = 0.0
    mujoco.mj_forward(model, data)


def bench_world_xml(
    spec: HSRSpec | None = None,
    *,
    object_xy: tuple[float, float] = (0.0, -0.8),
    object_size: tuple[float, float, float] = (0.05, 0.05, 0.10),
    object_mass: float = 0.1,
    extra_worldbody: str = "",
) -> str:
    """The robot, the contract's dining table and one box object ``object_box``, for robot tests.

    A stand-in for ``world.py`` (which builds the real room): table top surface at z = 0.74 m,
    0.80 m along x by 1.80 m along y, centred at the origin, top slab ``table_top`` and legs
    ``table_leg_<i>``; the box (w, d, h) stands on it at ``object_xy`` with ``condim="4"``.
    """
    w, d, h = object_size
    legs = "".join(
        f'<geom name="table_leg_{i}" type="box" size="0.025 0.025 0.3625" pos="{_f(sx * 0.325, sy * 0.825, 0.3625)}"/>'
        for i, (sx, sy) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1)))
    )
    world = f"""
    <geom name="table_top" type="box" size="0.4 0.9 0.015" pos="0 0 0.725" rgba="0.6 0.45 0.3 1"/>
    {legs}
    <body name="object_box" pos="{_f(object_xy[0], object_xy[1], 0.74 + h / 2)}">
      <freejoint name="object_box_free"/>
      <geom name="object_box" type="box" size="{_f(w / 2, d / 2, h / 2)}" mass="{object_mass:.6g}" condim="4"
            rgba="0.9 0.2 0.2 1"/>
    </body>
    {extra_worldbody}
    """
    return standalone_robot_xml(spec, worldbody=world)
