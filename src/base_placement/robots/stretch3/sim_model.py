"""Stretch 3 in the simulator: MJCF fragments built from Hello Robot's URDF, and its reset.

:func:`robot_mjcf` loads the installed ``stretch_urdf`` URDF (:mod:`.model`) with
``mujoco.MjSpec.from_file`` (static links kept, meshes read from the package by absolute path,
never copied), edits the spec and cuts ``spec.to_xml()`` into the fragments that
:func:`base_placement.sim.world.world_xml` drops into the world's MJCF. The conventions of
:mod:`base_placement.sim.robot_models` hold:

- The root body ``stretch_base`` *is* URDF ``base_link`` (renamed; origin on the floor under the
  base centre, x forward, y left, z up) raised ``base_clearance`` (5 mm) above the floor and held
  there by its joints ``base_x``, ``base_y`` (world-axis slides) and ``base_yaw`` (hinge about
  world z), driven by the world-frame velocity actuators ``base_x_vel``, ``base_y_vel``,
  ``base_yaw_vel`` (the HSR's gains). The wheels and caster never touch the floor. Every other
  robot body keeps its URDF name and descends from ``stretch_base``; geoms are named
  ``stretch_<body>_<k>``, meshes ``stretch_<mesh>``.
- Head joints ``head_pan_joint``, ``head_tilt_joint`` (URDF ``joint_head_pan``/``tilt``) with
  position actuators ``head_pan``, ``head_tilt``; camera ``head_rgbd`` on
  ``camera_color_optical_frame`` (MuJoCo camera = optical frame rotated by pi about x), the
  D435i colour camera's 42 deg vertical field of view at 640x480. Stretch's D435i is mounted in
  portrait, so at pan = tilt = 0 the image's right is world down and its up the robot's right
  (-y). The simulator's camera is turned 90 deg about its view axis for an upright image, as
  Stretch's software turns the head image before it uses it (``StretchSimSpec.camera_upright``,
  default True; False: the URDF's optical frame itself). The geoms of ``link_head_tilt`` and
  ``camera_link`` enclose the camera: they are in geom group 3 (not rendered, still colliding).
- Position actuators: ``lift`` (``joint_lift``), ``arm_l3`` .. ``arm_l0`` (the four telescoping
  segments, commanded alike: extension / 4 each), ``wrist_yaw``, ``wrist_pitch``, ``wrist_roll``,
  ``gripper`` (the right finger; the left follows by the joint equality
  ``stretch_finger_coupling``). The lift's subtree (arm, wrist, gripper) and the head are
  gravity compensated. Geoms have ``contype=2 conaffinity=1``; finger geoms ``condim="4"``,
  friction ``finger_friction``; the gripper's torque limit gives about ``grip_force_n`` per
  fingertip (measured: 16.5 N on a held 5 cm box).

Measured (MuJoCo 4.0.1, ``base_link`` = ``stretch_base`` frame, metres): the base 5 mm above the
floor; ``head_rgbd`` at (0.045, -0.003, 1.322) looking along +x with the head level;
stowed (lift 0.23, wrist yaw 3.4) ``link_grasp_center`` at (-0.090, 0.116, 0.340) over the base;
wrist unfolded (yaw 0), arm in, pitch 0: at (-0.0213, -0.415, 0.340), so the gripper works in
the plane x = -0.0213 and reaches along -y (as :mod:`.model` and :mod:`.reach_model` measured).
Finger joints touch at 0 and open with positive angles (range -0.3..0.6 here; squeezing commands
-0.3).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco

from base_placement.core.pose import Pose2D
from base_placement.robots.stretch3 import model as stretch
from base_placement.sim.robot_models import RobotMJCF

PREFIX = "stretch_"
BASE_BODY = "stretch_base"
CAMERA = "head_rgbd"
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
HEAD_JOINTS = ("head_pan_joint", "head_tilt_joint")
#: The HSR's physics options (2 ms implicitfast, elliptic cone, impratio 10).
PHYSICS_VALUES: Mapping[str, object] = {"timestep": 0.002, "integrator": "implicitfast", "cone": "elliptic",
                                        "impratio": 10.0}
#: Position actuator -> joint.
POSITION_ACTUATORS: Mapping[str, str] = {
    "lift": stretch.LIFT,
    **{f"arm_{j[-2:]}": j for j in stretch.ARM_SEGMENTS},
    "wrist_yaw": stretch.WRIST_YAW,
    "wrist_pitch": stretch.WRIST_PITCH,
    "wrist_roll": stretch.WRIST_ROLL,
    "gripper": stretch.FINGERS[1],
    "head_pan": HEAD_JOINTS[0],
    "head_tilt": HEAD_JOINTS[1],
}
ARM_ACTUATORS = tuple(f"arm_{j[-2:]}" for j in stretch.ARM_SEGMENTS)
#: Finger joint range (rad) given to the model: 0 touching, 0.6 wide open.
FINGER_RANGE = (-0.3, 0.6)
#: Stowed pose (Stretch's ``stow``: lift 0.23, arm in, wrist folded over the base, head level).
STOW: Mapping[str, float] = {stretch.LIFT: 0.23, stretch.WRIST_YAW: 3.4, stretch.WRIST_PITCH: 0.0,
                             stretch.WRIST_ROLL: 0.0, HEAD_JOINTS[0]: 0.0, HEAD_JOINTS[1]: 0.0,
                             **{j: 0.0 for j in stretch.ARM_SEGMENTS}, **{j: 0.0 for j in stretch.FINGERS}}
#: Bodies (and their subtrees) that are gravity compensated.
GRAVCOMP_ROOTS = ("link_lift", "link_head")
#: The upright camera in the optical frame (columns x = (0, -1, 0), y = (-1, 0, 0), z = (0, 0, -1)).
UPRIGHT_QUAT = [0.0, 0.7071067811865476, -0.7071067811865476, 0.0]
#: Bodies whose geoms enclose the head camera: geom group 3 (not rendered, still colliding).
HIDDEN_BODIES = ("link_head_tilt", "camera_link")
FINGER_BODIES = ("link_gripper_finger_left", "link_gripper_fingertip_left",
                 "link_gripper_finger_right", "link_gripper_fingertip_right")


@dataclass(frozen=True)
class StretchSimSpec:
    """Tunables of the simulated Stretch 3 (m, kg, N, rad; gains as (kp, kv) per actuator)."""

    base_clearance: float = 0.005
    base_max_speed: float = 1.0
    base_max_yaw_rate: float = 2.0
    base_kv: float = 4000.0
    base_yaw_kv: float = 400.0
    base_force_limit: float = 400.0
    base_torque_limit: float = 200.0
    camera_fovy_deg: float = 42.0
    camera_width: int = 640
    camera_height: int = 480
    camera_upright: bool = True  # the image turned upright (False: the URDF's optical frame)
    grip_force_n: float = 15.0
    finger_lever_m: float = 0.18  # finger hinge to fingertip pad
    finger_friction: tuple[float, float, float] = (1.5, 0.02, 0.001)
    gains: Mapping[str, tuple[float, float]] = field(default_factory=lambda: {
        "lift": (20000.0, 800.0), "arm": (8000.0, 250.0), "wrist_yaw": (30.0, 2.0),
        "wrist_pitch": (30.0, 2.0), "wrist_roll": (10.0, 0.6), "gripper": (40.0, 0.6),
        "head_pan": (20.0, 1.5), "head_tilt": (20.0, 1.5)})
    #: (armature, damping) per joint kind.
    joint_dynamics: Mapping[str, tuple[float, float]] = field(default_factory=lambda: {
        "lift": (2.0, 20.0), "arm": (1.0, 10.0), "wrist": (0.02, 0.2), "finger": (0.005, 0.05),
        "head": (0.02, 0.2)})

    @property
    def grip_torque(self) -> float:
        """Torque limit (N m) of the gripper actuator: both fingers' squeeze through the lever."""
        return 2.0 * self.grip_force_n * self.finger_lever_m


