"""``base-placement eval perception``: detection accuracy on the simulator's frames, or on recorded
frames with measured truth (``--frames``)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from base_placement.cli.options import DEPTH_NOISE_OPTION, JSON_OPTION
from base_placement.cli.output import EXIT_FAILED, err, out, print_json, styled

eval_app = typer.Typer(help="Evaluate a stage against ground truth: the simulator's, or recorded frames with a truth.json.", no_args_is_help=True)


#: Where the recorded frames come from, for a ``--frames`` folder that is not there.
RECORDED_FRAMES = ("recorded RGB-D frames are not part of the repository: they are the shared data set "
                   "(shared/data/rgbd/ beside the checkout: twelve frames others published with NVlabs' "
                   "UnseenObjectClustering and 6dof-graspnet and the TUM RGB-D benchmark, each with a "
                   "truth.json; see the docs' Reproducing page)")


def check_recorded(frames: list[Path]) -> None:
    """Refuse a ``--frames`` folder that is not there, saying where recorded frames come from."""
    from base_placement.core.errors import InvalidInputError

    missing = [str(f) for f in frames if not f.exists()]
    if missing:
        raise InvalidInputError(f"--frames {missing[0]}: no such folder; {RECORDED_FRAMES}")


@eval_app.command("perception")
def perception_command(
    clutter: list[int] = typer.Option([0, 4], "--clutter", min=0, max=8, metavar="N",
                                      help="Clutter counts to evaluate (repeat the flag; default 0 and 4)."),
    seed: int = typer.Option(0, "--seed", help="First seed; scene i uses seed + i."),
    depth_noise: str | None = DEPTH_NOISE_OPTION,
    vessels: int = typer.Option(0, "--vessels", min=0, max=4, metavar="N",
                                help="Add N handled vessels (a mug, a jug, in turn) to every scene; "
                                     "0 (the default): the scenes of the campaigns."),
    frames: list[Path] | None = typer.Option(
        None, "--frames", metavar="DIR", help="Recorded frame folders with a truth.json (or folders of them; repeat "
                               "the flag): evaluate on these instead of the simulator's frames."),
    as_json: bool = JSON_OPTION,
) -> None:
    """Detect objects in head-camera frames over all 12 cells, every target kind and clutter
    count; compare with the simulator's ground truth; print the error table. Exits 1 when the
    limits are not met (every target found, its errors within 2 cm horizontally and 1.5 cm in
    height and width; no phantom, no split). With --frames: the same on recorded frames with a truth.json,
    exit 1 unless every trusted object is found within its limits and no detection is a phantom."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    if frames:
        check_recorded(frames)
        _frames_command(frames, as_json)
        return

    from base_placement.depth_noise import DepthNoise
    from base_placement.sim.scene import CELLS
    from base_placement.sim.perception_eval import KINDS, run_perception_eval

    depth_noise = depth_noise or "structured-light"  # the simulated HSR-like robot's camera
    DepthNoise.profile(depth_noise)
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeRemainingColumn(), console=err, transient=True) as progress:
        task = progress.add_task("frames", total=len(CELLS) * len(KINDS) * len(clutter))
        result = run_perception_eval(
            clutter=tuple(clutter), first_seed=seed, depth_noise=depth_noise, vessels=vessels,
            on_frame=lambda f: progress.update(task, advance=1, description=f"cell {f.cell} {f.kind} clutter {f.clutter}"))
    doc = result.as_dict()
    if as_json:
        print_json(doc)
    else:
        _print_table(doc)
    if not doc["meets_limits"]:
        raise typer.Exit(EXIT_FAILED)


def _cm(stat: dict | None, key: str) -> str:
    return "-" if stat is None else f"{stat[key] * 100:.1f}"


def _kinds_table(title: str, kinds: dict) -> Table:
    """One row per object kind: counts, and the errors' median / max in cm."""
    table = Table(title=title)
    for col in ("kind", "objects", "found", "missed", "measured", "horizontal", "height", "width"):
        table.add_column(col, justify="right")
    for kind, r in kinds.items():
        table.add_row(kind, str(r["objects"]), str(r["found"]), str(r["missed"]), str(r["measured"]),
                      *[f"{_cm(r[e], 'median')} / {_cm(r[e], 'max')}" for e in ("horizontal", "height", "width")])
    return table


