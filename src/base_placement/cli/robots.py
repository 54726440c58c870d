"""The robot a simulation command runs, from its ``--robot`` and ``--depth-noise``."""

from __future__ import annotations


def sim_robot_profile(robot: str, depth_noise: str | None):
    """The simulated ``robot``'s profile, and the depth model (``depth_noise``, or the robot's
    camera's); a robot the simulator cannot build or an unknown model is a named error."""
    from base_placement.core.errors import InvalidParameterError
    from base_placement.depth_noise import DepthNoise
    from base_placement.robots import load_robot
    from base_placement.sim.robot_models import sim_robot, sim_robot_names

    if robot not in sim_robot_names():
        raise InvalidParameterError(f"--robot must be a simulated robot ({', '.join(sim_robot_names())}), got {robot!r}")
    depth_noise = depth_noise or sim_robot(robot).depth_noise
    DepthNoise.profile(depth_noise)
    return load_robot(robot, "--robot"), depth_noise