def default_spec() -> StretchSimSpec:
    return StretchSimSpec()


def _kind(joint: str) -> str:
    if joint == stretch.LIFT:
        return "lift"
    if joint in stretch.ARM_SEGMENTS:
        return "arm"
    if joint in stretch.FINGERS:
        return "finger"
    return "head" if joint.startswith("head") or joint.startswith("joint_head") else "wrist"


def _subtree_names(spec: mujoco.MjSpec, roots: tuple[str, ...]) -> set[str]:
    out: set[str] = set()
    for root in roots:
        stack = [spec.body(root)]
        while stack:
            b = stack.pop()
            out.add(b.name)
            stack.extend(b.bodies)
    return out


def _edit_assets_geoms(spec: mujoco.MjSpec, s: StretchSimSpec) -> None:
    for mesh in spec.meshes:
        mesh.file = os.path.normpath(os.path.join(stretch.urdf_dir(), mesh.file))
        mesh.name = PREFIX + mesh.name
    fingers = set(FINGER_BODIES)
    counts: dict[str, int] = {}
    for geom in spec.geoms:
        body = geom.parent.name
        k = counts[body] = counts.get(body, -1) + 1
        geom.name = f"{PREFIX}{body}_{k}"
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            geom.meshname = PREFIX + geom.meshname
        geom.contype, geom.conaffinity = 2, 1
        geom.group = 3 if body in HIDDEN_BODIES else 1
        geom.mass = 0.0  # masses come from the URDF's inertials only
        if body in fingers:
            geom.condim, geom.friction = 4, list(s.finger_friction)
            geom.priority = 1


