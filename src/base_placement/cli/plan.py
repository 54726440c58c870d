"""``base-placement plan``: Algorithm 1 on a map file and a cloud file, or on a ROS bag."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from base_placement.cli.options import (
    JSON_OPTION,
    PLANNER_DEFAULTS,
    default_help,
    POINT,
    POSE,
    ROBOT_OPTION,
    STRATEGY_OPTION,
)
from base_placement.cli.output import EXIT_USAGE, fail, out, print_json, styled, warn
from base_placement.cli.usage import flag_names

if TYPE_CHECKING:  # the planner, SciPy and the file readers load when the command runs (issue 18)
    import numpy as np
    from rich.table import Table

    from base_placement.core.grid import OccupancyGrid
    from base_placement.core.planner import PlacementPlan
    from base_placement.core.pose import Pose2D


def plan_to_dict(plan: PlacementPlan, robot_pose: Pose2D | None,
                 grid: OccupancyGrid | None = None) -> dict:
    """The plan as the CLI's JSON document (candidates sorted by cost if a robot pose is given;
    the ``reach`` strategy's cost needs the ``grid`` for its path lengths)."""
    import numpy as np

    from base_placement.core.ranking import candidate_costs, motion_cost

    pairs = plan.candidate_directions
    cands = plan.candidates
    cost = motion_cost(plan, grid) if grid is not None else None
    costs = (candidate_costs(cands, np.array(plan.object_position), robot_pose, *([cost] if cost else []))
             if robot_pose is not None else [None] * len(cands))
    rows = [
        {"x": c.x, "y": c.y, "yaw": c.yaw, "distance": t.distance, "direction": d.angle,
         "cost": cost, **_reach_fields(t)}
        for c, (d, t), cost in zip(cands, pairs, costs)
    ]
    if robot_pose is not None:
        rows.sort(key=lambda r: r["cost"])
    x, y, z = plan.object_position
    return {
        "object": {"x": x, "y": y, "z": z, "width": plan.object_size[0],
                   "height": plan.object_size[1]},
        "params": plan.params.as_dict(),
        "robot_pose": robot_pose.as_dict() if robot_pose is not None else None,
        "cloud": {"points": plan.cloud_points, "dropped_non_finite": plan.dropped_points},
        "candidates": rows,
        "directions": [
            {"angle": d.angle, "tries": [
                {"x": t.x, "y": t.y, "distance": t.distance, "accepted": t.accepted,
                 "reasons": list(t.reasons), "body_points": t.body_points,
                 "arm_points": t.arm_points, **_reach_fields(t)} for t in d.tries]}
            for d in plan.directions
        ],
    }


def robot_used(profile, params) -> dict:
    """Which robot and which footprint a plan used (``--json``'s ``robot``): the profile, and the
    footprint as planned (the profile's, or flags' and configs' replacements)."""
    return {**profile.as_dict(), "footprint": params.base_footprint.as_dict(),
            "navigation_radius": params.navigation_radius}


def _reach_fields(t) -> dict:
    """The ``reach`` strategy's extra fields of a try (none for the paper's)."""
    if t.margin is None:
        return {}
    return {"margin": t.margin, "grasp": t.grasp, "pitch": t.pitch}


def candidates_table(rows: list[dict], ranked: bool) -> Table:
    """A Rich table of the candidate rows of :func:`plan_to_dict`."""
    from rich.table import Table

    table = Table(title="Stand-point candidates" + (" (ranked by cost)" if ranked else ""))
    for col in ("#", "x (m)", "y (m)", "yaw (deg)", "reach (m)", "direction (deg)", "cost (m)"):
        table.add_column(col, justify="right")
    for i, r in enumerate(rows, 1):
        table.add_row(str(i), f"{r['x']:.3f}", f"{r['y']:.3f}", f"{math.degrees(r['yaw']):.1f}",
                      f"{r['distance']:.2f}", f"{math.degrees(r['direction']):.1f}",
                      "-" if r["cost"] is None else f"{r['cost']:.3f}")
    return table


#: The largest ROS time (s): stamps are unsigned 64-bit nanoseconds.
ROS_TIME_MAX_S = (2**64 - 1) / 1e9


