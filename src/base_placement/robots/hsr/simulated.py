"""The HSR-like robot for the simulator: its MuJoCo model (:mod:`base_placement.sim.hsr`), its
pickup (:mod:`base_placement.sim.pickup`) and its stand-point oracle (:mod:`base_placement.sim.oracle`)."""

from __future__ import annotations

from base_placement.sim import hsr
from base_placement.sim.oracle import find_stand_point
from base_placement.sim.pickup import pickup
from base_placement.sim.robot_models import SimRobotModel


def sim_robot_model() -> SimRobotModel:
    """The HSR-like robot (:class:`~base_placement.sim.robot_models.SimRobotModel`)."""
    return SimRobotModel("hsr", "hsr_", hsr.PHYSICS_VALUES, hsr.HSRSpec, hsr.robot_mjcf, hsr.reset_robot,
                         pickup, oracle=find_stand_point)
