"""``base-placement ros1 ...``: the ROS 1 node (see :mod:`base_placement.ros.ros1.node`)."""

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