def load_inputs(map_path: Path | None, cloud_path: Path | None, bag: Path | None, *,
                map_topic: str, cloud_topic: str, at: float | None,
                tf_tolerance: float) -> tuple[OccupancyGrid, np.ndarray, dict | None, tuple]:
    """The grid and the map-frame cloud from ``--map``/``--cloud`` files or from ``--bag``;
    the third item describes where in the bag they came from (None for files), the fourth the
    look the bag's cloud was taken in (one when it is organised; none for files)."""
    from base_placement.core import validate
    from base_placement.core.errors import InvalidInputError

    if bag is None:
        if map_path is None or cloud_path is None:
            raise InvalidInputError("give --map and --cloud, or --bag")
        from base_placement.io.cloudfile import load_cloud
        from base_placement.io.mapfile import load_map

        return load_map(map_path), load_cloud(cloud_path), None, ()
    if map_path is not None or cloud_path is not None:
        raise InvalidInputError("--bag replaces --map and --cloud; give one or the other")
    if at is not None:  # ROS time: unsigned 64-bit nanoseconds
        validate.real(at, "--at (seconds, ROS time)", minimum=0.0, maximum=ROS_TIME_MAX_S)
    validate.real(tf_tolerance, "--tf-tolerance (seconds)", minimum=0.0, maximum=ROS_TIME_MAX_S)
    from base_placement.ros.bag import read_bag_scene

    scene = read_bag_scene(bag, map_topic=map_topic, cloud_topic=cloud_topic,
                           at_ns=None if at is None else int(round(at * 1e9)),
                           tf_tolerance_s=tf_tolerance)
    return scene.grid, scene.cloud, {"path": str(bag), **scene.as_dict()}, scene.views


