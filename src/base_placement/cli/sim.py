"""``base-placement demo``, ``sim export`` and ``sim experiment``: the MuJoCo backend from the CLI."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import typer
from rich.table import Table

from base_placement.cli.options import (
    CELL,
    BASE_SLACK_OPTION,
    CHAIRS_OPTION,
    CLUTTER_OPTION,
    CONFIG_OPTION,
    DEPTH_NOISE_OPTION,
    SIM_ROBOT_OPTION,
    PERCEPTION_OPTION,
    SELECT_OPTION,
    JSON_OPTION,
    OBJECT_OPTION,
    NO_SECOND_LOOK_OPTION,
    REPLANS_OPTION,
    OPEN_LOOP_OPTION,
    RETRY_OPTION,
    RECORD_OPTION,
    STRATEGY_OPTION,
)
from base_placement.cli.output import (
    EXIT_FAILED,
    EXIT_USAGE,
    err,
    fail,
    out,
    print_json,
    styled,
)
from base_placement.cli.robots import sim_robot_profile
from base_placement.cli.usage import flag_names
from base_placement.sim.limits import MAX_JITTER

#: Words the simulation's messages use for the options of demo and sim experiment.
SIM_FLAGS = {"cell": "--cell", "cx": "--cell", "cy": "--cell", "approach": "--approach",
             "localization_noise": "--localization-noise", "jitter": "--jitter", "kind": "--object",
             "chairs": "--chairs", "clutter": "--clutter", "seed": "--seed", "trials": "--trials",
             "depth_noise": "--depth-noise", "perception": "--perception", "select": "--select",
             "replans": "--replans"}

sim_app = typer.Typer(help="The MuJoCo simulation backend.", no_args_is_help=True)



def _check_cell(cell: tuple[int, int]) -> tuple[int, int]:
    from base_placement.sim.scene import cell_position

    cell_position(*cell)  # raises a named error for a cell off the paper's 3 x 4 grid
    return (int(cell[0]), int(cell[1]))


def demo_command(
    cell: tuple[int, int] = typer.Option((1, 0), "--cell", metavar=CELL, help="Paper grid cell (x 0..2 across, y 0..3 along the table)."),
    approach: str = typer.Option("proposed", "--approach", metavar="proposed|baseline", help="proposed (Algorithms 1+2) or baseline (fixed goal by the short edge)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the start pose and everything random."),
    out_dir: Path | None = typer.Option(Path("out/demo"), "--out", help="Directory for figures."),
    config_path: Path | None = CONFIG_OPTION,
    retry_unreachable: bool = RETRY_OPTION,
    localization_noise: tuple[float, float] = typer.Option((0.0, 0.0), "--localization-noise", metavar="M RAD", help="Std of the final-pose error after navigation: metres, radians."),
    jitter: float = typer.Option(0.0, "--jitter", min=0.0, max=MAX_JITTER, help="Half-width (m) of the object's seeded offset within its cell."),
    object_kind: str = OBJECT_OPTION,
    chairs: int = CHAIRS_OPTION,
    clutter: int = CLUTTER_OPTION,
    depth_noise: str | None = DEPTH_NOISE_OPTION,
    base_slack: float = BASE_SLACK_OPTION,
    strategy: str | None = STRATEGY_OPTION,
    robot: str = SIM_ROBOT_OPTION,
    perception: str = PERCEPTION_OPTION,
    select: str = SELECT_OPTION,
    open_loop: bool = OPEN_LOOP_OPTION,
    no_second_look: bool = NO_SECOND_LOOK_OPTION,
    replans: int = REPLANS_OPTION,
    gesture_model: Path | None = typer.Option(None, "--gesture-model", help="Gesture model .npz the virtual operator's hands are classified with (gesture train / gesture adapt --out; default: the shipped one)."),
    record: Path | None = RECORD_OPTION,
    live: int | None = typer.Option(None, "--live", min=0, max=65535, metavar="[PORT]",
                                    help="Serve the recording to Foxglove over its WebSocket on PORT (default 8765; 0: any free port)."),
    as_json: bool = JSON_OPTION,
) -> None:
    """Run the whole workflow in simulation: sense, select the target, plan stand points, drive, pick up."""
    from base_placement.io import validate as files
    from base_placement.io.config import params_with_overrides
    from base_placement.sim.workflow import DemoConfig, run_demo

    # Everything is checked before anything is created; the figures' folder is made when written.
    with flag_names(SIM_FLAGS):
        profile, depth_noise = sim_robot_profile(robot, depth_noise)
        config = DemoConfig(cell=_check_cell(cell), approach=approach, seed=seed,
                            out=files.output_dir(out_dir, "--out") if out_dir is not None else None,
                            params=params_with_overrides(config_path, {"strategy": strategy},
                                                         base=profile.planner_values()),
                            robot=profile.name,
                            retry_unreachable=retry_unreachable,
                            localization_noise=localization_noise, object_jitter=jitter,
                            object_kind=object_kind, chairs=chairs, clutter=clutter,
                            depth_noise=depth_noise, base_slack=base_slack,
                            perception=perception, select=select, open_loop=open_loop,
                            second_look=not no_second_look, replans=replans, gesture_model=gesture_model)
        if gesture_model is not None:
            from base_placement.gesture.mlp import GestureClassifier

            GestureClassifier.load(gesture_model)  # a bad file is a one-line error before anything runs
        if record is not None:
            files.output_file(record, "--record", (".mcap",))
    recorder = open_recorder(record, live)
    try:
        with err.status("starting") as status:
            report = run_demo(
                config, on_stage=lambda name: status.update(f"stage: {name}"),
                on_attempt=lambda a: status.update(
                    f"navigation to ({a.goal.x:.2f}, {a.goal.y:.2f}) {'ok' if a.navigated else 'failed'}"),
                recorder=recorder)
        if recorder is not None and recorder.url is not None and sys.stdin.isatty():
            err.print(f"serving the recording on {recorder.url}; Ctrl-C to stop")
            _wait_for_interrupt()
    finally:
        if recorder is not None:
            recorder.close()
    doc = report.as_dict()
    doc["recording"] = None if record is None else str(record)
    if as_json:
        print_json(doc)
    else:
        _print_report(doc)
    if report.figure_error:
        fail(report.figure_error)
        raise typer.Exit(EXIT_USAGE)
    if not report.success:
        raise typer.Exit(EXIT_FAILED)


def open_recorder(path: Path | None, live: int | None):
    """A :class:`~base_placement.record.recorder.Recorder` for ``--record`` and ``--live`` (None
    without either); a port that cannot be served is a user error naming it."""
    if path is None and live is None:
        return None
    from base_placement.record.recorder import Recorder

    recorder = Recorder(path, live_port=live)
    if recorder.url is not None:
        err.print(f"live: Foxglove can connect to {recorder.url} (Open connection > Foxglove WebSocket)")
    return recorder


def _wait_for_interrupt() -> None:
    import time

    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass


def _print_selection(sel: dict | None) -> None:
    if not sel or sel["by"] != "gesture":
        if sel and sel["by"] == "cell":
            out.print("target: the detection nearest the cell's object (--select cell)")
        return
    for e in sel.get("events", []):
        out.print(f"  gesture {e['time_s']:5.1f} s  {e['state']:<10} {e['message']}")
    if sel["intended"]:
        out.print(styled(("gesture", "bold"), f": the operator pointed at the object, box {tuple(sel['bbox'])}"))
    else:
        out.print(styled(("gesture selection failed", "bold red"), f": {sel['failure']}"
                         + (f" ({sel['reason']})" if sel.get("reason") else "")))


def _print_report(doc: dict) -> None:
    o = doc["object"]
    out.print(styled(("demo", "bold"), f": cell {tuple(doc['cell'])}, approach {doc['approach']}, seed {doc['seed']}"))
    if o["position"] is None:
        out.print(styled(("object not detected", "bold red"), f": {doc['perception']['error']}"))
    elif o["source"] == "perception":
        out.print(f"object at ({o['position'][0]:.3f}, {o['position'][1]:.3f}, {o['position'][2]:.3f}) m, "
                  f"size {o['size'][0]:.3f} x {o['size'][1]:.3f} m, detected by perception "
                  f"({doc['perception']['detected_objects']} object(s) on the table; "
                  f"{o['position_error_m'] * 100:.1f} cm from the simulator's position)")
    else:
        out.print(styled(f"object at ({o['position'][0]:.3f}, {o['position'][1]:.3f}, {o['position'][2]:.3f}) m, "
                         f"size {o['size'][0]:.3f} x {o['size'][1]:.3f} m ",
                         ("(position and size from the simulator: --perception truth)", "yellow")))
    _print_selection(doc.get("selection"))
    cloud = doc["cloud"]
    out.print(styled(f"head camera cloud: {cloud['points']} points ({cloud['dropped_invalid']} invalid pixels dropped; "
                     f"depth model: {cloud['depth_noise']})",
                     (", ray-cast fallback (no GL)" if cloud["raycast_fallback"] else "", "yellow")))
    out.print(f"stand-point candidates (Algorithm 1): {doc['candidates']}"
              + ("" if doc["approach"] == "proposed" else " (not used by the baseline)"))
    stages = Table(title="stages")
    stages.add_column("stage")
    stages.add_column("wall time", justify="right")
    for name, seconds in doc["timings_s"].items():
        stages.add_row(name, f"{seconds:.2f} s")
    out.print(stages)
    attempts = Table(title="navigation attempts (Algorithm 2)")
    for col in ("#", "goal x", "goal y", "goal yaw (deg)", "navigated", "look again", "pickup"):
        attempts.add_column(col, justify="right")
    for i, a in enumerate(doc["attempts"], 1):
        g = a["goal"]
        attempts.add_row(str(i), f"{g['x']:.3f}", f"{g['y']:.3f}", f"{math.degrees(g['yaw']):.1f}",
                         "yes" if a["navigated"] else styled(("no", "red")), _look_cell(a.get("look")),
                         a["pickup"] or "-")
    out.print(attempts)
    if not doc["reobservation"]["closed_loop"]:
        out.print("open loop (--open-loop): the pickup got the object as measured from the start pose")
    p = doc["pickup"]
    if doc["success"]:
        out.print(styled(("success", "bold green"), f": {p['grasp']} grasp, lifted {p['lift_height_m'] * 100:.1f} cm"))
    else:
        detail = f" ({p['detail']})" if p and p.get("detail") else ""
        out.print(styled(("failed", "bold red"), f": {doc['failure_reason']}{detail}"))
    for f in doc["figures"]:
        out.print(f"figure: {f}")
    if doc.get("recording"):
        out.print(f"recording: {doc['recording']} (open it in Foxglove; layout: docs/foxglove_layout.json)")


def _look_cell(look: dict | None) -> str:
    """An attempt's look from the stand point, in a few words."""
    if look is None:
        return "-"
    if look["remeasured"] is None:
        return styled(("object lost", "red"))
    text = f"moved {look['correction_m'] * 100:.1f} cm, {math.degrees(look['correction_rad']):+.1f} deg"
    return text if look["verdict"] == "ok" else styled((f"{text}; stand point no good", "red"))


