"""``base-placement ros1 ...`` and ``ros2 ...``: the ROS nodes (see :mod:`base_placement.ros.ros1.node`
and :mod:`base_placement.ros.ros2.node`)."""

from __future__ import annotations

import sys

import typer

ros1_app = typer.Typer(help="ROS 1 integration (rospy; Debian's ROS packages).", no_args_is_help=True)


@ros1_app.command("node", context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
def node_command(ctx: typer.Context) -> None:
    """Run the planner node: ROS_MASTER_URI names the master; private parameters (_robot_radius:=0.25)
    and remappings (map:=/other_map) as for any ROS node."""
    from base_placement.ros.ros1.node import run

    run([sys.argv[0], *ctx.args])


ros2_app = typer.Typer(help="ROS 2 integration (rclpy, Jazzy; Nav2).", no_args_is_help=True)


@ros2_app.command("node", context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
def ros2_node_command(ctx: typer.Context) -> None:
    """Run the planner node (Nav2's navigate_to_pose, tf, /map, /points): parameters and remappings
    after --ros-args as for any ROS 2 node (--ros-args -p d_max:=0.8 --params-file p.yaml -r __ns:=/robot).
    Runs in the ROS 2 prefix that make setup builds (.venv/ros2); restarts itself there."""
    from base_placement.ros.ros2.overlay import exec_in_overlay

    exec_in_overlay()
    from base_placement.ros.ros2.node import run

    run([sys.argv[0], *ctx.args])
