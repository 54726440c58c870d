"""Stretch 3's MuJoCo model, compiled at run time from the installed ``stretch_urdf`` package.

The URDF is ``stretch_urdf/SE3/stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf`` (package
``hello-robot-stretch-urdf`` 0.1.2); its meshes (``./meshes/...``, MuJoCo uses the
``*_collision.STL`` ones) are read from the package directory, never copied. Static links are
kept as bodies (``fusestatic = False``) so that ``link_grasp_center`` exists. ``base_link`` is
fixed at the world origin facing +x (no free joint); robot geoms collide with world geoms only
(``contype 1``, ``conaffinity 0``; world geoms added here get ``contype 0``, ``conaffinity 1``).

Measured here (MuJoCo 4.0.1, ``mj_kinematics``, all joints at zero unless stated; ``base_link``
frame, metres): the mast at (-0.067, 0.135), the lift carriage (``link_lift``) at
(-0.104, 0.135, 0.195 + lift); the telescoping arm reaches along -y, its tube (``link_arm_l4``
.. ``l0``) centred at x = -0.104, z = 0.195 + lift, 0.075 x 0.075 in section, from y = +0.103
(fixed) to y = -0.170 - extension; the wrist pitch axis at (-0.041, -0.145 - ext, 0.134 + lift);
``link_grasp_center`` at (-0.021, -0.415 - ext, 0.110 + lift) with the wrist straight
(-0.935 at full extension 0.52), at (-0.021, -0.121 - ext, lift - 0.136) with wrist pitch
-1.57 (its lower limit: negative pitch points the gripper down); fingertips 0.008 beyond the
grasp centre; finger joints (no limits in the URDF) touch at 0 and open with positive angles
(fingertip gap 0.066 m at 0.2 rad, 0.130 at 0.4). The base's collision mesh spans
y -0.1805..0.1815, z 0..0.171.
"""

from __future__ import annotations

import os
import re
import sys
from functools import lru_cache

import mujoco

from base_placement.io.quiet import captured_c_output

URDF = "stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf"
LIFT = "joint_lift"
ARM_SEGMENTS = ("joint_arm_l3", "joint_arm_l2", "joint_arm_l1", "joint_arm_l0")
WRIST_YAW = "joint_wrist_yaw"
WRIST_PITCH = "joint_wrist_pitch"
WRIST_ROLL = "joint_wrist_roll"
FINGERS = ("joint_gripper_finger_left", "joint_gripper_finger_right")
HEAD = ("joint_head_pan", "joint_head_tilt")
WHEELS = ("joint_left_wheel", "joint_right_wheel")
GRASP_CENTER = "link_grasp_center"
BASE = "base_link"


def urdf_dir() -> str:
    """The installed package's ``SE3`` directory (holds the URDF and ``meshes/``)."""
    import stretch_urdf

    return os.path.join(os.path.dirname(stretch_urdf.__file__), "SE3")


#: What MuJoCo says of the URDF that is known and harmless: the gripper's finger joints have
#: no range in the URDF (lower = upper = 0), so MuJoCo ignores their limits; the simulated
#: model gives them their own.
KNOWN_WARNING = "has equal lower and upper limits, limit ignored"


def urdf_spec() -> mujoco.MjSpec:
    """The URDF parsed by MuJoCo (static links kept); MuJoCo's known warning about the finger
    joints is dropped, anything else it prints goes on to stderr."""
    with captured_c_output() as lines:
        spec = mujoco.MjSpec.from_file(os.path.join(urdf_dir(), URDF))
    for line in lines:
        if line.strip() and KNOWN_WARNING not in line:
            print(line, file=sys.stderr)
    spec.compiler.fusestatic = False
    return spec


@lru_cache(maxsize=1)
def robot_xml() -> str:
    """The robot as MJCF text (absolute ``meshdir``, static links kept, robot geoms
    colliding with world geoms only)."""
    spec = urdf_spec()
    spec.meshdir = urdf_dir()
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = 1, 0
    xml = spec.to_xml()
    return xml.replace("<compiler ", '<compiler fusestatic="false" ', 1)


def compile_model(worldbody: str = "") -> mujoco.MjModel:
    """The compiled robot, with ``worldbody`` (MJCF elements, e.g. a slab geom) added to the
    world; such geoms default to ``contype 0``, ``conaffinity 1`` so that they meet the robot
    and not each other."""
    xml = robot_xml()
    if worldbody:
        extra = re.sub(r"<geom(?![^>]*contype)", '<geom contype="0" conaffinity="1"', worldbody)
        xml = xml.replace("<worldbody>", "<worldbody>\n" + extra, 1)
    return mujoco.MjModel.from_xml_string(xml)


def qpos_address(model: mujoco.MjModel, joint: str) -> int:
    """Index in ``qpos`` of a (1-DoF) joint."""
    return int(model.jnt_qposadr[model.joint(joint).id])
