"""Typer options shared by several commands, and the command line's conventions.

One convention per kind of value, in every command:

* a point, a pose, a size or a grid cell is one option with several values, typed as separate
  words or as one comma-separated word: ``--object 0.2 -0.2 0.8`` or ``--object 0.2,-0.2,0.8``,
  ``--cell 0 3`` or ``--cell 0,3`` (:func:`base_placement.cli.usage.split_multi_values`); its
  metavar names the values (:data:`POINT`, :data:`POSE`, :data:`CELL`);
* a list of cells is one word, ``x,y;x,y`` (``sim experiment --cells``);
* a flag takes no value: ``--json``, ``--resume``, ``--open-loop``.
"""

import typer

from base_placement.sim.limits import CHAIR_SLOTS, MAX_CLUTTER

#: Metavars of the multi-value kinds: a point in ``map`` (m), a 2D pose (m, m, rad), a grid cell.
POINT, POSE, CELL = "X Y Z", "X Y YAW", "X Y"

#: The planner's defaults as ``--help`` shows them: :class:`~base_placement.core.params.PlannerParams`'
#: and, where a robot profile sets the value, the default robot's (hsr). Text, so that ``--help``
#: needs no import of the planner; ``tests/cli/test_conventions.py`` checks them against both.
PLANNER_DEFAULTS = {
    "robot_radius": "0.22 (hsr's; --robot sets it)", "footprint_padding": "0.03 (hsr's; --robot sets it)",
    "robot_height": "1.35 (hsr's; --robot sets it)", "d_min": "0.5 (hsr's; --robot sets it)",
    "d_max": "0.75 (hsr's; --robot sets it)", "k_obs": "10", "angle_step": "2 asin(r_r / 2 d_min)",
    "floor_clearance": "0.05", "surface_clearance": "0.02", "distance_step": "r_r, as in the paper",
    "reach_step": "0.02",
}


def default_help(text: str, default: str) -> str:
    """An option's help with its default, as Click shows a plain default: ``[default: ...]``.
    For options whose value is None until a robot profile or a config file fills it in."""
    return f"{text}  [default: {default}]"

CONFIG_OPTION = typer.Option(None, "--config", metavar="PARAMS.yaml", help="YAML file of planner parameters.")
RETRY_OPTION = typer.Option(False, "--retry-unreachable",
                            help="Go on to the next stand point when no grasp is reachable (extends the paper).")
OBJECT_OPTION = typer.Option("box", "--object", metavar="box|cylinder|can", help="Target object: box, cylinder or can.")
CHAIRS_OPTION = typer.Option(0, "--chairs", min=0, max=len(CHAIR_SLOTS),
                             help=f"Seeded chairs around the table (0..{len(CHAIR_SLOTS)}; they are in the map).")
CLUTTER_OPTION = typer.Option(0, "--clutter", min=0, max=MAX_CLUTTER,
                              help=f"Seeded clutter items on the table (0..{MAX_CLUTTER}; only the camera sees them).")
JSON_OPTION = typer.Option(False, "--json", help="Print one JSON object on stdout.")
DEPTH_NOISE_OPTION = typer.Option(
    None, "--depth-noise", metavar="MODEL",
    help="Head camera depth model (default: the robot's camera: structured-light for hsr, "
         "active-stereo for stretch3): structured-light (an Xtion-class sensor: range-dependent noise, "
         "jitter, holes, 1 mm steps), structured-light-measured (the same with the noise level and "
         "the slow correlated error measured on real Kinect frames), active-stereo (a RealSense "
         "D435-class sensor, Stretch's: noise growing with the square of the range, stereo "
         "occlusion shadows, calibrated on real RealSense frames) or none (perfect depth).")
BASE_SLACK_OPTION = typer.Option(
    0.0, "--base-slack", min=0.0, max=0.5,
    help="How far (m) the pickup may move the base towards or away from the object when no grasp "
         "is clear from where it stands (0: turn in place only, as the paper's pickup is modelled).")
STRATEGY_OPTION = typer.Option(
    None, "--strategy", metavar="reach|paper",
    help="Placement strategy (default reach): reach (the robot's reachability model, the arm's swept "
         "volume, navigation path cost; beyond the paper) or paper (Algorithm 1 as published).")
PERCEPTION_OPTION = typer.Option(
    "detect", "--perception", metavar="detect|truth",
    help="Where the target's position and size come from: detect (perception on the head camera's "
         "frame) or truth (the simulator, for comparison).")
SELECT_OPTION = typer.Option(
    "gesture", "--select", metavar="gesture|cell",
    help="How the target is chosen among the detections: gesture (a virtual operator shows Scan, "
         "then points at it) or cell (the detection nearest the cell's object).")
OPEN_LOOP_OPTION = typer.Option(
    False, "--open-loop",
    help="The paper's open-loop pipeline: grasp the object as measured from the start pose, without "
         "looking at it again from the stand point (default: look again, closed loop).")
NO_SECOND_LOOK_OPTION = typer.Option(
    False, "--no-second-look",
    help="Never drive to a viewpoint to look again (default: look again from a viewpoint when the "
         "target is not found from the start, or no stand point is found for it from afar).")
REPLANS_OPTION = typer.Option(
    1, "--replans", min=0, max=10,
    help="How many times to plan the stand points again around the target as re-measured from a stand "
         "point, when every stand point was refused for it (0: give up then).")
RECORD_OPTION = typer.Option(
    None, "--record", metavar="RUN.mcap", help="Write a Foxglove recording (.mcap) of the run: frames, map, camera, cloud, "
                           "detections, hands, every try, the ranking, the route, the grasp, the outcome.")
ROBOT_OPTION = typer.Option(
    "hsr", "--robot", metavar="hsr|stretch3|ROBOT.yaml",
    help="Robot profile: a shipped robot (hsr, stretch3) or a profile YAML file (its footprint, "
         "arm direction and reach model; see the docs' Your robot page).")
SIM_ROBOT_OPTION = typer.Option(
    "hsr", "--robot", metavar="hsr|stretch3|ROBOT.yaml",
    help="Simulated robot: hsr (the HSR-like robot) or stretch3 (Hello Robot's Stretch 3 from its "
         "published URDF); its profile gives the planner's footprint, arm and reach model.")