def _print_table(doc: dict) -> None:
    from base_placement.sim.perception_eval import MIN_VISIBLE_WIDTH_PX

    lim = doc["limits"]
    out.print(_kinds_table(f"perception on {doc['frames']} simulated head-camera frames "
                           f"(depth model: {doc['depth_noise']}); errors in cm, median / max", doc["kinds"]))
    out.print(f"phantoms {doc['phantoms']}, split objects {doc['splits']}; limits: horizontal "
              f"{lim['horizontal'] * 100:g} cm, height {lim['height'] * 100:g} cm, width {lim['width'] * 100:g} cm; "
              f"detection {doc['detect_s']['median'] * 1e3:.0f} ms median per frame")
    if doc.get("not_required"):
        out.print(f"not required (seen only as a strip under {MIN_VISIBLE_WIDTH_PX} px wide, not found): "
                  + ", ".join(f"{n['name']} (cell {tuple(n['cell'])} {n['kind']} clutter {n['clutter']} seed {n['seed']})"
                              for n in doc["not_required"]))
    for f in doc["failures"]:
        out.print(f"  cell {tuple(f['cell'])} {f['kind']} clutter {f['clutter']} seed {f['seed']}: "
                  + ", ".join(x for x in (f["error"], f"missed {f['missed']}" if f["missed"] else "",
                                          f"over limit {f['over_limit']}" if f["over_limit"] else "",
                                          f"{f['phantoms']} phantom(s)" if f["phantoms"] else "",
                                          f"{f['splits']} split(s)" if f["splits"] else "") if x))
    out.print(styled(("meets the limits", "bold green")) if doc["meets_limits"]
              else styled(("does not meet the limits", "bold red")))


def _frames_command(frames: list[Path], as_json: bool) -> None:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from base_placement.perception.frame_eval import FramesEval, evaluate_frame, find_frames

    folders = find_frames(frames)
    results = []
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), console=err,
                  transient=True) as progress:
        task = progress.add_task("frames", total=len(folders))
        for folder in folders:
            progress.update(task, description=f"frame {folder.name}")
            results.append(evaluate_frame(folder))
            progress.update(task, advance=1)
    doc = FramesEval(tuple(results)).as_dict()
    if as_json:
        print_json(doc)
    else:
        _print_frames_table(doc)
    if not doc["meets_limits"]:
        raise typer.Exit(EXIT_FAILED)


def _print_frames_table(doc: dict) -> None:
    out.print(_kinds_table(f"perception on {doc['frames']} recorded frames; errors in cm, median / max",
                           doc["kinds"]))
    out.print(f"found {doc['found']} of {doc['objects']} trusted objects within their limits; "
              f"phantoms {doc['phantoms']}; detection {doc['detect_s']['median'] * 1e3:.0f} ms median per frame")
    for f in doc["failures"]:
        out.print(f"  {f['frame']}: {f['object']} {f['status']}: {f['why']}")
    for f in doc["per_frame"]:
        for p in f["phantoms"]:
            x, y, _ = p["position"]
            out.print(f"  {f['frame']}: phantom at ({x:.3f}, {y:.3f}) m, {p['height'] * 100:.1f} cm high, "
                      f"bbox {' '.join(str(v) for v in p['bbox'])}")
    out.print(styled(("meets the limits", "bold green")) if doc["meets_limits"]
              else styled(("does not meet the limits", "bold red")))


@eval_app.command("depth-noise")
def depth_noise_command(
    frames: list[Path] = typer.Option(..., "--frames", metavar="DIR", help="Recorded frame folders (camera.json and depth; "
                                                            "or folders of them; repeat the flag)."),
    as_json: bool = JSON_OPTION,
) -> None:
    """Measure how a real sensor's pixels scatter about the supporting plane, by range and
    incidence angle, and compare with the depth sensor model (DepthNoise)."""
    from base_placement.depth_calibration import measure_frames
    from base_placement.perception.frame_eval import find_frames

    check_recorded(frames)
    bins = measure_frames(find_frames(frames, marker="camera.json"))
    if as_json:
        print_json({"bins": [b.as_dict() for b in bins]})
        return
    table = Table(title="depth noise on the supporting plane: measured (local) vs the model, axial sigma in mm")
    for col in ("sensor", "range (m)", "incidence (deg)", "pixels", "measured", "model", "ratio", "plane RMS"):
        table.add_column(col, justify="right")
    for b in bins:
        table.add_row(b.sensor, f"{b.range_m[0]:.2f}-{b.range_m[1]:.2f}", f"{b.angle_deg[0]:.0f}-{b.angle_deg[1]:.0f}",
                      str(b.pixels), f"{b.measured * 1e3:.2f}", f"{b.model * 1e3:.2f}",
                      f"{b.measured / b.model:.2f}", f"{b.plane * 1e3:.2f}")
    out.print(table)