def plan_command(
    map_path: Path | None = typer.Option(None, "--map", help="map_server YAML (with its PGM/PNG image)."),
    cloud_path: Path | None = typer.Option(None, "--cloud", help="Point cloud in map frame: .ply, .pcd or .npy (N x 3)."),
    object_xyz: tuple[float, float, float] = typer.Option(..., "--object", metavar=POINT, help="Object centre (m, map)."),
    object_size: tuple[float, float] = typer.Option(..., "--object-size", metavar="W H", help="Object width and height (m)."),
    robot_pose: tuple[float, float, float] | None = typer.Option(None, "--robot-pose", metavar=POSE, help="Robot pose (m, m, rad) to rank by cost (and, for the reach strategy, to ask for a route to each stand point)."),
    robot_radius: float | None = typer.Option(None, metavar="M", help=default_help("r_r, the base's radius (m).", PLANNER_DEFAULTS["robot_radius"])),
    footprint_padding: float | None = typer.Option(
        None, metavar="M", help=default_help("Margin (m) the navigation keeps beyond r_r: the map check's disc is r_r + this.", PLANNER_DEFAULTS["footprint_padding"])),
    robot_height: float | None = typer.Option(None, metavar="M", help=default_help("h_r, the robot's height (m).", PLANNER_DEFAULTS["robot_height"])),
    d_min: float | None = typer.Option(None, metavar="M", help=default_help("Minimum reach (m).", PLANNER_DEFAULTS["d_min"])),
    d_max: float | None = typer.Option(None, metavar="M", help=default_help("Maximum reach (m).", PLANNER_DEFAULTS["d_max"])),
    k_obs: int | None = typer.Option(None, metavar="N", help=default_help("Points tolerated in a checked region.", PLANNER_DEFAULTS["k_obs"])),
    angle_step: float | None = typer.Option(None, metavar="RAD", help=default_help("Direction spacing (rad).", PLANNER_DEFAULTS["angle_step"])),
    floor_clearance: float | None = typer.Option(None, metavar="M", help=default_help("Points at or below this z are floor (m).", PLANNER_DEFAULTS["floor_clearance"])),
    surface_clearance: float | None = typer.Option(None, metavar="M", help=default_help("Arm corridor starts this far above the object's bottom (m).", PLANNER_DEFAULTS["surface_clearance"])),
    distance_step: float | None = typer.Option(None, metavar="M", help=default_help("paper strategy: spacing of tries along a direction (m).", PLANNER_DEFAULTS["distance_step"])),
    reach_step: float | None = typer.Option(None, metavar="M", help=default_help("reach strategy: spacing of tries along a direction (m).", PLANNER_DEFAULTS["reach_step"])),
    unknown_is_free: bool | None = typer.Option(None, "--unknown-is-free/--unknown-is-occupied", help=default_help("How unknown map cells count.", "occupied")),
    config: Path | None = typer.Option(None, "--config", metavar="PARAMS.yaml", help="YAML file of planner parameters (flags override it)."),
    strategy: str | None = STRATEGY_OPTION,
    as_json: bool = JSON_OPTION,
    figure: Path | None = typer.Option(None, "--figure", help="Write a top-down planning figure (PNG)."),
    bag: Path | None = typer.Option(None, "--bag", help="ROS 1 .bag or ROS 2 bag (directory, .db3 or .mcap) instead of --map/--cloud."),
    map_topic: str = typer.Option("/map", "--map-topic", help="With --bag: nav_msgs/OccupancyGrid topic."),
    cloud_topic: str = typer.Option("/points", "--cloud-topic", help="With --bag: sensor_msgs/PointCloud2 topic."),
    at: float | None = typer.Option(None, "--at", help="With --bag: use the cloud recorded nearest this time (s, ROS time); default the last."),
    tf_tolerance: float = typer.Option(0.5, "--tf-tolerance", help="With --bag: how far (s) a transform may be from the cloud's stamp."),
    record: Path | None = typer.Option(None, "--record", help="Write a Foxglove recording (.mcap): map, cloud, every try, the ranking."),
    robot: str = ROBOT_OPTION,
    nav2_params: Path | None = typer.Option(
        None, "--nav2-params", help="Nav2 parameters YAML: its global costmap's footprint (or robot_radius) "
                                    "and footprint_padding replace the robot profile's."),
    map_kind: str | None = typer.Option(
        None, "--map-kind", metavar="occupancy|costmap",
        help="What the map is (default occupancy): occupancy or costmap (Nav2's global costmap, "
                                 "e.g. --bag B --map-topic /global_costmap/costmap: a stand point's cell "
                                 "must be known and below the inscribed cost, 99)."),
) -> None:
    """Generate collision-free stand points around an object (Algorithm 1) and rank them."""
    import numpy as np

    from base_placement.core import validate
    from base_placement.core.params import MAX_LENGTH
    from base_placement.core.planner import plan_placements
    from base_placement.core.pose import Pose2D
    from base_placement.io import validate as files
    from base_placement.io.config import params_with_overrides
    from base_placement.io.validate import FIGURE_SUFFIXES

    from base_placement.robots import load_reach_model, load_robot

    profile = load_robot(robot, "--robot")
    base, footprint_source = profile.planner_values(), f"robot {profile.name}"
    if nav2_params is not None:
        from base_placement.io.nav2params import nav2_footprint, planner_values

        base = {**base, **planner_values(nav2_footprint(nav2_params))}
        footprint_source = f"--nav2-params {nav2_params}"
    params = params_with_overrides(config, {
        "robot_radius": robot_radius, "footprint_padding": footprint_padding,
        "robot_height": robot_height, "d_min": d_min,
        "d_max": d_max, "k_obs": k_obs, "angle_step": angle_step,
        "floor_clearance": floor_clearance, "surface_clearance": surface_clearance,
        "unknown_is_free": unknown_is_free, "distance_step": distance_step, "reach_step": reach_step,
        "strategy": strategy,
        "map_kind": map_kind,
    }, base=base)
    reach_map = load_reach_model(profile) if params.strategy == "reach" else None
    pose = Pose2D(*robot_pose) if robot_pose is not None else None
    size = tuple(validate.positive(v, f"--object-size {name}", maximum=MAX_LENGTH)
                 for v, name in zip(object_size, ("width", "height")))
    if figure is not None:
        files.output_file(figure, "--figure", FIGURE_SUFFIXES)
    if record is not None:
        files.output_file(record, "--record", (".mcap",))
    grid, cloud, source, views = load_inputs(map_path, cloud_path, bag, map_topic=map_topic,
                                             cloud_topic=cloud_topic, at=at, tf_tolerance=tf_tolerance)
    t0 = time.perf_counter()
    cloud_source = f"--cloud {cloud_path}" if bag is None else f"--bag {bag} ({cloud_topic})"
    map_source = f"--map {map_path}" if bag is None else f"--bag {bag} ({map_topic})"
    with flag_names({"cloud": cloud_source, "object": "--object", "map": map_source}):
        plan = plan_placements(object_position=np.array(object_xyz), object_size=size,
                               cloud=cloud, grid=grid, params=params, start=pose, reach_map=reach_map,
                               views=views)
    planning_s = time.perf_counter() - t0
    if plan.dropped_points:
        warn(f"dropped {plan.dropped_points} non-finite (NaN/inf) cloud point(s) of {len(cloud)}")
    doc = plan_to_dict(plan, pose, grid)
    doc["robot"] = {**robot_used(profile, params), "footprint_source": footprint_source}
    doc["timing_s"] = {"plan": planning_s}
    if source is not None:
        doc["bag"] = source

    figure_error = None
    if figure is not None:
        from base_placement.viz.planning_figure import plot_plan

        best = doc["candidates"][0] if doc["candidates"] else None
        try:
            plot_plan(plan, grid, cloud, figure, robot_pose=pose,
                      best=Pose2D(best["x"], best["y"], best["yaw"]) if best else None)
            doc["figure"] = str(figure)
        except (OSError, ValueError) as exc:
            figure_error = f"could not write figure {figure}: {exc}"
            doc["figure"] = None

    if record is not None:
        _record(record, doc, plan, grid, cloud, pose, 0.0 if source is None else source.get("cloud_stamp", 0.0))
        doc["recording"] = str(record)

    if as_json:
        print_json(doc)
    else:
        _print_human(doc, plan)
    if figure_error:
        fail(figure_error)
        raise typer.Exit(EXIT_USAGE)


