"""The nodes' ``record`` parameter: every plan as a Foxglove recording, one MCAP file per request.

``<record>/plan_<ROS time ns>.mcap`` holds the map, the robot's pose (tf, latest), every try with
the checks it failed, the accepted tries' regions and the ranking from the robot's pose, stamped
with the request's ROS time. One file per request: each is complete when the reply is sent, and
a long-running node never holds one growing file open.
"""

from __future__ import annotations

from pathlib import Path

from base_placement.core.planner import PlacementPlan
from base_placement.ros.node_core.planning import Planner, plan_reply


def record_plan(directory: str | Path, planner: Planner, plan: PlacementPlan, frame: str,
                stamp_ns: int) -> Path:
    """Write ``plan`` (made in ``frame`` at ROS time ``stamp_ns``) into ``directory``; returns
    the file. Raises ``OSError`` or a ``BasePlacementError`` when it cannot be written."""
    from base_placement.record.recorder import Recorder
    from base_placement.record.tape import Ranked, RunTape

    pose = planner.robot_pose()
    reply = plan_reply(plan, frame, pose)
    costs = reply.costs or (None,) * len(reply.candidates)
    t = stamp_ns / 1e9
    path = Path(directory) / f"plan_{stamp_ns}.mcap"
    with Recorder(path) as rec:
        rec.write(RunTape(t0=t, grid=planner.grid, start_pose=pose, plan=plan, plan_t=t,
                          ranking=tuple(Ranked(c, cost) for c, cost in zip(reply.candidates, costs))))
    return path