@sim_app.command("export")
def export_command(
    out_dir: Path = typer.Option(..., "--out", help="Directory to write the files to."),
    cell: tuple[int, int] = typer.Option((1, 0), "--cell", metavar=CELL, help="Paper grid cell (x 0..2 across, y 0..3 along the table)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the start pose and of the sensor noise."),
    depth_noise: str | None = DEPTH_NOISE_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """Write map, RGB-D frame, camera, cloud and ground truth for `base-placement plan`."""
    from base_placement.depth_noise import DepthNoise
    from base_placement.io import validate as files
    from base_placement.io.outdir import ensure_output_dir
    from base_placement.sim.export import export_scene

    depth_noise = depth_noise or "structured-light"  # the simulated HSR-like robot's camera
    with flag_names(SIM_FLAGS):
        DepthNoise.profile(depth_noise)
        checked_cell = _check_cell(cell)
    ensure_output_dir(files.output_dir(out_dir, "--out"))
    with err.status("exporting the simulated scene"):
        doc = export_scene(out_dir, cell=checked_cell, seed=seed, depth_noise=depth_noise)
    if as_json:
        print_json(doc)
        return
    for f in doc["files"]:
        out.print(f"wrote {f}")
    p, s = doc["object"]["position"], doc["object"]["size"]
    out.print("plan on it with:\n  base-placement plan "
              f"--map {out_dir}/map.yaml --cloud {out_dir}/cloud.ply "
              f"--object {p[0]:.4f} {p[1]:.4f} {p[2]:.4f} --object-size {s['width']:.3f} {s['height']:.3f} "
              f"--robot-pose {doc['robot_start']['x']:.3f} {doc['robot_start']['y']:.3f} {doc['robot_start']['yaw']:.3f}",
              soft_wrap=True)


# The experiment campaigns live in their own module (base_placement.campaign, cli/experiment.py).
from base_placement.cli.experiment import experiment_command  # noqa: E402

sim_app.command("experiment")(experiment_command)
