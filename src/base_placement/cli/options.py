"""Typer options shared by several commands."""

import typer

from base_placement.sim.limits import CHAIR_SLOTS, MAX_CLUTTER

CONFIG_OPTION = typer.Option(None, "--config", help="YAML file of planner parameters.")
RETRY_OPTION = typer.Option(False, "--retry-unreachable",
                            help="Go on to the next stand point when no grasp is reachable (extends the paper).")
OBJECT_OPTION = typer.Option("box", "--object", help="Target object: box, cylinder or can.")
CHAIRS_OPTION = typer.Option(0, "--chairs", min=0, max=len(CHAIR_SLOTS),
                             help=f"Seeded chairs around the table (0..{len(CHAIR_SLOTS)}; they are in the map).")
CLUTTER_OPTION = typer.Option(0, "--clutter", min=0, max=MAX_CLUTTER,
                              help=f"Seeded clutter items on the table (0..{MAX_CLUTTER}; only the camera sees them).")
JSON_OPTION = typer.Option(False, "--json", help="Print one JSON object on stdout.")
DEPTH_NOISE_OPTION = typer.Option(
    None, "--depth-noise",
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
    None, "--strategy",
    help="Placement strategy: reach (the default: the robot's reachability model, the arm's swept "
         "volume, navigation path cost; beyond the paper) or paper (Algorithm 1 as published).")
PERCEPTION_OPTION = typer.Option(
    "detect", "--perception",
    help="Where the target's position and size come from: detect (perception on the head camera's "
         "frame) or truth (the simulator, for comparison).")
SELECT_OPTION = typer.Option(
    "gesture", "--select",
    help="How the target is chosen among the detections: gesture (a virtual operator shows Scan, "
         "then points at it) or cell (the detection nearest the cell's object).")
OPEN_LOOP_OPTION = typer.Option(
    False, "--open-loop",
    help="The paper's open-loop pipeline: grasp the object as measured from the start pose, without "
         "looking at it again from the stand point (default: look again, closed loop).")
RECORD_OPTION = typer.Option(
    None, "--record", help="Write a Foxglove recording (.mcap) of the run: frames, map, camera, cloud, "
                           "detections, hands, every try, the ranking, the route, the grasp, the outcome.")
ROBOT_OPTION = typer.Option(
    "hsr", "--robot",
    help="Robot profile: a shipped robot (hsr, stretch3) or a profile YAML file (its footprint, "
         "arm direction and reach model; see the docs' Your robot page).")
SIM_ROBOT_OPTION = typer.Option(
    "hsr", "--robot",
    help="Simulated robot: hsr (the HSR-like robot) or stretch3 (Hello Robot's Stretch 3 from its "
         "published URDF); its profile gives the planner's footprint, arm and reach model.")