def _record(path: Path, doc: dict, plan: PlacementPlan, grid: OccupancyGrid, cloud: np.ndarray,
            pose: Pose2D | None, t: float) -> None:
    """The plan as a Foxglove recording at ``path``, on the input's clock (the bag's cloud
    stamp; 0 for files): the map, the cloud, every try and the ranked candidates."""
    from base_placement.core.pose import Pose2D
    from base_placement.record.recorder import Recorder
    from base_placement.record.tape import Ranked, RunTape

    ranking = tuple(Ranked(Pose2D(r["x"], r["y"], r["yaw"]), r["cost"]) for r in doc["candidates"])
    with Recorder(path) as rec:
        rec.write(RunTape(t0=t, grid=grid, start_pose=pose, cloud=cloud, plan=plan, plan_t=t,
                          ranking=ranking))


def _print_human(doc: dict, plan: PlacementPlan) -> None:
    o = doc["object"]
    r = doc["robot"]
    shape = (f"radius {r['footprint']['radius']:.3f} m" if "radius" in r["footprint"]
             else f"{len(r['footprint']['polygon'])}-point polygon")
    out.print(f"robot {r['name']} ({shape} footprint, padding {r['footprint']['padding']:.3f} m, "
              f"from {r['footprint_source']})")
    out.print(f"object at ({o['x']:.3f}, {o['y']:.3f}, {o['z']:.3f}) m, "
              f"size {o['width']:.3f} x {o['height']:.3f} m; cloud {doc['cloud']['points']} points")
    if doc.get("bag"):
        b = doc["bag"]
        used = [c for c in b.get("tf_connections", []) if c["used"]]
        fed = ", ".join(f"{c['topic']} ({c['msgtype']}, {c['transforms']} "
                        f"transform{'' if c['transforms'] == 1 else 's'})" for c in used)
        out.print(f"from bag {b['path']}: cloud stamped {b['cloud_stamp']:.3f} s in "
                  f"{b['cloud_frame']!r}" + (f" (tf to {b['map_frame']!r} from {fed})" if b["transformed"] else ""))
    rows = doc["candidates"]
    if rows:
        out.print(candidates_table(rows, doc["robot_pose"] is not None))
    else:
        out.print(styled(("no collision-free stand point found", "bold red")))
    tries = [t for d in plan.directions for t in d.tries]
    names = ("map", "body", "reach", "arm") if plan.params.strategy == "reach" else ("map", "body", "arm")
    by_reason = {r: sum(r in t.reasons for t in tries) for r in names}
    out.print(f"{len(plan.directions)} directions, {len(tries)} tries, {len(rows)} accepted "
              f"({plan.params.strategy} strategy); rejections by check: "
              + ", ".join(f"{r} {n}" for r, n in by_reason.items())
              + f"; planned in {doc['timing_s']['plan'] * 1e3:.1f} ms")
    if doc.get("figure"):
        out.print(f"figure: {doc['figure']}")
    if doc.get("recording"):
        out.print(f"recording: {doc['recording']} (open it in Foxglove)")
