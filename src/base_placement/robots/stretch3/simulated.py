"""Stretch 3 for the simulator: its MuJoCo model (:mod:`.sim_model`), its pickup (:mod:`.pickup`)
and its stand-point oracle (:mod:`.oracle`)."""

from __future__ import annotations

from base_placement.robots.stretch3 import sim_model
from base_placement.robots.stretch3.oracle import find_stand_point
from base_placement.robots.stretch3.pickup import pickup
from base_placement.sim.robot_models import SimRobotModel


def sim_robot_model() -> SimRobotModel:
    """Stretch 3 (:class:`~base_placement.sim.robot_models.SimRobotModel`)."""
    return SimRobotModel("stretch3", sim_model.PREFIX, sim_model.PHYSICS_VALUES, sim_model.StretchSimSpec,
                         sim_model.robot_mjcf, sim_model.reset_robot, pickup,
                         baseline_standoff=sim_model.BASELINE_STANDOFF, overhead_footprint=sim_model.MAST_FOOTPRINT,
                         depth_noise="active-stereo", oracle=find_stand_point)
