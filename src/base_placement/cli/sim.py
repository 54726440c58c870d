"""``base-placement demo``, ``sim export`` and ``sim experiment``: the MuJoCo backend from the CLI."""

from __future__ import annotations

import math
from pathlib import Path

import typer
from rich.table import Table

from base_placement.cli.options import (
    CHAIRS_OPTION,
    CLUTTER_OPTION,
    CONFIG_OPTION,
    DEPTH_NOISE_OPTION,
    JSON_OPTION,
    OBJECT_OPTION,
    RETRY_OPTION,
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
from base_placement.cli.usage import flag_names
from base_placement.sim.experiment import MAX_TRIALS  # data only: no MuJoCo import
from base_placement.sim.scene import MAX_JITTER

#: Words the simulation's messages use for the options of demo and sim experiment.
SIM_FLAGS = {"cell": "--cell", "cx": "--cell", "cy": "--cell", "approach": "--approach",
             "localization_noise": "--localization-noise", "jitter": "--jitter", "kind": "--object",
             "chairs": "--chairs", "clutter": "--clutter", "seed": "--seed", "trials": "--trials",
             "depth_noise": "--depth-noise"}

sim_app = typer.Typer(help="The MuJoCo simulation backend.", no_args_is_help=True)



def _check_cell(cell: tuple[int, int]) -> tuple[int, int]:
    from base_placement.sim.scene import cell_position

    cell_position(*cell)  # raises a named error for a cell off the paper's 3 x 4 grid
    return (int(cell[0]), int(cell[1]))


def demo_command(
    cell: tuple[int, int] = typer.Option((1, 0), "--cell", help="Paper grid cell X Y (x 0..2 across, y 0..3 along the table)."),
    approach: str = typer.Option("proposed", "--approach", help="proposed (Algorithms 1+2) or baseline (fixed goal by the short edge)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the start pose and everything random."),
    out_dir: Path | None = typer.Option(Path("out/demo"), "--out", help="Directory for figures."),
    config_path: Path | None = CONFIG_OPTION,
    retry_unreachable: bool = RETRY_OPTION,
    localization_noise: tuple[float, float] = typer.Option((0.0, 0.0), "--localization-noise", help="Std of the final-pose error after navigation: metres, radians."),
    jitter: float = typer.Option(0.0, "--jitter", min=0.0, max=MAX_JITTER, help="Half-width (m) of the object's seeded offset within its cell."),
    object_kind: str = OBJECT_OPTION,
    chairs: int = CHAIRS_OPTION,
    clutter: int = CLUTTER_OPTION,
    depth_noise: str = DEPTH_NOISE_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """Run the whole workflow in simulation: sense, plan stand points, drive, pick up."""
    from base_placement.depth_noise import DepthNoise
    from base_placement.io import validate as files
    from base_placement.io.config import params_with_overrides
    from base_placement.sim.workflow import DemoConfig, run_demo

    # Everything is checked before anything is created; the figures' folder is made when written.
    with flag_names(SIM_FLAGS):
        DepthNoise.profile(depth_noise)
        config = DemoConfig(cell=_check_cell(cell), approach=approach, seed=seed,
                            out=files.output_dir(out_dir, "--out") if out_dir is not None else None,
                            params=params_with_overrides(config_path, {}),
                            retry_unreachable=retry_unreachable,
                            localization_noise=localization_noise, object_jitter=jitter,
                            object_kind=object_kind, chairs=chairs, clutter=clutter,
                            depth_noise=depth_noise)
    with err.status("starting") as status:
        report = run_demo(
            config, on_stage=lambda name: status.update(f"stage: {name}"),
            on_attempt=lambda a: status.update(
                f"navigation to ({a.goal.x:.2f}, {a.goal.y:.2f}) {'ok' if a.navigated else 'failed'}"))
    doc = report.as_dict()
    if as_json:
        print_json(doc)
    else:
        _print_report(doc)
    if report.figure_error:
        fail(report.figure_error)
        raise typer.Exit(EXIT_USAGE)
    if not report.success:
        raise typer.Exit(EXIT_FAILED)


def _print_report(doc: dict) -> None:
    o = doc["object"]
    out.print(styled(("demo", "bold"), f": cell {tuple(doc['cell'])}, approach {doc['approach']}, seed {doc['seed']}"))
    out.print(styled(f"object at ({o['position'][0]:.3f}, {o['position'][1]:.3f}, {o['position'][2]:.3f}) m, "
                     f"size {o['size'][0]:.3f} x {o['size'][1]:.3f} m ",
                     (f"(position and size from the {o['source']}, not perception)", "yellow")))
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
    for col in ("#", "goal x", "goal y", "goal yaw (deg)", "navigated", "pickup"):
        attempts.add_column(col, justify="right")
    for i, a in enumerate(doc["attempts"], 1):
        g = a["goal"]
        attempts.add_row(str(i), f"{g['x']:.3f}", f"{g['y']:.3f}", f"{math.degrees(g['yaw']):.1f}",
                         "yes" if a["navigated"] else styled(("no", "red")), a["pickup"] or "-")
    out.print(attempts)
    p = doc["pickup"]
    if doc["success"]:
        out.print(styled(("success", "bold green"), f": {p['grasp']} grasp, lifted {p['lift_height_m'] * 100:.1f} cm"))
    else:
        detail = f" ({p['detail']})" if p and p.get("detail") else ""
        out.print(styled(("failed", "bold red"), f": {doc['failure_reason']}{detail}"))
    for f in doc["figures"]:
        out.print(f"figure: {f}")


@sim_app.command("export")
def export_command(
    out_dir: Path = typer.Option(..., "--out", help="Directory to write the files to."),
    cell: tuple[int, int] = typer.Option((1, 0), "--cell", help="Paper grid cell X Y."),
    seed: int = typer.Option(0, "--seed", help="Seed of the start pose and of the sensor noise."),
    depth_noise: str = DEPTH_NOISE_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """Write map, RGB-D frame, camera, cloud and ground truth for `base-placement plan`."""
    from base_placement.depth_noise import DepthNoise
    from base_placement.io import validate as files
    from base_placement.io.outdir import ensure_output_dir
    from base_placement.sim.export import export_scene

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


@sim_app.command("experiment")
def experiment_command(
    trials: int = typer.Option(5, "--trials", min=1, max=MAX_TRIALS,
                               help=f"Trials per cell and approach (the paper: 5; at most {MAX_TRIALS})."),
    approach: str = typer.Option("both", "--approach", help="both, proposed or baseline."),
    cell: tuple[int, int] | None = typer.Option(None, "--cell", help="Only this cell X Y (default: all 12)."),
    seed: int = typer.Option(0, "--seed", help="First seed; trial i in cell k uses seed + 12 i + k, for both approaches."),
    localization_noise: tuple[float, float] = typer.Option((0.02, 0.02), "--localization-noise", help="Std of the final-pose error after navigation: metres, radians."),
    jitter: float = typer.Option(0.03, "--jitter", min=0.0, max=MAX_JITTER, help="Half-width (m) of the object's seeded offset within its cell."),
    out_dir: Path | None = typer.Option(Path("out/experiment"), "--out", help="Directory for heatmap.png and trials.json."),
    config_path: Path | None = CONFIG_OPTION,
    retry_unreachable: bool = RETRY_OPTION,
    object_kind: str = OBJECT_OPTION,
    chairs: int = CHAIRS_OPTION,
    clutter: int = CLUTTER_OPTION,
    depth_noise: str = DEPTH_NOISE_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """The paper's grasping experiment in simulation: every cell, both approaches, paired seeds."""
    import json

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from base_placement.core.errors import InvalidParameterError
    from base_placement.depth_noise import DepthNoise
    from base_placement.io.config import params_with_overrides
    from base_placement.sim.experiment import (
        CELLS,
        PAPER_SUCCESSES,
        PAPER_TRIALS,
        run_experiment,
    )
    from base_placement.sim.workflow import APPROACHES, DemoConfig
    from base_placement.viz.heatmap import plot_success_heatmaps

    if approach not in ("both", *APPROACHES):
        raise InvalidParameterError(f"--approach must be both, proposed or baseline, got {approach!r}")
    approaches = APPROACHES if approach == "both" else (approach,)
    params = params_with_overrides(config_path, {})
    with flag_names(SIM_FLAGS):
        DepthNoise.profile(depth_noise)
        cells = (_check_cell(cell),) if cell is not None else CELLS
        if out_dir is not None:  # checked now, created only when the results are written
            from base_placement.io import validate as files

            files.output_dir(out_dir, "--out")
        DemoConfig(cell=cells[0], seed=seed, params=params, localization_noise=localization_noise,
                   object_jitter=jitter, retry_unreachable=retry_unreachable,
                   object_kind=object_kind, chairs=chairs, clutter=clutter,
                   depth_noise=depth_noise)  # every trial's checks, before the first trial
    total = len(cells) * len(approaches) * trials
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeRemainingColumn(), console=err, transient=True) as progress:
        task = progress.add_task("trials", total=total)
        result = run_experiment(
            cells=cells, approaches=approaches, trials=trials, first_seed=seed,
            localization_noise=localization_noise, object_jitter=jitter, params=params,
            retry_unreachable=retry_unreachable, depth_noise=depth_noise,
            scene={"object_kind": object_kind, "chairs": chairs, "clutter": clutter}, on_trial=lambda t: progress.update(
                task, advance=1, description=f"cell {t.cell} {t.approach} seed {t.seed}: "
                                             f"{'ok' if t.success else t.failure_reason}"))
    doc = result.as_dict()
    if out_dir is not None:
        from base_placement.io.outdir import ensure_output_dir

        ensure_output_dir(out_dir)
        (out_dir / "trials.json").write_text(json.dumps(doc, indent=2))
        panels = {f"simulated {a}": {c: result.successes(a, c) for c in cells} for a in approaches}
        for a in approaches:
            panels[f"paper (real HSR) {a}"] = {c: (PAPER_SUCCESSES[c][APPROACHES.index(a)], PAPER_TRIALS)
                                               for c in cells}
        heatmap = plot_success_heatmaps(
            panels, out_dir / "heatmap.png",
            title=f"{trials} trials per cell; localisation noise {localization_noise[0]:g} m / "
                  f"{localization_noise[1]:g} rad, object jitter {jitter:g} m, depth {depth_noise}")
        doc["figures"] = [str(heatmap), str(out_dir / "trials.json")]
    if as_json:
        print_json(doc)
        return
    table = Table(title=f"successes per cell ({trials} trials each; paper: {PAPER_TRIALS} on a real HSR)")
    table.add_column("cell")
    for a in approaches:
        table.add_column(f"sim {a}", justify="right")
    for a in approaches:
        table.add_column(f"paper {a}", justify="right")
    for c in cells:
        table.add_row(f"({c[0]}, {c[1]})",
                      *[f"{result.successes(a, c)[0]}/{trials}" for a in approaches],
                      *[f"{PAPER_SUCCESSES[c][APPROACHES.index(a)]}/{PAPER_TRIALS}" for a in approaches])
    out.print(table)
    for a in approaches:
        ok, n = result.successes(a)
        reasons = ", ".join(f"{k} {v}" for k, v in result.failure_reasons(a).items()) or "none"
        out.print(f"{a}: {ok}/{n} ({100 * ok / n:.1f} %); failures: {reasons}")
    for f in doc.get("figures", []):
        out.print(f"wrote {f}")