def _edit_joints_bodies(spec: mujoco.MjSpec, s: StretchSimSpec) -> None:
    rename = {"joint_head_pan": HEAD_JOINTS[0], "joint_head_tilt": HEAD_JOINTS[1]}
    for joint in spec.joints:
        joint.name = rename.get(joint.name, joint.name)
        armature, damping = s.joint_dynamics[_kind(joint.name)]
        if joint.name in stretch.FINGERS:
            joint.range, joint.limited = list(FINGER_RANGE), mujoco.mjtLimited.mjLIMITED_TRUE
        if joint.name not in stretch.WHEELS:
            joint.armature, joint.damping = armature, [damping, 0.0, 0.0]
    for name in _subtree_names(spec, GRAVCOMP_ROOTS):
        spec.body(name).gravcomp = 1.0
    spec.body(stretch.BASE).name = BASE_BODY
    frame = spec.body("camera_color_optical_frame")
    cam = frame.add_camera(name=CAMERA, fovy=s.camera_fovy_deg, resolution=[s.camera_width, s.camera_height])
    # MuJoCo camera = optical frame rotated by pi about x (Stretch's portrait-mounted D435i); upright:
    # image right = optical -y, image up = optical -x, still looking along optical +z
    cam.quat = UPRIGHT_QUAT if s.camera_upright else [0.0, 1.0, 0.0, 0.0]


def _velocity(name: str, joint: str, kv: float, speed: float, force: float) -> str:
    return (f'<velocity name="{name}" joint="{joint}" kv="{kv:g}" ctrlrange="{-speed:g} {speed:g}" '
            f'forcerange="{-force:g} {force:g}"/>')


def _actuator_xml(s: StretchSimSpec) -> str:
    """The base's world-frame velocity actuators and the position actuators (ranges = the joints')."""
    parts = [_velocity("base_x_vel", "base_x", s.base_kv, s.base_max_speed, s.base_force_limit),
             _velocity("base_y_vel", "base_y", s.base_kv, s.base_max_speed, s.base_force_limit),
             _velocity("base_yaw_vel", "base_yaw", s.base_yaw_kv, s.base_max_yaw_rate, s.base_torque_limit)]
    for name, joint in POSITION_ACTUATORS.items():
        kp, kv = s.gains["arm" if name in ARM_ACTUATORS else name]
        extra = f' forcerange="{-s.grip_torque:g} {s.grip_torque:g}"' if name == "gripper" else ""
        parts.append(f'<position name="{name}" joint="{joint}" kp="{kp:g}" kv="{kv:g}" inheritrange="1"{extra}/>')
    return "".join(parts)


