"""Stretch 3's body above its base, measured on the URDF model: what the profile's
``upper_body`` must hold (:mod:`.model`, ``base_link`` frame, metres).

Stowed (lift 0.23, arm in, wrist yaw 3.4: the pose the robot drives and stands in) the base's
collision mesh is 0.171 m high and the lift's carriage, the retracted arm and the folded wrist
sit over it up to 0.512 m; above that only the mast and the head stand. During a pickup the
lift carries the carriage, the arm and the wrist up the mast, so their columns (their
footprints at every lift height) are body above the base too. :func:`upper_points` gives the
horizontal points of all of it; a profile's upper tier must hold them, and its bottom must lie
above everything else of the stowed robot.
"""

from __future__ import annotations

import mujoco
import numpy as np

from base_placement.robots.stretch3 import reach_model as reach

#: Bodies that stand above the base whatever the lift does: the mast and the head's parts.
STANDING = ("link_mast", "link_head", "link_head_pan", "link_head_tilt", "link_head_nav_cam", "respeaker_base")
#: The body the lift moves (with its subtree: the carriage, the arm, the wrist, the gripper).
LIFTED = "link_lift"


def stowed_points(robot: reach.CheckRobot | None = None) -> dict[str, np.ndarray]:
    """Each robot body's collision-mesh vertices (N, 3) at the stowed pose, ``base_link``, m."""
    r = robot or reach.CheckRobot()
    r.pose(reach.STOW_LIFT, 0.0, yaw=reach.STOW_YAW)
    m = r.model
    meshes = m.geom_bodyid[(m.geom_type == mujoco.mjtGeom.mjGEOM_MESH) & (m.geom_contype > 0)]
    return {m.body(int(b)).name: reach.hull_points(r, [int(b)]) for b in np.unique(meshes) if b > 0}


def upper_points(bottom: float, robot: reach.CheckRobot | None = None) -> np.ndarray:
    """Horizontal points (M, 2) the upper body above ``bottom`` (m) must hold: every stowed
    point above it, the mast's and the head's, and the lifted parts' (their columns)."""
    r = robot or reach.CheckRobot()
    points = stowed_points(r)
    lifted = {r.model.body(b).name for b in reach.subtree(r.model, LIFTED)}
    out = [p[p[:, 2] > bottom, :2] for p in points.values()]
    out += [p[:, :2] for name, p in points.items() if name in STANDING or name in lifted]
    return np.concatenate(out)