def _add_base_joints(worldbody: ET.Element, clearance: float) -> None:
    """Raise ``stretch_base`` by the clearance and give it the planar joints (first, in order:
    the slides come before the hinge, so their axes are never rotated)."""
    base = worldbody.find(f"body[@name='{BASE_BODY}']")
    base.set("pos", f"0 0 {clearance:g}")
    for i, (name, kind, axis) in enumerate((("base_x", "slide", "1 0 0"), ("base_y", "slide", "0 1 0"),
                                            ("base_yaw", "hinge", "0 0 1"))):
        base.insert(i, ET.Element("joint", name=name, type=kind, axis=axis, pos="0 0 0"))
    # keep the inertial the body's first child, as the exporter wrote it
    inertial = base.find("inertial")
    if inertial is not None:
        base.remove(inertial)
        base.insert(0, inertial)


def _children(root: ET.Element, tag: str) -> str:
    el = root.find(tag)
    return "" if el is None else "".join(ET.tostring(c, encoding="unicode") for c in el)


def robot_mjcf(spec: StretchSimSpec | None = None) -> RobotMJCF:
    """The simulated Stretch 3 as MJCF fragments (see the module docstring)."""
    s = spec or StretchSimSpec()
    ms = stretch.urdf_spec()
    _edit_assets_geoms(ms, s)
    _edit_joints_bodies(ms, s)
    ms.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name="stretch_finger_coupling", name1=stretch.FINGERS[0],
                    name2=stretch.FINGERS[1], data=[0, 1, 0, 0, 0] + [0] * 7, solref=[0.005, 1.0])
    root = ET.fromstring(ms.to_xml())
    _add_base_joints(root.find("worldbody"), s.base_clearance)
    return RobotMJCF(assets=_children(root, "asset"), defaults="", worldbody=_children(root, "worldbody"),
                     actuators=_actuator_xml(s), equality=_children(root, "equality"), contact="",
                     sensors="")


# -- reset ------------------------------------------------------------------------------------
def _qadr(model: mujoco.MjModel, joint: str) -> int:
    return int(model.jnt_qposadr[model.joint(joint).id])


def reset_robot(model: mujoco.MjModel, data: mujoco.MjData, pose: Pose2D | None = None) -> None:
    """Base at ``pose`` (default: where it is), arm stowed (lift 0.23, arm in, wrist yaw 3.4),
    head level looking ahead, every position actuator's ``ctrl`` on its joint; ``mj_forward``."""
    if pose is not None:
        for joint, value in zip(BASE_JOINTS, (pose.x, pose.y, pose.yaw)):
            data.qpos[_qadr(model, joint)] = value
    for joint, value in STOW.items():
        data.qpos[_qadr(model, joint)] = value
    for i in range(model.njnt):
        if model.body_rootid[model.jnt_bodyid[i]] == model.body(BASE_BODY).id:
            data.qvel[model.jnt_dofadr[i]] = 0.0
    for name in ("base_x_vel", "base_y_vel", "base_yaw_vel"):
        data.ctrl[model.actuator(name).id] = 0.0
    for name, joint in POSITION_ACTUATORS.items():
        data.ctrl[model.actuator(name).id] = data.qpos[_qadr(model, joint)]
    mujoco.mj_forward(model, data)


#: The baseline's fixed goal: base origin this far (m) beyond the table's short edge, its right
#: side (the arm's) 0.18 m from the edge, the arm reaching along the table (the cells lie
#: 0.45-1.05 m from the origin: top grasps to 0.64 m, side grasps 0.50-0.93 m).
BASELINE_STANDOFF = 0.35
#: The mast (base_link (-0.067, 0.135), the lift carriage and the head above it) with 2 cm to
#: spare: it must not stand under a table top.
MAST_FOOTPRINT = (-0.067, 0.135, 0.10)


__all__ = ["BASE_BODY", "CAMERA", "PHYSICS_VALUES", "POSITION_ACTUATORS", "RobotMJCF", "STOW", "StretchSimSpec",
           "default_spec", "reset_robot", "robot_mjcf"]
